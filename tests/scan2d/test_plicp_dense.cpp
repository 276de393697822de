// PlicpParams::dense_scan() and its three options (min_point_spacing_deg, normal_points,
// min_relative_error_decrease): the preset recovers the known transforms of test_plicp.cpp to the
// same bounds; each option does what its comment says; the defaults (k = 2, no spacing, no
// relative stop) are untouched (test_plicp.cpp and test_plicp_coarse.cpp run them unchanged).
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/geometry/symmetric_eigen.hpp"
#include "lidarloc/scan2d/plicp.hpp"
#include "lidarloc/sim/scan_simulator_2d.hpp"
#include "plicp_test_beams.hpp"
#include "support/allocation_counter.hpp"

using namespace lidarloc;

namespace {

double dense_trans_err(const Pose2d& est, const Pose2d& truth) { return std::hypot(est.x - truth.x, est.y - truth.y); }
double dense_rot_err(const Pose2d& est, const Pose2d& truth) { return std::abs(angle_diff(est.yaw, truth.yaw)); }

}  // namespace

TEMPLATE_TEST_CASE("PLICP dense preset recovers known rigid transforms in a simulated room", "[scan2d][plicp][dense]",
                   float, double) {
  // The motions and bounds of "PLICP recovers known rigid transforms in a simulated room".
  const Scene2D room = Scene2D::room();
  const Pose2d ref_pose(3.0, 2.5, 0.2);
  const std::vector<Pose2d> motions = {{0.2, 0.05, 0.05}, {-0.1, 0.15, -0.2}, {0.3, -0.2, 0.35}, {0.0, 0.0, 0.0}};
  PlicpMatcher<TestType> m(PlicpParams::dense_scan());
  for (int n : {180, 360, 1081}) {
    const LaserScan ref = simulate_scan(room, ref_pose, test::plicp_test_beams(n));
    for (const Pose2d& mo : motions) {
      const LaserScan sens = simulate_scan(room, ref_pose * mo, test::plicp_test_beams(n));
      const auto r = m.match(ref, sens, Pose2<TestType>());
      INFO("beams " << n << " motion " << mo.x << " " << mo.y << " " << mo.yaw << " status " << to_string(r.status)
                    << " it " << r.iterations);
      REQUIRE(r.ok());
      const Pose2d est = r.T_ref_sens.template cast<double>();
      CHECK(dense_trans_err(est, mo) <= 1e-3);
      CHECK(dense_rot_err(est, mo) <= deg_to_rad(0.05));
      if (n == 1081) CHECK(r.sensor_points == 361);  // one query point per 0.75° of 270°
    }
  }
}

TEST_CASE("PLICP dense preset: noise bounds and covariance at 1081 beams", "[scan2d][plicp][dense]") {
  // The bounds of "PLICP with range noise stays within its noise bounds", at 1081 beams.
  const Scene2D room = Scene2D::room();
  const Pose2d a(3.0, 2.5, 0.3);
  const Pose2d mo(0.15, -0.1, 0.1);
  PlicpMatcher<double> m(PlicpParams::dense_scan());
  const int runs = 24;
  std::vector<double> ex, ey, eth;
  Eigen::Matrix3d mean_cov = Eigen::Matrix3d::Zero();
  for (int s = 0; s < runs; ++s) {
    Rng rng(2000 + std::uint64_t(s));
    const LaserScan ref = simulate_scan(room, a, test::plicp_test_beams(1081, 0.01), &rng);
    const LaserScan sens = simulate_scan(room, a * mo, test::plicp_test_beams(1081, 0.01), &rng);
    const auto r = m.match(ref, sens, Pose2d());
    REQUIRE(r.ok());
    ex.push_back(r.T_ref_sens.x - mo.x);
    ey.push_back(r.T_ref_sens.y - mo.y);
    eth.push_back(angle_diff(r.T_ref_sens.yaw, mo.yaw));
    mean_cov += r.covariance / runs;
  }
  double mx = 0, my = 0, mt = 0, vx = 0, vy = 0, vt = 0;
  for (int s = 0; s < runs; ++s) {
    mx = std::max(mx, std::abs(ex[std::size_t(s)]));
    my = std::max(my, std::abs(ey[std::size_t(s)]));
    mt = std::max(mt, std::abs(eth[std::size_t(s)]));
    vx += ex[std::size_t(s)] * ex[std::size_t(s)] / runs;
    vy += ey[std::size_t(s)] * ey[std::size_t(s)] / runs;
    vt += eth[std::size_t(s)] * eth[std::size_t(s)] / runs;
  }
  CHECK(mx < 0.01);
  CHECK(my < 0.01);
  CHECK(mt < deg_to_rad(0.3));
  // The k-point covariance neglects the fitted normal's derivative: same order as the spread
  // (mean squared error, bias included).
  INFO("mse x " << vx << " pred " << mean_cov(0, 0) << "; y " << vy << " pred " << mean_cov(1, 1) << "; th " << vt
                << " pred " << mean_cov(2, 2));
  CHECK(mean_cov(0, 0) > 0.2 * vx);
  CHECK(mean_cov(0, 0) < 5.0 * vx);
  CHECK(mean_cov(1, 1) > 0.2 * vy);
  CHECK(mean_cov(1, 1) < 5.0 * vy);
  CHECK(mean_cov(2, 2) > 0.2 * vt);
  CHECK(mean_cov(2, 2) < 5.0 * vt);
}

