#include <cmath>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/grid2d/distance_transform.hpp"

using namespace lidarloc;

namespace {
std::vector<float> brute_force(const std::vector<std::uint8_t>& sites, int w, int h) {
  std::vector<float> out(std::size_t(w) * h, DistanceTransform::no_site_value());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int sy = 0; sy < h; ++sy)
        for (int sx = 0; sx < w; ++sx)
          if (sites[std::size_t(sy) * w + sx]) {
            const float d = float((x - sx) * (x - sx) + (y - sy) * (y - sy));
            float& o = out[std::size_t(y) * w + x];
            if (d < o) o = d;
          }
  return out;
}
}  // namespace

TEST_CASE("Felzenszwalb-Huttenlocher EDT equals the brute-force squared distance", "[reloc][edt]") {
  Rng rng(5);
  DistanceTransform dt;
  std::vector<float> out;
  for (int trial = 0; trial < 30; ++trial) {
    const int w = 1 + int(rng.uniform_index(23)), h = 1 + int(rng.uniform_index(19));
    const double density = trial % 3 == 0 ? 0.02 : 0.2;
    std::vector<std::uint8_t> sites(std::size_t(w) * h);
    for (auto& s : sites) s = rng.uniform01() < density ? 1 : 0;
    dt.squared(sites.data(), w, h, out);
    const std::vector<float> ref = brute_force(sites, w, h);
    REQUIRE(out.size() == ref.size());
    for (std::size_t i = 0; i < ref.size(); ++i) REQUIRE(out[i] == ref[i]);
  }
}

TEST_CASE("EDT degenerate inputs: empty, no site, single site", "[reloc][edt]") {
  DistanceTransform dt;
  std::vector<float> out;
  dt.squared(nullptr, 0, 0, out);
  CHECK(out.empty());
  std::vector<std::uint8_t> none(12, 0);
  dt.squared(none.data(), 4, 3, out);
  for (float v : out) CHECK(v == DistanceTransform::no_site_value());
  std::vector<std::uint8_t> one(100, 0);
  one[7 * 10 + 2] = 1;
  dt.squared(one.data(), 10, 10, out);
  CHECK(out[7 * 10 + 2] == 0.f);
  CHECK(out[0] == float(2 * 2 + 7 * 7));
  CHECK(out[99] == float(7 * 7 + 2 * 2));
}
