#pragma once
/// @file
/// Lines and segments: 2D line (unit normal n, offset c: n·p + c = 0) and segment types with
/// point distances; total-least-squares 2D line fit (closed-form 2×2 eigen-analysis); 3D line fit
/// via PCA (direction = v1). Used by scan-feature and brick (split-and-merge) code.
///
/// Frames: whatever frame the points are in; metres. Non-finite points are skipped.
/// Heap: none. Thread safety: pure functions and value types.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include <Eigen/Core>

#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/geometry/fit_status.hpp"
#include "lidarloc/geometry/pca.hpp"

namespace lidarloc {

template <typename Scalar>
struct Line2 {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  Vec2 normal = Vec2::UnitY();  ///< unit length
  Scalar offset = 0;            ///< c in n·p + c = 0

  /// The line through `point` with unit direction `direction` (normalised here).
  static Line2 from_point_direction(const Vec2& point, const Vec2& direction) {
    const Vec2 d = direction.normalized();
    Line2 l;
    l.normal = Vec2(-d.y(), d.x());
    l.offset = -l.normal.dot(point);
    return l;
  }
  /// Unit direction d (the normal is d turned by +90°), so that
  /// from_point_direction(p, d).direction() == d.
  Vec2 direction() const { return Vec2(normal.y(), -normal.x()); }
  Scalar signed_distance(const Vec2& p) const { return normal.dot(p) + offset; }
  Scalar distance(const Vec2& p) const { return std::abs(signed_distance(p)); }
  Vec2 project(const Vec2& p) const { return p - signed_distance(p) * normal; }
  /// Line angle of the direction, wrapped to (−π, π].
  Scalar angle() const { const Vec2 d = direction(); return std::atan2(d.y(), d.x()); }
};

/// The line through a and b; false when they coincide.
template <typename Scalar>
bool line_through_points(const Eigen::Matrix<Scalar, 2, 1>& a, const Eigen::Matrix<Scalar, 2, 1>& b,
                         Line2<Scalar>& out) {
  const Eigen::Matrix<Scalar, 2, 1> d = b - a;
  const Scalar len = d.norm();
  if (!(len > Scalar(0))) return false;
  out = Line2<Scalar>::from_point_direction(a, d / len);
  return true;
}

template <typename Scalar>
struct Segment2 {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  Vec2 a = Vec2::Zero(), b = Vec2::Zero();

  Scalar length() const { return (b - a).norm(); }
  Vec2 midpoint() const { return Scalar(0.5) * (a + b); }
  /// Closest point of the segment to p (a when the segment has zero length).
  Vec2 closest_point(const Vec2& p) const {
    const Vec2 d = b - a;
    const Scalar l2 = d.squaredNorm();
    if (!(l2 > Scalar(0))) return a;
    const Scalar t = std::clamp((p - a).dot(d) / l2, Scalar(0), Scalar(1));
    return a + t * d;
  }
  Scalar distance(const Vec2& p) const { return (p - closest_point(p)).norm(); }
};

template <typename Scalar>
struct Line3 {
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  Vec3 point = Vec3::Zero();          ///< a point on the line (the centroid for fits)
  Vec3 direction = Vec3::UnitX();     ///< unit length

  Vec3 project(const Vec3& p) const { return point + (p - point).dot(direction) * direction; }
  Scalar distance(const Vec3& p) const { return (p - project(p)).norm(); }
};

// ------------------------------------------------------------------------------------------------
// Fits

template <typename Scalar>
struct LineFit2Result {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  FitStatus status = FitStatus::empty_input;
  const char* reason = "no points";
  Line2<Scalar> line;              ///< total-least-squares line
  Segment2<Scalar> segment;        ///< extent of the points projected on the line (along direction)
  Vec2 centroid = Vec2::Zero();
  Scalar lambda_major = 0;         ///< variance along the line (1/n)
  Scalar lambda_minor = 0;         ///< variance across it (1/n) = mean squared distance
  Scalar rms = 0;                  ///< RMS point–line distance, metres (= √lambda_minor)
  std::size_t n_used = 0;

