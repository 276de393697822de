#pragma once
/// @file
/// Plane<Scalar> (unit normal n, offset d: n·p + d = 0), signed distances, orientation toward a
/// viewpoint, an in-plane 2D frame, and the least-squares plane of a point set via PCA.
///
/// Frames: whatever frame the points are in (usually the sensor frame, REP-103); metres.
/// Heap: none. Thread safety: pure functions and value types.
/// Reference (Reflective Fiducials): "Reflective Fiducials for Localization With 3D Light Detection
///   and Ranging Scanners".
/// Reference (Flange Interface): "Robust Localization of Flange Interface for LNG Tanker Loading
///   and Unloading Under Variable Illumination: a Fusion Approach of Monocular Vision and LiDAR".

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstddef>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()

#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/geometry/fit_status.hpp"
#include "lidarloc/geometry/pca.hpp"

namespace lidarloc {

template <typename Scalar>
struct Plane {
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;

  Vec3 normal = Vec3::UnitZ();  ///< unit length
  Scalar offset = 0;            ///< d in n·p + d = 0 (= the signed distance of the origin)

  /// The plane through `point` with normal `n` (normalised here; n must be non-zero).
  static Plane from_point_normal(const Vec3& point, const Vec3& n) {
    Plane pl;
    pl.normal = n.normalized();
    pl.offset = -pl.normal.dot(point);
    return pl;
  }

  /// Signed distance of p (positive on the side the normal points to), metres.
  Scalar signed_distance(const Vec3& p) const { return normal.dot(p) + offset; }
  Scalar distance(const Vec3& p) const { return std::abs(signed_distance(p)); }
  /// Orthogonal projection of p onto the plane.
  Vec3 project(const Vec3& p) const { return p - signed_distance(p) * normal; }
  /// The point of the plane closest to the origin.
  Vec3 closest_point_to_origin() const { return -offset * normal; }

  Plane flipped() const {
    Plane pl;
    pl.normal = -normal;
    pl.offset = -offset;
    return pl;
  }
  /// The same plane with its normal pointing to the side of `viewpoint` (Reflective Fiducials: "all
  /// normal vectors are flipped to face the origin": viewpoint = sensor origin). A viewpoint on the
  /// plane leaves it unchanged.
  Plane oriented_toward(const Vec3& viewpoint) const {
    return signed_distance(viewpoint) < Scalar(0) ? flipped() : *this;
  }

  template <typename T>
  Plane<T> cast() const {
    Plane<T> pl;
    pl.normal = normal.template cast<T>();
    pl.offset = T(offset);
    return pl;
  }
};

/// Flips `normal` (of a surface through `point`) to face `viewpoint`: n·(viewpoint − point) ≥ 0.
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 1> orient_toward(const Eigen::Matrix<Scalar, 3, 1>& normal,
                                          const Eigen::Matrix<Scalar, 3, 1>& point,
                                          const Eigen::Matrix<Scalar, 3, 1>& viewpoint) {
  return normal.dot(viewpoint - point) < Scalar(0) ? Eigen::Matrix<Scalar, 3, 1>(-normal) : normal;
}

/// The plane through a, b, c. Returns false (and leaves `out` alone) when the three points are
/// (nearly) collinear or coincident: |(b − a) × (c − a)| ≤ min_sine · |b − a| · |c − a|, i.e. the
/// angle at a is below asin(min_sine).
template <typename Scalar>
bool plane_through_points(const Eigen::Matrix<Scalar, 3, 1>& a, const Eigen::Matrix<Scalar, 3, 1>& b,
                          const Eigen::Matrix<Scalar, 3, 1>& c, Plane<Scalar>& out,
                          Scalar min_sine = Scalar(1e-4)) {
  const Eigen::Matrix<Scalar, 3, 1> ab = b - a, ac = c - a;
  const Eigen::Matrix<Scalar, 3, 1> n = ab.cross(ac);
  const Scalar n2 = n.squaredNorm();
  const Scalar bound = min_sine * min_sine * ab.squaredNorm() * ac.squaredNorm();
  if (!(n2 > bound) || !(n2 > Scalar(0))) return false;
  out.normal = n / std::sqrt(n2);
  out.offset = -out.normal.dot(a);
  return true;
}

/// A 2D frame in a plane: origin on the plane, orthonormal in-plane axes u, v, and the normal,
/// right-handed (u × v = normal). Used to reduce a planar 3D problem to 2D (Flange Interface
/// §3.5.4: eq. (23) s = r·u, t = r·v; eq. (25) back-projection P0 + s u + t v).
template <typename Scalar>
struct PlaneFrame {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  Vec3 origin = Vec3::Zero();
  Vec3 u = Vec3::UnitX();
  Vec3 v = Vec3::UnitY();
  Vec3 normal = Vec3::UnitZ();

