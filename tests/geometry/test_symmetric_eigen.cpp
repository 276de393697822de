#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/QR>
#include <catch2/catch.hpp>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/geometry/symmetric_eigen.hpp"

using namespace lidarloc;

namespace {

Eigen::Matrix3d random_rotation(Rng& rng) {
  Eigen::Matrix3d g;
  for (int i = 0; i < 9; ++i) g(i / 3, i % 3) = rng.normal();
  Eigen::Matrix3d q = Eigen::HouseholderQR<Eigen::Matrix3d>(g).householderQ();
  if (q.determinant() < 0) q.col(0) = -q.col(0);
  return q;
}

/// Random symmetric matrix of a chosen spectral shape, scaled by 10^[-6, 6].
Eigen::Matrix3d random_symmetric(Rng& rng, int kind) {
  double l[3] = {rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)};
  switch (kind) {
    case 1: l[1] = l[0]; break;                                   // exactly double
    case 2: l[1] = l[0] * (1 + 1e-7 * rng.normal()); break;       // nearly double
    case 3: l[1] = l[0]; l[2] = l[0]; break;                      // triple (a multiple of I)
    case 4: l[1] = l[0] * (1 + 1e-9); l[2] = l[0] * (1 - 1e-9); break;  // nearly triple
    case 5: l[0] = std::abs(l[0]); l[1] = 0; l[2] = 0; break;     // collinear-point covariance
    case 6: l[0] = std::abs(l[0]); l[1] = std::abs(l[1]); l[2] = 1e-10 * l[0]; break;  // planar
    case 7: l[2] = 0; l[1] = 0; l[0] = 0; break;                  // zero
    default: break;                                               // generic
  }
  const Eigen::Matrix3d q = random_rotation(rng);
  Eigen::Matrix3d a = q * Eigen::Vector3d(l[0], l[1], l[2]).asDiagonal() * q.transpose();
  a = 0.5 * (a + a.transpose()).eval();
  return a * std::pow(10.0, rng.uniform(-6, 6));
}

struct Errors {
  double residual = 0, value = 0, orthogonality = 0;
  bool sorted = true, right_handed = true;
};

template <typename Scalar>
void measure(const Eigen::Matrix<Scalar, 3, 3>& a, const SymmetricEigen3<Scalar>& e, Errors& err) {
  const Eigen::Matrix3d ad = a.template cast<double>();
  const double na = std::max(ad.norm(), std::numeric_limits<double>::min());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> ref(ad);  // ascending
  const Eigen::Matrix3d v = e.vectors.template cast<double>();
  for (int i = 0; i < 3; ++i) {
    const double lam = double(e.values[i]);
    err.residual = std::max(err.residual, (ad * v.col(i) - lam * v.col(i)).norm() / na);
    err.value = std::max(err.value, std::abs(lam - ref.eigenvalues()[2 - i]) / na);
  }
  err.orthogonality = std::max(err.orthogonality, (v.transpose() * v - Eigen::Matrix3d::Identity()).norm());
  err.sorted = err.sorted && e.values[0] >= e.values[1] && e.values[1] >= e.values[2];
  err.right_handed = err.right_handed && v.determinant() > 0;
}

}  // namespace

TEMPLATE_TEST_CASE("symmetric_eigen3 matches Eigen on thousands of random and near-degenerate matrices",
                   "[geometry][eigen]", float, double) {
  using Scalar = TestType;
  const Eigen3Method method = GENERATE(Eigen3Method::jacobi, Eigen3Method::closed_form);
  const double eps = std::numeric_limits<Scalar>::epsilon();
  Rng rng(20240611);
  Errors err;
  int max_sweeps = 0;
  for (int it = 0; it < 8000; ++it) {
    const Eigen::Matrix<Scalar, 3, 3> a = random_symmetric(rng, it % 8).cast<Scalar>();
    const SymmetricEigen3<Scalar> e = symmetric_eigen3(a, method);
    measure(a, e, err);
    max_sweeps = std::max(max_sweeps, e.sweeps);
  }
  INFO(to_string(method) << ": residual " << err.residual << " value " << err.value << " orth "
                         << err.orthogonality << " (eps " << eps << ")");
  // Backward-stable: errors of a few ulps of ‖A‖, whatever the spectrum.
  CHECK(err.residual < 16 * eps);
  CHECK(err.value < 16 * eps);
  CHECK(err.orthogonality < 16 * eps);
  CHECK(err.sorted);
  CHECK(err.right_handed);
  CHECK(max_sweeps <= 6);
}

