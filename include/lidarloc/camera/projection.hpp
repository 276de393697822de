#pragma once
/// @file
/// LidarCameraProjector — projects LiDAR points (a PointView, optionally an index subset) into a
/// camera image: p_cam = R p_lidar + t, then the pinhole + Brown–Conrady model (Flange Interface
/// eq. (6)–(11)), keeping the points that pass the paper's filters: image bounds (0 ≤ u < width,
/// 0 ≤ v < height) and the depth window z_cam ∈ [min_depth_m, max_depth_m] ([1.0, 2.5] m).
///
/// Speed: the camera's field of view is precomputed as a box in normalized coordinates (the
/// undistorted image border, widened a little), so most points are rejected after the rigid
/// transform with three comparisons and no division; only candidates get the distortion
/// polynomial. Points past the distortion model's fold radius are rejected (they would wrap into
/// the image).
///
/// Protocol: the window (ProjectionParams) at construction, the camera and extrinsics by
/// set_camera(); `project(view[, subset])` returns a ProjectionResult by value and the kept points
/// are `projected()` (structure of arrays: the view index, the pixel, the camera-frame point)
/// until the next call.
/// Heap: the projected points' buffers grow to the largest frame, then no allocation.
/// Thread safety: one projector per thread for project(); project_point() is const and pure.
/// Reference (Flange Interface): "Robust Localization of Flange Interface for LNG Tanker Loading
///   and Unloading Under Variable Illumination: a Fusion Approach of Monocular Vision and LiDAR".

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/camera/extrinsics.hpp"
#include "lidarloc/camera/pinhole_camera.hpp"
#include "lidarloc/core/enum.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/rigid3.hpp"
#include "lidarloc/core/span.hpp"

namespace lidarloc {

struct ProjectionParams {
  double min_depth_m = 1.0;    ///< keep z_cam ≥ this (paper §2.1: 1.0 m)
  double max_depth_m = 2.5;    ///< keep z_cam ≤ this (paper §2.1: 2.5 m)
  bool image_bounds = true;    ///< keep only pixels inside the image
  double image_margin_px = 0;  ///< > 0 shrinks the image by this on every side; < 0 widens it

  const char* invalid_reason() const {
    if (!(min_depth_m > 0.0) || !std::isfinite(min_depth_m)) return "ProjectionParams.min_depth_m must be > 0";
    if (!(max_depth_m >= min_depth_m)) return "ProjectionParams.max_depth_m must be >= min_depth_m";
    if (!std::isfinite(image_margin_px)) return "ProjectionParams.image_margin_px must be finite";
    return nullptr;
  }
};

#define LIDARLOC_PROJECTION_STATUS(X)                                                         \
  X(ok)                                                                                       \
  X(invalid_params) /* the ProjectionParams are invalid (the reason names the field) */       \
  X(no_camera)      /* set_camera() was not called, or refused the camera or extrinsics */
LIDARLOC_ENUM(ProjectionStatus, std::uint8_t, LIDARLOC_PROJECTION_STATUS)

/// One project() call: its status and why the input points were dropped (the counts sum to
/// `input` with `projected`).
struct ProjectionResult {
  ProjectionStatus status = ProjectionStatus::ok;
  const char* reason = "";         ///< static text; "" when ok
  std::size_t input = 0;
  std::size_t non_finite = 0;
  std::size_t outside_depth = 0;   ///< z_cam outside the window (including behind the camera)
  std::size_t outside_image = 0;   ///< outside the field of view or the image bounds
  std::size_t projected = 0;

  bool ok() const { return status == ProjectionStatus::ok; }
};

/// Projected points, structure of arrays; entry k is view point index[k].
template <typename Scalar>
struct ProjectedPoints {
  std::vector<std::uint32_t> index;
  std::vector<Eigen::Matrix<Scalar, 2, 1>> pixel;  ///< (u, v), distorted image
  std::vector<Eigen::Matrix<Scalar, 3, 1>> p_cam;  ///< camera frame, metres

