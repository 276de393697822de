#include <cmath>

#include <Eigen/Eigenvalues>
#include <catch2/catch.hpp>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/reloc/pose_history.hpp"

using namespace lidarloc;

TEMPLATE_TEST_CASE("PoseHistory mean and 1/(n-1) covariance equal the closed form", "[reloc][history]", float,
                   double) {
  using P = Pose2<TestType>;
  PoseHistory<TestType> h;
  CHECK(h.empty());
  CHECK(std::isinf(h.mahalanobis(P())));
  CHECK(h.needs_relocalization(P()));
  // Small spread: nothing is clamped.
  const TestType xs[4] = {1.0, 1.2, 0.9, 1.1}, ys[4] = {2.0, 2.1, 1.9, 2.2}, ts[4] = {0.1, 0.12, 0.08, 0.1};
  for (int i = 0; i < 4; ++i) h.add(P(xs[i], ys[i], ts[i]));
  const P mu = h.mean();
  CHECK(mu.x == Approx(1.05));
  CHECK(mu.y == Approx(2.05));
  CHECK(mu.yaw == Approx(0.1).margin(1e-4));
  const auto c = h.raw_covariance();
  double sxx = 0, sxy = 0;
  for (int i = 0; i < 4; ++i) {
    sxx += (xs[i] - 1.05) * (xs[i] - 1.05);
    sxy += (xs[i] - 1.05) * (ys[i] - 2.05);
  }
  CHECK(c(0, 0) == Approx(sxx / 3).epsilon(1e-4));
  CHECK(c(0, 1) == Approx(sxy / 3).epsilon(1e-4));
  CHECK(h.covariance()(0, 0) == Approx(c(0, 0)).epsilon(1e-5));
  // Mahalanobis distance against d^T Σ^-1 d.
  const P q(1.3, 1.8, 0.2);
  const Eigen::Matrix<TestType, 3, 1> d(q.x - mu.x, q.y - mu.y, angle_diff(q.yaw, mu.yaw));
  const double dm = std::sqrt(double(d.dot(h.covariance().inverse() * d)));
  CHECK(h.mahalanobis(q) == Approx(dm).epsilon(1e-3));
  CHECK(h.needs_relocalization(q) == (dm > 3.7625));
  CHECK_FALSE(h.needs_relocalization(mu));
}

TEST_CASE("PoseHistory clamps to 0.25 m^2 / 0.09 rad^2, keeps correlation (up to 0.99) and PSD", "[reloc][history]") {
  PoseHistory<double> h;
  // Strongly correlated, large spread in x and y: clamping only the diagonal would be indefinite.
  for (int i = 0; i < 10; ++i) h.add(Pose2d(3.0 * i, 3.0 * i + 0.01 * (i % 2), 0.3 * (i % 3)));
  const Eigen::Matrix3d raw = h.raw_covariance();
  const Eigen::Matrix3d c = h.covariance();
  CHECK(raw(0, 0) > 0.25);
  CHECK(c(0, 0) == Approx(0.25));
  CHECK(c(1, 1) == Approx(0.25));
  CHECK(c(2, 2) <= 0.09 + 1e-12);
  const double rho_raw = raw(0, 1) / std::sqrt(raw(0, 0) * raw(1, 1));
  const double rho = c(0, 1) / std::sqrt(c(0, 0) * c(1, 1));
  CHECK(rho == Approx(std::min(rho_raw, PoseHistory<double>::kMaxCorrelation)).epsilon(1e-9));
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(c);
  CHECK(es.eigenvalues().minCoeff() > 0);
  // A capacity-10 ring drops the oldest.
  h.add(Pose2d(100, 100, 0));
  CHECK(h.size() == 10);
  CHECK(h[0].x == Approx(3.0));
  CHECK(h.latest().x == Approx(100));
}

