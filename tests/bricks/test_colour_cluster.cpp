// CIELAB conversion against published reference values, and Algorithm 6 (spatial + colour
// clustering with a running mean) on a ring across bricks stacked without gaps (paper 002 §3.6).
#include <cmath>
#include <cstdint>
#include <numeric>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/bricks/colour_clusterer.hpp"
#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/core/rng.hpp"

using namespace lidarloc;

TEST_CASE("sRGB to CIELAB matches the reference values", "[bricks][colour]") {
  // Reference L*a*b* (D65) of the sRGB primaries, white, black and a mid grey.
  struct Ref {
    Rgb8 rgb;
    double L, a, b;
  };
  const Ref refs[] = {{{255, 255, 255}, 100.0, 0.0, 0.0},     {{0, 0, 0}, 0.0, 0.0, 0.0},
                      {{255, 0, 0}, 53.2408, 80.0925, 67.2032}, {{0, 255, 0}, 87.7347, -86.1827, 83.1793},
                      {{0, 0, 255}, 32.2970, 79.1875, -107.8602}, {{128, 128, 128}, 53.5850, 0.0, 0.0}};
  for (const Ref& r : refs) {
    const Lab lab = rgb_to_lab(r.rgb);
    CHECK(lab.x() == Approx(r.L).margin(0.01));
    CHECK(lab.y() == Approx(r.a).margin(0.02));
    CHECK(lab.z() == Approx(r.b).margin(0.02));
  }
  CHECK(delta_e76(rgb_to_lab({255, 0, 0}), rgb_to_lab({255, 0, 0})) == 0.f);
  // Green and blue brick paints are far apart in L*a*b* (the thesis's reason to use it).
  const BrickPalette pal;
  const auto lab = pal.lab();
  CHECK(delta_e76(lab[1], lab[2]) > 50.f);
  CHECK(delta_e76(lab[0], lab[3]) > 25.f);  // red vs orange: the closest pair
}

namespace {
/// A ring crossing `colours.size()` bricks of the given lengths stacked end to end without gaps,
/// 4 m in front of the sensor, points every 0.014 m; per-point colours with camera noise.
struct Ring {
  PointCloudf cloud;
  std::vector<Lab> lab;
  std::vector<std::uint32_t> idx;
};
Ring stacked(const std::vector<Rgb8>& colours, const std::vector<double>& lengths, double noise, std::uint64_t seed) {
  Ring r;
  Rng rng(seed);
  double y = 0.0;
  for (std::size_t b = 0; b < colours.size(); ++b) {
    const double end = y + lengths[b];
    for (; y < end - 1e-9; y += 0.014) {
      r.cloud.push_back(4.0f, float(y), 0.1f);
      auto jitter = [&](std::uint8_t c) {
        return std::uint8_t(std::max(0.0, std::min(255.0, double(c) + rng.normal(0, noise))));
      };
      r.lab.push_back(rgb_to_lab({jitter(colours[b].r), jitter(colours[b].g), jitter(colours[b].b)}));
    }
    y = end;
  }
  r.idx.resize(r.cloud.size());
  std::iota(r.idx.begin(), r.idx.end(), 0u);
  return r;
}
}  // namespace

TEMPLATE_TEST_CASE("Algorithm 6 separates bricks stacked without gaps by their colour", "[bricks][colour]", float, double) {
  const BrickPalette pal;
  // red 0.3, green 0.6, blue 1.2, red 0.3 — one straight lidar segment, four bricks.
  const Ring r = stacked({pal.rgb[0], pal.rgb[1], pal.rgb[2], pal.rgb[0]}, {0.3, 0.6, 1.2, 0.3}, 12.0, 3);
  ColourClusterer<TestType> cc;
  const ColourClusterResult res = cc.cluster_ring(r.cloud.view(), r.idx, r.lab, ColourClusterParams{});
  REQUIRE(res.ok());
  REQUIRE(cc.clusters().size() == 4);
  CHECK(res.colour_splits == 3);
  const BrickClass want[] = {BrickClass::red, BrickClass::green, BrickClass::blue, BrickClass::red};
  const double len[] = {0.3, 0.6, 1.2, 0.3};
  std::size_t total = 0;
  for (std::size_t k = 0; k < 4; ++k) {
    CHECK(cc.clusters()[k].colour == want[k]);
    CHECK(double(cc.clusters()[k].length_m) == Approx(len[k]).margin(0.03));
    total += cc.clusters()[k].count;
  }
  CHECK(total == r.cloud.size());  // the point that ends a cluster starts the next one
  // The thesis's rule (no held-back outliers) cuts the dark blue brick at its noisiest pixels.
  ColourClusterParams thesis;
  thesis.tolerate_outliers = 0;
  cc.clear();
  const ColourClusterResult rt = cc.cluster_ring(r.cloud.view(), r.idx, r.lab, thesis);
  CHECK(rt.colour_splits > 3);
  // A distance gap also ends a cluster; a too-small cluster is dropped.
  ColourClusterParams p;
  p.min_size = 25;  // the 0.3 m bricks have 22 points
  cc.clear();
  const ColourClusterResult res2 = cc.cluster_ring(r.cloud.view(), r.idx, r.lab, p);
  CHECK(res2.too_small == 2);
  CHECK(cc.clusters().size() == 2);
}

TEST_CASE("Algorithm 6: the running mean keeps noisy clusters whole; gaps; bad input", "[bricks][colour]") {
  const BrickPalette pal;
  // Camera noise on one long blue brick: compared with the running mean, a noisy point
  // seldom leaves the threshold; compared with its neighbour it would.
  const Ring r = stacked({pal.rgb[2]}, {1.8}, 15.0, 9);
  ColourClusterer<float> cc;
  ColourClusterParams p;
  p.colour_distance = 30.0;
  const ColourClusterResult res = cc.cluster_ring(r.cloud.view(), r.idx, r.lab, p);
  REQUIRE(res.ok());
  CHECK(cc.clusters().size() == 1);
  std::size_t neighbour_breaks = 0;
  for (std::size_t i = 1; i < r.lab.size(); ++i) neighbour_breaks += delta_e76(r.lab[i], r.lab[i - 1]) >= 30.f;
  CHECK(neighbour_breaks > 0);
  // A gap of 0.2 m splits the ring.
  Ring g = stacked({pal.rgb[1]}, {1.2}, 5.0, 2);
  for (std::size_t i = g.cloud.size() / 2; i < g.cloud.size(); ++i) g.cloud.y[i] += 0.2f;
  cc.clear();
  const ColourClusterResult rg = cc.cluster_ring(g.cloud.view(), g.idx, g.lab, ColourClusterParams{});
  CHECK(rg.clusters == 2);
  CHECK(rg.colour_splits == 0);
  cc.clear();
  CHECK(cc.cluster_ring(g.cloud.view(), IndexSpan{}, g.lab, ColourClusterParams{}).status == ColourClusterStatus::empty_input);
  ColourClusterParams bad;
  bad.colour_distance = 0;
  CHECK(cc.cluster_ring(g.cloud.view(), g.idx, g.lab, bad).status == ColourClusterStatus::invalid_params);
}