TEST_CASE("PLICP dense preset handles partial overlap and reports a corridor's missing direction",
          "[scan2d][plicp][dense]") {
  // "PLICP handles partial overlap" with the preset (360 beams: every second bin is queried).
  Scene2D s;
  s.add_polygon({{0, 0}, {10, 0}, {10, 2}, {2, 2}, {2, 10}, {0, 10}});
  s.add_box(6, 0.5, 6.4, 0.9);
  s.add_circle({1, 7}, 0.15);
  const Pose2d a(1.0, 1.2, 0.4);
  const Pose2d mo(0.4, 0.3, 0.6);
  PlicpMatcher<double> m(PlicpParams::dense_scan());
  for (int n : {360, 1081}) {
    INFO("beams " << n);
    const LaserScan ref = simulate_scan(s, a, test::plicp_test_beams(n));
    const LaserScan sens = simulate_scan(s, a * mo, test::plicp_test_beams(n));
    const auto r = m.match(ref, sens, Pose2d(0.3, 0.25, 0.5));
    REQUIRE(r.ok());
    CHECK(r.valid_correspondences < int(0.9 * r.sensor_points));
    CHECK(dense_trans_err(r.T_ref_sens, mo) < 2e-3);
    CHECK(dense_rot_err(r.T_ref_sens, mo) < deg_to_rad(0.1));
  }
  // Corridor: the fitted lines of a straight wall carry no information along it.
  const Scene2D c = Scene2D::corridor(60.0, 3.0);
  const Pose2d ca(0.0, 0.2, 0.05), cmo(0.3, 0.05, 0.03);
  const LaserScan ref = simulate_scan(c, ca, test::plicp_test_beams(1081));
  const LaserScan sens = simulate_scan(c, ca * cmo, test::plicp_test_beams(1081));
  const auto r = m.match(ref, sens, Pose2d(0.1, 0.0, 0.0));
  REQUIRE(r.ok());
  const Pose2d world = ca * r.T_ref_sens, truth = ca * cmo;
  CHECK(std::abs(world.y - truth.y) < 0.01);
  CHECK(std::abs(angle_diff(world.yaw, truth.yaw)) < deg_to_rad(0.3));
  CHECK(r.translation_conditioning < 1e-6);
  const SymmetricEigen2<double> es = symmetric_eigen2<double>(r.covariance.topLeftCorner<2, 2>());
  CHECK(std::abs(es.vectors.col(0).dot(Eigen::Vector2d(std::cos(-ca.yaw), std::sin(-ca.yaw)))) > 0.99);
  CHECK(es.values(0) > 1e6 * es.values(1));
}

TEST_CASE("PLICP min_point_spacing_deg: a bearing rule that fills gaps", "[scan2d][plicp][dense]") {
  const Scene2D room = Scene2D::room();
  const Pose2d a(3.0, 2.5, 0.2), mo(0.1, -0.05, 0.04);
  const LaserScan ref = simulate_scan(room, a, test::plicp_test_beams(1081));
  LaserScan sens = simulate_scan(room, a * mo, test::plicp_test_beams(1081));
  // Exactly 3 increments (270° / 1080 = 0.25°) with every bin valid: the same points as stride 3.
  PlicpParams by_angle, by_stride;
  by_angle.min_point_spacing_deg = 0.75;
  by_stride.sensor_stride = 3;
  PlicpMatcher<double> ma(by_angle), ms(by_stride);
  const auto ra = ma.match(ref, sens, Pose2d()), rs = ms.match(ref, sens, Pose2d());
  REQUIRE(ra.ok());
  REQUIRE(rs.ok());
  CHECK(ra.sensor_points == 361);
  CHECK(ra.sensor_points == rs.sensor_points);
  CHECK(ra.T_ref_sens.x == rs.T_ref_sens.x);  // same points, same arithmetic (same machine)
  CHECK(ra.T_ref_sens.yaw == rs.T_ref_sens.yaw);
  CHECK(ra.iterations == rs.iterations);
  // Every other bin invalid: a stride of 3 keeps the valid ones among 0, 3, 6, … (half of them),
  // the bearing rule takes the next valid bin after each gap (≈ 270° / 1°: bins 0, 4, 8, …).
  for (std::size_t k = 1; k < sens.ranges.size(); k += 2) sens.ranges[k] = std::numeric_limits<float>::quiet_NaN();
  const auto ra2 = ma.match(ref, sens, Pose2d()), rs2 = ms.match(ref, sens, Pose2d());
  REQUIRE(ra2.ok());
  CHECK(rs2.sensor_points == 181);
  CHECK(ra2.sensor_points == 271);
  CHECK(dense_trans_err(ra2.T_ref_sens, mo) < 1e-3);
  // A spacing below the increment keeps every point.
  by_angle.min_point_spacing_deg = 0.1;
  ma.set_params(by_angle);
  CHECK(ma.match(ref, simulate_scan(room, a * mo, test::plicp_test_beams(1081)), Pose2d()).sensor_points == 1081);
}

