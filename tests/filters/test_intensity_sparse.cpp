// Intensity filter on reflective-like frames: a contiguous float intensity column (PointCloudf)
// where ≈ 1 point in 70 passes, in runs — the 64-point "none kept" skip of the selection — against
// a brute-force oracle, at every alignment of the runs and sizes around the 64/256 boundaries.
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/filters/intensity_filter.hpp"
#include "filters/filter_test_support.hpp"

namespace {

/// A SoA cloud of n points whose intensities are diffuse (0–100) except runs of bright returns
/// (101–255) starting every ≈ 70 points; a few NaN intensities and NaN coordinates.
lidarloc::PointCloudf sparse_reflective_cloud(std::size_t n, std::uint64_t seed) {
  lidarloc::Rng rng(seed);
  lidarloc::PointCloudf c;
  c.has_intensity = true;
  c.resize(n);
  std::size_t run = 0;
  for (std::size_t i = 0; i < n; ++i) {
    c.x[i] = float(rng.uniform(-5, 5));
    c.y[i] = float(rng.uniform(-5, 5));
    c.z[i] = float(rng.uniform(-1, 2));
    if (run == 0 && rng.uniform_index(70) == 0) run = 1 + rng.uniform_index(6);
    if (run > 0) {
      c.intensity[i] = float(101 + rng.uniform_index(155));
      --run;
    } else {
      c.intensity[i] = float(rng.uniform_index(101));
    }
    const std::uint32_t r = rng.uniform_index(300);
    if (r == 0) c.intensity[i] = std::numeric_limits<float>::quiet_NaN();
    if (r == 1) c.y[i] = std::numeric_limits<float>::quiet_NaN();
  }
  return c;
}

std::vector<std::uint32_t> sparse_oracle(const lidarloc::PointCloudf& c, float thr, bool finite_only) {
  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const bool finite = std::isfinite(c.x[i]) && std::isfinite(c.y[i]) && std::isfinite(c.z[i]);
    if (c.intensity[i] >= thr && (finite || !finite_only)) out.push_back(std::uint32_t(i));
  }
  return out;
}

}  // namespace

TEST_CASE("intensity filter on sparse reflective runs matches the oracle at every alignment",
          "[filters][intensity]") {
  using namespace lidarloc;
  using lidarloc_test::apply_to;
  for (std::size_t n : {63u, 64u, 65u, 127u, 128u, 255u, 256u, 257u, 320u, 1000u, 27700u}) {
    const PointCloudf c = sparse_reflective_cloud(n, 500 + n);
    for (float thr : {101.f, 180.f, 0.f, 300.f}) {
      for (const bool finite_only : {false, true}) {
        IntensityFilterParams p;
        p.min_intensity = thr;
        p.drop_non_finite = finite_only;
        std::vector<std::uint32_t> out;
        const FilterResult r = apply_to(IntensityFilter(p), c.view(), out);
        REQUIRE(r.ok());
        CHECK(out == sparse_oracle(c, thr, finite_only));
      }
    }
  }
  // A single bright point at each position of a 64-point group (and of the next one).
  for (std::size_t at = 0; at < 130; ++at) {
    PointCloudf c;
    c.has_intensity = true;
    c.resize(200);
    for (std::size_t i = 0; i < c.size(); ++i) c.x[i] = c.y[i] = c.z[i] = 1.f, c.intensity[i] = 50.f;
    c.intensity[at] = 101.f;
    IntensityFilterParams p;
    std::vector<std::uint32_t> out;
    apply_to(IntensityFilter(p), c.view(), out);
    REQUIRE(out.size() == 1);
    CHECK(out[0] == at);
  }
}
