#pragma once
/// @file
/// Monocular pose of a circle of known radius from its image (Flange Interface §4.2's control
/// group, "monocular vision"): the image ellipse, expressed as a conic Q in ideal normalized
/// coordinates (undistorted x = X/Z, y = Y/Z), is the cone of rays xᵀ Q x = 0 through the 3D
/// circle. Its circular sections have two possible orientations; the known radius fixes the
/// distance.
///
/// Closed form (after Shiu & Ahmad 1989, Safaee-Rad et al. 1992), derived in
/// docs/algorithms/flange.md: with Q = V diag(λ1, λ2, λ3) Vᵀ, λ1 ≥ λ2 > 0 > λ3 (Q's sign chosen so),
///   Q(x) = λ2 |x|² + L₁(x) L₂(x),  L_{1,2} = √(λ1−λ2) x₁ ∓ √(λ2−λ3) x₃,
/// so each plane L₁ = const (or L₂ = const) cuts the cone in a circle. Normal n = (a, 0, ∓b) in the
/// eigenbasis, a = √((λ1−λ2)/(λ1−λ3)), b = √((λ2−λ3)/(λ1−λ3)); plane distance
/// d = R λ2 / √(−λ1 λ3); centre c = −(k/2) m + (d + (k/2)(a² − b²)) n with k = (λ1−λ3) d / λ2 and
/// m = (a, 0, ±b) the other normal. The two solutions coincide when the image is a circle centred
/// on the principal point (λ1 = λ2).
///
/// Also here: the "pinhole radius" estimate Z = f·R/r (what a fronto-parallel model gives), and
/// conics of a detector's circle or of edge pixels in normalized coordinates (undistorting them).
///
/// Frames: camera frame (x right, y down, z optical axis), metres. Heap: none. Thread safety: pure.
/// Reference (Flange Interface): "Robust Localization of Flange Interface for LNG Tanker Loading
///   and Unloading Under Variable Illumination: a Fusion Approach of Monocular Vision and LiDAR".

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include "lidarloc/camera/conic.hpp"
#include "lidarloc/camera/pinhole_camera.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/geometry/fit_status.hpp"
#include "lidarloc/geometry/symmetric_eigen.hpp"

namespace lidarloc {

/// A 3D circle in the camera frame: centre, unit normal (pointing toward the camera), radius.
template <typename Scalar>
struct CirclePose3 {
  Eigen::Matrix<Scalar, 3, 1> center = Eigen::Matrix<Scalar, 3, 1>::Zero();
  Eigen::Matrix<Scalar, 3, 1> normal = -Eigen::Matrix<Scalar, 3, 1>::UnitZ();
  Scalar radius = 0;
};

template <typename Scalar>
struct CirclePoseResult {
  FitStatus status = FitStatus::empty_input;
  const char* reason = "no conic";
  CirclePose3<Scalar> solutions[2];
  std::size_t count = 0;  ///< 2 normally; 1 when both coincide

