#pragma once
/// @file
/// PinholeCamera — intrinsics K (fx, fy, cx, cy; Flange Interface eq. (1)), image size and
/// Brown–Conrady distortion (distortion.hpp): projection of camera-frame points to pixels (eq.
/// (7)–(10)), iterative undistortion of pixels, back-projection to rays and to points at a given
/// depth.
///
/// Frames and units: camera frame x right, y down, z along the optical axis (metres); pixels u
/// right, v down, with the centre of pixel (0, 0) at u = v = 0 (OpenCV's convention). A pixel is
/// in the image when 0 ≤ u < width and 0 ≤ v < height (the paper's 0 ≤ u ≤ 1280, 0 ≤ v ≤ 720).
///
/// Undistortion inverts x_d = distort(x) by Newton's method on the 2×2 Jacobian, started at x_d:
/// quadratic convergence, 3–5 iterations for usual lenses (OpenCV's fixed-point iteration needs
/// 5–20 and can stall on strong distortion). It refuses to leave the monotonic region of the
/// model (BrownConrady::fold_radius2) and says whether it converged.
///
/// Heap: none. Thread safety: value type; const functions are pure.
/// Reference (Flange Interface): "Robust Localization of Flange Interface for LNG Tanker Loading
///   and Unloading Under Variable Illumination: a Fusion Approach of Monocular Vision and LiDAR".

#include <cmath>
#include <cstdint>
#include <limits>

#include <Eigen/Core>
#include <Eigen/LU>

#include "lidarloc/camera/distortion.hpp"
#include "lidarloc/core/result.hpp"

namespace lidarloc {

struct UndistortParams {
  std::uint32_t max_iterations = 20;  ///< Newton iterations (≥ 1)
  /// Stop when the re-distorted point is within this many pixels of the input. The floor is the
  /// Scalar's resolution (≈ 1e-4 px for float at f ≈ 1400).
  double tolerance_px = 1e-6;

  const char* invalid_reason() const {
    if (max_iterations < 1) return "UndistortParams.max_iterations must be >= 1";
    if (!(tolerance_px > 0.0) || !std::isfinite(tolerance_px)) return "UndistortParams.tolerance_px must be > 0";
    return nullptr;
  }
};

template <typename Scalar>
struct UndistortResult {
  Eigen::Matrix<Scalar, 2, 1> normalized = Eigen::Matrix<Scalar, 2, 1>::Zero();  ///< ideal (X/Z, Y/Z)
  bool converged = false;
  std::uint32_t iterations = 0;
  Scalar residual_px = 0;  ///< |distort(normalized) − input| in pixels
};

template <typename Scalar>
struct PinholeCamera {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Mat3 = Eigen::Matrix<Scalar, 3, 3>;

  Scalar fx = 1, fy = 1;  ///< focal lengths, pixels
  Scalar cx = 0, cy = 0;  ///< principal point, pixels
  std::uint32_t width = 0, height = 0;  ///< image size, pixels
  BrownConrady<Scalar> distortion;

  /// The paper's Logitech C270 at 1280 × 720 (eq. (2)); no distortion coefficients are printed.
  static PinholeCamera paper_c270() {
    PinholeCamera c;
    c.fx = Scalar(1430.53);
    c.fy = Scalar(1430.67);
    c.cx = Scalar(641.6);
    c.cy = Scalar(346.85);
    c.width = 1280;
    c.height = 720;
    return c;
  }

  const char* invalid_reason() const {
    if (!(fx > 0) || !std::isfinite(fx)) return "PinholeCamera.fx must be > 0 and finite";
    if (!(fy > 0) || !std::isfinite(fy)) return "PinholeCamera.fy must be > 0 and finite";
    if (!std::isfinite(cx) || !std::isfinite(cy)) return "PinholeCamera.cx/cy must be finite";
    if (width == 0 || height == 0) return "PinholeCamera.width/height must be > 0";
    if (!distortion.all_finite()) return "PinholeCamera.distortion coefficients must be finite";
    return nullptr;
  }

  Mat3 K() const {
    Mat3 k;
    k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
    return k;
  }
  Scalar mean_focal() const { return Scalar(0.5) * (fx + fy); }

  /// Pixel of an ideal normalized point (distortion applied). Eq. (9)–(10).
  Vec2 pixel_from_normalized(const Vec2& xn) const {
    const Vec2 xd = distortion.distort(xn);
    return {fx * xd.x() + cx, fy * xd.y() + cy};
  }
  /// Pixel of an ideal normalized point with no distortion (the undistorted image).
  Vec2 ideal_pixel_from_normalized(const Vec2& xn) const { return {fx * xn.x() + cx, fy * xn.y() + cy}; }
  /// Distorted normalized coordinates of a pixel (K⁻¹ only).
  Vec2 distorted_normalized_from_pixel(const Vec2& px) const { return {(px.x() - cx) / fx, (px.y() - cy) / fy}; }