  std::size_t size() const { return index.size(); }
  bool empty() const { return index.empty(); }
  void clear() {
    index.clear();
    pixel.clear();
    p_cam.clear();
  }
  void reserve(std::size_t n) {
    index.reserve(n);
    pixel.reserve(n);
    p_cam.reserve(n);
  }
};

template <typename Scalar>
class LidarCameraProjector {
 public:
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Mat3 = Eigen::Matrix<Scalar, 3, 3>;

  explicit LidarCameraProjector(const ProjectionParams& params = {}) { set_params(params); }
  LidarCameraProjector(const PinholeCamera<Scalar>& camera, const Rigid3<Scalar>& T_cam_lidar,
                       const ProjectionParams& params = {}) {
    set_params(params);
    set_camera(camera, T_cam_lidar);
  }

  /// Replaces and re-validates the window and bounds.
  void set_params(const ProjectionParams& params) {
    params_ = params;
    invalid_ = params_.invalid_reason();
  }
  const ProjectionParams& params() const { return params_; }

  /// Sets the camera and the extrinsics and precomputes the field-of-view box. An invalid camera
  /// or extrinsics is reported here (with the deviation, for extrinsics); project() then returns
  /// no_camera.
  Status set_camera(const PinholeCamera<Scalar>& camera, const Rigid3<Scalar>& T_cam_lidar) {
    camera_ = camera;
    T_ = T_cam_lidar;
    status_ = validate(camera);
    if (status_.ok()) status_ = validate_extrinsics(T_cam_lidar, std::is_same<Scalar, float>::value ? 1e-3 : 1e-6);
    if (!status_.ok()) return status_;
    R_ = T_cam_lidar.linear();
    t_ = T_cam_lidar.translation();
    fold2_ = camera.distortion.fold_radius2();
    compute_fov_box();
    return status_;
  }

  const Status& status() const { return status_; }
  const PinholeCamera<Scalar>& camera() const { return camera_; }
  const Rigid3<Scalar>& T_cam_lidar() const { return T_; }
  /// Squared fold radius of the distortion model (cached).
  Scalar fold_radius2() const { return fold2_; }

  /// One LiDAR point → pixel; false when behind the camera or past the fold (no window/bounds).
  bool project_point(const Vec3& p_lidar, Vec2& px, Vec3* p_cam = nullptr) const {
    if (!status_.ok()) return false;
    const Vec3 pc = R_ * p_lidar + t_;
    if (p_cam) *p_cam = pc;
    return camera_.project(pc, px, fold2_);
  }

  /// Projects every point of the view that passes the filters into projected().
  ProjectionResult project(const PointView& cloud) { return run(cloud, nullptr, cloud.size()); }
  /// The same over the points `subset` of the view.
  ProjectionResult project(const PointView& cloud, IndexSpan subset) {
    return run(cloud, subset.data(), subset.size());
  }
  /// The points the last project() kept, valid until the next call.
  const ProjectedPoints<Scalar>& projected() const { return projected_; }

 private:
  void compute_fov_box() {
    // The undistorted image border bounds the normalized coordinates of every in-image pixel
    // (for monotonic distortion); sample it densely, then widen by 2 % for the samples' gaps.
    const Scalar w = Scalar(camera_.width), h = Scalar(camera_.height);
    Scalar x0 = std::numeric_limits<Scalar>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
    bool ok = true;
    const int steps = 64;
    auto visit = [&](Scalar u, Scalar v) {
      const UndistortResult<Scalar> r = camera_.undistort(Vec2(u, v));
      if (!r.converged) {
        ok = false;
        return;
      }
      x0 = std::min(x0, r.normalized.x());
      x1 = std::max(x1, r.normalized.x());
      y0 = std::min(y0, r.normalized.y());
      y1 = std::max(y1, r.normalized.y());
    };
    for (int s = 0; s <= steps; ++s) {
      const Scalar f = Scalar(s) / Scalar(steps);
      visit(f * w, Scalar(0));
      visit(f * w, h);
      visit(Scalar(0), f * h);
      visit(w, f * h);
    }
    if (!ok || !(x1 > x0) || !(y1 > y0)) {
      // Strong distortion at the border: fall back to the fold circle (or a 160° field of view).
      const Scalar r = std::isfinite(fold2_) ? std::sqrt(fold2_) : Scalar(6);
      x0 = y0 = -r;
      x1 = y1 = r;
    } else {
      const Scalar mx = Scalar(0.02) * (x1 - x0), my = Scalar(0.02) * (y1 - y0);
      x0 -= mx;
      x1 += mx;
      y0 -= my;
      y1 += my;
    }
    box_ = {x0, x1, y0, y1};
  }

