// Conics, the direct ellipse fit and the monocular pose of a circle of known radius, against
// simulated ground truth (3D circles projected through the camera model).
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/camera/circle_pose.hpp"
#include "lidarloc/camera/conic.hpp"
#include "lidarloc/core/rng.hpp"

using namespace lidarloc;

namespace {
struct TrueCircle {
  Eigen::Vector3d center, normal;
  double radius;
};

/// A random circle in front of the camera: depth 1–3 m, normal within max_tilt of −z.
TrueCircle random_circle(Rng& rng, double max_tilt) {
  TrueCircle t;
  // (named draws: a call's argument order is unspecified; this is the order g++ used)
  const double cz = rng.uniform(1.0, 3.0), cy = rng.uniform(-0.25, 0.25), cx = rng.uniform(-0.4, 0.4);
  t.center = Eigen::Vector3d(cx, cy, cz);
  const double tilt = rng.uniform(0.0, max_tilt), az = rng.uniform(-M_PI, M_PI);
  t.normal = Eigen::Vector3d(std::sin(tilt) * std::cos(az), std::sin(tilt) * std::sin(az), -std::cos(tilt));
  t.radius = 0.07;
  return t;
}

std::vector<Eigen::Vector3d> circle_points(const TrueCircle& t, int n) {
  const Eigen::Vector3d e1 = t.normal.unitOrthogonal(), e2 = t.normal.cross(e1);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    pts.push_back(t.center + t.radius * (std::cos(a) * e1 + std::sin(a) * e2));
  }
  return pts;
}

double pose_error(const CirclePoseResult<double>& r, const TrueCircle& t, double* normal_err = nullptr) {
  double best = 1e9;
  for (std::size_t s = 0; s < r.count; ++s) {
    const double e = (r.solutions[s].center - t.center).norm();
    if (e < best) {
      best = e;
      if (normal_err) *normal_err = std::min((r.solutions[s].normal - t.normal).norm(), (r.solutions[s].normal + t.normal).norm());
    }
  }
  return best;
}
}  // namespace

TEMPLATE_TEST_CASE("direct ellipse fit recovers an exact ellipse", "[camera][conic]", float, double) {
  using Scalar = TestType;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  const Eigen::Vector2d c(640.5, 352.25);
  const double a = 80, b = 47, th = 0.6;
  std::vector<Vec2> pts;
  for (int i = 0; i < 40; ++i) {
    const double t = 0.3 + 1.9 * i / 39.0;  // an arc of ≈ 110°: the fit must not need a full ellipse
    const Eigen::Vector2d p = c + Eigen::Rotation2Dd(th) * Eigen::Vector2d(a * std::cos(t), b * std::sin(t));
    pts.push_back(p.cast<Scalar>());
  }
  pts.push_back(Vec2::Constant(std::numeric_limits<Scalar>::quiet_NaN()));
  const auto f = fit_ellipse<Scalar>(pts);
  REQUIRE(f.ok());
  CHECK(f.n_used == 40);
  const double tol = std::is_same<Scalar, float>::value ? 5e-2 : 1e-6;
  CHECK((f.ellipse.center.template cast<double>() - c).norm() < tol);
  CHECK(double(f.ellipse.a) == Approx(a).margin(tol));
  CHECK(double(f.ellipse.b) == Approx(b).margin(tol));
  CHECK(std::abs(std::remainder(double(f.ellipse.angle) - th, M_PI)) < tol);
  CHECK(double(f.rms) < tol);
}

TEST_CASE("ellipse fit: noise, degenerate and short input", "[camera][conic]") {
  Rng rng(621);
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i < 200; ++i) {
    const double t = rng.uniform(0, 2 * M_PI);
    const double ny = rng.normal(0, 0.3), nx = rng.normal(0, 0.3);  // (g++'s order, see above)
    pts.push_back(Eigen::Vector2d(100 + 30 * std::cos(t), -20 + 12 * std::sin(t)) + Eigen::Vector2d(nx, ny));
  }
  const auto f = fit_ellipse<double>(pts);
  REQUIRE(f.ok());
  CHECK((f.ellipse.center - Eigen::Vector2d(100, -20)).norm() < 0.15);
  CHECK(f.ellipse.a == Approx(30).margin(0.3));
  CHECK(f.ellipse.b == Approx(12).margin(0.3));
  CHECK(f.rms == Approx(0.3).epsilon(0.3));
  const std::vector<Eigen::Vector2d> four(pts.begin(), pts.begin() + 4);
  CHECK(fit_ellipse<double>(four).status == FitStatus::too_few_points);
  std::vector<Eigen::Vector2d> line;
  for (int i = 0; i < 10; ++i) line.emplace_back(i, 2 * i + 1);
  CHECK(fit_ellipse<double>(line).status == FitStatus::degenerate);
  CHECK(fit_ellipse<double>(std::vector<Eigen::Vector2d>{}).status == FitStatus::empty_input);
  std::vector<Eigen::Vector2d> same(8, Eigen::Vector2d(3, 4));
  CHECK(fit_ellipse<double>(same).status == FitStatus::degenerate);
  // The conic of a circle is the ellipse with equal axes.
  Ellipse2<double> e;
  REQUIRE(ellipse_from_conic<double>(conic_from_circle<double>(Eigen::Vector2d(3, -2), 5), e));
  CHECK(e.a == Approx(5));
  CHECK(e.b == Approx(5));
  CHECK((e.center - Eigen::Vector2d(3, -2)).norm() < 1e-12);
  // An imaginary conic (x² + y² + 1 = 0) is not an ellipse.
  CHECK_FALSE(ellipse_from_conic<double>(Eigen::Matrix3d::Identity(), e));
}

