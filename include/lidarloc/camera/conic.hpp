#pragma once
/// @file
/// Conics in the image plane (3×3 symmetric matrices C with xᵀ C x = 0 for homogeneous points
/// x = (u, v, 1)): the conic of a circle, the centre and axes of an ellipse, transforms by a
/// homography, and the direct least-squares ellipse fit of Fitzgibbon, Pilu & Fisher (1999) in the
/// numerically stable form of Halíř & Flusser (1998).
///
/// Used by the monocular circle pose (circle_pose.hpp): the image of a circle is an ellipse, and
/// its conic in normalized camera coordinates is the cone of rays through the circle.
///
/// The fit runs in double whatever the caller's Scalar, on coordinates centred and scaled to unit
/// RMS (the design matrix of raw pixel coordinates is badly conditioned). Heap: none (Eigen
/// fixed-size). Thread safety: pure functions.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>

#include <Eigen/Core>
#include <Eigen/LU>  // 3×3 inverse()

#include "lidarloc/core/span.hpp"
#include "lidarloc/geometry/fit_status.hpp"
#include "lidarloc/geometry/small_linalg.hpp"
#include "lidarloc/geometry/symmetric_eigen.hpp"

namespace lidarloc {

/// Conic matrix of the circle |x − c| = r.
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 3> conic_from_circle(const Eigen::Matrix<Scalar, 2, 1>& c, Scalar r) {
  Eigen::Matrix<Scalar, 3, 3> m;
  m << 1, 0, -c.x(), 0, 1, -c.y(), -c.x(), -c.y(), c.squaredNorm() - r * r;
  return m;
}

/// Conic of the same curve after mapping points by x' = H x: C' = H⁻ᵀ C H⁻¹.
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 3> transform_conic(const Eigen::Matrix<Scalar, 3, 3>& C, const Eigen::Matrix<Scalar, 3, 3>& H) {
  const Eigen::Matrix<Scalar, 3, 3> hi = H.inverse();
  const Eigen::Matrix<Scalar, 3, 3> out = hi.transpose() * C * hi;
  return Scalar(0.5) * (out + out.transpose());
}

/// Algebraic value xᵀ C x at (u, v).
template <typename Scalar>
Scalar conic_value(const Eigen::Matrix<Scalar, 3, 3>& C, const Eigen::Matrix<Scalar, 2, 1>& p) {
  const Eigen::Matrix<Scalar, 3, 1> x(p.x(), p.y(), Scalar(1));
  return x.dot(C * x);
}

/// Sampson (first-order geometric) distance of p to the conic.
template <typename Scalar>
Scalar conic_sampson_distance(const Eigen::Matrix<Scalar, 3, 3>& C, const Eigen::Matrix<Scalar, 2, 1>& p) {
  const Eigen::Matrix<Scalar, 3, 1> x(p.x(), p.y(), Scalar(1));
  const Eigen::Matrix<Scalar, 3, 1> g = C * x;
  const Scalar grad = Scalar(2) * std::sqrt(g.x() * g.x() + g.y() * g.y());
  return grad > Scalar(0) ? std::abs(x.dot(g)) / grad : std::numeric_limits<Scalar>::infinity();
}

/// Centre, semi-axes (a ≥ b) and orientation (angle of the major axis from +u, radians) of an
/// ellipse conic.
template <typename Scalar>
struct Ellipse2 {
  Eigen::Matrix<Scalar, 2, 1> center = Eigen::Matrix<Scalar, 2, 1>::Zero();
  Scalar a = 0, b = 0;
  Scalar angle = 0;
};

/// True when C is a real, non-degenerate ellipse; then `out` gets its parameters.
template <typename Scalar>
bool ellipse_from_conic(const Eigen::Matrix<Scalar, 3, 3>& C, Ellipse2<Scalar>& out) {
  const Eigen::Matrix<double, 3, 3> c = C.template cast<double>();
  const Eigen::Matrix2d a = c.topLeftCorner<2, 2>();
  const double det = a.determinant();
  if (!(det > 0.0) || !c.allFinite()) return false;
  const Eigen::Vector2d ctr = -a.inverse() * c.topRightCorner<2, 1>();
  // Value at the centre: the conic is (x − x0)ᵀ A (x − x0) + k = 0 with k = C(x0).
  const double k = c(2, 2) + c.topRightCorner<2, 1>().dot(ctr);
  // Real ellipse: A definite and k of the opposite sign.
  const double tr = a.trace();
  if (!(k * tr < 0.0)) return false;
  const SymmetricEigen2<double> es = symmetric_eigen2<double>(a);
  const Eigen::Vector2d l = es.values;
  double ra = std::sqrt(-k / l(0)), rb = std::sqrt(-k / l(1));
  Eigen::Vector2d major = es.vectors.col(0);
  if (ra < rb) {  // A's sign is arbitrary: the major axis belongs to the smaller |λ|
    std::swap(ra, rb);
    major = es.vectors.col(1);
  }
  out.center = ctr.cast<Scalar>();
  out.a = Scalar(ra);
  out.b = Scalar(rb);
  out.angle = Scalar(std::atan2(major.y(), major.x()));
  return std::isfinite(ra) && std::isfinite(rb);
}

template <typename Scalar>
struct EllipseFitResult {
  FitStatus status = FitStatus::empty_input;
  const char* reason = "no points";
  Eigen::Matrix<Scalar, 3, 3> conic = Eigen::Matrix<Scalar, 3, 3>::Zero();  ///< unit Frobenius norm
  Ellipse2<Scalar> ellipse;
  Scalar rms = 0;            ///< RMS Sampson distance of the points, in the points' unit
  std::size_t n_used = 0;    ///< finite points

