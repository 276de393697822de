#include <cmath>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/geometry/symmetric_eigen.hpp"
#include "lidarloc/scan2d/plicp.hpp"
#include "lidarloc/sim/scan_simulator_2d.hpp"
#include "plicp_test_beams.hpp"

using namespace lidarloc;

namespace {

ScanSimulator2DParams beams(int n, double fov_deg = 180.0, double sigma = 0.0) {
  ScanSimulator2DParams p;
  p.beam_count = n;
  p.angle_increment_rad = deg_to_rad(fov_deg) / (fov_deg >= 360.0 ? n : n - 1);
  p.angle_min_rad = fov_deg >= 360.0 ? -pi_v<double> : -deg_to_rad(fov_deg) / 2;
  p.range_noise_sigma_m = sigma;
  return p;
}


}  // namespace

TEST_CASE("Constrained solver recovers an exact transform (point-to-point and point-to-line rows)", "[scan2d][plicp]") {
  Rng rng(7);
  const Pose2d truth(0.3, -0.2, 0.4);
  detail::ConstrainedSolver4 pp, pl;
  for (int k = 0; k < 30; ++k) {
    const double py = rng.uniform(-5, 5), px = rng.uniform(-5, 5);  // (g++'s former argument order)
    const Eigen::Vector2d p(px, py);
    const Eigen::Vector2d q = truth * p;
    pp.add_row({1, 0, p.x(), -p.y()}, q.x(), 1.0);
    pp.add_row({0, 1, p.y(), p.x()}, q.y(), 1.0);
    const double a = rng.uniform(-3, 3);
    const Eigen::Vector2d n(std::cos(a), std::sin(a));
    pl.add_row({n.x(), n.y(), n.x() * p.x() + n.y() * p.y(), n.y() * p.x() - n.x() * p.y()}, n.dot(q), 1.0);
  }
  double x, y, th;
  REQUIRE(pp.solve(x, y, th));
  CHECK(x == Approx(truth.x).margin(1e-9));
  CHECK(y == Approx(truth.y).margin(1e-9));
  CHECK(th == Approx(truth.yaw).margin(1e-9));
  REQUIRE(pl.solve(x, y, th));
  CHECK(x == Approx(truth.x).margin(1e-9));
  CHECK(y == Approx(truth.y).margin(1e-9));
  CHECK(th == Approx(truth.yaw).margin(1e-9));
}

TEMPLATE_TEST_CASE("PLICP recovers known rigid transforms in a simulated room", "[scan2d][plicp]", float, double) {
  const Scene2D room = Scene2D::room();
  const Pose2d ref_pose(3.0, 2.5, 0.2);
  const std::vector<Pose2d> motions = {{0.2, 0.05, 0.05}, {-0.1, 0.15, -0.2}, {0.3, -0.2, 0.35}, {0.0, 0.0, 0.0}};
  PlicpMatcher<TestType> m;
  for (int n : {180, 360, 1081}) {
    const LaserScan ref = simulate_scan(room, ref_pose, beams(n, n == 1081 ? 270.0 : 180.0));
    for (const Pose2d& mo : motions) {
      const Pose2d sens_pose = ref_pose * mo;
      const LaserScan sens = simulate_scan(room, sens_pose, beams(n, n == 1081 ? 270.0 : 180.0));
      const auto r = m.match(ref, sens, Pose2<TestType>());
      INFO("beams " << n << " motion " << mo.x << " " << mo.y << " " << mo.yaw << " status " << to_string(r.status)
                    << " it " << r.iterations);
      REQUIRE(r.ok());
      const Pose2d est = r.T_ref_sens.template cast<double>();
      CHECK(std::hypot(est.x - mo.x, est.y - mo.y) <= 1e-3);
      CHECK(std::abs(angle_diff(est.yaw, mo.yaw)) <= deg_to_rad(0.05));
    }
  }
}

namespace {
double max_abs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}
}  // namespace