  bool ok() const { return status == FitStatus::ok; }
  /// The solution whose normal is closest to `prior` (camera frame), e.g. a LiDAR plane normal.
  const CirclePose3<Scalar>& closest_to(const Eigen::Matrix<Scalar, 3, 1>& prior) const {
    if (count < 2) return solutions[0];
    return std::abs(solutions[0].normal.dot(prior)) >= std::abs(solutions[1].normal.dot(prior)) ? solutions[0]
                                                                                                 : solutions[1];
  }
  /// The solution seen most frontally (normal closest to the line of sight).
  const CirclePose3<Scalar>& most_frontal() const {
    if (count < 2) return solutions[0];
    auto frontal = [](const CirclePose3<Scalar>& s) { return std::abs(s.normal.dot(s.center.normalized())); };
    return frontal(solutions[0]) >= frontal(solutions[1]) ? solutions[0] : solutions[1];
  }
};

/// Image conic (ideal normalized coordinates) of a 3D circle in the camera frame: with H =
/// [e1 e2 c] mapping circle-plane coordinates (a, b, 1) to rays, C = H⁻ᵀ diag(1, 1, −R²) H⁻¹.
/// False when the circle's plane passes through the camera centre (its image is a line).
template <typename Scalar>
bool conic_of_circle(const CirclePose3<Scalar>& circle, Eigen::Matrix<Scalar, 3, 3>& conic) {
  const Eigen::Vector3d n = circle.normal.template cast<double>().normalized();
  const Eigen::Vector3d c = circle.center.template cast<double>();
  const Eigen::Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1);
  Eigen::Matrix3d h;
  h.col(0) = e1;
  h.col(1) = e2;
  h.col(2) = c;
  if (!(std::abs(n.dot(c)) > 1e-12 * (1.0 + c.norm()))) return false;
  const double r = double(circle.radius);
  const Eigen::Matrix3d c0 = Eigen::Vector3d(1.0, 1.0, -r * r).asDiagonal();
  const Eigen::Matrix3d hi = h.inverse();
  const Eigen::Matrix3d m = hi.transpose() * c0 * hi;
  conic = (0.5 * (m + m.transpose())).cast<Scalar>();
  return conic.allFinite();
}

/// Centre of the image ellipse of a 3D circle (ideal normalized coordinates). Under perspective it
/// is not the projection of the circle's centre: the nearer half of a tilted circle looks larger.
template <typename Scalar>
bool image_center_of_circle(const CirclePose3<Scalar>& circle, Eigen::Matrix<Scalar, 2, 1>& center) {
  Eigen::Matrix<Scalar, 3, 3> q;
  if (!conic_of_circle(circle, q)) return false;
  Ellipse2<Scalar> e;
  if (!ellipse_from_conic(q, e)) return false;
  center = e.center;
  return true;
}

/// The (up to) two poses of a circle of radius `radius` whose image is the conic `Q_normalized`
/// (ideal normalized coordinates). Status degenerate when Q is not the cone of a real ellipse.
template <typename Scalar>
CirclePoseResult<Scalar> circle_pose_from_conic(const Eigen::Matrix<Scalar, 3, 3>& Q_normalized, Scalar radius) {
  CirclePoseResult<Scalar> res;
  if (!(radius > Scalar(0)) || !std::isfinite(radius)) {
    res.status = FitStatus::invalid_params;
    res.reason = "the circle radius must be > 0";
    return res;
  }
  Eigen::Matrix3d q = Q_normalized.template cast<double>();
  if (!q.allFinite() || !(q.norm() > 0.0)) {
    res.status = FitStatus::degenerate;
    res.reason = "the conic is zero or not finite";
    return res;
  }
  q = 0.5 * (q + q.transpose()) / q.norm();
  SymmetricEigen3<double> e = symmetric_eigen3(q, Eigen3Method::jacobi);
  // Two positive and one negative eigenvalue (after choosing the sign of Q).
  if (e.values[1] < 0.0) {
    q = -q;
    e = symmetric_eigen3(q, Eigen3Method::jacobi);
  }
  const double l1 = e.values[0], l2 = e.values[1], l3 = e.values[2];
  if (!(l2 > 0.0) || !(l3 < 0.0) || !(l1 >= l2)) {
    res.status = FitStatus::degenerate;
    res.reason = "the conic is not the image of a circle in front of the camera (wrong eigenvalue signs)";
    return res;
  }
  const Eigen::Matrix3d V = e.vectors;
  const double a = std::sqrt(std::max(0.0, (l1 - l2) / (l1 - l3)));
  const double b = std::sqrt(std::max(0.0, (l2 - l3) / (l1 - l3)));
  const double d = double(radius) * l2 / std::sqrt(-l1 * l3);
  const double k = (l1 - l3) * d / l2;
  const double nm = a * a - b * b;
  res.count = a > 1e-9 ? 2 : 1;
  for (std::size_t s = 0; s < res.count; ++s) {
    const double sign = s == 0 ? 1.0 : -1.0;
    const Eigen::Vector3d n_e(a, 0.0, -sign * b);
    const Eigen::Vector3d m_e(a, 0.0, sign * b);
    Eigen::Vector3d c = V * (-(0.5 * k) * m_e + (d + 0.5 * k * nm) * n_e);
    Eigen::Vector3d n = V * n_e;
    if (c.z() < 0.0) c = -c;        // the other sign of d: the circle in front of the camera
    if (n.dot(c) > 0.0) n = -n;     // normal toward the camera
    res.solutions[s].center = c.cast<Scalar>();
    res.solutions[s].normal = n.normalized().cast<Scalar>();
    res.solutions[s].radius = radius;
  }
  if (res.count == 1) res.solutions[1] = res.solutions[0];
  res.status = FitStatus::ok;
  res.reason = "";
  return res;
}