TEST_CASE("PLICP normal_points: fitted lines reduce the error of dense noisy scans", "[scan2d][plicp][dense]") {
  // 1081 beams with 2 cm range noise: two-point normals are mostly noise; a 9-point line fit is
  // not. Same pairs, all points, only normal_points differs.
  Scene2D room = Scene2D::room(10.0, 7.0);
  room.add_box(6.5, 1.0, 7.2, 1.5);
  PlicpParams two, nine;
  nine.normal_points = 9;
  two.compute_covariance = nine.compute_covariance = false;
  PlicpMatcher<double> m2(two), m9(nine);
  Rng rng(77);
  double e2 = 0, e9 = 0, r2 = 0, r9 = 0;
  int it2 = 0, it9 = 0;
  const int pairs = 4;
  for (int k = 0; k < pairs; ++k) {
    const Pose2d a = test::plicp_test_pose(rng, 3.0, 6.0, 2.5, 4.5, -3.1, 3.1);
    const Pose2d mo = test::plicp_test_pose(rng, -0.15, 0.15, -0.1, 0.1, -0.1, 0.1);
    const LaserScan ref = simulate_scan(room, a, test::plicp_test_beams(1081, 0.02), &rng);
    const LaserScan sens = simulate_scan(room, a * mo, test::plicp_test_beams(1081, 0.02), &rng);
    const auto x2 = m2.match(ref, sens, Pose2d()), x9 = m9.match(ref, sens, Pose2d());
    REQUIRE(x2.ok());
    REQUIRE(x9.ok());
    e2 += dense_trans_err(x2.T_ref_sens, mo) / pairs;
    e9 += dense_trans_err(x9.T_ref_sens, mo) / pairs;
    r2 += dense_rot_err(x2.T_ref_sens, mo) / pairs;
    r9 += dense_rot_err(x9.T_ref_sens, mo) / pairs;
    it2 += x2.iterations;
    it9 += x9.iterations;
  }
  INFO("translation " << e2 << " -> " << e9 << " m, rotation " << r2 << " -> " << r9 << " rad, iterations " << it2
                      << " -> " << it9);
  CHECK(e9 < e2);
  CHECK(r9 < r2);
  CHECK(it9 < it2);
  // Noise-free walls: the fitted line is the wall, the answer exact.
  const Pose2d a(3.0, 2.5, 0.2), mo(0.2, 0.05, 0.05);
  const auto x = m9.match(simulate_scan(room, a, test::plicp_test_beams(1081)), simulate_scan(room, a * mo, test::plicp_test_beams(1081)),
                          Pose2d());
  REQUIRE(x.ok());
  CHECK(dense_trans_err(x.T_ref_sens, mo) < 1e-4);
  CHECK(dense_rot_err(x.T_ref_sens, mo) < deg_to_rad(0.005));
}

