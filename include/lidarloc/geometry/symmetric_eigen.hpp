#pragma once
/// @file
/// symmetric_eigen3 — eigenvalues and eigenvectors of a real symmetric 3×3 matrix (a covariance),
/// fast and accurate also for repeated and near-repeated eigenvalues (collinear, planar and
/// identical points give exactly such covariances).
///
/// symmetric_eigen2 — the 2×2 case in closed form: one exact Jacobi rotation (used for 2D
/// covariances and conic axes, in place of Eigen's SelfAdjointEigenSolver<Matrix2d> and its compile
/// time: docs/algorithms/geometry.md).
///
/// Two methods for 3×3, same result contract:
///  - `Eigen3Method::jacobi` (default): cyclic Jacobi rotations on the max-scaled matrix until
///    every off-diagonal element is negligible relative to its diagonal pair (Demmel–Veselić
///    stopping rule). Backward stable: residual ‖A v − λ v‖ and eigenvalue errors are a few ulps
///    of ‖A‖ for any spectrum; the eigenvector basis is orthonormal to rounding. 3–5 sweeps.
///  - `Eigen3Method::closed_form`: non-iterative. The trigonometric (Smith 1961) solution of the
///    characteristic cubic gives the *best separated* eigenvalue; its eigenvector is the largest
///    cross product of two rows of (A − λI) (after Eberly, "A robust eigensolver for 3×3 symmetric
///    matrices"). The other two eigenpairs come from one exact 2×2 Jacobi rotation of A projected
///    on the orthogonal complement, and every eigenvalue is the Rayleigh quotient of its vector.
///    That last step is what removes the √ε error the plain trigonometric formula (and Eigen's
///    computeDirect) has on near-repeated eigenvalues.
///
/// Contract: reads the upper triangle only. `values` are sorted λ1 ≥ λ2 ≥ λ3; column i of
/// `vectors` is the unit eigenvector of values[i]; the basis is orthonormal and right-handed
/// (v3 = v1 × v2 up to rounding). For a repeated eigenvalue any orthonormal basis of its
/// eigenspace is returned (deterministically). Non-finite input gives non-finite output (callers
/// such as compute_pca never pass it). Heap: none. Thread safety: pure function.

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <limits>
#include <type_traits>

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()

#include "lidarloc/core/enum.hpp"