TEST_CASE("PoseHistory yaw uses circular statistics across ±pi", "[reloc][history]") {
  PoseHistory<double> h;
  h.add(Pose2d(0, 0, 3.1));
  h.add(Pose2d(0, 0, -3.1));
  h.add(Pose2d(0, 0, 3.12));
  const Pose2d mu = h.mean();
  CHECK(std::abs(angle_diff(mu.yaw, M_PI)) < 0.02);
  CHECK(h.raw_covariance()(2, 2) < 0.01);  // an arithmetic mean would give ≈ 12 rad²
  const SearchEllipse<double> e = h.search_region();
  CHECK(e.yaw_contains(-3.05));
  CHECK_FALSE(e.yaw_contains(0.0));
}

TEST_CASE("PoseHistory degenerate cases: one pose, identical poses, 3-sigma region", "[reloc][history]") {
  PoseHistory<double> h;
  h.add(Pose2d(1, 2, 0.5));
  CHECK(h.covariance()(0, 0) == Approx(0.25));
  CHECK(h.covariance()(2, 2) == Approx(0.09));
  const SearchEllipse<double> one = h.search_region();
  CHECK(one.semi_major_m == Approx(1.5));
  CHECK(one.yaw_half_width == Approx(0.9));
  h.add(Pose2d(std::nan(""), 0, 0));  // ignored
  CHECK(h.size() == 1);
  PoseHistory<double> still;
  for (int i = 0; i < 10; ++i) still.add(Pose2d(4, 5, -1));
  CHECK(still.covariance()(0, 0) == Approx(1e-4));  // floor
  CHECK(std::isfinite(still.mahalanobis(Pose2d(4.1, 5, -1))));
  CHECK(still.mahalanobis(Pose2d(4.1, 5, -1)) == Approx(10.0).epsilon(1e-6));
  // Anisotropic: semi-axes are k·sqrt(eigenvalues) and the major axis follows the spread.
  PoseHistory<double> line;
  Rng rng(9);
  for (int i = 0; i < 10; ++i) {
    const double t = rng.uniform(-0.3, 0.3);
    line.add(Pose2d(t * std::cos(0.7), t * std::sin(0.7), 0.0));
  }
  const SearchEllipse<double> e = line.search_region();
  CHECK((std::abs(angle_diff(e.orientation_rad, 0.7)) < 0.05 || std::abs(angle_diff(e.orientation_rad, 0.7 - M_PI)) < 0.05));
  CHECK(e.semi_major_m > 5 * e.semi_minor_m);
  CHECK(e.contains(Eigen::Vector2d(0.2 * std::cos(0.7), 0.2 * std::sin(0.7))));
  CHECK_FALSE(e.contains(Eigen::Vector2d(-0.2 * std::sin(0.7), 0.2 * std::cos(0.7))));
  PoseHistoryParams bad;
  bad.capacity = 0;
  CHECK_FALSE(bad.validate().ok());
}

TEST_CASE("PoseHistory: a drive along a straight diagonal line keeps a usable Mahalanobis distance", "[reloc][history]") {
  PoseHistory<double> h;
  for (int i = 0; i < 10; ++i) h.add(Pose2d(1.0 + 0.08 * i, 2.0 + 0.08 * i, 0.785 + 0.01 * (i % 3 - 1)));
  const Eigen::Matrix3d c = h.covariance();
  CHECK(c.determinant() > 0);
  CHECK(std::abs(c(0, 1)) <= PoseHistory<double>::kMaxCorrelation * std::sqrt(c(0, 0) * c(1, 1)) + 1e-15);
  // 1 m across the line is far outside the history; on the line's centre it is inside.
  CHECK(h.mahalanobis(Pose2d(1.36 + 0.707, 2.36 - 0.707, 0.785)) > 10.0);
  CHECK(h.mahalanobis(Pose2d(1.36, 2.36, 0.785)) < 1.0);
  CHECK(h.needs_relocalization(Pose2d(9.0, 2.0, 0.785)));
}
