#include <cmath>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/geometry/line.hpp"
#include "lidarloc/geometry/line_ransac.hpp"
#include "geometry/ransac_test_support.hpp"

using namespace lidarloc;
using lidarloc_test::fit_into;

TEMPLATE_TEST_CASE("Line2 and Segment2 distances", "[geometry][line]", float, double) {
  using Scalar = TestType;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  const Line2<Scalar> l = Line2<Scalar>::from_point_direction(Vec2(0, 1), Vec2(2, 0));
  CHECK(l.direction().isApprox(Vec2(1, 0)));
  CHECK(l.normal.isApprox(Vec2(0, 1)));
  CHECK(l.signed_distance(Vec2(5, 3)) == Approx(2));
  CHECK(l.signed_distance(Vec2(5, -1)) == Approx(-2));
  CHECK(l.project(Vec2(5, 3)).isApprox(Vec2(5, 1)));
  CHECK(l.angle() == Approx(0));
  Line2<Scalar> l2;
  REQUIRE(line_through_points<Scalar>(Vec2(0, 0), Vec2(1, 1), l2));
  CHECK(l2.distance(Vec2(1, 0)) == Approx(std::sqrt(0.5)));
  CHECK(l2.angle() == Approx(M_PI / 4));
  CHECK_FALSE(line_through_points<Scalar>(Vec2(1, 1), Vec2(1, 1), l2));

  const Segment2<Scalar> s{Vec2(0, 0), Vec2(2, 0)};
  CHECK(s.length() == Approx(2));
  CHECK(s.distance(Vec2(1, 1)) == Approx(1));   // beside the segment
  CHECK(s.distance(Vec2(3, 0)) == Approx(1));   // beyond b
  CHECK(s.distance(Vec2(-3, 4)) == Approx(5));  // beyond a
  const Segment2<Scalar> point_seg{Vec2(1, 1), Vec2(1, 1)};
  CHECK(point_seg.distance(Vec2(4, 5)) == Approx(5));

  const Line3<Scalar> l3{Eigen::Matrix<Scalar, 3, 1>(0, 0, 1), Eigen::Matrix<Scalar, 3, 1>(1, 0, 0)};
  CHECK(l3.distance(Eigen::Matrix<Scalar, 3, 1>(7, 3, 5)) == Approx(5));
}

TEMPLATE_TEST_CASE("fit_line_2d is the total-least-squares line", "[geometry][line]", float, double) {
  using Scalar = TestType;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  Rng rng(41);
  // A steep line (TLS, not y-on-x regression, must get it), 1 cm noise across.
  const double ang = 1.3;
  const Eigen::Vector2d d(std::cos(ang), std::sin(ang)), nrm(-d.y(), d.x()), p0(3, -2);
  std::vector<Vec2> pts;
  for (int i = 0; i < 300; ++i) {
    // (named draws: the operands' evaluation order is unspecified; this is the order g++ used,
    // right to left through Eigen's operator+)
    const double e = rng.normal(0, 0.01), t = rng.uniform(-1, 1);
    const Eigen::Vector2d p = p0 + t * d + e * nrm;
    pts.push_back(p.cast<Scalar>());
  }
  const auto r = fit_line_2d<Scalar>(pts);
  REQUIRE(r.ok());
  CHECK(std::abs(r.line.direction().template cast<double>().dot(d)) > 0.9999);
  CHECK(std::abs(double(r.line.signed_distance(p0.cast<Scalar>()))) < 3e-3);
  CHECK(double(r.rms) == Approx(0.01).epsilon(0.15));
  // Brute force: no other direction through the centroid has a smaller sum of squares.
  const auto sse = [&](double a) {
    const Eigen::Vector2d n2(-std::sin(a), std::cos(a));
    double s = 0;
    for (const auto& p : pts) s += std::pow(n2.dot(p.template cast<double>() - r.centroid.template cast<double>()), 2);
    return s;
  };
  const double best = sse(std::atan2(double(r.line.direction().y()), double(r.line.direction().x())));
  for (int k = 0; k < 360; ++k) CHECK(sse(k * M_PI / 360) >= best * (1 - 1e-4));
  double tmin = 1e9, tmax = -1e9;
  for (const auto& p : pts) {
    const double t = d.dot(p.template cast<double>() - p0);
    tmin = std::min(tmin, t);
    tmax = std::max(tmax, t);
  }
  CHECK(double(r.segment.length()) == Approx(tmax - tmin).epsilon(1e-3));
  CHECK(double(r.segment.length()) > 1.9);
  CHECK(double(r.rms) * double(r.rms) == Approx(best / 300).epsilon(1e-3));
}

