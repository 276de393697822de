// After warm-up, matching scans of the same size allocates nothing (docs/conventions.md).
#define LIDARLOC_DEFINE_ALLOCATION_COUNTER
#include "support/allocation_counter.hpp"

#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/scan2d/cloud_to_scan.hpp"
#include "lidarloc/scan2d/plicp.hpp"
#include "lidarloc/scan2d/scan_odometry.hpp"
#include "lidarloc/sim/scan_simulator_2d.hpp"

using namespace lidarloc;
using lidarloc::test::count_allocations;

TEMPLATE_TEST_CASE("PlicpMatcher allocates nothing after warm-up", "[scan2d][plicp][alloc]", float, double) {
  const Scene2D room = Scene2D::room();
  ScanSimulator2DParams sp;
  sp.beam_count = 360;
  sp.angle_increment_rad = pi_v<double> / 359;
  sp.range_noise_sigma_m = 0.01;
  Rng rng(4);
  std::vector<LaserScan> ref, sens;
  for (int k = 0; k < 4; ++k) {
    const Pose2d a(2.5 + 0.5 * k, 2.5, 0.3 * k);
    ref.push_back(simulate_scan(room, a, sp, &rng));
    sens.push_back(simulate_scan(room, a * Pose2d(0.1, 0.02, 0.05), sp, &rng));
  }
  PlicpMatcher<TestType> m;
  std::vector<PolarScan<TestType>> R(4), S(4);
  for (int k = 0; k < 4; ++k) {
    R[std::size_t(k)].assign(ref[std::size_t(k)]);
    S[std::size_t(k)].assign(sens[std::size_t(k)]);
  }
  m.match(R[0], S[0], Pose2<TestType>());  // warm-up
  m.match(ref[0], sens[0], Pose2<TestType>());
  int ok = 0;
  const std::size_t n = count_allocations([&] {
    for (int k = 0; k < 4; ++k) {
      ok += m.match(R[std::size_t(k)], S[std::size_t(k)], Pose2<TestType>()).ok();
      ok += m.match(ref[std::size_t(k)], sens[std::size_t(k)], Pose2<TestType>()).ok();
    }
  });
  CHECK(ok == 8);
  CHECK(n == 0);
  // A polar scan re-assigned with a scan of the same size allocates nothing either.
  CHECK(count_allocations([&] { R[0].assign(ref[1]); }) == 0);
}

TEST_CASE("ScanOdometry (keyframe-to-scan) and cloud_to_scan allocate nothing after warm-up", "[scan2d][alloc]") {
  const Scene2D room = Scene2D::room();
  ScanSimulator2DParams sp;
  Rng rng(6);
  std::vector<LaserScan> scans;
  for (int k = 0; k < 30; ++k) scans.push_back(simulate_scan(room, Pose2d(2.0 + 0.03 * k, 2.5, 0.01 * k), sp));
  ScanOdometry odo;  // local_map_keyframes = 1, no mapping: two PolarScans swapped
  for (int k = 0; k < 5; ++k) odo.update(scans[std::size_t(k)], Pose2d());
  const std::size_t n = count_allocations([&] {
    for (std::size_t k = 5; k < scans.size(); ++k) odo.update(scans[k], Pose2d());
  });
  CHECK(n == 0);

  std::vector<Eigen::Vector3f> pts;
  for (int k = 0; k < 1000; ++k) {
    const double z = rng.uniform(-1, 1), y = rng.uniform(-5, 5), x = rng.uniform(-5, 5);  // (g++'s former order)
    pts.emplace_back(float(x), float(y), float(z));
  }
  struct P {
    float x, y, z;
  };
  std::vector<P> cloud;
  for (const auto& p : pts) cloud.push_back({p.x(), p.y(), p.z()});
  CloudToScanParams cp;
  cp.min_height_m = -0.2;
  cp.max_height_m = 0.2;
  LaserScan out;
  REQUIRE(cloud_to_scan(make_point_view(cloud), cp, out).ok());
  CHECK(count_allocations([&] { (void)cloud_to_scan(make_point_view(cloud), cp, out); }) == 0);
}