TEST_CASE("circle pose from the exact image conic recovers centre and normal", "[camera][circle_pose]") {
  Rng rng(622);
  const PinholeCamera<double> cam = PinholeCamera<double>::paper_c270();
  double worst = 0, worst_n = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const TrueCircle t = random_circle(rng, 1.2);
    std::vector<Eigen::Vector2d> xn;
    for (const auto& p : circle_points(t, 24)) xn.emplace_back(p.x() / p.z(), p.y() / p.z());
    const auto fit = fit_ellipse<double>(xn);
    REQUIRE(fit.ok());
    const auto pose = circle_pose_from_conic<double>(fit.conic, t.radius);
    REQUIRE(pose.ok());
    double nerr = 0;
    worst = std::max(worst, pose_error(pose, t, &nerr));
    worst_n = std::max(worst_n, nerr);
    for (std::size_t s = 0; s < pose.count; ++s) {
      CHECK(pose.solutions[s].center.z() > 0);
      CHECK(pose.solutions[s].normal.dot(pose.solutions[s].center) < 0);  // faces the camera
    }
  }
  CHECK(worst < 1e-7);
  CHECK(worst_n < 1e-6);
  // Frontal circle on the optical axis: the two solutions coincide and the pinhole-radius
  // estimate is exact too.
  TrueCircle f{Eigen::Vector3d(0, 0, 2), -Eigen::Vector3d::UnitZ(), 0.07};
  const auto q = circle_pose_from_conic<double>(conic_from_circle<double>(Eigen::Vector2d::Zero(), 0.035), 0.07);
  REQUIRE(q.ok());
  CHECK(q.count == 1);
  CHECK(pose_error(q, f) < 1e-12);
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  REQUIRE(circle_center_from_pixel_radius<double>(cam, Eigen::Vector2d(cam.cx, cam.cy), 0.035 * cam.mean_focal(), 0.07, c));
  CHECK((c - f.center).norm() < 1e-9);
  CHECK_FALSE(circle_pose_from_conic<double>(Eigen::Matrix3d::Identity(), 0.07).ok());
  CHECK(circle_pose_from_conic<double>(conic_from_circle<double>(Eigen::Vector2d::Zero(), 0.1), -1).status ==
        FitStatus::invalid_params);
}

TEST_CASE("circle pose through a distorted camera: edge pixels and detector circles", "[camera][circle_pose]") {
  Rng rng(623);
  PinholeCamera<double> cam = PinholeCamera<double>::paper_c270();
  cam.distortion = {-0.12, 0.09, 0.0008, -0.0011, 0.0};
  std::vector<Eigen::Vector2d> scratch;
  double worst_edges = 0, worst_circle_frontal = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const TrueCircle t = random_circle(rng, 0.8);
    std::vector<Eigen::Vector2d> px;
    for (const auto& p : circle_points(t, 60)) {
      Eigen::Vector2d q = Eigen::Vector2d::Zero();
      REQUIRE(cam.project(p, q));
      px.push_back(q);
    }
    const auto fit = normalized_conic_of_edge_pixels<double>(cam, px, scratch);
    REQUIRE(fit.ok());
    const auto pose = circle_pose_from_conic<double>(fit.conic, t.radius);
    REQUIRE(pose.ok());
    worst_edges = std::max(worst_edges, pose_error(pose, t));
  }
  CHECK(worst_edges < 1e-6);
  // A frontal circle off-axis: its image is (nearly) a circle; the detector's (u, v, r) read back
  // through the distortion gives the pose to within the distortion's non-circularity.
  for (int trial = 0; trial < 50; ++trial) {
    TrueCircle t = random_circle(rng, 0.0);
    std::vector<Eigen::Vector2d> px;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& p : circle_points(t, 60)) {
      Eigen::Vector2d q = Eigen::Vector2d::Zero();
      REQUIRE(cam.project(p, q));
      px.push_back(q);
      mean += q;
    }
    mean /= double(px.size());
    double r = 0;
    for (const auto& q : px) r += (q - mean).norm() / double(px.size());
    const auto fit = normalized_conic_of_pixel_circle<double>(cam, mean, r);
    REQUIRE(fit.ok());
    const auto pose = circle_pose_from_conic<double>(fit.conic, t.radius);
    REQUIRE(pose.ok());
    worst_circle_frontal = std::max(worst_circle_frontal, pose_error(pose, t));
  }
  CHECK(worst_circle_frontal < 0.02);
}