  ProjectionResult run(const PointView& cloud, const std::uint32_t* idx, std::size_t n) {
    ProjectionResult st;
    ProjectedPoints<Scalar>& out = projected_;
    const ProjectionParams& params = params_;
    out.clear();
    st.input = n;
    if (invalid_) {
      st.status = ProjectionStatus::invalid_params;
      st.reason = invalid_;
      return st;
    }
    if (!status_.ok()) {
      st.status = ProjectionStatus::no_camera;
      st.reason = "no valid camera (see set_camera())";
      return st;
    }
    if (n == 0 || cloud.empty()) return st;
    const Scalar zmin = Scalar(params.min_depth_m), zmax = Scalar(params.max_depth_m);
    const Scalar margin = Scalar(params.image_margin_px);
    const Scalar u_hi = Scalar(camera_.width) - margin, v_hi = Scalar(camera_.height) - margin;
    const bool bounds = params.image_bounds;
    const Mat3 R = R_;
    const Vec3 t = t_;
    const BrownConrady<Scalar>& d = camera_.distortion;
    const Scalar fx = camera_.fx, fy = camera_.fy, cx = camera_.cx, cy = camera_.cy;
    visit_xyz(cloud, [&](const auto& acc) {
      for (std::size_t k = 0; k < n; ++k) {
        const std::size_t i = idx ? std::size_t(idx[k]) : k;
        LIDARLOC_ASSERT(i < cloud.size(), "point index out of range");
        const Vec3 p = acc.template operator[]<Scalar>(i);
        if (!p.allFinite()) {
          ++st.non_finite;
          continue;
        }
        const Vec3 pc = R * p + t;
        const Scalar z = pc.z();
        if (!(z >= zmin && z <= zmax) || !(z > Scalar(0))) {
          ++st.outside_depth;
          continue;
        }
        // Field-of-view box in normalized coordinates, tested without dividing (z > 0).
        if (bounds && (pc.x() < box_.x0 * z || pc.x() > box_.x1 * z || pc.y() < box_.y0 * z || pc.y() > box_.y1 * z)) {
          ++st.outside_image;
          continue;
        }
        const Scalar inv_z = Scalar(1) / z;
        const Vec2 xn(pc.x() * inv_z, pc.y() * inv_z);
        const Scalar s = xn.squaredNorm();
        const Scalar slope = Scalar(1) + s * (Scalar(3) * d.k1 + s * (Scalar(5) * d.k2 + s * Scalar(7) * d.k3));
        if (!(s < fold2_) || !(slope > Scalar(0))) {
          ++st.outside_image;
          continue;
        }
        const Vec2 xd = d.distort(xn);
        const Vec2 px(fx * xd.x() + cx, fy * xd.y() + cy);
        if (bounds && !(px.x() >= margin && px.y() >= margin && px.x() < u_hi && px.y() < v_hi)) {
          ++st.outside_image;
          continue;
        }
        out.index.push_back(std::uint32_t(i));
        out.pixel.push_back(px);
        out.p_cam.push_back(pc);
      }
    });
    st.projected = out.size();
    return st;
  }

  struct Box {
    Scalar x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  };

  ProjectionParams params_;
  const char* invalid_ = nullptr;  // params_.invalid_reason()
  ProjectedPoints<Scalar> projected_;
  PinholeCamera<Scalar> camera_;
  Rigid3<Scalar> T_ = Rigid3<Scalar>::Identity();
  Mat3 R_ = Mat3::Identity();
  Vec3 t_ = Vec3::Zero();
  Scalar fold2_ = std::numeric_limits<Scalar>::infinity();
  Box box_;
  Status status_{ErrorCode::invalid_argument, "LidarCameraProjector: no camera set"};
};

using LidarCameraProjectorf = LidarCameraProjector<float>;
using LidarCameraProjectord = LidarCameraProjector<double>;

}  // namespace lidarloc