  bool ok() const { return status == FitStatus::ok; }
};

/// Direct least-squares ellipse fit (Fitzgibbon et al. 1999; Halíř & Flusser 1998): minimises the
/// algebraic distance Σ (xᵀ C x)² subject to 4ac − b² = 1, which always returns an ellipse.
/// Needs ≥ 5 finite points not on a line; non-finite points are skipped.
template <typename Scalar>
EllipseFitResult<Scalar> fit_ellipse(Span<const Eigen::Matrix<Scalar, 2, 1>> points) {
  EllipseFitResult<Scalar> res;
  // Centre and scale (unit RMS distance from the centroid).
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  std::size_t n = 0;
  for (const auto& p : points) {
    if (!p.allFinite()) continue;
    mean += p.template cast<double>();
    ++n;
  }
  res.n_used = n;
  if (n == 0) {
    res.reason = points.empty() ? "no points" : "every point is non-finite";
    return res;
  }
  if (n < 5) {
    res.status = FitStatus::too_few_points;
    res.reason = "an ellipse needs five points";
    return res;
  }
  mean /= double(n);
  double ss = 0;
  for (const auto& p : points)
    if (p.allFinite()) ss += (p.template cast<double>() - mean).squaredNorm();
  const double scale = std::sqrt(ss / double(n));
  if (!(scale > 0.0)) {
    res.status = FitStatus::degenerate;
    res.reason = "all points coincide";
    return res;
  }
  Eigen::Matrix3d s1 = Eigen::Matrix3d::Zero(), s2 = Eigen::Matrix3d::Zero(), s3 = Eigen::Matrix3d::Zero();
  for (const auto& p : points) {
    if (!p.allFinite()) continue;
    const Eigen::Vector2d q = (p.template cast<double>() - mean) / scale;
    const Eigen::Vector3d d1(q.x() * q.x(), q.x() * q.y(), q.y() * q.y());
    const Eigen::Vector3d d2(q.x(), q.y(), 1.0);
    s1.noalias() += d1 * d1.transpose();
    s2.noalias() += d1 * d2.transpose();
    s3.noalias() += d2 * d2.transpose();
  }
  // S3 = Σ d2 d2ᵀ is positive definite unless the points are collinear (then rank 2).
  Eigen::Matrix3d l3;
  if (!cholesky_factor<double, 3>(s3, l3, 1e-12)) {
    res.status = FitStatus::degenerate;
    res.reason = "the points are collinear";
    return res;
  }
  Eigen::Matrix3d t;
  for (int j = 0; j < 3; ++j) t.col(j) = -cholesky_substitute<double, 3>(l3, s2.row(j).transpose());
  // Reduced scatter m0 = S1 − S2 S3⁻¹ S2ᵀ (symmetric, positive semi-definite): the quadratic
  // coefficients a1 solve m0 a1 = λ C1 a1 with C1 the constraint 4ac − b² = a1ᵀ C1 a1. Halíř &
  // Flusser take the eigenvectors of the non-symmetric C1⁻¹ m0; we solve the same pencil through
  // two symmetric 3×3 problems instead (m0 = V E Vᵀ, then K = E^-½ Vᵀ C1 V E^-½), because a general
  // EigenSolver costs ~17 s of compile time in every translation unit that instantiates it. By
  // Sylvester's law of inertia K has exactly one positive eigenvalue (C1 has one); its eigenvector
  // gives the ellipse. Noise-free points make m0 singular (λ = 0 is the exact fit): the floor on E
  // turns that direction into K's dominant one, so the null vector is still found.
  Eigen::Matrix3d m0 = s1 + s2 * t;
  m0 = 0.5 * (m0 + m0.transpose());
  const SymmetricEigen3<double> es_m0 = symmetric_eigen3(m0);
  const Eigen::Vector3d ev = es_m0.values;
  if (!ev.allFinite()) {
    res.status = FitStatus::degenerate;
    res.reason = "the eigen-decomposition failed";
    return res;
  }
  const double ev_floor = std::max(ev.maxCoeff(), 0.0) * 1e-14 + std::numeric_limits<double>::min();
  Eigen::Matrix3d w = es_m0.vectors;  // columns scaled by E^-½ below
  for (int k = 0; k < 3; ++k) w.col(k) /= std::sqrt(std::max(ev(k), ev_floor));
  Eigen::Matrix3d c1;
  c1 << 0, 0, 2, 0, -1, 0, 2, 0, 0;
  Eigen::Matrix3d k_sym = w.transpose() * c1 * w;
  k_sym = 0.5 * (k_sym + k_sym.transpose());
  const SymmetricEigen3<double> es_k = symmetric_eigen3(k_sym);
  // Eigenvalues descending: the first one is the positive one, if the pencil has an elliptic solution.
  Eigen::Vector3d a1 = w * es_k.vectors.col(0);
  if (!(es_k.values(0) > 0.0) || !a1.allFinite() || !(4.0 * a1(0) * a1(2) - a1(1) * a1(1) > 0.0)) {
    res.status = FitStatus::degenerate;
    res.reason = "no elliptic solution (points on a line or a hyperbola)";
    return res;
  }
  a1.normalize();
  const Eigen::Vector3d a2 = t * a1;
  Eigen::Matrix3d cn;
  cn << a1(0), 0.5 * a1(1), 0.5 * a2(0), 0.5 * a1(1), a1(2), 0.5 * a2(1), 0.5 * a2(0), 0.5 * a2(1), a2(2);
  Eigen::Matrix3d nrm;
  nrm << 1.0 / scale, 0, -mean.x() / scale, 0, 1.0 / scale, -mean.y() / scale, 0, 0, 1;
  Eigen::Matrix3d c = nrm.transpose() * cn * nrm;
  c = 0.5 * (c + c.transpose());
  c /= c.norm();
  res.conic = c.cast<Scalar>();
  Ellipse2<double> e;
  if (!ellipse_from_conic<double>(c, e)) {
    res.status = FitStatus::degenerate;
    res.reason = "the fitted conic is not a real ellipse";
    return res;
  }
  res.ellipse.center = e.center.cast<Scalar>();
  res.ellipse.a = Scalar(e.a);
  res.ellipse.b = Scalar(e.b);
  res.ellipse.angle = Scalar(e.angle);
  double sse = 0;
  for (const auto& p : points) {
    if (!p.allFinite()) continue;
    const double dist = conic_sampson_distance<double>(c, p.template cast<double>());
    sse += dist * dist;
  }
  res.rms = Scalar(std::sqrt(sse / double(n)));
  res.status = FitStatus::ok;
  res.reason = "";
  return res;
}

}  // namespace lidarloc