  /// In-plane coordinates (s, t) of p (p's out-of-plane component is dropped). Eq. (23).
  Vec2 to_plane(const Vec3& p) const {
    const Vec3 r = p - origin;
    return {r.dot(u), r.dot(v)};
  }
  /// The 3D point of in-plane coordinates st. Eq. (25).
  Vec3 from_plane(const Vec2& st) const { return origin + st.x() * u + st.y() * v; }
};

/// The frame of `plane` with origin at the projection of `origin_hint` (pass the centroid: the
/// paper's P0 = (0, 0, −d/c) is undefined for a vertical plane). u = normalize(n × e), e the
/// coordinate axis least aligned with n (the paper's fixed e = x̂ degenerates when n ∥ x̂, e.g. a
/// flange facing a forward-looking sensor), v = n × u.
template <typename Scalar>
PlaneFrame<Scalar> make_plane_frame(const Plane<Scalar>& plane, const Eigen::Matrix<Scalar, 3, 1>& origin_hint) {
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  PlaneFrame<Scalar> f;
  f.normal = plane.normal;
  f.origin = plane.project(origin_hint);
  const Vec3 a = plane.normal.cwiseAbs();
  const Vec3 e = (a.x() <= a.y() && a.x() <= a.z()) ? Vec3::UnitX()
                 : (a.y() <= a.z())                 ? Vec3::UnitY()
                                                    : Vec3::UnitZ();
  f.u = plane.normal.cross(e).normalized();
  f.v = plane.normal.cross(f.u);
  return f;
}

// ------------------------------------------------------------------------------------------------
// Least-squares plane

struct PlaneFitParams {
  PcaParams pca;  ///< normalization does not change the plane; min_points ≥ 3 is enforced
  /// λ2 ≤ max(collinear_ratio, 64ε) · λ1 → FitStatus::degenerate (the points span a line, or
  /// one point): the normal is then undetermined around the line. 64ε (ε of the Scalar) is the
  /// rounding floor of the covariance: exactly collinear float points give λ2 ≈ ε·λ1, not 0.
  double collinear_ratio = 1e-10;

  const char* invalid_reason() const {
    if (const char* bad = pca.invalid_reason()) return bad;
    if (pca.min_points < 3) return "PlaneFitParams.pca.min_points must be >= 3";
    if (!(collinear_ratio >= 0.0 && collinear_ratio < 1.0))
      return "PlaneFitParams.collinear_ratio must be in [0, 1)";
    return nullptr;
  }
};

template <typename Scalar>
struct PlaneFitResult {
  FitStatus status = FitStatus::empty_input;
  const char* reason = "no points";
  Plane<Scalar> plane;                 ///< through the centroid, normal = v3 (sign arbitrary)
  PcaResult<Scalar> pca;               ///< centroid, covariance, eigenvalues of the points
  Scalar rms = 0;                      ///< RMS point–plane distance, metres (= √λ3 with 1/n)
  std::size_t n_used = 0;              ///< finite points used

  bool ok() const { return status == FitStatus::ok; }
};

namespace detail {
template <typename Scalar>
PlaneFitResult<Scalar> plane_from_pca(const PcaResult<Scalar>& pca, const PlaneFitParams& params) {
  PlaneFitResult<Scalar> r;
  r.pca = pca;
  r.n_used = pca.n_used;
  if (const char* bad = params.invalid_reason()) {
    r.status = FitStatus::invalid_params;
    r.reason = bad;
    return r;
  }
  if (!pca.ok()) {
    r.status = pca.status;
    r.reason = pca.reason;
    return r;
  }
  const Scalar l1 = pca.eigenvalues[0], l2 = pca.eigenvalues[1];
  const Scalar ratio = std::max(Scalar(params.collinear_ratio), Scalar(64) * std::numeric_limits<Scalar>::epsilon());
  if (!(l1 > Scalar(0)) || l2 <= ratio * l1) {
    r.status = FitStatus::degenerate;
    r.reason = l1 > Scalar(0) ? "the points are collinear" : "all points coincide";
    return r;
  }
  r.plane = Plane<Scalar>::from_point_normal(pca.centroid, pca.normal());
  // λ3 is the mean squared distance to the plane through the centroid with normal v3 (1/n);
  // rescale when the caller asked for 1/(n − 1).
  Scalar mean_sq = pca.eigenvalues[2] < Scalar(0) ? Scalar(0) : pca.eigenvalues[2];
  if (params.pca.normalization == CovarianceNormalization::sample && pca.n_used > 0)
    mean_sq *= Scalar(pca.n_used - 1) / Scalar(pca.n_used);
  r.rms = std::sqrt(mean_sq);
  r.status = FitStatus::ok;
  r.reason = "";
  return r;
}
}  // namespace detail

/// Least-squares (total, orthogonal-distance) plane of the view's finite points: through the
/// centroid, normal = smallest-eigenvalue eigenvector of the covariance (Reflective Fiducials
/// §III-B).
template <typename Scalar>
PlaneFitResult<Scalar> fit_plane(const PointView& view, const PlaneFitParams& params = {}) {
  return detail::plane_from_pca(compute_pca<Scalar>(view, params.pca), params);
}

/// The same over the points `subset` of the view.
template <typename Scalar>
PlaneFitResult<Scalar> fit_plane(const PointView& view, IndexSpan subset, const PlaneFitParams& params = {}) {
  return detail::plane_from_pca(compute_pca<Scalar>(view, subset, params.pca), params);
}

/// The same over an array of Eigen points.
template <typename Scalar>
PlaneFitResult<Scalar> fit_plane(Span<const Eigen::Matrix<Scalar, 3, 1>> points, const PlaneFitParams& params = {}) {
  return detail::plane_from_pca(compute_pca<Scalar>(points, params.pca), params);
}

}  // namespace lidarloc
