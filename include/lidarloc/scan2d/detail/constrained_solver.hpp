#pragma once
/// @file
/// Closed-form minimiser of a sum of squared linear residuals in x = (t_x, t_y, cos θ, sin θ)
/// under the constraint cos²θ + sin²θ = 1 (Censi 2008, §VI and appendix: "the solution reduces to
/// the roots of a fourth-order polynomial" found with a Lagrange multiplier).
///
/// Internal to scan2d; the PLICP matcher feeds it one row per residual: J(x) = Σ w·(aᵀx − c)².
/// Heap: none (fixed-size Eigen).

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include "lidarloc/core/detail/fast_math.hpp"

namespace lidarloc::detail {

/// std::lround / std::ceil without the libm calls (baseline x86-64 has no rounding
/// instruction): |v| must fit a long.
inline long round_to_long(double v) {
  const long r = long(v);  // toward zero
  const double f = v - double(r);
  return r + (f >= 0.5 ? 1 : 0) - (f <= -0.5 ? 1 : 0);  // halves away from zero, as lround
}
inline long ceil_to_long(double v) {
  const long r = long(v);
  return r + (double(r) < v ? 1 : 0);
}

/// Accumulates in double whatever the caller's Scalar, so float scans lose nothing here.
struct ConstrainedSolver4 {
  using Mat4 = Eigen::Matrix<double, 4, 4>;
  using Vec4 = Eigen::Matrix<double, 4, 1>;
  Mat4 M = Mat4::Zero();  ///< Σ w a aᵀ
  Vec4 b = Vec4::Zero();  ///< Σ w a c
  double weight_sum = 0;

  void clear() {
    M.setZero();
    b.setZero();
    weight_sum = 0;
  }

  // Inlined into PLICP's per-correspondence loop (GCC at -O2 otherwise calls it once per row).
#if defined(__GNUC__) || defined(__clang__)
  __attribute__((always_inline))
#endif
  void add_row(const Vec4& a, double c, double w) {
    // M += (w a) aᵀ column by column: the same products as Eigen's outer product (it forms
    // w·a_i once and adds a_j · (w·a_i) to M(i, j)), so the same bits, but inline — GCC at -O2
    // called Eigen's generic_product_impl::addTo per row (≈ 4 % of a dense-preset match).
    const Vec4 wa = w * a;
    M.col(0) += a(0) * wa;
    M.col(1) += a(1) * wa;
    M.col(2) += a(2) * wa;
    M.col(3) += a(3) * wa;
    b += (w * c) * a;
    weight_sum += w;
  }

