// Zero heap allocations per frame after warm-up for the beacon pipeline's first stages:
// intensity filter → voxel grid → uniform-grid search → Euclidean clustering (docs/conventions.md).
// This TU defines test_filters' allocation counter (tests/support/allocation_counter.hpp).
#include <cstdint>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/filters.hpp"
#include "lidarloc/search/uniform_grid_search.hpp"
#include "lidarloc/segmentation/euclidean_cluster.hpp"
#define LIDARLOC_DEFINE_ALLOCATION_COUNTER
#include "support/allocation_counter.hpp"


using namespace lidarloc;

namespace {
struct VelodynePoint {
  float x, y, z, pad;
  float intensity;
  std::uint16_t ring;
  float time;
};

/// A VLP-16-sized frame: diffuse background plus two bright stripe patches and bright clutter.
std::vector<VelodynePoint> frame(std::uint64_t seed, double stripe_range) {
  Rng rng(seed);
  std::vector<VelodynePoint> pts;
  for (int i = 0; i < 28800; ++i) {
    const double az = rng.uniform(-3.14159, 3.14159), r = rng.uniform(2, 20);
    pts.push_back({float(r * std::cos(az)), float(r * std::sin(az)), float(rng.uniform(-1, 2)), 0.f,
                   float(rng.uniform(0, 100)), std::uint16_t(i % 16), 0.f});
  }
  for (int side = -1; side <= 1; side += 2)
    for (int k = 0; k < 300; ++k)
      pts[std::size_t(rng.uniform_index(28800))] = {float(stripe_range), float(side * (0.31 + 0.168 * rng.uniform01())),
                                                    float(rng.uniform(-0.2, 0.2)), 0.f, float(rng.uniform(180, 220)), 0, 0.f};
  for (int k = 0; k < 200; ++k) pts[std::size_t(rng.uniform_index(28800))].intensity = 150.f;
  pts[5].x = std::numeric_limits<float>::quiet_NaN();
  pts[5].intensity = 250.f;
  return pts;
}
}  // namespace

TEST_CASE("intensity filter → voxel grid → grid search → clustering allocates nothing after warm-up",
          "[filters][alloc][pipeline]") {
  const auto f1 = frame(1, 3.0);
  const auto f2 = frame(2, 1.5);  // same size, different content
  IntensityFilterParams ip;
  VoxelGridParams vp;
  vp.leaf_size_m = 0.017;
  vp.keep_source_indices = true;
  EuclideanClusterParams cp;
  cp.max_intensity_diff = 40.f;
  UniformGridSearchParams gp;
  gp.radius_m = 0.42;

  std::vector<std::uint32_t> kept;
  VoxelGrid<float> voxels(vp);
  UniformGridSearch<float> grid(gp);
  EuclideanCluster<float> clusters(cp);
  std::vector<std::uint32_t> neighbours;
  std::size_t found = 0;

  // No Catch assertion inside the measured region (with -s its reporting would allocate).
  bool ok = true;
  const auto run = [&](const std::vector<VelodynePoint>& pts) {
    const PointView v = make_point_view(pts);
    ok = ok && intensity_filter(v, ip, kept).ok();
    ok = ok && voxels.downsample(v, kept).ok();
    const PointView vox = voxels.cloud().view();
    ok = ok && grid.build(vox).ok();
    for (std::size_t i = 0; i < vox.size(); i += 7) found += grid.radius_search(vox.point(i), 0.42f, neighbours);
    std::uint32_t knn_idx[8];
    float knn_d2[8];
    if (!vox.empty()) found += grid.knn_search(vox.point(0), 8, knn_idx, knn_d2);
    ok = ok && clusters.extract(vox).ok();
    found += clusters.clusters().size();
  };

  run(f1);  // warm-up: buffers grow to this frame's size
  run(f2);
  CHECK(lidarloc::test::count_allocations([&] { run(f1); }) == 0);
  CHECK(lidarloc::test::count_allocations([&] { run(f2); }) == 0);
  CHECK(ok);
  CHECK(kept.size() > 500);
  CHECK(voxels.size() > 100);
  CHECK(clusters.clusters().size() >= 2);
  CHECK(found > 0);

  SECTION("the counter does count") {
    CHECK(lidarloc::test::count_allocations([] { std::vector<int> v(10); }) == 1);
  }
}
