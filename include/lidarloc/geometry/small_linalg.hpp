#pragma once
/// @file
/// Fixed-size dense linear algebra for the small systems of the fits (N ≤ 8): a Cholesky solve
/// and inverse for symmetric positive definite matrices, and a cyclic-Jacobi eigen-decomposition
/// of symmetric matrices.
///
/// Why not Eigen's decompositions: each of them costs seconds of compile time in every
/// translation unit that instantiates it, and lidarloc's inline headers instantiate them in most
/// translation units (the figures are in docs/algorithms/geometry.md). The loops below compile in
/// a fraction of that and are at least as accurate for these well-scaled small problems (Jacobi
/// is backward stable with high relative accuracy; Cholesky is backward stable on SPD input).
///
/// Contracts: matrices are read whole (callers pass symmetric matrices; the Cholesky reads the
/// lower triangle, Jacobi symmetrises). No heap, no exceptions; non-finite input gives `false`
/// or NaN output, never a hang (Jacobi stops after a fixed number of sweeps). Thread safety: pure
/// functions.

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

#include <Eigen/Core>

namespace lidarloc {

/// Cholesky factor L (lower, A = L Lᵀ) of the symmetric matrix `a` (lower triangle read).
/// Returns false when a pivot is not positive or not finite, or when it falls below
/// `relative_pivot_floor` times the largest diagonal entry (numerically singular).
template <typename Scalar, int N>
bool cholesky_factor(const Eigen::Matrix<Scalar, N, N>& a, Eigen::Matrix<Scalar, N, N>& l,
                     Scalar relative_pivot_floor = Scalar(0)) {
  static_assert(N > 0, "fixed size only");
  Scalar max_diag = 0;
  for (int i = 0; i < N; ++i) max_diag = std::max(max_diag, std::abs(a(i, i)));
  const Scalar floor = relative_pivot_floor * max_diag;
  l.setZero();
  for (int j = 0; j < N; ++j) {
    Scalar d = a(j, j);
    for (int k = 0; k < j; ++k) d -= l(j, k) * l(j, k);
    if (!(d > floor) || !std::isfinite(d)) return false;
    const Scalar ljj = std::sqrt(d);
    l(j, j) = ljj;
    for (int i = j + 1; i < N; ++i) {
      Scalar s = a(i, j);
      for (int k = 0; k < j; ++k) s -= l(i, k) * l(j, k);
      l(i, j) = s / ljj;
    }
  }
  return true;
}

/// x = L⁻ᵀ L⁻¹ b for a Cholesky factor from cholesky_factor.
template <typename Scalar, int N>
Eigen::Matrix<Scalar, N, 1> cholesky_substitute(const Eigen::Matrix<Scalar, N, N>& l,
                                                Eigen::Matrix<Scalar, N, 1> b) {
  for (int i = 0; i < N; ++i) {  // L y = b
    for (int k = 0; k < i; ++k) b(i) -= l(i, k) * b(k);
    b(i) /= l(i, i);
  }
  for (int i = N - 1; i >= 0; --i) {  // Lᵀ x = y
    for (int k = i + 1; k < N; ++k) b(i) -= l(k, i) * b(k);
    b(i) /= l(i, i);
  }
  return b;
}

/// Solves A x = b for symmetric positive definite A (lower triangle read). False (x untouched)
/// when A is not numerically positive definite (see cholesky_factor) or x is not finite.
template <typename Scalar, int N>
bool cholesky_solve(const Eigen::Matrix<Scalar, N, N>& a, const Eigen::Matrix<Scalar, N, 1>& b,
                    Eigen::Matrix<Scalar, N, 1>& x, Scalar relative_pivot_floor = Scalar(0)) {
  Eigen::Matrix<Scalar, N, N> l;
  if (!cholesky_factor(a, l, relative_pivot_floor)) return false;
  const Eigen::Matrix<Scalar, N, 1> s = cholesky_substitute(l, b);
  if (!s.allFinite()) return false;
  x = s;
  return true;
}

/// A⁻¹ for symmetric positive definite A (e.g. a covariance from an information matrix). False
/// (inv untouched) when A is not numerically positive definite.
template <typename Scalar, int N>
bool cholesky_inverse(const Eigen::Matrix<Scalar, N, N>& a, Eigen::Matrix<Scalar, N, N>& inv,
                      Scalar relative_pivot_floor = Scalar(0)) {
  Eigen::Matrix<Scalar, N, N> l;
  if (!cholesky_factor(a, l, relative_pivot_floor)) return false;
  Eigen::Matrix<Scalar, N, N> out;
  for (int j = 0; j < N; ++j) out.col(j) = cholesky_substitute<Scalar, N>(l, Eigen::Matrix<Scalar, N, 1>::Unit(j));
  if (!out.allFinite()) return false;
  inv = Scalar(0.5) * (out + out.transpose());  // exact symmetry for downstream eigen-decompositions
  return true;
}

template <typename Scalar, int N>
struct SymmetricEigenN {
  Eigen::Matrix<Scalar, N, 1> values = Eigen::Matrix<Scalar, N, 1>::Zero();       ///< λ1 ≥ … ≥ λN
  Eigen::Matrix<Scalar, N, N> vectors = Eigen::Matrix<Scalar, N, N>::Identity();  ///< column i ↔ values[i]
  int sweeps = 0;
  bool converged = true;  ///< false: non-finite input, or the sweep limit was reached
};

/// Eigen-decomposition of the symmetric matrix `a` by cyclic Jacobi rotations (Golub & Van Loan
/// §8.5; Rutishauser's formulation), on the matrix scaled by its largest entry. Stops when every
/// off-diagonal element is negligible next to its diagonal pair (the Demmel–Veselić rule, as
/// symmetric_eigen3), at most 60 sweeps (quadratic convergence needs ≈ 6–10 for N ≤ 8).
/// Eigenvalues sorted descending, orthonormal eigenvectors in the columns. Non-finite input:
/// NaN values, converged = false.
template <typename Scalar, int N>
SymmetricEigenN<Scalar, N> symmetric_eigen_jacobi(const Eigen::Matrix<Scalar, N, N>& a_in) {
  static_assert(std::is_floating_point<Scalar>::value, "symmetric_eigen_jacobi needs float or double");
  static_assert(N > 0 && N <= 16, "small fixed sizes only");
  SymmetricEigenN<Scalar, N> out;
  if (!a_in.allFinite()) {
    out.values.setConstant(std::numeric_limits<Scalar>::quiet_NaN());
    out.converged = false;
    return out;
  }
  const Scalar scale = a_in.cwiseAbs().maxCoeff();
  if (!(scale > Scalar(0))) return out;  // the zero matrix
  Eigen::Matrix<Scalar, N, N> a = (a_in + a_in.transpose()) * (Scalar(0.5) / scale);
  Eigen::Matrix<Scalar, N, N> v = Eigen::Matrix<Scalar, N, N>::Identity();
  const Scalar eps = std::numeric_limits<Scalar>::epsilon();
  constexpr int max_sweeps = 60;
  bool done = false;
  int sweep = 0;
  for (; sweep < max_sweeps && !done; ++sweep) {
    done = true;
    for (int p = 0; p < N - 1; ++p) {
      for (int q = p + 1; q < N; ++q) {
        const Scalar apq = a(p, q);
        // Negligible relative to the diagonal pair (or underflowing): skip.
        if (std::abs(apq) <= eps * std::sqrt(std::abs(a(p, p) * a(q, q))) ||
            std::abs(apq) < std::numeric_limits<Scalar>::min()) {
          continue;
        }
        done = false;
        // tan of the rotation angle that zeroes a(p, q); the smaller root for stability.
        const Scalar theta = (a(q, q) - a(p, p)) / (Scalar(2) * apq);
        const Scalar t = (theta >= Scalar(0) ? Scalar(1) : Scalar(-1)) /
                         (std::abs(theta) + std::sqrt(theta * theta + Scalar(1)));
        const Scalar c = Scalar(1) / std::sqrt(t * t + Scalar(1));
        const Scalar s = t * c;
        for (int k = 0; k < N; ++k) {  // A ← A J (columns p, q)
          const Scalar akp = a(k, p), akq = a(k, q);
          a(k, p) = c * akp - s * akq;
          a(k, q) = s * akp + c * akq;
        }
        for (int k = 0; k < N; ++k) {  // A ← Jᵀ A (rows p, q)
          const Scalar apk = a(p, k), aqk = a(q, k);
          a(p, k) = c * apk - s * aqk;
          a(q, k) = s * apk + c * aqk;
        }
        a(p, q) = a(q, p) = Scalar(0);
        for (int k = 0; k < N; ++k) {  // V ← V J
          const Scalar vkp = v(k, p), vkq = v(k, q);
          v(k, p) = c * vkp - s * vkq;
          v(k, q) = s * vkp + c * vkq;
        }
      }
    }
  }
  out.sweeps = sweep;
  out.converged = done;
  // Sort descending.
  int order[N];
  for (int i = 0; i < N; ++i) order[i] = i;
  std::sort(order, order + N, [&](int i, int j) { return a(i, i) > a(j, j); });
  for (int i = 0; i < N; ++i) {
    out.values(i) = a(order[i], order[i]) * scale;
    out.vectors.col(i) = v.col(order[i]);
  }
  return out;
}

}  // namespace lidarloc