/// Conic (ideal normalized coordinates) of a circle detected in the distorted image at pixel
/// centre (u, v) with pixel radius r: `samples` points of the pixel circle are undistorted and an
/// ellipse is fitted to them (exact for a distortion-free camera).
template <typename Scalar>
EllipseFitResult<Scalar> normalized_conic_of_pixel_circle(const PinholeCamera<Scalar>& camera,
                                                          const Eigen::Matrix<Scalar, 2, 1>& center_px, Scalar radius_px,
                                                          std::size_t samples = 48) {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  constexpr std::size_t kMax = 256;
  Vec2 pts[kMax];
  const std::size_t n = samples < 8 ? 8 : (samples > kMax ? kMax : samples);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = 2.0 * 3.14159265358979323846 * double(i) / double(n);
    const Vec2 px = center_px + radius_px * Vec2(Scalar(std::cos(t)), Scalar(std::sin(t)));
    const UndistortResult<Scalar> u = camera.undistort(px);
    pts[i] = u.converged ? u.normalized : Vec2::Constant(std::numeric_limits<Scalar>::quiet_NaN());
  }
  return fit_ellipse<Scalar>(Span<const Vec2>(pts, n));
}

/// Ellipse fit to edge pixels of the distorted image, in ideal normalized coordinates. `scratch`
/// (caller-owned, resized) receives the undistorted points.
template <typename Scalar>
EllipseFitResult<Scalar> normalized_conic_of_edge_pixels(const PinholeCamera<Scalar>& camera,
                                                         Span<const Eigen::Matrix<Scalar, 2, 1>> edge_px,
                                                         std::vector<Eigen::Matrix<Scalar, 2, 1>>& scratch) {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  scratch.resize(edge_px.size());
  for (std::size_t i = 0; i < edge_px.size(); ++i) {
    const UndistortResult<Scalar> u = camera.undistort(edge_px[i]);
    scratch[i] = u.converged ? u.normalized : Vec2::Constant(std::numeric_limits<Scalar>::quiet_NaN());
  }
  return fit_ellipse<Scalar>(Span<const Vec2>(scratch.data(), scratch.size()));
}

/// Fronto-parallel ("pinhole radius") estimate: depth Z = f̄·R / r with f̄ = (fx + fy)/2, the
/// centre back-projected from the undistorted pixel centre at that depth. False when r ≤ 0 or the
/// pixel does not undistort.
template <typename Scalar>
bool circle_center_from_pixel_radius(const PinholeCamera<Scalar>& camera, const Eigen::Matrix<Scalar, 2, 1>& center_px,
                                     Scalar radius_px, Scalar radius_m, Eigen::Matrix<Scalar, 3, 1>& center_cam) {
  if (!(radius_px > Scalar(0)) || !(radius_m > Scalar(0))) return false;
  const Scalar z = camera.mean_focal() * radius_m / radius_px;
  return camera.back_project(center_px, z, center_cam);
}

}  // namespace lidarloc
