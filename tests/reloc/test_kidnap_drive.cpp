// sim::KidnapDriveScenario: the drive keeps clear of obstacles at the commanded speed and yaw rate,
// the kidnapping carries the robot >= 5 m while the odometry sees nothing, the odometry is exact
// without noise and drifts (within its model) with it, people stay near the requested fraction of
// the beams, and a seed gives the same drive.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/sim/grid_worlds.hpp"
#include "lidarloc/sim/kidnap_drive.hpp"
#include "reloc/reloc_test_maps.hpp"

using namespace lidarloc;

namespace {

sim::KidnapDriveParams short_drive() {
  sim::KidnapDriveParams p;
  p.scan_count = 60;
  p.kidnap_scan = 25;
  return p;
}
}  // namespace

TEST_CASE("KidnapDriveScenario: a collision-free drive at the commanded speed, carried off once", "[reloc][sim][drive]") {
  const sim::KidnapDriveParams p = short_drive();
  sim::KidnapDriveScenario sc(test::office20(), p);
  REQUIRE(sc.region_cells() > 1000);
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    Rng rng(seed);
    sim::KidnapDrive d;
    REQUIRE(sc.generate(rng, d));
    REQUIRE(d.scans.size() == 60);
    CHECK(d.kidnap_scan == 25);
    CHECK((d.kidnap_to.translation() - d.kidnap_from.translation()).norm() >= 5.0);
    CHECK(d.kidnap_from.x == d.scans[24].truth.x);
    CHECK(d.kidnap_to.x == d.scans[25].truth.x);
    const double dt = 1.0 / p.scan_rate_hz;
    double min_clearance = 1e9;
    for (std::size_t k = 0; k < d.scans.size(); ++k) {
      const sim::DriveScan& s = d.scans[k];
      REQUIRE(s.scan.size() == 512);  // the Hokuyo-like default
      CHECK(s.after_kidnap == (k >= 25));
      const Eigen::Vector2i c = test::office20().cell_of(s.truth.translation());
      min_clearance = std::min(min_clearance, sc.clearance(c.x(), c.y()));
      if (k == 0 || k == 25) continue;
      const Pose2d u = d.scans[k - 1].truth.between(s.truth);
      CHECK(std::hypot(u.x, u.y) <= p.speed_mps * dt + 1e-9);
      CHECK(std::abs(u.yaw) <= p.max_yaw_rate_rad_s * dt + 1e-9);
      CHECK(u.x >= -1e-9);  // never backwards
    }
    // The pursuit cuts corners a little: the robot (≈ 0.2 m radius) stays well clear.
    CHECK(min_clearance >= 0.25);
    CHECK(d.distance_m > 0.5 * p.speed_mps * dt * 58);
    // The odometry did not see the carrying: the same odometry pose before and after.
    CHECK(d.scans[25].odom.x == d.scans[24].odom.x);
    CHECK(d.scans[25].odom.y == d.scans[24].odom.y);
    CHECK(d.scans[25].odom.yaw == d.scans[24].odom.yaw);
  }
}

TEST_CASE("KidnapDriveScenario: exact odometry without noise, bounded drift with it", "[reloc][sim][drive]") {
  sim::KidnapDriveParams p = short_drive();
  p.kidnap_scan = 1000;  // no kidnapping
  sim::KidnapDriveParams exact = p;
  exact.odometry = sim::OdometryNoiseParams{0, 0, 0, 0, 0, 0};
  sim::KidnapDriveScenario noisy(test::office20(), p), clean(test::office20(), exact);
  Rng r1(4), r2(4);
  sim::KidnapDrive a, b;
  REQUIRE(clean.generate(r1, a));
  REQUIRE(noisy.generate(r2, b));
  CHECK(a.kidnap_scan == a.scans.size());
  for (std::size_t k = 1; k < a.scans.size(); ++k) {
    const Pose2d t = a.scans[k - 1].truth.between(a.scans[k].truth);
    const Pose2d o = a.scans[k - 1].odom.between(a.scans[k].odom);
    CHECK(o.x == Approx(t.x).margin(1e-9));
    CHECK(o.y == Approx(t.y).margin(1e-9));
    CHECK(angle_diff(o.yaw, t.yaw) == Approx(0).margin(1e-9));
  }
  // Same seed, same path (the noise is drawn either way, scaled by 0 or not); the noisy odometry drifts
  // by a few per cent of the distance, as its model allows, but is not exact.
  REQUIRE(b.scans.size() == a.scans.size());
  CHECK(b.scans.back().truth.x == a.scans.back().truth.x);
  const Pose2d T_truth = b.scans.front().truth.between(b.scans.back().truth);
  const Pose2d T_odom = b.scans.front().odom.between(b.scans.back().odom);
  const double drift = std::hypot(T_truth.x - T_odom.x, T_truth.y - T_odom.y);
  INFO("distance " << b.distance_m << " m, drift " << drift << " m, scale " << b.odom_scale << ", yaw drift "
                   << b.odom_yaw_drift << " rad/m");
  CHECK(drift > 1e-4);
  CHECK(drift < 0.15 * b.distance_m + 0.05);
}

TEST_CASE("KidnapDriveScenario: people near the requested fraction, determinism, parameter checks", "[reloc][sim][drive]") {
  sim::KidnapDriveParams p = short_drive();
  sim::KidnapDriveScenario sc(test::office20(), p);
  Rng r1(9), r2(9);
  sim::KidnapDrive a, b;
  REQUIRE(sc.generate(r1, a));
  REQUIRE(sc.generate(r2, b));
  double mean = 0;
  int in_band = 0;
  for (std::size_t k = 0; k < a.scans.size(); ++k) {
    const std::vector<float>& ra = a.scans[k].scan.ranges;
    const std::vector<float>& rb = b.scans[k].scan.ranges;
    REQUIRE(ra.size() == rb.size());
    std::size_t same = 0;
    for (std::size_t i = 0; i < ra.size(); ++i) same += ra[i] == rb[i] || (std::isnan(ra[i]) && std::isnan(rb[i])) ? 1 : 0;
    CHECK(same == ra.size());
    CHECK(a.scans[k].odom.x == b.scans[k].odom.x);
    mean += a.scans[k].people_fraction;
    in_band += a.scans[k].people_fraction <= 1.5 * 0.12 + 1e-9 ? 1 : 0;
  }
  mean /= double(a.scans.size());
  INFO("mean people fraction " << mean);
  CHECK(mean > 0.06);
  CHECK(mean < 0.18);
  CHECK(in_band == int(a.scans.size()));

  sim::KidnapDriveParams bad = p;
  bad.speed_mps = -1;
  CHECK_FALSE(bad.validate().ok());
  bad = p;
  bad.odometry.trans_per_trans = std::nan("");
  CHECK_FALSE(bad.validate().ok());
  bad = p;
  bad.scan_count = 0;
  CHECK_FALSE(bad.validate().ok());
  sim::KidnapDriveScenario bad_sc(test::office20(), bad);
  Rng r3(1);
  CHECK_FALSE(bad_sc.generate(r3, a));
  // A map without room to drive.
  OccupancyGrid tiny(10, 10, 0.05, Pose2d(), CellState::free);  // 0.5 m: nowhere 0.4 m from the border
  sim::KidnapDriveScenario none(tiny, p);
  CHECK(none.region_cells() == 0);
  CHECK_FALSE(none.generate(r3, a));
}
