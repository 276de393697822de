// small_linalg.hpp: Cholesky solve / inverse and cyclic-Jacobi eigen-decomposition against
// matrices built from a known spectrum (no Eigen decomposition as oracle: the header exists to
// keep those out of the translation units).
#include <algorithm>
#include <cmath>
#include <limits>

#include <catch2/catch.hpp>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/geometry/small_linalg.hpp"

using namespace lidarloc;

namespace {

/// Random orthogonal N×N matrix: a product of random Givens rotations (det +1).
template <int N>
Eigen::Matrix<double, N, N> small_linalg_random_orthogonal(Rng& rng) {
  Eigen::Matrix<double, N, N> q = Eigen::Matrix<double, N, N>::Identity();
  for (int round = 0; round < 4; ++round) {
    for (int p = 0; p < N - 1; ++p) {
      for (int r = p + 1; r < N; ++r) {
        const double a = rng.uniform(-3.14159, 3.14159), c = std::cos(a), s = std::sin(a);
        for (int k = 0; k < N; ++k) {
          const double qp = q(k, p), qr = q(k, r);
          q(k, p) = c * qp - s * qr;
          q(k, r) = s * qp + c * qr;
        }
      }
    }
  }
  return q;
}

template <int N>
Eigen::Matrix<double, N, N> small_linalg_from_spectrum(const Eigen::Matrix<double, N, N>& q,
                                                       const Eigen::Matrix<double, N, 1>& l) {
  return q * l.asDiagonal() * q.transpose();
}

template <int N>
void small_linalg_check_eigen(Rng& rng, int kind) {
  using Mat = Eigen::Matrix<double, N, N>;
  using Vec = Eigen::Matrix<double, N, 1>;
  Vec l;
  for (int i = 0; i < N; ++i) l(i) = rng.uniform(-1, 1);
  if (kind == 1) l(1) = l(0);                             // repeated eigenvalue
  if (kind == 2) l(N - 1) = 0;                            // singular
  if (kind == 3) l *= 1e-9;                               // tiny scale
  if (kind == 4) l(0) = 1e6;                              // wide spread
  const Mat q = small_linalg_random_orthogonal<N>(rng);
  const Mat a = small_linalg_from_spectrum<N>(q, l);
  const SymmetricEigenN<double, N> e = symmetric_eigen_jacobi<double, N>(a);
  REQUIRE(e.converged);
  CHECK(e.sweeps <= 12);
  std::sort(l.data(), l.data() + N, [](double x, double y) { return x > y; });
  const double norm = a.cwiseAbs().maxCoeff();
  for (int i = 0; i < N; ++i) {
    CHECK(std::abs(e.values(i) - l(i)) <= 1e-13 * norm);
    if (i > 0) CHECK(e.values(i - 1) >= e.values(i));
    CHECK((a * e.vectors.col(i) - e.values(i) * e.vectors.col(i)).norm() <= 1e-13 * norm);
  }
  CHECK((e.vectors.transpose() * e.vectors - Mat::Identity()).cwiseAbs().maxCoeff() < 1e-13);
}

}  // namespace

TEST_CASE("symmetric_eigen_jacobi recovers known spectra (N = 2, 3, 5, 6, 8)", "[geometry][small_linalg]") {
  Rng rng(2026);
  for (int kind = 0; kind < 5; ++kind) {
    for (int rep = 0; rep < 20; ++rep) {
      small_linalg_check_eigen<2>(rng, kind);
      small_linalg_check_eigen<3>(rng, kind);
      small_linalg_check_eigen<5>(rng, kind);
      small_linalg_check_eigen<6>(rng, kind);
      small_linalg_check_eigen<8>(rng, kind);
    }
  }
}

TEST_CASE("symmetric_eigen_jacobi: zero, diagonal and non-finite input", "[geometry][small_linalg]") {
  using Mat5 = Eigen::Matrix<double, 5, 5>;
  const auto z = symmetric_eigen_jacobi<double, 5>(Mat5::Zero());
  CHECK(z.converged);
  CHECK(z.values.isZero());
  CHECK(z.vectors.isIdentity());
  Mat5 d = Mat5::Zero();
  d.diagonal() << 3, -1, 7, 0, 2;
  const auto e = symmetric_eigen_jacobi<double, 5>(d);
  CHECK(e.sweeps == 1);  // one sweep that finds nothing to rotate
  CHECK(e.values(0) == 7);
  CHECK(e.values(4) == -1);
  Mat5 bad = d;
  bad(1, 2) = bad(2, 1) = std::numeric_limits<double>::quiet_NaN();
  const auto n = symmetric_eigen_jacobi<double, 5>(bad);
  CHECK_FALSE(n.converged);
  CHECK(std::isnan(n.values(0)));
  // float: same contract at float precision.
  Eigen::Matrix3f f;
  f << 4, 1, 0, 1, 3, 1, 0, 1, 2;
  const auto ef = symmetric_eigen_jacobi<float, 3>(f);
  REQUIRE(ef.converged);
  for (int i = 0; i < 3; ++i) CHECK((f * ef.vectors.col(i) - ef.values(i) * ef.vectors.col(i)).norm() < 1e-5f);
}

TEST_CASE("cholesky_solve and cholesky_inverse on SPD, semi-definite and indefinite matrices", "[geometry][small_linalg]") {
  Rng rng(7);
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  for (int rep = 0; rep < 50; ++rep) {
    Vec6 l;
    for (int i = 0; i < 6; ++i) l(i) = std::pow(10.0, rng.uniform(-4, 4));
    const Mat6 a = small_linalg_from_spectrum<6>(small_linalg_random_orthogonal<6>(rng), l);
    Vec6 x_true;
    for (int i = 0; i < 6; ++i) x_true(i) = rng.normal();
    const Vec6 b = a * x_true;
    Vec6 x;
    REQUIRE(cholesky_solve<double, 6>(a, b, x));
    CHECK((a * x - b).norm() <= 1e-10 * b.norm());
    Mat6 inv;
    REQUIRE(cholesky_inverse<double, 6>(a, inv));
    CHECK((a * inv - Mat6::Identity()).cwiseAbs().maxCoeff() < 1e-6);
    CHECK(inv == inv.transpose());
  }
  // Indefinite and singular matrices are refused; x stays untouched.
  Eigen::Matrix3d ind;
  ind << 1, 2, 0, 2, 1, 0, 0, 0, 1;  // eigenvalues 3, -1, 1
  Eigen::Vector3d x = Eigen::Vector3d::Constant(42);
  CHECK_FALSE(cholesky_solve<double, 3>(ind, Eigen::Vector3d::Ones(), x));
  CHECK(x == Eigen::Vector3d::Constant(42));
  Eigen::Matrix3d sing;
  sing << 1, 1, 0, 1, 1, 0, 0, 0, 1;  // rank 2
  CHECK_FALSE(cholesky_solve<double, 3>(sing, Eigen::Vector3d::Ones(), x));
  // A nearly singular one passes without a floor and is refused with a relative floor.
  Eigen::Matrix3d near = sing;
  near(1, 1) += 1e-14;
  CHECK(cholesky_solve<double, 3>(near, Eigen::Vector3d::Ones(), x));
  CHECK_FALSE(cholesky_solve<double, 3>(near, Eigen::Vector3d::Ones(), x, 1e-12));
  Eigen::Matrix3d nan = Eigen::Matrix3d::Identity();
  nan(2, 2) = std::numeric_limits<double>::quiet_NaN();
  Eigen::Matrix3d inv;
  CHECK_FALSE(cholesky_inverse<double, 3>(nan, inv));
}