TEST_CASE("PolarScan jump tables match their definition (linear and circular)", "[scan2d][plicp]") {
  Rng rng(3);
  for (bool full : {false, true}) {
    LaserScan s;
    const int n = 97;
    s.angle_min = -float(M_PI);
    s.angle_increment = float((full ? 2.0 : 1.0) * M_PI / n);
    s.range_min = 0.1f;
    s.range_max = 10.f;
    for (int k = 0; k < n; ++k)
      s.ranges.push_back(rng.uniform01() < 0.1 ? std::numeric_limits<float>::quiet_NaN() : float(1.0 + std::floor(rng.uniform(0, 5))));
    PolarScan<double> ps;
    REQUIRE(ps.assign(s).ok());
    CHECK(ps.circular() == full);
    auto walk = [&](std::size_t k, int dir, bool bigger) {
      int step = 1;
      for (; step < n; ++step) {
        long j = long(k) + dir * step;
        if (full) j = ((j % n) + n) % n;
        else if (j < 0 || j >= n) break;
        if (!ps.valid(std::size_t(j))) break;
        const double r = ps.range(std::size_t(j)), r0 = ps.range(k);
        if (bigger ? r > r0 : r < r0) break;
      }
      return dir * step;
    };
    for (std::size_t k = 0; k < std::size_t(n); ++k) {
      if (!ps.valid(k)) continue;
      INFO("full " << full << " k " << k);
      CHECK(ps.up_bigger(k) == walk(k, +1, true));
      CHECK(ps.up_smaller(k) == walk(k, +1, false));
      CHECK(ps.down_bigger(k) == walk(k, -1, true));
      CHECK(ps.down_smaller(k) == walk(k, -1, false));
    }
  }
}

TEST_CASE("Jump-table search finds the brute-force correspondences", "[scan2d][plicp]") {
  const Scene2D room = Scene2D::room();
  Rng rng(11);
  int agree = 0, total = 0;
  for (int trial = 0; trial < 10; ++trial) {
    const Pose2d a = test::plicp_test_pose(rng, 2, 6, 1.5, 4.5, -3, 3);
    const Pose2d mo = test::plicp_test_pose(rng, -0.2, 0.2, -0.2, 0.2, -0.2, 0.2);
    const bool full = trial % 2 == 1;
    const LaserScan ref = simulate_scan(room, a, beams(360, full ? 360.0 : 180.0, 0.005), &rng);
    const LaserScan sens = simulate_scan(room, a * mo, beams(360, full ? 360.0 : 180.0, 0.005), &rng);
    PlicpParams p;
    p.max_iterations = 1;  // compare the first correspondences, from the same guess
    PlicpMatcher<double> fast(p);
    p.use_jump_tables = false;
    PlicpMatcher<double> slow(p);
    fast.match(ref, sens, Pose2d());
    slow.match(ref, sens, Pose2d());
    for (std::size_t i = 0; i < 360; ++i) {
      const int jf = fast.correspondence(i), js = slow.correspondence(i);
      if (js < 0 && jf < 0) continue;
      ++total;
      agree += jf == js;
    }
  }
  INFO(agree << " of " << total);
  CHECK(double(agree) >= 0.98 * double(total));
}

TEST_CASE("PLICP with range noise stays within its noise bounds; covariance is consistent", "[scan2d][plicp]") {
  const Scene2D room = Scene2D::room();
  const Pose2d a(3.0, 2.5, 0.3);
  const Pose2d mo(0.15, -0.1, 0.1);
  const double sigma = 0.01;
  std::vector<double> ex, ey, eth;
  Eigen::Matrix3d mean_cov = Eigen::Matrix3d::Zero();
  PlicpParams p;
  p.range_sigma_m = sigma;
  PlicpMatcher<double> m(p);
  const int runs = 60;
  for (int s = 0; s < runs; ++s) {
    Rng rng(1000 + s);
    const LaserScan ref = simulate_scan(room, a, beams(360, 180.0, sigma), &rng);
    const LaserScan sens = simulate_scan(room, a * mo, beams(360, 180.0, sigma), &rng);
    const auto r = m.match(ref, sens, Pose2d());
    REQUIRE(r.ok());
    ex.push_back(r.T_ref_sens.x - mo.x);
    ey.push_back(r.T_ref_sens.y - mo.y);
    eth.push_back(angle_diff(r.T_ref_sens.yaw, mo.yaw));
    mean_cov += r.covariance / runs;
  }
  // Errors of 1 cm range noise over ~300 correspondences: a few mm, a few hundredths of a degree.
  CHECK(max_abs(ex) < 0.01);
  CHECK(max_abs(ey) < 0.01);
  CHECK(max_abs(eth) < deg_to_rad(0.3));
  auto var = [](const std::vector<double>& v) {
    double s = 0, s2 = 0;
    for (double x : v) s += x, s2 += x * x;
    return s2 / v.size() - (s / v.size()) * (s / v.size());
  };
  // Censi 2007's estimate against the Monte Carlo spread: same order (trimming and the discrete
  // correspondences make it approximate).
  INFO("var x " << var(ex) << " pred " << mean_cov(0, 0) << "; y " << var(ey) << " pred " << mean_cov(1, 1)
                << "; th " << var(eth) << " pred " << mean_cov(2, 2));
  CHECK(mean_cov(0, 0) > 0.25 * var(ex));
  CHECK(mean_cov(0, 0) < 4.0 * var(ex));
  CHECK(mean_cov(1, 1) > 0.25 * var(ey));
  CHECK(mean_cov(1, 1) < 4.0 * var(ey));
  CHECK(mean_cov(2, 2) > 0.25 * var(eth));
  CHECK(mean_cov(2, 2) < 4.0 * var(eth));
}