  bool ok() const { return status == FitStatus::ok; }
};

namespace detail {
template <typename Scalar, typename Get>
LineFit2Result<Scalar> fit_line_2d_impl(std::size_t n, Get&& get) {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  LineFit2Result<Scalar> r;
  // Pass 1: moments about the first finite point (as MomentAccumulator3 does in 3D).
  Vec2 ref = Vec2::Zero();
  Scalar sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
  std::size_t m = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const Vec2 p = get(k);
    if (!p.allFinite()) continue;
    if (m == 0) ref = p;
    const Vec2 d = p - ref;
    sx += d.x(); sy += d.y();
    sxx += d.x() * d.x(); sxy += d.x() * d.y(); syy += d.y() * d.y();
    ++m;
  }
  r.n_used = m;
  if (m == 0) {
    r.reason = n > 0 ? "every point is non-finite" : "no points";
    return r;
  }
  const Scalar inv = Scalar(1) / Scalar(m);
  const Scalar mx = sx * inv, my = sy * inv;
  r.centroid = ref + Vec2(mx, my);
  if (m < 2) {
    r.status = FitStatus::too_few_points;
    r.reason = "a line needs two distinct points";
    return r;
  }
  const Scalar cxx = std::max(Scalar(0), (sxx - sx * mx) * inv);
  const Scalar cyy = std::max(Scalar(0), (syy - sy * my) * inv);
  const Scalar cxy = (sxy - sx * my) * inv;
  // Closed-form 2×2 eigen-analysis: the major axis is at ½·atan2(2cxy, cxx − cyy).
  const Scalar half_diff = Scalar(0.5) * (cxx - cyy);
  const Scalar rad = std::sqrt(half_diff * half_diff + cxy * cxy);
  const Scalar mean = Scalar(0.5) * (cxx + cyy);
  r.lambda_major = mean + rad;
  if (!(r.lambda_major > Scalar(0))) {
    r.status = FitStatus::degenerate;
    r.reason = "all points coincide";
    return r;
  }
  // λ_minor = det / λ_major avoids the cancellation of mean − rad for thin point sets.
  r.lambda_minor = std::max(Scalar(0), (cxx * cyy - cxy * cxy) / r.lambda_major);
  const Scalar theta = Scalar(0.5) * std::atan2(Scalar(2) * cxy, cxx - cyy);
  const Vec2 dir(std::cos(theta), std::sin(theta));
  r.line = Line2<Scalar>::from_point_direction(r.centroid, dir);
  r.rms = std::sqrt(r.lambda_minor);
  Scalar tmin = std::numeric_limits<Scalar>::infinity(), tmax = -tmin;
  for (std::size_t k = 0; k < n; ++k) {
    const Vec2 p = get(k);
    if (!p.allFinite()) continue;
    const Scalar t = (p - r.centroid).dot(dir);
    tmin = std::min(tmin, t);
    tmax = std::max(tmax, t);
  }
  r.segment.a = r.centroid + tmin * dir;
  r.segment.b = r.centroid + tmax * dir;
  r.status = FitStatus::ok;
  r.reason = "";
  return r;
}
}  // namespace detail

/// Total-least-squares line of 2D points (minimises the sum of squared orthogonal distances).
/// Status: empty_input, too_few_points (< 2 finite), degenerate (all coincide), ok.
template <typename Scalar>
LineFit2Result<Scalar> fit_line_2d(Span<const Eigen::Matrix<Scalar, 2, 1>> points) {
  return detail::fit_line_2d_impl<Scalar>(points.size(), [&](std::size_t k) { return points[k]; });
}

/// The same over points[subset[k]].
template <typename Scalar>
LineFit2Result<Scalar> fit_line_2d(Span<const Eigen::Matrix<Scalar, 2, 1>> points, IndexSpan subset) {
  return detail::fit_line_2d_impl<Scalar>(subset.size(), [&](std::size_t k) {
    LIDARLOC_ASSERT(subset[k] < points.size(), "point index out of range");
    return points[subset[k]];
  });
}

/// The same over the x, y of a view's points (z ignored): a scan line in the sensor's xy plane.
template <typename Scalar>
LineFit2Result<Scalar> fit_line_2d(const PointView& view, IndexSpan subset) {
  return detail::fit_line_2d_impl<Scalar>(subset.size(), [&](std::size_t k) {
    LIDARLOC_ASSERT(subset[k] < view.size(), "point index out of range");
    return Eigen::Matrix<Scalar, 2, 1>(view.x.get<Scalar>(subset[k]), view.y.get<Scalar>(subset[k]));
  });
}

template <typename Scalar>
struct LineFit3Result {
  FitStatus status = FitStatus::empty_input;
  const char* reason = "no points";
  Line3<Scalar> line;           ///< through the centroid along v1
  PcaResult<Scalar> pca;
  Scalar rms = 0;               ///< RMS point–line distance, metres (= √(λ2 + λ3) with 1/n)
  std::size_t n_used = 0;

  bool ok() const { return status == FitStatus::ok; }
};

namespace detail {
template <typename Scalar>
LineFit3Result<Scalar> line3_from_pca(const PcaResult<Scalar>& pca) {
  LineFit3Result<Scalar> r;
  r.pca = pca;
  r.n_used = pca.n_used;
  if (pca.status != FitStatus::ok && pca.status != FitStatus::too_few_points) {
    r.status = pca.status;
    r.reason = pca.reason;
    return r;
  }
  if (pca.n_used < 2) {
    r.status = FitStatus::too_few_points;
    r.reason = "a line needs two distinct points";
    return r;
  }
  if (!(pca.eigenvalues[0] > Scalar(0))) {
    r.status = FitStatus::degenerate;
    r.reason = "all points coincide";
    return r;
  }
  r.line.point = pca.centroid;
  r.line.direction = pca.major_axis();
  r.rms = std::sqrt(std::max(Scalar(0), pca.eigenvalues[1] + pca.eigenvalues[2]));
  r.status = FitStatus::ok;
  r.reason = "";
  return r;
}
}  // namespace detail

/// Least-squares 3D line (direction = largest-variance eigenvector) of the view's finite points.
template <typename Scalar>
LineFit3Result<Scalar> fit_line_3d(const PointView& view) {
  PcaParams p;
  p.min_points = 2;
  return detail::line3_from_pca(compute_pca<Scalar>(view, p));
}

template <typename Scalar>
LineFit3Result<Scalar> fit_line_3d(const PointView& view, IndexSpan subset) {
  PcaParams p;
  p.min_points = 2;
  return detail::line3_from_pca(compute_pca<Scalar>(view, subset, p));
}

}  // namespace lidarloc
