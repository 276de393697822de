#include <cmath>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/geometry/circle.hpp"
#include "lidarloc/geometry/circle_ransac.hpp"
#include "geometry/ransac_test_support.hpp"

using namespace lidarloc;
using lidarloc_test::fit_into;

namespace {
/// n points on the arc [a0, a1] (radians) of a circle, radial Gaussian noise sigma.
template <typename Scalar>
std::vector<Eigen::Matrix<Scalar, 2, 1>> arc(Rng& rng, std::size_t n, const Eigen::Vector2d& c, double r, double a0,
                                             double a1, double sigma) {
  std::vector<Eigen::Matrix<Scalar, 2, 1>> pts;
  for (std::size_t i = 0; i < n; ++i) {
    const double a = a0 + (a1 - a0) * (n > 1 ? double(i) / double(n - 1) : 0.0);
    const double rr = r + (sigma > 0 ? rng.normal(0, sigma) : 0.0);
    pts.push_back((c + rr * Eigen::Vector2d(std::cos(a), std::sin(a))).cast<Scalar>());
  }
  return pts;
}

template <typename Scalar>
double tight() {
  return std::is_same<Scalar, float>::value ? 1e-4 : 1e-9;
}
}  // namespace

TEMPLATE_TEST_CASE("circle fits are exact on exact points", "[geometry][circle]", float, double) {
  using Scalar = TestType;
  Rng rng(51);
  const Eigen::Vector2d c(2.5, -1.25);
  const double r = 0.07;  // the flange's 140 mm outer diameter
  const auto pts = arc<Scalar>(rng, 12, c, r, 0.3, 5.5, 0.0);
  const auto k = fit_circle_kasa<Scalar>(pts);
  REQUIRE(k.ok());
  CHECK((k.circle.center.template cast<double>() - c).norm() < tight<Scalar>());
  CHECK(double(k.circle.radius) == Approx(r).margin(tight<Scalar>()));
  CHECK(double(k.rms) < tight<Scalar>());
  const auto g = fit_circle_geometric<Scalar>(pts);
  REQUIRE(g.ok());
  CHECK((g.circle.center.template cast<double>() - c).norm() < tight<Scalar>());
  const auto f = fit_circle_fixed_radius<Scalar>(pts, Scalar(r));
  REQUIRE(f.ok());
  CHECK((f.circle.center.template cast<double>() - c).norm() < tight<Scalar>());
  CHECK(f.circle.radius == Scalar(r));
  Circle2<Scalar> three;
  REQUIRE(circle_through_points(pts[0], pts[4], pts[8], three));
  CHECK((three.center.template cast<double>() - c).norm() < tight<Scalar>());
  CHECK(double(three.radius) == Approx(r).margin(tight<Scalar>()));
  Circle2<Scalar> two[2];
  REQUIRE(circles_through_two_points(pts[0], pts[5], Scalar(r), two) == 2);
  const double e0 = (two[0].center.template cast<double>() - c).norm();
  const double e1 = (two[1].center.template cast<double>() - c).norm();
  CHECK(std::min(e0, e1) < tight<Scalar>());
}

TEMPLATE_TEST_CASE("geometric fit: noisy full circle, first-order optimality", "[geometry][circle]", float, double) {
  using Scalar = TestType;
  Rng rng(52);
  const Eigen::Vector2d c(-4, 7);
  const auto pts = arc<Scalar>(rng, 200, c, 1.5, 0, 2 * M_PI, 0.01);
  const auto g = fit_circle_geometric<Scalar>(pts);
  REQUIRE(g.ok());
  CHECK((g.circle.center.template cast<double>() - c).norm() < 3e-3);
  CHECK(double(g.circle.radius) == Approx(1.5).margin(3e-3));
  CHECK(double(g.rms) == Approx(0.01).epsilon(0.15));
  // Gradient of Σe² vanishes at the optimum (the oracle for a non-linear least-squares fit).
  Eigen::Vector3d grad = Eigen::Vector3d::Zero();
  const Eigen::Vector2d gc = g.circle.center.template cast<double>();
  for (const auto& p : pts) {
    const Eigen::Vector2d d = p.template cast<double>() - gc;
    const double e = d.norm() - double(g.circle.radius);
    grad += e * Eigen::Vector3d(-d.x() / d.norm(), -d.y() / d.norm(), -1);
  }
  CHECK(grad.norm() < (std::is_same<Scalar, float>::value ? 1e-3 : 1e-8));
}

