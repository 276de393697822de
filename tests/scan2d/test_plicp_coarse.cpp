// PlicpParams::coarse_stride: coarse to fine gives a full-resolution answer as accurate as the
// plain iteration's, costs fewer full-resolution iterations, and stays out of small scans.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/scan2d/plicp.hpp"
#include "lidarloc/sim/scan_simulator_2d.hpp"
#include "plicp_test_beams.hpp"

using namespace lidarloc;

TEMPLATE_TEST_CASE("PLICP coarse to fine: same accuracy, fewer full-resolution iterations", "[scan2d][plicp][coarse]",
                   float, double) {
  Scene2D room = Scene2D::room(10.0, 7.0);
  room.add_box(6.5, 1.0, 7.2, 1.5);
  PlicpParams off;
  off.coarse_stride = 1;
  const PlicpParams on;  // defaults: coarse_stride 6, coarse_min_points 120
  PlicpMatcher<TestType> m_off(off), m_on(on);
  for (int n : {360, 1081}) {
    Rng rng(1234 + std::uint64_t(n));
    double err_off = 0, err_on = 0, yaw_off = 0, yaw_on = 0;
    int it_off = 0, it_on = 0, coarse_on = 0;
    const int pairs = 6;
    for (int k = 0; k < pairs; ++k) {
      const Pose2d a = test::plicp_test_pose(rng, 2.0, 7.5, 1.5, 5.0, -3.1, 3.1);
      const Pose2d mo = test::plicp_test_pose(rng, -0.15, 0.15, -0.1, 0.1, -0.1, 0.1);
      const LaserScan ref = simulate_scan(room, a, test::plicp_test_beams(n, 0.01), &rng);
      const LaserScan sens = simulate_scan(room, a * mo, test::plicp_test_beams(n, 0.01), &rng);
      const auto r0 = m_off.match(ref, sens, Pose2<TestType>());
      const auto r1 = m_on.match(ref, sens, Pose2<TestType>());
      INFO("beams " << n << " pair " << k << " " << to_string(r0.status) << " / " << to_string(r1.status));
      REQUIRE(r0.ok());
      REQUIRE(r1.ok());
      CHECK(r0.coarse_iterations == 0);
      const Pose2d e0 = r0.T_ref_sens.template cast<double>(), e1 = r1.T_ref_sens.template cast<double>();
      err_off += std::hypot(e0.x - mo.x, e0.y - mo.y);
      err_on += std::hypot(e1.x - mo.x, e1.y - mo.y);
      // Both are fixed points of the same full-resolution iteration; with 1 cm noise they differ
      // by millimetres and tenths of a degree, not by a different basin.
      const double yaw0 = std::abs(angle_diff(e0.yaw, mo.yaw)), yaw1 = std::abs(angle_diff(e1.yaw, mo.yaw));
      INFO("yaw error off " << rad_to_deg(yaw0) << " deg, on " << rad_to_deg(yaw1) << " deg");
      CHECK(std::hypot(e1.x - e0.x, e1.y - e0.y) < 0.01);
      CHECK(std::abs(angle_diff(e1.yaw, e0.yaw)) < deg_to_rad(0.5));
      CHECK(yaw1 < deg_to_rad(1.0));
      yaw_off += yaw0;
      yaw_on += yaw1;
      it_off += r0.iterations;
      it_on += r1.iterations;
      coarse_on += r1.coarse_iterations;
    }
    INFO("beams " << n << " mean error off " << 1e3 * err_off / pairs << " mm, on " << 1e3 * err_on / pairs
                  << " mm; iterations " << it_off << " vs " << it_on << " + coarse " << coarse_on);
    CHECK(err_on <= 1.25 * err_off + 1e-3 * pairs);
    CHECK(yaw_on <= 1.25 * yaw_off + deg_to_rad(0.1) * pairs);
    CHECK(coarse_on > 0);
    CHECK(it_on < it_off);  // the point of it
  }
}

TEST_CASE("PLICP coarse to fine stays out of small scans and obeys its parameters", "[scan2d][plicp][coarse]") {
  const Scene2D room = Scene2D::room();
  const Pose2d a(3.0, 2.5, 0.2), mo(0.1, -0.05, 0.05);
  const LaserScan ref180 = simulate_scan(room, a, test::plicp_test_beams(180, 0.0));
  const LaserScan sens180 = simulate_scan(room, a * mo, test::plicp_test_beams(180, 0.0));
  PlicpMatcher<double> m;
  // 180 beams: 180 / coarse_min_points (120) < 2, so no coarse phase and Censi's PLICP exactly.
  const auto r = m.match(ref180, sens180, Pose2d());
  REQUIRE(r.ok());
  CHECK(r.coarse_iterations == 0);
  PlicpParams off;
  off.coarse_stride = 1;
  PlicpMatcher<double> m_off(off);
  const auto r_off = m_off.match(ref180, sens180, Pose2d());
  CHECK(r.T_ref_sens.x == r_off.T_ref_sens.x);  // same code path: bit-identical
  CHECK(r.T_ref_sens.y == r_off.T_ref_sens.y);
  CHECK(r.T_ref_sens.yaw == r_off.T_ref_sens.yaw);
  CHECK(r.iterations == r_off.iterations);
  // Forced onto the small scan (every 3rd point, no size limit) it runs, and still converges.
  PlicpParams forced;
  forced.coarse_stride = 3;
  forced.coarse_min_points = 1;
  PlicpMatcher<double> m_forced(forced);
  const auto rf = m_forced.match(ref180, sens180, Pose2d());
  REQUIRE(rf.ok());
  CHECK(rf.coarse_iterations > 0);
  CHECK(std::hypot(rf.T_ref_sens.x - mo.x, rf.T_ref_sens.y - mo.y) < 1e-3);
  // A conditioning bound of 1 rejects every coarse answer: the full problem starts at the guess,
  // so the answer is the plain one (the coarse phase changes no state that the full one reads).
  forced.coarse_min_conditioning = 1.0;
  m_forced.set_params(forced);
  const auto rg = m_forced.match(ref180, sens180, Pose2d());
  CHECK(rg.coarse_iterations > 0);
  CHECK(rg.T_ref_sens.x == r_off.T_ref_sens.x);
  CHECK(rg.T_ref_sens.yaw == r_off.T_ref_sens.yaw);
  CHECK(rg.iterations == r_off.iterations);
  // Parameters are validated by name.
  PlicpParams bad;
  bad.coarse_min_points = 0;
  CHECK(bad.validate().message().find("coarse_min_points") != std::string::npos);
  bad = {};
  bad.coarse_min_conditioning = 1.5;
  CHECK(bad.validate().message().find("coarse_min_conditioning") != std::string::npos);
  bad = {};
  bad.coarse_stride = -1;
  CHECK(bad.validate().message().find("coarse_stride") != std::string::npos);
}