TEST_CASE("PLICP handles partial overlap", "[scan2d][plicp]") {
  // An L-shaped floor: moving around the corner, a large part of each scan is new.
  Scene2D s;
  s.add_polygon({{0, 0}, {10, 0}, {10, 2}, {2, 2}, {2, 10}, {0, 10}});
  s.add_box(6, 0.5, 6.4, 0.9);
  s.add_circle({1, 7}, 0.15);
  const Pose2d a(1.0, 1.2, 0.4);
  const Pose2d mo(0.4, 0.3, 0.6);  // 0.5 m and 34°: about a third of the view changes
  PlicpMatcher<double> m;
  const LaserScan ref = simulate_scan(s, a, beams(360, 180.0));
  const LaserScan sens = simulate_scan(s, a * mo, beams(360, 180.0));
  const auto r = m.match(ref, sens, Pose2d(0.3, 0.25, 0.5));  // guess off by 0.1 m / 6°
  REQUIRE(r.ok());
  CHECK(r.valid_correspondences < int(0.9 * r.sensor_points));
  CHECK(std::hypot(r.T_ref_sens.x - mo.x, r.T_ref_sens.y - mo.y) < 2e-3);
  CHECK(std::abs(angle_diff(r.T_ref_sens.yaw, mo.yaw)) < deg_to_rad(0.1));
}

TEST_CASE("PLICP in a featureless corridor reports the missing direction", "[scan2d][plicp]") {
  const Scene2D c = Scene2D::corridor(60.0, 3.0);
  const Pose2d a(0.0, 0.2, 0.05);
  const Pose2d mo(0.3, 0.05, 0.03);
  PlicpMatcher<double> m;
  for (double sigma : {0.0, 0.002}) {
    INFO("sigma " << sigma);
    Rng rng(5);
    const LaserScan ref = simulate_scan(c, a, beams(180, 180.0, sigma), &rng);
    const LaserScan sens = simulate_scan(c, a * mo, beams(180, 180.0, sigma), &rng);
    const auto r = m.match(ref, sens, Pose2d(0.1, 0.0, 0.0));
    REQUIRE(r.ok());
    // Lateral offset and heading are observed; the along-corridor one is not.
    const Pose2d world = a * r.T_ref_sens;
    const Pose2d truth = a * mo;
    CHECK(std::abs(world.y - truth.y) < 0.01);
    CHECK(std::abs(angle_diff(world.yaw, truth.yaw)) < deg_to_rad(0.3));
    // The covariance is large along the corridor axis (x of the world = yaw −a.yaw in the reference).
    const SymmetricEigen2<double> es = symmetric_eigen2<double>(r.covariance.topLeftCorner<2, 2>());  // descending
    const Eigen::Vector2d axis = es.vectors.col(0);
    CHECK(std::abs(axis.dot(Eigen::Vector2d(std::cos(-a.yaw), std::sin(-a.yaw)))) > 0.99);
    if (sigma == 0.0) {
      // Exact normals: no information at all along the axis.
      CHECK(r.translation_conditioning < 1e-6);
      CHECK(r.hessian_eigenvalues(0) < 1e-6 * r.hessian_eigenvalues(2));
      CHECK(es.values(0) > 1e6 * es.values(1));
      CHECK(std::abs(world.x - (a * Pose2d(0.1, 0.0, 0.0)).x) < 0.02);  // stays at the guess
    } else {
      // Noisy normals from neighbouring points leak a little information along the axis.
      CHECK(r.translation_conditioning < 0.05);
      CHECK(es.values(0) > 20 * es.values(1));
    }
  }
  // In a room, the same matcher is well conditioned.
  const LaserScan r1 = simulate_scan(Scene2D::room(), Pose2d(3, 2.5, 0), beams(360, 180.0));
  const auto rr = m.match(r1, r1, Pose2d());
  REQUIRE(rr.ok());
  CHECK(rr.translation_conditioning > 0.05);
}