namespace lidarloc {

/// How symmetric_eigen3 decomposes: jacobi (iterative, the most accurate; the default) or
/// closed_form (non-iterative, slightly less accurate on nearly triple eigenvalues).
#define LIDARLOC_EIGEN3_METHOD(X) X(jacobi) X(closed_form)
LIDARLOC_ENUM(Eigen3Method, std::uint8_t, LIDARLOC_EIGEN3_METHOD)

template <typename Scalar>
struct SymmetricEigen3 {
  Eigen::Matrix<Scalar, 3, 1> values = Eigen::Matrix<Scalar, 3, 1>::Zero();     ///< λ1 ≥ λ2 ≥ λ3
  Eigen::Matrix<Scalar, 3, 3> vectors = Eigen::Matrix<Scalar, 3, 3>::Identity();  ///< columns v1 v2 v3
  int sweeps = 0;  ///< Jacobi sweeps used (0 for the closed form and for diagonal input)
};

namespace detail {

template <typename Scalar>
struct Sym3 {
  Scalar a00, a01, a02, a11, a12, a22;
};

/// Sorts three eigenpairs into descending order and makes the basis right-handed.
template <typename Scalar>
SymmetricEigen3<Scalar> sorted_eigen3(const Scalar (&lam)[3], const Eigen::Matrix<Scalar, 3, 3>& vec,
                                      int sweeps) {
  int i0 = 0, i1 = 1, i2 = 2;
  if (lam[i0] < lam[i1]) std::swap(i0, i1);
  if (lam[i1] < lam[i2]) std::swap(i1, i2);
  if (lam[i0] < lam[i1]) std::swap(i0, i1);
  SymmetricEigen3<Scalar> out;
  out.values << lam[i0], lam[i1], lam[i2];
  out.vectors.col(0) = vec.col(i0);
  out.vectors.col(1) = vec.col(i1);
  out.vectors.col(2) = vec.col(i2);
  // A sign flip keeps every column an eigenvector; the cross product would add rounding.
  if (out.vectors.col(0).cross(out.vectors.col(1)).dot(out.vectors.col(2)) < Scalar(0))
    out.vectors.col(2) = -out.vectors.col(2);
  out.sweeps = sweeps;
  return out;
}

/// tan of the Jacobi angle that zeroes a_pq (the smaller root, |t| ≤ 1, for stability).
template <typename Scalar>
Scalar jacobi_tangent(Scalar app, Scalar aqq, Scalar apq) {
  const Scalar theta = (aqq - app) / (Scalar(2) * apq);
  const Scalar abs_theta = std::abs(theta);
  // Beyond 1/√ε, √(θ²+1) = |θ| to working precision (and θ² could overflow).
  const Scalar big = Scalar(1) / std::sqrt(std::numeric_limits<Scalar>::epsilon());
  const Scalar t = abs_theta > big ? Scalar(0.5) / abs_theta
                                   : Scalar(1) / (abs_theta + std::sqrt(theta * theta + Scalar(1)));
  return theta < Scalar(0) ? -t : t;
}

/// One rotation in the (p, q) plane; r is the remaining index. a_rp / a_rq are the off-diagonal
/// elements coupling r with p and q.
template <typename Scalar>
inline void jacobi_rotate(Scalar& app, Scalar& aqq, Scalar& apq, Scalar& arp, Scalar& arq,
                          Eigen::Matrix<Scalar, 3, 3>& v, int p, int q) {
  const Scalar t = jacobi_tangent(app, aqq, apq);
  const Scalar c = Scalar(1) / std::sqrt(t * t + Scalar(1));
  const Scalar s = t * c;
  const Scalar tau = s / (Scalar(1) + c);
  app -= t * apq;
  aqq += t * apq;
  apq = Scalar(0);
  const Scalar rp = arp, rq = arq;
  arp = rp - s * (rq + tau * rp);
  arq = rq + s * (rp - tau * rq);
  for (int k = 0; k < 3; ++k) {
    const Scalar vp = v(k, p), vq = v(k, q);
    v(k, p) = vp - s * (vq + tau * vp);
    v(k, q) = vq + s * (vp - tau * vq);
  }
}

/// Whether a_pq still matters: above ε·√|a_pp a_qq| (relative rule, keeps small eigenvalues of
/// graded matrices accurate) and above ε² of the unit-scaled matrix (absolute floor, so exact
/// zeros on the diagonal cannot keep the loop spinning on denormals).
template <typename Scalar>
inline bool jacobi_significant(Scalar app, Scalar aqq, Scalar apq) {
  constexpr Scalar eps = std::numeric_limits<Scalar>::epsilon();
  const Scalar a = std::abs(apq);
  return a > eps * eps && a > eps * std::sqrt(std::abs(app * aqq));
}

template <typename Scalar>
SymmetricEigen3<Scalar> eigen3_jacobi(Sym3<Scalar> m, Scalar scale) {
  Eigen::Matrix<Scalar, 3, 3> v = Eigen::Matrix<Scalar, 3, 3>::Identity();
  constexpr int max_sweeps = 12;  // quadratic convergence: 3–5 in practice
  int sweeps = 0;
  for (; sweeps < max_sweeps; ++sweeps) {
    bool rotated = false;
    if (jacobi_significant(m.a00, m.a11, m.a01)) {
      jacobi_rotate(m.a00, m.a11, m.a01, m.a02, m.a12, v, 0, 1);
      rotated = true;
    }
    if (jacobi_significant(m.a00, m.a22, m.a02)) {
      jacobi_rotate(m.a00, m.a22, m.a02, m.a01, m.a12, v, 0, 2);
      rotated = true;
    }
    if (jacobi_significant(m.a11, m.a22, m.a12)) {
      jacobi_rotate(m.a11, m.a22, m.a12, m.a01, m.a02, v, 1, 2);
      rotated = true;
    }
    if (!rotated) break;
  }
  const Scalar lam[3] = {m.a00 * scale, m.a11 * scale, m.a22 * scale};
  return sorted_eigen3(lam, v, sweeps);
}

/// Unit vectors u, v with (w, u, v) orthonormal; w must be unit.
template <typename Scalar>
void orthogonal_complement(const Eigen::Matrix<Scalar, 3, 1>& w, Eigen::Matrix<Scalar, 3, 1>& u,
                           Eigen::Matrix<Scalar, 3, 1>& v) {
  if (std::abs(w.x()) > std::abs(w.y())) {
    const Scalar inv = Scalar(1) / std::sqrt(w.x() * w.x() + w.z() * w.z());
    u << -w.z() * inv, Scalar(0), w.x() * inv;
  } else {
    const Scalar inv = Scalar(1) / std::sqrt(w.y() * w.y() + w.z() * w.z());
    u << Scalar(0), w.z() * inv, -w.y() * inv;
  }
  v = w.cross(u);
}

template <typename Scalar>
SymmetricEigen3<Scalar> eigen3_closed_form(const Sym3<Scalar>& m, Scalar scale) {
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Mat3 = Eigen::Matrix<Scalar, 3, 3>;
  // Shift by q = tr/3 and scale by p so that C = (A − qI)/p has eigenvalues 2cos(·) in [−2, 2].
  const Scalar q = (m.a00 + m.a11 + m.a22) / Scalar(3);
  const Scalar b00 = m.a00 - q, b11 = m.a11 - q, b22 = m.a22 - q;
  const Scalar off2 = m.a01 * m.a01 + m.a02 * m.a02 + m.a12 * m.a12;
  const Scalar p = std::sqrt((b00 * b00 + b11 * b11 + b22 * b22 + Scalar(2) * off2) / Scalar(6));
  if (!(p > Scalar(0))) {  // A = qI (or NaN): any basis
    const Scalar lam[3] = {m.a00 * scale, m.a11 * scale, m.a22 * scale};
    return sorted_eigen3(lam, Mat3::Identity().eval(), 0);
  }
  const Scalar ip = Scalar(1) / p;
  Mat3 c;
  c << b00 * ip, m.a01 * ip, m.a02 * ip,  //
      m.a01 * ip, b11 * ip, m.a12 * ip,   //
      m.a02 * ip, m.a12 * ip, b22 * ip;
  const Scalar det = c(0, 0) * (c(1, 1) * c(2, 2) - c(1, 2) * c(1, 2)) -
                     c(0, 1) * (c(0, 1) * c(2, 2) - c(1, 2) * c(0, 2)) +
                     c(0, 2) * (c(0, 1) * c(1, 2) - c(1, 1) * c(0, 2));
  const Scalar half_det = std::clamp(det / Scalar(2), Scalar(-1), Scalar(1));
  const Scalar phi = std::acos(half_det) / Scalar(3);
  // det ≥ 0: the largest root 2cos φ is the best separated one; otherwise the smallest.
  constexpr Scalar two_pi_3 = Scalar(2.0943951023931954923084289221863353L);
  const Scalar beta = half_det >= Scalar(0) ? Scalar(2) * std::cos(phi)
                                           : Scalar(2) * std::cos(phi + two_pi_3);
  // Eigenvector of the separated root: the longest cross product of two rows of C − βI.
  const Vec3 r0(c(0, 0) - beta, c(0, 1), c(0, 2));
  const Vec3 r1(c(0, 1), c(1, 1) - beta, c(1, 2));
  const Vec3 r2(c(0, 2), c(1, 2), c(2, 2) - beta);
  const Vec3 x01 = r0.cross(r1), x02 = r0.cross(r2), x12 = r1.cross(r2);
  const Scalar n01 = x01.squaredNorm(), n02 = x02.squaredNorm(), n12 = x12.squaredNorm();
  Vec3 w;
  if (n01 >= n02 && n01 >= n12) w = x01 / std::sqrt(n01);
  else if (n02 >= n12) w = x02 / std::sqrt(n02);
  else w = x12 / std::sqrt(n12);
  if (!(std::max({n01, n02, n12}) > Scalar(0)) || !w.allFinite()) {
    // Only a (numerically) triple eigenvalue gets here; Jacobi handles it exactly.
    return eigen3_jacobi(m, scale);
  }
  // The other two eigenvectors lie in span{u, v}: diagonalise C restricted to it exactly.
  Vec3 u, v;
  orthogonal_complement(w, u, v);
  const Vec3 cu = c * u, cv = c * v;
  const Scalar m00 = u.dot(cu), m01 = u.dot(cv), m11 = v.dot(cv);
  Scalar mu0 = m00, mu1 = m11;
  Vec3 e0 = u, e1 = v;
  if (m01 != Scalar(0)) {
    const Scalar t = jacobi_tangent(m00, m11, m01);
    const Scalar cs = Scalar(1) / std::sqrt(t * t + Scalar(1));
    const Scalar sn = t * cs;
    mu0 = m00 - t * m01;
    mu1 = m11 + t * m01;
    e0 = cs * u - sn * v;
    e1 = sn * u + cs * v;
  }
  const Scalar mu_w = w.dot(c * w);  // Rayleigh quotient: consistent with w, accurate to ε
  Mat3 vec;
  vec << w, e0, e1;
  const Scalar lam[3] = {(q + p * mu_w) * scale, (q + p * mu0) * scale, (q + p * mu1) * scale};
  return sorted_eigen3(lam, vec, 0);
}

}  // namespace detail

/// Eigen-decomposition of the symmetric matrix `a` (upper triangle read). See the file comment.
template <typename Scalar>
SymmetricEigen3<Scalar> symmetric_eigen3(const Eigen::Matrix<Scalar, 3, 3>& a,
                                         Eigen3Method method = Eigen3Method::jacobi) {
  static_assert(std::is_floating_point<Scalar>::value, "symmetric_eigen3 needs float or double");
  detail::Sym3<Scalar> m{a(0, 0), a(0, 1), a(0, 2), a(1, 1), a(1, 2), a(2, 2)};
  // Scaling by the largest magnitude keeps every square far from overflow and underflow.
  const Scalar scale = std::max({std::abs(m.a00), std::abs(m.a01), std::abs(m.a02),
                                 std::abs(m.a11), std::abs(m.a12), std::abs(m.a22)});
  const bool finite = std::isfinite(m.a00) && std::isfinite(m.a01) && std::isfinite(m.a02) &&
                      std::isfinite(m.a11) && std::isfinite(m.a12) && std::isfinite(m.a22);
  if (!finite || !(scale > Scalar(0))) {
    SymmetricEigen3<Scalar> out;  // zero matrix: λ = 0, identity basis
    if (!finite) out.values.setConstant(std::numeric_limits<Scalar>::quiet_NaN());
    return out;
  }
  const Scalar inv = Scalar(1) / scale;
  m.a00 *= inv; m.a01 *= inv; m.a02 *= inv; m.a11 *= inv; m.a12 *= inv; m.a22 *= inv;
  if (m.a01 == Scalar(0) && m.a02 == Scalar(0) && m.a12 == Scalar(0)) {
    const Scalar lam[3] = {m.a00 * scale, m.a11 * scale, m.a22 * scale};
    return detail::sorted_eigen3(lam, Eigen::Matrix<Scalar, 3, 3>::Identity().eval(), 0);
  }
  return method == Eigen3Method::jacobi ? detail::eigen3_jacobi(m, scale)
                                        : detail::eigen3_closed_form(m, scale);
}

template <typename Scalar>
struct SymmetricEigen2 {
  Eigen::Matrix<Scalar, 2, 1> values = Eigen::Matrix<Scalar, 2, 1>::Zero();     ///< λ1 ≥ λ2
  Eigen::Matrix<Scalar, 2, 2> vectors = Eigen::Matrix<Scalar, 2, 2>::Identity();  ///< columns v1 v2
};

/// Eigen-decomposition of the symmetric 2×2 matrix `a` (upper triangle read): λ1 ≥ λ2 and unit
/// eigenvectors v1, v2 (a rotation matrix: v2 is v1 turned by +90°). One Jacobi rotation zeroes
/// a01 exactly, so the result is backward stable for any spectrum, repeated eigenvalues included.
/// Non-finite input gives NaN eigenvalues.
template <typename Scalar>
SymmetricEigen2<Scalar> symmetric_eigen2(const Eigen::Matrix<Scalar, 2, 2>& a) {
  static_assert(std::is_floating_point<Scalar>::value, "symmetric_eigen2 needs float or double");
  SymmetricEigen2<Scalar> out;
  const Scalar a00 = a(0, 0), a01 = a(0, 1), a11 = a(1, 1);
  if (!(std::isfinite(a00) && std::isfinite(a01) && std::isfinite(a11))) {
    out.values.setConstant(std::numeric_limits<Scalar>::quiet_NaN());
    return out;
  }
  Scalar l0 = a00, l1 = a11, c = 1, s = 0;
  if (a01 != Scalar(0)) {
    const Scalar t = detail::jacobi_tangent(a00, a11, a01);
    c = Scalar(1) / std::sqrt(t * t + Scalar(1));
    s = t * c;
    l0 = a00 - t * a01;  // eigenvector (c, −s)
    l1 = a11 + t * a01;  // eigenvector (s, c)
  }
  if (l0 >= l1) {
    out.values << l0, l1;
    out.vectors << c, s, -s, c;
  } else {
    out.values << l1, l0;
    out.vectors << s, -c, c, s;
  }
  return out;
}

}  // namespace lidarloc