  /// Solves; false when the translation block is singular (fewer than two independent
  /// translation directions — the caller adds a weak prior to avoid that).
  bool solve(double& tx, double& ty, double& theta) const {
    // Block form M = [[A, B], [Bᵀ, D]], b = [b1; b2]. For a fixed r = (cos θ, sin θ) the optimal
    // translation is t = A⁻¹(b1 − B r); substituting leaves J(r) = rᵀ S r − 2 hᵀ r + const with
    // S = D − Bᵀ A⁻¹ B and h = b2 − Bᵀ A⁻¹ b1.
    const Eigen::Matrix2d A = M.topLeftCorner<2, 2>();
    const Eigen::Matrix2d B = M.topRightCorner<2, 2>();
    const Eigen::Matrix2d D = M.bottomRightCorner<2, 2>();
    const double det_a = A(0, 0) * A(1, 1) - A(0, 1) * A(1, 0);
    const double scale_a = A.cwiseAbs().maxCoeff();
    if (!(std::abs(det_a) > 1e-18 * scale_a * scale_a) || !std::isfinite(det_a)) return false;
    Eigen::Matrix2d Ainv;
    Ainv << A(1, 1), -A(0, 1), -A(1, 0), A(0, 0);
    Ainv /= det_a;
    const Eigen::Vector2d b1 = b.head<2>();
    const Eigen::Vector2d b2 = b.tail<2>();
    Eigen::Matrix2d S = D - B.transpose() * Ainv * B;
    S = 0.5 * (S + S.transpose());
    const Eigen::Vector2d h = b2 - B.transpose() * (Ainv * b1);

    // Lagrange condition (S + λI) r = h with |r| = 1. In S's eigenbasis (s1 ≤ s2, h' = Qᵀh) the
    // constraint is the secular equation f(λ) = h1'²/(s1+λ)² + h2'²/(s2+λ)² − 1 = 0, whose
    // numerator is Censi's quartic in λ. The global minimum is its largest root, the one with
    // S + λI ⪰ 0, i.e. λ > −s1, where f falls monotonically from +∞ to −1.
    const double tr = S(0, 0) + S(1, 1);
    const double dif = S(0, 0) - S(1, 1);
    const double disc = std::sqrt(dif * dif + 4.0 * S(0, 1) * S(0, 1));
    const double s1 = 0.5 * (tr - disc), s2 = 0.5 * (tr + disc);
    // Eigenvector of s1.
    Eigen::Vector2d e1;
    if (std::abs(S(0, 1)) > 1e-300) e1 = Eigen::Vector2d(s1 - S(1, 1), S(0, 1));
    else e1 = S(0, 0) <= S(1, 1) ? Eigen::Vector2d(1, 0) : Eigen::Vector2d(0, 1);
    e1.normalize();
    const Eigen::Vector2d e2(-e1.y(), e1.x());
    const double h1 = e1.dot(h), h2 = e2.dot(h);
    const double hn = std::sqrt(h1 * h1 + h2 * h2);
    if (!std::isfinite(hn)) return false;

    auto f = [&](double lambda) {
      const double d1 = s1 + lambda, d2 = s2 + lambda;
      return h1 * h1 / (d1 * d1) + h2 * h2 / (d2 * d2) - 1.0;
    };
    Eigen::Vector2d r;
    const double lo = -s1;
    const double tiny = 1e-12 * (std::abs(s1) + std::abs(s2) + hn + 1e-300);
    if (hn == 0.0 || f(lo + tiny) <= 0.0) {
      // "Hard case": no root right of −s1 (h has no component along e1). Then λ = −s1 and r is
      // the particular solution plus the missing length along e1.
      const double d2 = s2 - s1;
      const double r2 = d2 > 0 ? h2 / d2 : 0.0;
      const double r1 = std::sqrt(std::max(0.0, 1.0 - r2 * r2));
      r = r1 * e1 + r2 * e2;
    } else {
      // f(lo + hn) ≤ 0 because both denominators are then ≥ |h|. Safeguarded Newton in the bracket.
      double a = lo + tiny, c = lo + hn + tiny;
      double lambda = c;
      for (int it = 0; it < 100; ++it) {
        const double d1 = s1 + lambda, d2 = s2 + lambda;
        const double fv = h1 * h1 / (d1 * d1) + h2 * h2 / (d2 * d2) - 1.0;
        if (fv > 0) a = lambda;
        else c = lambda;
        const double df = -2.0 * (h1 * h1 / (d1 * d1 * d1) + h2 * h2 / (d2 * d2 * d2));
        double next = lambda - fv / df;
        if (!(next > a && next < c)) next = 0.5 * (a + c);
        if (std::abs(next - lambda) <= 1e-15 * (std::abs(lambda) + 1.0)) {
          lambda = next;
          break;
        }
        lambda = next;
      }
      r = (h1 / (s1 + lambda)) * e1 + (h2 / (s2 + lambda)) * e2;
    }
    const double rn = r.norm();
    if (!(rn > 0) || !std::isfinite(rn)) return false;
    r /= rn;
    const Eigen::Vector2d t = Ainv * (b1 - B * r);
    tx = t.x();
    ty = t.y();
    theta = std::atan2(r.y(), r.x());
    return std::isfinite(tx) && std::isfinite(ty) && std::isfinite(theta);
  }
};

}  // namespace lidarloc::detail