TEST_CASE("PLICP point-to-point variant converges, less precisely than point-to-line", "[scan2d][plicp]") {
  const Scene2D room = Scene2D::room();
  const Pose2d a(3.0, 2.5, -0.4), mo(0.1, 0.05, 0.08);
  const LaserScan ref = simulate_scan(room, a, beams(360, 180.0));
  const LaserScan sens = simulate_scan(room, a * mo, beams(360, 180.0));
  PlicpParams p;
  PlicpMatcher<double> pl(p);
  p.metric = IcpMetric::point_to_point;
  p.max_iterations = 200;
  PlicpMatcher<double> pp(p);
  const auto rl = pl.match(ref, sens, Pose2d());
  const auto rp = pp.match(ref, sens, Pose2d());
  REQUIRE(rl.ok());
  REQUIRE(rp.ok());
  const double el = std::hypot(rl.T_ref_sens.x - mo.x, rl.T_ref_sens.y - mo.y);
  const double ep = std::hypot(rp.T_ref_sens.x - mo.x, rp.T_ref_sens.y - mo.y);
  CHECK(ep < 0.03);  // the sampled points never coincide: a bias of a fraction of the spacing
  CHECK(el < ep);
  CHECK(rl.iterations < rp.iterations);
  CHECK(rp.covariance(0, 0) > 0);
}

TEST_CASE("PLICP full-circle scans match across the ±π seam", "[scan2d][plicp]") {
  const Scene2D room = Scene2D::room();
  const Pose2d a(4.0, 3.0, 3.1), mo(-0.15, 0.1, 0.12);
  const LaserScan ref = simulate_scan(room, a, beams(720, 360.0));
  const LaserScan sens = simulate_scan(room, a * mo, beams(720, 360.0));
  PlicpMatcher<float> m;
  const auto r = m.match(ref, sens, Pose2f());
  REQUIRE(r.ok());
  CHECK(std::hypot(r.T_ref_sens.x - float(mo.x), r.T_ref_sens.y - float(mo.y)) < 1e-3f);
  CHECK(std::abs(angle_diff(double(r.T_ref_sens.yaw), mo.yaw)) < deg_to_rad(0.05));
}

TEST_CASE("PLICP failures are results with reasons", "[scan2d][plicp]") {
  const Scene2D room = Scene2D::room();
  const LaserScan good = simulate_scan(room, Pose2d(3, 2.5, 0), beams(180));
  PlicpMatcher<double> m;
  LaserScan empty = good;
  empty.ranges.clear();
  auto r = m.match(empty, good, Pose2d());
  CHECK(r.status == PlicpStatus::invalid_input);
  LaserScan nan = good;
  for (float& x : nan.ranges) x = std::numeric_limits<float>::quiet_NaN();
  r = m.match(good, nan, Pose2d());
  CHECK(r.status == PlicpStatus::invalid_input);
  CHECK(std::string(r.reason).find("fewer than 3") != std::string::npos);
  r = m.match(good, good, Pose2d(std::nan(""), 0, 0));
  CHECK(r.status == PlicpStatus::invalid_input);
  // A guess far outside the correspondence distance: nothing matches.
  r = m.match(good, good, Pose2d(2.0, 2.0, 1.0));
  CHECK_FALSE(r.ok());
  CHECK((r.status == PlicpStatus::too_few_correspondences || r.status == PlicpStatus::correction_exceeded));
  CHECK(std::string(to_string(r.status)) != "unknown");
  // Bad parameters name the field.
  PlicpParams p;
  p.outliers_max_perc = 1.5;
  CHECK(p.validate().message().find("outliers_max_perc") != std::string::npos);
  p = {};
  p.max_iterations = 0;
  CHECK_FALSE(p.validate().ok());
  m.set_params(p);
  CHECK(m.match(good, good, Pose2d()).status == PlicpStatus::invalid_input);
}

TEST_CASE("PLICP defaults are the paper's Table 4.1", "[scan2d][plicp]") {
  const PlicpParams p;
  CHECK(p.max_iterations == 40);
  CHECK(p.max_correspondence_dist_m == 0.4);
  CHECK(p.max_angular_correction_deg == 45.0);
  CHECK(p.max_linear_correction_m == 0.5);
  CHECK(p.epsilon_xy_m == 1e-6);
  CHECK(p.epsilon_theta_rad == 1e-6);
  CHECK(p.outliers_max_perc == 0.90);
  CHECK(p.validate().ok());
}