TEMPLATE_TEST_CASE("fit_line_2d degenerate and non-finite input", "[geometry][line]", float, double) {
  using Scalar = TestType;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  std::vector<Vec2> pts = {Vec2(0, 0), Vec2(nan, 1), Vec2(1, 1), Vec2(2, 2)};
  const auto r = fit_line_2d<Scalar>(pts);
  REQUIRE(r.ok());
  CHECK(r.n_used == 3);
  CHECK(r.rms < 1e-6);
  CHECK(std::abs(double(r.line.direction().dot(Vec2(1, 1).normalized()))) == Approx(1));
  // Subset and view overloads agree.
  const std::vector<std::uint32_t> subset = {0, 2, 3};
  CHECK(fit_line_2d<Scalar>(pts, IndexSpan(subset)).line.normal.isApprox(r.line.normal));
  PointCloud<Scalar> c;
  for (const auto& p : pts) c.push_back(p.x(), p.y(), Scalar(9));
  CHECK(fit_line_2d<Scalar>(c.view(), IndexSpan(subset)).line.normal.isApprox(r.line.normal));

  CHECK(fit_line_2d<Scalar>(std::vector<Vec2>{}).status == FitStatus::empty_input);
  CHECK(fit_line_2d<Scalar>(std::vector<Vec2>{Vec2(nan, nan)}).status == FitStatus::empty_input);
  CHECK(fit_line_2d<Scalar>(std::vector<Vec2>{Vec2(1, 1)}).status == FitStatus::too_few_points);
  CHECK(fit_line_2d<Scalar>(std::vector<Vec2>{Vec2(1, 1), Vec2(1, 1), Vec2(1, 1)}).status == FitStatus::degenerate);
}

TEMPLATE_TEST_CASE("fit_line_3d via PCA", "[geometry][line]", float, double) {
  using Scalar = TestType;
  Rng rng(42);
  const Eigen::Vector3d d = Eigen::Vector3d(1, 2, -0.5).normalized(), p0(10, 5, 1);
  PointCloud<Scalar> c;
  for (int i = 0; i < 200; ++i) {
    const double ez = rng.normal(), ey = rng.normal(), ex = rng.normal();  // (right to left, as above)
    const double t = rng.uniform(-2, 2);
    const Eigen::Vector3d p = p0 + t * d + Eigen::Vector3d(ex, ey, ez) * 0.005;
    c.push_back(Scalar(p.x()), Scalar(p.y()), Scalar(p.z()));
  }
  const auto r = fit_line_3d<Scalar>(c.view());
  REQUIRE(r.ok());
  CHECK(std::abs(r.line.direction.template cast<double>().dot(d)) > 0.99999);
  CHECK(double(r.line.distance(p0.cast<Scalar>())) < 2e-3);
  // Two of three noise components are across the line: rms ≈ 0.005·√2.
  CHECK(double(r.rms) == Approx(0.005 * std::sqrt(2.0)).epsilon(0.15));
  PointCloud<Scalar> same;
  same.push_back(1, 1, 1);
  same.push_back(1, 1, 1);
  CHECK(fit_line_3d<Scalar>(same.view()).status == FitStatus::degenerate);
  PointCloud<Scalar> one;
  one.push_back(1, 1, 1);
  CHECK(fit_line_3d<Scalar>(one.view()).status == FitStatus::too_few_points);
  CHECK(fit_line_3d<Scalar>(PointView{}).status == FitStatus::empty_input);
  const std::vector<std::uint32_t> subset = {0, 1};
  CHECK(fit_line_3d<Scalar>(c.view(), IndexSpan(subset)).ok());
}

TEMPLATE_TEST_CASE("LineRansac with 40 % outliers", "[geometry][line][ransac]", float, double) {
  using Scalar = TestType;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  Rng rng(43);
  const Eigen::Vector2d base(500, -300);  // far from the origin: precision is kept
  std::vector<Vec2> pts;
  std::vector<bool> outlier;
  for (int i = 0; i < 60; ++i) {
    const double t = rng.uniform(-2, 2);
    pts.push_back((base + Eigen::Vector2d(t, -0.3 * t + rng.normal(0, 0.005))).cast<Scalar>());
    outlier.push_back(false);
  }
  for (int i = 0; i < 40; ++i) {
    const double t = rng.uniform(-2, 2), mag = rng.uniform(0.1, 1.5), off = mag * (rng.uniform01() < 0.5 ? -1 : 1);
    pts.push_back((base + Eigen::Vector2d(t, -0.3 * t + off)).cast<Scalar>());  // ≥ 0.095 m off the line
    outlier.push_back(true);
  }
  pts.push_back(Vec2(std::numeric_limits<Scalar>::quiet_NaN(), 0));
  outlier.push_back(true);
  RansacParams params;
  params.threshold = 0.02;
  std::vector<std::uint32_t> inliers;
  const auto r = fit_into(LineRansac<Scalar>(params), inliers, pts);
  REQUIRE(r.ok());
  CHECK(r.n_skipped == 1);
  CHECK(r.refitted);
  CHECK(inliers.size() == 60);
  for (const auto i : inliers) CHECK_FALSE(outlier[i]);
  const Eigen::Vector2d dir = Eigen::Vector2d(1, -0.3).normalized();
  CHECK(std::abs(r.line.direction().template cast<double>().dot(dir)) > 0.9999);
  CHECK(std::abs(double(r.line.signed_distance(base.cast<Scalar>()))) < (std::is_same<Scalar, float>::value ? 5e-3 : 3e-3));
  std::vector<std::uint32_t> subset = {0, 1, 2, 3, 4};
  CHECK(fit_into(LineRansac<Scalar>(params), inliers, pts, IndexSpan(subset)).ok());
  CHECK(inliers == subset);
  const std::vector<Vec2> same = {Vec2(1, 1), Vec2(1, 1), Vec2(1, 1)};
  CHECK(fit_into(LineRansac<Scalar>(params), inliers, same).status == RansacStatus::no_valid_sample);
  CHECK(fit_into(LineRansac<Scalar>(params), inliers, std::vector<Vec2>{}).status == RansacStatus::empty_input);
}