TEMPLATE_TEST_CASE("short arcs (60°–90° visible): geometric and known-radius fits", "[geometry][circle]", float,
                   double) {
  using Scalar = TestType;
  const double span_deg = GENERATE(60.0, 90.0);
  Rng rng(53);
  const Eigen::Vector2d c(1.0, 0.5);
  const double r = 0.07, sigma = 0.001;
  double err_kasa = 0, err_geo = 0, err_fixed = 0;
  const int trials = 20;
  for (int t = 0; t < trials; ++t) {
    const double a0 = rng.uniform(-M_PI, M_PI);
    const auto pts = arc<Scalar>(rng, 20, c, r, a0, a0 + span_deg * M_PI / 180, sigma);
    const auto k = fit_circle_kasa<Scalar>(pts);
    const auto g = fit_circle_geometric<Scalar>(pts);
    const auto f = fit_circle_fixed_radius<Scalar>(pts, Scalar(r));
    REQUIRE(k.ok());
    REQUIRE(g.ok());
    REQUIRE(f.ok());
    err_kasa += (k.circle.center.template cast<double>() - c).norm() / trials;
    err_geo += (g.circle.center.template cast<double>() - c).norm() / trials;
    err_fixed += (f.circle.center.template cast<double>() - c).norm() / trials;
  }
  INFO("span " << span_deg << "°: mean centre error kasa " << err_kasa << " geometric " << err_geo << " fixed "
               << err_fixed);
  // The radius prior pins the centre on short arcs (the reason paper 003 uses it).
  CHECK(err_fixed < 1.5e-3);
  CHECK(err_fixed < err_geo);
  CHECK(err_geo < 0.02);
}

TEMPLATE_TEST_CASE("circle fits: degenerate, small and non-finite input", "[geometry][circle]", float, double) {
  using Scalar = TestType;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  const std::vector<Vec2> line = {Vec2(0, 0), Vec2(1, 1), Vec2(2, 2), Vec2(3, 3)};
  CHECK(fit_circle_kasa<Scalar>(line).status == FitStatus::degenerate);
  CHECK(fit_circle_geometric<Scalar>(line).status == FitStatus::degenerate);
  CHECK(fit_circle_fixed_radius<Scalar>(line, Scalar(1)).status == FitStatus::degenerate);
  const std::vector<Vec2> same = {Vec2(1, 1), Vec2(1, 1), Vec2(1, 1)};
  CHECK(fit_circle_kasa<Scalar>(same).status == FitStatus::degenerate);
  const std::vector<Vec2> two = {Vec2(0, 0), Vec2(1, 0)};
  CHECK(fit_circle_kasa<Scalar>(two).status == FitStatus::too_few_points);
  CHECK(fit_circle_fixed_radius<Scalar>(two, Scalar(1)).status == FitStatus::too_few_points);
  // With a seed, two points and a radius determine the centre (the seed picks the side).
  const Vec2 seed(0.5, 0.5);
  const auto f2 = fit_circle_fixed_radius<Scalar>(two, Scalar(1), CircleFitParams{}, &seed);
  REQUIRE(f2.ok());
  CHECK(f2.circle.center.template cast<double>().isApprox(Eigen::Vector2d(0.5, std::sqrt(0.75)), 1e-4));
  CHECK(fit_circle_kasa<Scalar>(std::vector<Vec2>{}).status == FitStatus::empty_input);
  CHECK(fit_circle_geometric<Scalar>(std::vector<Vec2>{Vec2(nan, 0)}).status == FitStatus::empty_input);
  CHECK(fit_circle_fixed_radius<Scalar>(two, Scalar(-1)).status == FitStatus::invalid_params);
  CircleFitParams bad;
  bad.max_iterations = 0;
  CHECK(fit_circle_geometric<Scalar>(line, bad).status == FitStatus::invalid_params);
  CHECK(bad.invalid_reason() != nullptr);
  // NaN points are skipped.
  Rng rng(54);
  auto pts = arc<Scalar>(rng, 10, Eigen::Vector2d(0, 0), 1, 0, 3, 0);
  pts.insert(pts.begin() + 3, Vec2(nan, nan));
  const auto g = fit_circle_geometric<Scalar>(pts);
  REQUIRE(g.ok());
  CHECK(g.n_used == 10);
  CHECK(double(g.circle.radius) == Approx(1).margin(1e-4));
  // Subset overloads.
  const std::vector<std::uint32_t> subset = {0, 1, 2, 4, 5};
  CHECK(fit_circle_kasa<Scalar>(pts, IndexSpan(subset)).ok());
  CHECK(fit_circle_fixed_radius<Scalar>(pts, IndexSpan(subset), Scalar(1)).ok());
  CHECK(fit_circle_geometric<Scalar>(pts, IndexSpan(subset)).ok());
  Circle2<Scalar> out[2];
  CHECK(circles_through_two_points(Vec2(0, 0), Vec2(3, 0), Scalar(1), out) == 0);
  CHECK(circles_through_two_points(Vec2(0, 0), Vec2(2, 0), Scalar(1), out) == 1);
  CHECK_FALSE(circle_through_points(Vec2(0, 0), Vec2(1, 0), Vec2(2, 0), out[0]));
}