TEMPLATE_TEST_CASE("symmetric_eigen3 special matrices", "[geometry][eigen]", float, double) {
  using Scalar = TestType;
  using Mat3 = Eigen::Matrix<Scalar, 3, 3>;
  const Eigen3Method method = GENERATE(Eigen3Method::jacobi, Eigen3Method::closed_form);
  SECTION("zero matrix: zero eigenvalues, identity basis") {
    const auto e = symmetric_eigen3(Mat3::Zero().eval(), method);
    CHECK(e.values.isZero());
    CHECK(e.vectors.isApprox(Mat3::Identity()));
  }
  SECTION("diagonal matrix is sorted exactly") {
    Mat3 a = Mat3::Zero();
    a.diagonal() << 1, 3, 2;
    const auto e = symmetric_eigen3(a, method);
    CHECK(e.values == Eigen::Matrix<Scalar, 3, 1>(3, 2, 1));
    CHECK(std::abs(e.vectors.col(0).dot(Eigen::Matrix<Scalar, 3, 1>::UnitY())) == Approx(1));
    CHECK(std::abs(e.vectors.col(2).dot(Eigen::Matrix<Scalar, 3, 1>::UnitX())) == Approx(1));
    CHECK(e.vectors.determinant() == Approx(1));
  }
  SECTION("rank one (collinear points): v1 is the line direction") {
    const Eigen::Matrix<Scalar, 3, 1> d = Eigen::Matrix<Scalar, 3, 1>(1, 2, 3).normalized();
    const Mat3 a = Scalar(4) * d * d.transpose();
    const auto e = symmetric_eigen3(a, method);
    CHECK(e.values[0] == Approx(4).epsilon(1e-5));
    CHECK(std::abs(e.values[1]) < 1e-5);
    CHECK(std::abs(e.values[2]) < 1e-5);
    CHECK(std::abs(e.vectors.col(0).dot(d)) == Approx(1).epsilon(1e-5));
  }
  SECTION("a multiple of the identity") {
    const Mat3 a = Scalar(2.5) * Mat3::Identity();
    const auto e = symmetric_eigen3(a, method);
    CHECK(e.values.isApprox(Eigen::Matrix<Scalar, 3, 1>::Constant(2.5)));
    CHECK((e.vectors.transpose() * e.vectors).isApprox(Mat3::Identity()));
  }
  SECTION("only the upper triangle is read") {
    Mat3 a;
    a << 2, 1, 0, 99, 2, 0, 99, 99, 1;
    const auto e = symmetric_eigen3(a, method);
    CHECK(e.values[0] == Approx(3));
    CHECK(e.values[1] == Approx(1));
    CHECK(e.values[2] == Approx(1));
  }
  SECTION("NaN input gives NaN eigenvalues, never a hang") {
    Mat3 a = Mat3::Identity();
    a(0, 1) = std::numeric_limits<Scalar>::quiet_NaN();
    const auto e = symmetric_eigen3(a, method);
    CHECK_FALSE(e.values.allFinite());
  }
}

TEMPLATE_TEST_CASE("symmetric_eigen2: residual, order, rotation basis on random and degenerate 2x2",
                   "[geometry][eigen]", float, double) {
  using Scalar = TestType;
  using Mat2 = Eigen::Matrix<Scalar, 2, 2>;
  const double eps = double(std::numeric_limits<Scalar>::epsilon());
  Rng rng(29);
  double worst_residual = 0, worst_value = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const double phi = rng.uniform(-3.2, 3.2);
    double l0 = rng.uniform(-1, 1), l1 = rng.uniform(-1, 1);
    switch (trial % 5) {
      case 1: l1 = l0; break;                        // repeated: a multiple of I
      case 2: l1 = l0 * (1 + 1e-7); break;           // nearly repeated
      case 3: l1 = 0; break;                         // collinear-point covariance
      default: break;
    }
    const double scale = std::pow(10.0, rng.uniform(-6, 6));
    const Eigen::Matrix2d r = Eigen::Rotation2Dd(phi).toRotationMatrix();
    const Eigen::Matrix2d ad = scale * (r * Eigen::Vector2d(l0, l1).asDiagonal() * r.transpose());
    const Mat2 a = ad.cast<Scalar>();
    const SymmetricEigen2<Scalar> e = symmetric_eigen2<Scalar>(a);
    const Eigen::Matrix2d v = e.vectors.template cast<double>();
    const Eigen::Matrix2d a_used = a.template cast<double>();
    const double na = a_used.norm() > 0 ? a_used.norm() : 1.0;
    REQUIRE(e.values[0] >= e.values[1]);
    CHECK(v.determinant() == Approx(1.0).margin(10 * eps));
    CHECK((v.transpose() * v - Eigen::Matrix2d::Identity()).norm() <= 10 * eps);
    const double hi = std::max(l0, l1) * scale, lo = std::min(l0, l1) * scale;
    for (int i = 0; i < 2; ++i)
      worst_residual = std::max(worst_residual, (a_used * v.col(i) - double(e.values[i]) * v.col(i)).norm() / na);
    worst_value = std::max({worst_value, std::abs(double(e.values[0]) - hi) / na, std::abs(double(e.values[1]) - lo) / na});
  }
  CHECK(worst_residual <= 20 * eps);
  CHECK(worst_value <= 20 * eps);
}

TEST_CASE("symmetric_eigen2 special matrices", "[geometry][eigen]") {
  SECTION("diagonal: values sorted, axes kept") {
    const SymmetricEigen2<double> e = symmetric_eigen2<double>((Eigen::Matrix2d() << 1, 0, 0, 4).finished());
    CHECK(e.values == Eigen::Vector2d(4, 1));
    CHECK(std::abs(e.vectors(1, 0)) == 1.0);
    CHECK(e.vectors.determinant() == Approx(1.0));
  }
  SECTION("only the upper triangle is read; the classic [[2,1],[1,2]]") {
    const SymmetricEigen2<double> e = symmetric_eigen2<double>((Eigen::Matrix2d() << 2, 1, 99, 2).finished());
    CHECK(e.values[0] == Approx(3.0));
    CHECK(e.values[1] == Approx(1.0));
    CHECK(std::abs(e.vectors(0, 0)) == Approx(std::sqrt(0.5)));
    CHECK(e.vectors(0, 0) * e.vectors(1, 0) > 0);  // v1 ∥ (1, 1)
  }
  SECTION("zero matrix and NaN") {
    CHECK(symmetric_eigen2<double>(Eigen::Matrix2d::Zero()).values == Eigen::Vector2d::Zero());
    Eigen::Matrix2d a = Eigen::Matrix2d::Identity();
    a(0, 1) = std::numeric_limits<double>::quiet_NaN();
    CHECK_FALSE(symmetric_eigen2<double>(a).values.allFinite());
  }
}