  /// Projects p_cam (camera frame); false when it is not in front of the camera (z ≤ 0) or where
  /// the radial distortion is not increasing (d(rρ)/dr ≤ 0: a point past the fold, whose pixel
  /// would be meaningless). Eq. (7)–(10). `fold_radius2` (from distortion.fold_radius2(), cached by
  /// the caller) makes the test exact for models whose derivative changes sign more than once.
  bool project(const Vec3& p_cam, Vec2& px, Scalar fold_radius2 = std::numeric_limits<Scalar>::infinity()) const {
    if (!(p_cam.z() > Scalar(0)) || !p_cam.allFinite()) return false;
    const Vec2 xn(p_cam.x() / p_cam.z(), p_cam.y() / p_cam.z());
    const Scalar s = xn.squaredNorm();
    const BrownConrady<Scalar>& d = distortion;
    const Scalar slope = Scalar(1) + s * (Scalar(3) * d.k1 + s * (Scalar(5) * d.k2 + s * Scalar(7) * d.k3));
    if (!(slope > Scalar(0)) || !(s < fold_radius2)) return false;
    px = pixel_from_normalized(xn);
    return true;
  }

  /// Ideal normalized coordinates of a pixel: Newton iteration on distort(x) = K⁻¹ px.
  UndistortResult<Scalar> undistort(const Vec2& px, const UndistortParams& params = {}) const {
    UndistortResult<Scalar> out;
    const Vec2 xd = distorted_normalized_from_pixel(px);
    out.normalized = xd;
    if (!xd.allFinite() || params.invalid_reason()) return out;
    if (distortion.is_zero()) {
      out.converged = true;
      return out;
    }
    const Scalar fold = distortion.fold_radius2();
    const Scalar fmax = fx > fy ? fx : fy;
    Vec2 x = xd;
    for (std::uint32_t it = 0; it <= params.max_iterations; ++it) {
      const Vec2 f = distortion.distort(x) - xd;
      const Vec2 f_px(f.x() * fx, f.y() * fy);
      out.residual_px = f_px.norm();
      out.normalized = x;
      out.iterations = it;
      const Scalar floor = Scalar(4) * std::numeric_limits<Scalar>::epsilon() * (Scalar(1) + x.norm()) * fmax;
      if (out.residual_px <= Scalar(params.tolerance_px) || out.residual_px <= floor) {
        out.converged = true;
        return out;
      }
      if (it == params.max_iterations) break;
      const Eigen::Matrix<Scalar, 2, 2> j = distortion.jacobian(x);
      const Scalar det = j.determinant();
      if (!(det > Scalar(0))) break;  // left the monotonic region: no unique inverse
      const Vec2 xn = x - j.inverse() * f;
      if (!xn.allFinite() || !(xn.squaredNorm() < fold)) break;
      x = xn;
    }
    return out;
  }

  /// Undistorted pixel (ideal pinhole image) of a distorted pixel.
  Vec2 undistort_pixel(const Vec2& px, const UndistortParams& params = {}) const {
    return ideal_pixel_from_normalized(undistort(px, params).normalized);
  }

  /// Unit ray (camera frame) through pixel px; false when undistortion did not converge.
  bool ray(const Vec2& px, Vec3& direction, const UndistortParams& params = {}) const {
    const UndistortResult<Scalar> u = undistort(px, params);
    if (!u.converged) return false;
    direction = Vec3(u.normalized.x(), u.normalized.y(), Scalar(1)).normalized();
    return true;
  }

  /// The camera-frame point at depth z = depth (> 0) seen at pixel px (eq. (10) inverted).
  bool back_project(const Vec2& px, Scalar depth, Vec3& p_cam, const UndistortParams& params = {}) const {
    if (!(depth > Scalar(0))) return false;
    const UndistortResult<Scalar> u = undistort(px, params);
    if (!u.converged) return false;
    p_cam = Vec3(u.normalized.x() * depth, u.normalized.y() * depth, depth);
    return true;
  }

  bool in_image(const Vec2& px, Scalar margin_px = 0) const {
    return px.x() >= margin_px && px.y() >= margin_px && px.x() < Scalar(width) - margin_px &&
           px.y() < Scalar(height) - margin_px;
  }

  template <typename T>
  PinholeCamera<T> cast() const {
    PinholeCamera<T> c;
    c.fx = T(fx);
    c.fy = T(fy);
    c.cx = T(cx);
    c.cy = T(cy);
    c.width = width;
    c.height = height;
    c.distortion = distortion.template cast<T>();
    return c;
  }
};

}  // namespace lidarloc