TEMPLATE_TEST_CASE("CircleRansac with 30 % outliers", "[geometry][circle][ransac]", float, double) {
  using Scalar = TestType;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  Rng rng(55);
  const Eigen::Vector2d c(3, 4);
  const double r = 0.07;
  auto pts = arc<Scalar>(rng, 28, c, r, 0.2, 0.2 + 1.6 * M_PI, 0.001);
  std::vector<bool> outlier(pts.size(), false);
  for (int i = 0; i < 12; ++i) {  // background points (ground, pipe) in the ROI
    // (named draws: a call's argument order is unspecified; this is the order g++ used)
    const double oy = rng.uniform(-0.2, 0.2), ox = rng.uniform(-0.2, 0.2);
    pts.push_back((c + Eigen::Vector2d(ox, oy)).cast<Scalar>());
    outlier.push_back(std::abs((pts.back().template cast<double>() - c).norm() - r) > 0.004);
  }
  std::vector<std::uint32_t> inliers;
  CircleRansacParams params;
  params.ransac.threshold = 0.003;
  const bool known = GENERATE(false, true);
  params.known_radius = known ? r : 0.0;
  const auto res = fit_into(CircleRansac<Scalar>(params), inliers, pts);
  REQUIRE(res.ok());
  CHECK(res.refitted);
  CHECK((res.circle.center.template cast<double>() - c).norm() < 1.5e-3);
  CHECK(double(res.circle.radius) == Approx(r).margin(2e-3));
  for (const auto i : inliers) CHECK_FALSE(outlier[i]);
  CHECK(inliers.size() >= 27);
  // Subset + NaN: indices still refer to `pts`.
  pts.push_back(Vec2(std::numeric_limits<Scalar>::quiet_NaN(), 0));
  std::vector<std::uint32_t> subset;
  for (std::uint32_t i = 0; i < pts.size(); i += 1) subset.push_back(i);
  const auto res2 = fit_into(CircleRansac<Scalar>(params), inliers, pts, IndexSpan(subset));
  REQUIRE(res2.ok());
  CHECK(res2.n_skipped == 1);
  CHECK(fit_into(CircleRansac<Scalar>(params), inliers, std::vector<Vec2>{}).status == RansacStatus::empty_input);
  params.known_radius = -1;
  CHECK(fit_into(CircleRansac<Scalar>(params), inliers, pts).status == RansacStatus::invalid_params);
}
