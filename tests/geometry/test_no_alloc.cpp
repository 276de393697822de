// Proves the "no allocation after warm-up" claims of the geometry and estimation modules by
// counting heap allocations (this TU defines test_geometry's counter,
// tests/support/allocation_counter.hpp).
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/estimation/kmeans.hpp"
#include "lidarloc/geometry/circle.hpp"
#include "lidarloc/geometry/circle_ransac.hpp"
#include "lidarloc/geometry/pca.hpp"
#include "lidarloc/geometry/plane_ransac.hpp"
#define LIDARLOC_DEFINE_ALLOCATION_COUNTER
#include "support/allocation_counter.hpp"


using namespace lidarloc;

TEST_CASE("geometry and estimation allocate nothing after warm-up", "[geometry][alloc]") {
  Rng rng(81);
  PointCloudf cloud;
  for (int i = 0; i < 300; ++i) {
    float x = float(6 + rng.normal(0, 0.003));
    if (i % 10 == 0) x += 0.3f;
    // (named draws: a call's argument order is unspecified; this is the order g++ used)
    const float z = float(rng.uniform(-0.21, 0.21)), y = float(rng.uniform(-0.085, 0.085));
    cloud.push_back(x, y, z);
  }
  std::vector<std::uint32_t> subset;
  for (std::uint32_t i = 0; i < 300; i += 2) subset.push_back(i);
  std::vector<Eigen::Vector2f> rim;
  for (int i = 0; i < 25; ++i) {
    const double a = rng.uniform(0, 6.283);
    rim.emplace_back(float(0.07 * std::cos(a)), float(0.07 * std::sin(a)));
  }
  rim.emplace_back(0.3f, 0.1f);

  PlaneRansacParams pp;
  pp.ransac.threshold = 0.02;
  PlaneRansac<float> plane_ransac(pp);
  CircleRansacParams cp;
  cp.ransac.threshold = 0.003;
  cp.known_radius = 0.07;
  CircleRansac<float> circle_ransac(cp);
  KMeans2<float> km;

  auto frame = [&] {
    bool ok = true;
    ok &= compute_pca<float>(cloud.view()).ok();
    ok &= compute_pca<float>(cloud.view(), IndexSpan(subset)).ok();
    ok &= plane_ransac.fit(cloud.view()).ok();
    ok &= plane_ransac.fit(cloud.view(), IndexSpan(subset)).ok();
    ok &= fit_circle_fixed_radius<float>(rim, 0.07f).ok();
    ok &= fit_circle_geometric<float>(rim).ok();
    ok &= circle_ransac.fit(rim).ok();
    ok &= km.fit(rim).status != KMeansStatus::invalid_params;
    return ok;
  };
  bool warm = false;
  const std::size_t warm_up = lidarloc::test::count_allocations([&] { warm = frame(); });  // buffers grow here
  REQUIRE(warm);
  CHECK(warm_up > 0);  // the counter sees the warm-up's allocations
  bool ok = false;
  const std::size_t during = lidarloc::test::count_allocations([&] { ok = frame(); });
  REQUIRE(ok);
  CHECK(during == 0);
}