TEST_CASE("PLICP min_relative_error_decrease stops the wandering tail", "[scan2d][plicp][dense]") {
  Scene2D room = Scene2D::room(10.0, 7.0);
  room.add_box(6.5, 1.0, 7.2, 1.5);
  PlicpParams off, on;
  on.min_relative_error_decrease = 1e-3;
  off.compute_covariance = on.compute_covariance = false;
  off.coarse_stride = on.coarse_stride = 1;
  PlicpMatcher<double> m_off(off), m_on(on);
  Rng rng(91);
  int it_off = 0, it_on = 0;
  double e_off = 0, e_on = 0;
  for (int k = 0; k < 3; ++k) {
    const Pose2d a = test::plicp_test_pose(rng, 3.0, 6.0, 2.5, 4.5, -3.1, 3.1);
    const Pose2d mo = test::plicp_test_pose(rng, -0.15, 0.15, -0.1, 0.1, -0.1, 0.1);
    const LaserScan ref = simulate_scan(room, a, test::plicp_test_beams(1081, 0.01), &rng);
    const LaserScan sens = simulate_scan(room, a * mo, test::plicp_test_beams(1081, 0.01), &rng);
    const auto r0 = m_off.match(ref, sens, Pose2d()), r1 = m_on.match(ref, sens, Pose2d());
    REQUIRE(r0.ok());
    REQUIRE(r1.status == PlicpStatus::converged);
    it_off += r0.iterations;
    it_on += r1.iterations;
    e_off += dense_trans_err(r0.T_ref_sens, mo);
    e_on += dense_trans_err(r1.T_ref_sens, mo);
  }
  INFO("iterations " << it_off << " -> " << it_on << ", error " << e_off << " -> " << e_on);
  CHECK(it_on < it_off);
  CHECK(e_on < e_off + 3 * 0.002);  // within the noise level of which fixed point is reached
}

TEST_CASE("PLICP dense options: validation names the field, bad data gives results", "[scan2d][plicp][dense]") {
  PlicpParams p;
  p.normal_points = 4;
  CHECK(p.validate().message().find("normal_points") != std::string::npos);
  p.normal_points = 1;
  CHECK_FALSE(p.validate().ok());
  p = {};
  p.min_point_spacing_deg = -1;
  CHECK(p.validate().message().find("min_point_spacing_deg") != std::string::npos);
  p = {};
  p.min_relative_error_decrease = 1.0;
  CHECK(p.validate().message().find("min_relative_error_decrease") != std::string::npos);
  p = {};
  p.normal_max_step_factor = 0;
  CHECK(p.validate().message().find("normal_max_step_factor") != std::string::npos);
  CHECK(PlicpParams::dense_scan().validate().ok());
  // Table 4.1 stays in the preset.
  const PlicpParams d = PlicpParams::dense_scan(), t;
  CHECK(d.max_iterations == t.max_iterations);
  CHECK(d.max_correspondence_dist_m == t.max_correspondence_dist_m);
  CHECK(d.max_angular_correction_deg == t.max_angular_correction_deg);
  CHECK(d.max_linear_correction_m == t.max_linear_correction_m);
  CHECK(d.epsilon_xy_m == t.epsilon_xy_m);
  CHECK(d.outliers_max_perc == t.outliers_max_perc);
  CHECK(d.metric == IcpMetric::point_to_line);

  const LaserScan good = simulate_scan(Scene2D::room(), Pose2d(3, 2.5, 0), test::plicp_test_beams(1081));
  PlicpMatcher<float> m(PlicpParams::dense_scan());
  LaserScan empty = good;
  empty.ranges.clear();
  CHECK(m.match(empty, good, Pose2f()).status == PlicpStatus::invalid_input);
  LaserScan nan = good;
  for (float& x : nan.ranges) x = std::numeric_limits<float>::quiet_NaN();
  CHECK(m.match(good, nan, Pose2f()).status == PlicpStatus::invalid_input);
  CHECK(m.match(nan, good, Pose2f()).status == PlicpStatus::invalid_input);
  // Three valid reference points in a row: the fit has its 3 points (or falls back), no crash.
  LaserScan sparse = nan;
  for (std::size_t k = 500; k < 503; ++k) sparse.ranges[k] = 2.0f;
  const auto r = m.match(sparse, good, Pose2f());
  CHECK_FALSE(r.ok());
  CHECK(std::string(to_string(r.status)) != "unknown");
}

TEMPLATE_TEST_CASE("PLICP dense preset allocates nothing after warm-up", "[scan2d][plicp][dense][alloc]", float,
                   double) {
  const Scene2D room = Scene2D::room();
  Rng rng(8);
  std::vector<PolarScan<TestType>> R(3), S(3);
  for (int k = 0; k < 3; ++k) {
    const Pose2d a(2.5 + 0.5 * k, 2.5, 0.3 * k);
    R[std::size_t(k)].assign(simulate_scan(room, a, test::plicp_test_beams(1081, 0.01), &rng));
    S[std::size_t(k)].assign(simulate_scan(room, a * Pose2d(0.1, 0.02, 0.05), test::plicp_test_beams(1081, 0.01), &rng));
  }
  PlicpMatcher<TestType> m(PlicpParams::dense_scan());
  m.match(R[0], S[0], Pose2<TestType>());  // warm-up
  int ok = 0;
  const std::size_t n = lidarloc::test::count_allocations([&] {
    for (int k = 0; k < 3; ++k) ok += m.match(R[std::size_t(k)], S[std::size_t(k)], Pose2<TestType>()).ok();
  });
  CHECK(ok == 3);
  CHECK(n == 0);
}
