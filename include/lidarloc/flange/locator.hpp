#pragma once
/// @file
/// FlangeLocator — 3D centre of a flange from a LiDAR frame and the circles an image detector
/// found (paper 003 §3.5, Algorithm 1):
///  1. project the frame into the camera (eq. (5)–(11));
///  2. candidate circles → left/right flange pixel centres (candidates.hpp: radius filter,
///     groups judged by the LiDAR face test (face_test.hpp: a planar annulus at the depth the pixel
///     radius implies), K-means k = 2, weighted centre eq. (20)); the target is the right flange
///     (larger u) by default, as in the paper;
///  3. ROI: projected points within R_pixel = 60 px of the target's centre with camera depth in
///     [1.0, 2.5] m (§3.5.2, eq. (21));
///  4. RANSAC plane on the ROI, 0.01 m (§3.5.3);
///  5. the centre, by one of four methods (`FlangeFitMethod`):
///     - `paper`: the paper's Step 5 — plane inliers projected orthogonally to the plane, in-plane
///       basis (eq. (23)), circle of the known outer radius fitted to them (eq. (24)), back-
///       projection (eq. (25)). Kept to measure the paper's method; note that a face fills an
///       annulus, so a circle of the outer radius has no natural fit to its points (the study in
///       docs/algorithms/flange.md shows the cost: centimetre errors);
///     - `camera_ray`: the camera's ray through the detected centre (corrected for the
///       perspective offset of an ellipse's centre) meets the LiDAR plane;
///     - `rim`: LiDAR only — the joint plane + circle fit of joint_fit.hpp to the face points and
///       the rim points (rim.hpp) of the outer edge and the hole, radii known;
///     - `fused` (default): the same joint fit with the camera centre as a third measurement.
///     For rim/fused the face is then gated to the annulus round the first solution (removes the
///     flange's own side wall and bore, which are within the range noise of the plane at oblique
///     views) and the fit is repeated.
///  6. checks that never let a wrong centre out: a single scanline across the face leaves the tilt
///     about it ambiguous (the fused fit is run from both sides; mirror solutions farther apart
///     than `max_ambiguity_m` → `ambiguous`), the centre's σ from the fit's information must be
///     below `max_center_sigma_m`, and a LiDAR-only centre must project near the camera's.
///
/// Frames: the cloud in the LiDAR frame (REP-103, sensor at the origin); results in the camera
/// frame (x right, y down, z optical axis) and the LiDAR frame; metres.
///
/// Heap: the locator owns every buffer (projection, ROI, RANSAC workspace, rims, candidate
/// selector); after warm-up, a frame of the same size allocates nothing. Thread safety: one
/// locator per thread.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lidarloc/camera/circle_pose.hpp"
#include "lidarloc/camera/extrinsics.hpp"
#include "lidarloc/camera/pinhole_camera.hpp"
#include "lidarloc/camera/projection.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/rigid3.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/flange/candidates.hpp"
#include "lidarloc/flange/detail/robust_line.hpp"
#include "lidarloc/flange/flange_geometry.hpp"
#include "lidarloc/flange/joint_fit.hpp"
#include "lidarloc/flange/rim.hpp"
#include "lidarloc/geometry/circle.hpp"
#include "lidarloc/geometry/line.hpp"
#include "lidarloc/geometry/plane.hpp"
#include "lidarloc/geometry/plane_ransac.hpp"

namespace lidarloc {

enum class FlangeFitMethod : std::uint8_t { paper, camera_ray, rim, fused };

inline const char* to_string(FlangeFitMethod m) {
  switch (m) {
    case FlangeFitMethod::paper: return "paper";
    case FlangeFitMethod::camera_ray: return "camera_ray";
    case FlangeFitMethod::rim: return "rim";
    case FlangeFitMethod::fused: return "fused";
  }
  return "unknown";
}

enum class FlangeTarget : std::uint8_t { right, left };

enum class FlangeStatus : std::uint8_t {
  ok,
  invalid_params,
  no_camera,            ///< set_camera() was not called or failed
  no_candidates,        ///< the detector found no circle
  no_flange_circle,     ///< no candidate has a flange's size / LiDAR support
  one_flange,           ///< only one flange in view: left and right cannot be told apart
  too_few_roi_points,   ///< the ROI holds fewer than min_roi_points LiDAR points
  plane_failed,         ///< no plane in the ROI
  too_few_face_points,
  too_few_rim_points,
  single_scanline,      ///< one scanline across the face and no camera term to fix the tilt
  ambiguous,            ///< one scanline: two mirror solutions too far apart to choose
  fit_failed,
  poorly_constrained,   ///< the centre's σ exceeds max_center_sigma_m
  inconsistent,         ///< LiDAR centre and camera centre disagree
};

inline const char* to_string(FlangeStatus s) {
  switch (s) {
    case FlangeStatus::ok: return "ok";
    case FlangeStatus::invalid_params: return "invalid_params";
    case FlangeStatus::no_camera: return "no_camera";
    case FlangeStatus::no_candidates: return "no_candidates";
    case FlangeStatus::no_flange_circle: return "no_flange_circle";
    case FlangeStatus::one_flange: return "one_flange";
    case FlangeStatus::too_few_roi_points: return "too_few_roi_points";
    case FlangeStatus::plane_failed: return "plane_failed";
    case FlangeStatus::too_few_face_points: return "too_few_face_points";
    case FlangeStatus::too_few_rim_points: return "too_few_rim_points";
    case FlangeStatus::single_scanline: return "single_scanline";
    case FlangeStatus::ambiguous: return "ambiguous";
    case FlangeStatus::fit_failed: return "fit_failed";
    case FlangeStatus::poorly_constrained: return "poorly_constrained";
    case FlangeStatus::inconsistent: return "inconsistent";
  }
  return "unknown";
}

struct FlangeLocatorParams {
  /// Candidate stage; its face_test.range_sigma_m and ring_gap_rad are overwritten with
  /// fit.range_sigma_m and rim.ring_gap_rad.
  FlangeCandidateParams candidates;
  FlangeTarget target = FlangeTarget::right;
  FlangeFitMethod method = FlangeFitMethod::fused;
  /// ROI depth window (camera z) and image bounds (paper §2.1, §3.5.2: [1.0, 2.5] m).
  ProjectionParams roi_window{};
  double roi_radius_px = 60.0;         ///< paper §3.5.2
  double roi_radius_outer_radii = 0.0; ///< > 0: ROI radius = this × the outer pixel radius instead
  std::size_t min_roi_points = 5;
  PlaneRansacParams plane = paper_plane();  ///< RANSAC on the ROI: 0.01 m (paper §3.5.3)
  double face_band_sigmas = 3.0;       ///< rim/fused: face = within this × range σ of the plane
  double rim_search_outer_radii = 1.6; ///< rim/fused: points within this × outer pixel radius
  double rim_min_depth_m = 0.2;        ///< projected depth window for rims: [this, roi max + margin]
  double rim_depth_margin_m = 1.0;
  RimParams rim{};                     ///< face_threshold_m is overwritten by the face band
  double gate_margin_m = 0.0;          ///< annulus gate: [R_hole − this, R_outer + this] (see flange.md)
  FlangeFitParams fit{};
  bool perspective_correction = true;
  double max_center_sigma_m = 0.02;
  double max_ambiguity_m = 0.01;
  /// When one scanline crosses the face: prior σ on the face's tilt from vertical (LiDAR frame),
  /// the paper's rig (§4.1, upright flanges seen near-frontally). 0 = no prior (the fit must then
  /// resolve the tilt from the rim and camera alone, and usually reports ambiguous).
  double single_scanline_tilt_sigma_rad = 0.17;
  double max_image_disagreement_outer_radii = 0.5;
  double max_normalized_rms = 3.0;     ///< whitened RMS of face / rim residuals above this → inconsistent
  std::size_t min_rim_points = 3;
  /// The face must end at the outer radius: LiDAR points within the face band of the fitted plane
  /// at in-plane radius [R_outer + outside_margin_m, outside_outer_radii · R_outer]
  /// mean the plane goes on (a wall or a board seen through a spurious circle, where the annulus
  /// gate would otherwise manufacture rims at exactly R_outer). More than
  /// max(outside_min_points, outside_max_share × face points) → `inconsistent`.
  double outside_margin_m = 0.025;  ///< beyond the side wall's reach at 45° (20 mm flange)
  double outside_outer_radii = 2.0;
  std::size_t outside_min_points = 4;
  /// One scanline across the face: fewer face points in the fit than this → poorly_constrained
  /// (the line's direction, hence the face's yaw, is then left to the range noise).
  std::size_t min_single_scanline_face_points = 6;
  double outside_max_share = 0.25;
  bool clamp_depth_to_roi = false;     ///< paper Alg. 1 step 44 (camera z into the ROI's range)

  static PlaneRansacParams paper_plane() {
    PlaneRansacParams p;
    p.ransac.threshold = 0.01;
    p.ransac.max_iterations = 300;
    p.ransac.min_inliers = 3;
    p.ransac.seed = 0x0F1A46E5ULL;
    return p;
  }

  const char* first_invalid_field() const {
    if (const char* bad = candidates.first_invalid_field()) return bad;
    if (const char* bad = roi_window.first_invalid_field()) return bad;
    if (!(roi_radius_px > 0.0)) return "FlangeLocatorParams::roi_radius_px must be > 0";
    if (!(roi_radius_outer_radii >= 0.0)) return "FlangeLocatorParams::roi_radius_outer_radii must be >= 0";
    if (min_roi_points < 3) return "FlangeLocatorParams::min_roi_points must be >= 3";
    if (const char* bad = plane.first_invalid_field()) return bad;
    if (!(face_band_sigmas > 0.0)) return "FlangeLocatorParams::face_band_sigmas must be > 0";
    if (!(rim_search_outer_radii > 1.0)) return "FlangeLocatorParams::rim_search_outer_radii must be > 1";
    if (!(rim_min_depth_m > 0.0) || !(rim_depth_margin_m >= 0.0)) return "FlangeLocatorParams::rim depth window is invalid";
    if (!(gate_margin_m >= 0.0)) return "FlangeLocatorParams::gate_margin_m must be >= 0";
    if (const char* bad = fit.first_invalid_field()) return bad;
    if (!(max_center_sigma_m > 0.0)) return "FlangeLocatorParams::max_center_sigma_m must be > 0";
    if (!(max_ambiguity_m > 0.0)) return "FlangeLocatorParams::max_ambiguity_m must be > 0";
    if (!(max_image_disagreement_outer_radii > 0.0)) return "FlangeLocatorParams::max_image_disagreement_outer_radii must be > 0";
    if (!(max_normalized_rms > 0.0)) return "FlangeLocatorParams::max_normalized_rms must be > 0";
    if (!(outside_margin_m >= 0.0) || !(outside_max_share >= 0.0) || !(outside_outer_radii > 1.0)) return "FlangeLocatorParams::outside_margin_m / outside_max_share must be >= 0";
    if (min_rim_points < 1) return "FlangeLocatorParams::min_rim_points must be >= 1";
    RimParams r = rim;
    r.face_threshold_m = 1.0;
    return r.first_invalid_field();
  }
  Status validate() const {
    const char* bad = first_invalid_field();
    return bad ? Status(ErrorCode::invalid_argument, bad) : Status::success();
  }
};

struct FlangeLocation {
  FlangeStatus status = FlangeStatus::no_camera;
  const char* reason = "no camera";
  bool found() const { return status == FlangeStatus::ok; }

  FlangeFitMethod method = FlangeFitMethod::fused;
  CandidateStatus candidate_status = CandidateStatus::no_candidates;
  bool has_left = false, has_right = false;
  Eigen::Vector2d left_px = Eigen::Vector2d::Zero(), right_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d target_px = Eigen::Vector2d::Zero();  ///< the located flange's pixel centre
  double outer_radius_px = 0;                            ///< its expected outer pixel radius

  Eigen::Vector3d center_cam = Eigen::Vector3d::Zero();
  Eigen::Vector3d center_lidar = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_cam = -Eigen::Vector3d::UnitZ();  ///< toward the camera
  Eigen::Vector3d normal_lidar = -Eigen::Vector3d::UnitX();  ///< toward the LiDAR
  Eigen::Matrix3d center_covariance_cam = Eigen::Matrix3d::Zero();  ///< rim/fused: from the fit
  double radius_m = 0;                 ///< the known outer radius used
  double free_radius_m = std::numeric_limits<double>::quiet_NaN();       ///< diagnostic: outer rim, free radius
  double free_hole_radius_m = std::numeric_limits<double>::quiet_NaN();  ///< diagnostic: hole rim, free radius

  std::size_t roi_points = 0;
  std::size_t plane_inliers = 0;  ///< RANSAC inliers in the ROI
  std::size_t inliers = 0;        ///< points of the face the centre was fitted to
  std::size_t rim_points = 0, outer_rim_points = 0, inner_rim_points = 0;
  std::size_t rings = 0;          ///< scanlines across the face
  double face_rms_m = 0, rim_rms_m = 0;
  std::uint32_t iterations = 0;
};

template <typename Scalar = float>
class FlangeLocator {
 public:
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;

  explicit FlangeLocator(const FlangeLocatorParams& params = {}) { set_params(params); }

  Status set_params(const FlangeLocatorParams& params) {
    params_ = params;
    candidate_params_ = params.candidates;
    candidate_params_.face_test.range_sigma_m = params.fit.range_sigma_m;
    candidate_params_.face_test.ring_gap_rad = params.rim.ring_gap_rad;
    params_status_ = params.validate();
    return params_status_;
  }
  const FlangeLocatorParams& params() const { return params_; }

  /// Camera intrinsics/distortion and LiDAR → camera extrinsics (p_cam = R p_lidar + t).
  Status set_camera(const PinholeCamera<double>& camera, const Rigid3d& T_cam_lidar) {
    camera_ = camera;
    T_cam_lidar_ = T_cam_lidar;
    T_lidar_cam_ = T_cam_lidar.inverse();
    Rigid3<Scalar> Ts = Rigid3<Scalar>::Identity();
    Ts.linear() = T_cam_lidar.linear().cast<Scalar>();
    Ts.translation() = T_cam_lidar.translation().cast<Scalar>();
    camera_status_ = projector_.set_camera(camera.template cast<Scalar>(), Ts);
    face_test_.set_camera(camera, T_cam_lidar);
    return camera_status_;
  }

  /// Locates the target flange. The result stays valid until the next call.
  const FlangeLocation& locate(const PointView& cloud, Span<const CircleCandidate> candidates) {
    FlangeLocation& r = result_;
    r = FlangeLocation{};
    r.method = params_.method;
    cloud_ = cloud;
    r.radius_m = params_.candidates.geometry.outer_radius_m();
    roi_.clear();
    wide_.clear();
    wide_k_.clear();
    interior_.clear();
    face_.clear();
    rims_.clear();
    rim_stats_ = RimStats{};
    if (!params_status_.ok()) return fail(FlangeStatus::invalid_params, params_status_.message().c_str());
    if (!camera_status_.ok()) return fail(FlangeStatus::no_camera, "no valid camera (set_camera)");

    // 1. Projection (a window wide enough for the rim stage; the ROI applies the paper's).
    ProjectionParams pw = params_.roi_window;
    pw.min_depth_m = std::min(params_.rim_min_depth_m, params_.roi_window.min_depth_m);
    pw.max_depth_m = params_.roi_window.max_depth_m + params_.rim_depth_margin_m;
    projector_.project(cloud, pw, projected_);

    // 2. Candidates.
    const PinholeCamera<Scalar>& cam_s = projector_.camera();
    face_test_.set_frame(cloud, projected_);
    const FlangeCandidateResult& cr = selector_.select(candidates, candidate_params_, &cam_s, &projected_, &face_test_);
    r.candidate_status = cr.status;
    if (cr.count == 2) {
      r.has_left = r.has_right = true;
      r.left_px = cr.flanges[0].pixel;
      r.right_px = cr.flanges[1].pixel;
    }
    switch (cr.status) {
      case CandidateStatus::ok: break;
      case CandidateStatus::invalid_params: return fail(FlangeStatus::invalid_params, cr.reason);
      case CandidateStatus::no_candidates: return fail(FlangeStatus::no_candidates, "no candidate circles");
      case CandidateStatus::none_passed_filter:
        return fail(FlangeStatus::no_flange_circle, "no candidate circle has a flange's size at the LiDAR depth");
      case CandidateStatus::one_flange:
        return fail(FlangeStatus::one_flange, "only one flange in view: cannot tell left from right");
      case CandidateStatus::ambiguous:
        return fail(FlangeStatus::ambiguous, "more than two flange-like groups of circles in the image");
    }
    const FlangeImageCenter& tgt = params_.target == FlangeTarget::right ? cr.flanges[1] : cr.flanges[0];
    r.target_px = tgt.pixel;
    r.outer_radius_px = tgt.outer_radius_px;

    // 3. ROI (eq. (21) and the depth window).
    const double roi_r = params_.roi_radius_outer_radii > 0 ? params_.roi_radius_outer_radii * tgt.outer_radius_px
                                                            : params_.roi_radius_px;
    const double wide_r = params_.rim_search_outer_radii * tgt.outer_radius_px;
    const double roi_r2 = roi_r * roi_r, wide_r2 = wide_r * wide_r, interior_r2 = 0.8 * 0.8 * wide_r2;
    for (std::size_t k = 0; k < projected_.size(); ++k) {
      const double du = double(projected_.pixel[k].x()) - tgt.pixel.x();
      const double dv = double(projected_.pixel[k].y()) - tgt.pixel.y();
      const double d2 = du * du + dv * dv;
      const double z = double(projected_.p_cam[k].z());
      if (d2 <= roi_r2 && z >= params_.roi_window.min_depth_m && z <= params_.roi_window.max_depth_m)
        roi_.push_back(projected_.index[k]);
      if (d2 <= wide_r2) {
        wide_.push_back(projected_.index[k]);
        wide_k_.push_back(std::uint32_t(k));
        interior_.push_back(d2 <= interior_r2 ? 1 : 0);
      }
    }
    r.roi_points = roi_.size();
    if (roi_.size() < params_.min_roi_points) return fail(FlangeStatus::too_few_roi_points, "too few LiDAR points in the ROI");

    // 4. RANSAC plane (paper §3.5.3).
    const PlaneRansacResult<Scalar> pr = fit_plane_ransac<Scalar>(cloud, IndexSpan(roi_.data(), roi_.size()), params_.plane,
                                                                  ransac_ws_, inliers_);
    r.plane_inliers = pr.inlier_count;
    if (!pr.ok()) return fail(FlangeStatus::plane_failed, pr.reason);
    Plane<double> plane = pr.plane.template cast<double>().oriented_toward(Eigen::Vector3d::Zero());

    // The camera's measurement: ideal normalized centre, and its ray in the LiDAR frame.
    const UndistortResult<double> und = camera_.undistort(tgt.pixel);
    if (!und.converged) return fail(FlangeStatus::fit_failed, "the flange's pixel centre does not undistort");
    m_meas_ = und.normalized;
    ray_origin_ = T_lidar_cam_.translation();
    ray_dir_ = (T_lidar_cam_.linear() * Eigen::Vector3d(m_meas_.x(), m_meas_.y(), 1.0)).normalized();

    if (params_.method == FlangeFitMethod::paper) return paper_fit(cloud, plane);

    // 5. The face plane for the rim stage. The paper's 0.01 m RANSAC threshold is half the range
    // noise of a ±2 cm sensor, which leaves its plane's tilt to chance with 20–30 points; here the
    // seed is the part of the wide set on the flange in the image and at the LiDAR depth the
    // candidate stage measured, and RANSAC runs at 2σ with MSAC scoring. A single scanline fixes
    // only a line: the seed plane then contains it and faces the camera (the fit decides the tilt).
    const double sigma = params_.fit.range_sigma_m;
    double z_face = tgt.depth_m;
    if (!std::isfinite(z_face)) {
      depth_scratch_.clear();
      for (const std::uint32_t i : inliers_) depth_scratch_.push_back((T_cam_lidar_ * cloud.point<double>(i)).z());
      const auto mid = depth_scratch_.begin() + std::ptrdiff_t(depth_scratch_.size() / 2);
      std::nth_element(depth_scratch_.begin(), mid, depth_scratch_.end());
      z_face = depth_scratch_.empty() ? 0.0 : *mid;
    }
    const double slab = 1.5 * params_.candidates.geometry.outer_radius_m() + 3.0 * sigma;
    const double seed_r2 = std::pow(1.05 * tgt.outer_radius_px, 2);
    seed_.clear();
    for (std::size_t w = 0; w < wide_.size(); ++w) {
      const std::size_t k = wide_k_[w];
      const double du = double(projected_.pixel[k].x()) - tgt.pixel.x();
      const double dv = double(projected_.pixel[k].y()) - tgt.pixel.y();
      if (du * du + dv * dv <= seed_r2 && std::abs(double(projected_.p_cam[k].z()) - z_face) <= slab) seed_.push_back(wide_[w]);
    }
    if (seed_.size() < 3) return fail(FlangeStatus::too_few_face_points, "too few LiDAR points on the flange face");
    PlaneRansacParams sp = params_.plane;
    sp.ransac.threshold = 2.0 * sigma;
    sp.ransac.score = RansacScore::msac;
    const PlaneRansacResult<Scalar> spr = fit_plane_ransac<Scalar>(cloud, IndexSpan(seed_.data(), seed_.size()), sp,
                                                                   ransac_ws_, seed_inliers_);
    const std::size_t seed_rings =
        spr.ok() ? count_rings(cloud, IndexSpan(seed_inliers_.data(), seed_inliers_.size()), params_.rim.ring_gap_rad, depth_scratch_)
                 : count_rings(cloud, IndexSpan(seed_.data(), seed_.size()), params_.rim.ring_gap_rad, depth_scratch_);
    if (spr.ok() && seed_rings >= 2) {
      plane = spr.plane.template cast<double>().oriented_toward(Eigen::Vector3d::Zero());
    } else {
      Line3<double> line;
      if (!detail::robust_scanline_line(cloud, IndexSpan(seed_.data(), seed_.size()), 2.0 * sigma,
                                        0.5 * params_.candidates.geometry.outer_radius_m(), seed_inliers_, line)) return fail(FlangeStatus::too_few_face_points, "the face points do not span a line");
      const Eigen::Vector3d l = line.direction.normalized();
      const Eigen::Vector3d v = -ray_dir_;
      const Eigen::Vector3d n = v - v.dot(l) * l;
      if (!(n.norm() > 1e-6)) return fail(FlangeStatus::plane_failed, "the scanline is parallel to the camera ray");
      plane = Plane<double>::from_point_normal(line.point, n).oriented_toward(Eigen::Vector3d::Zero());
    }
    const double band = params_.face_band_sigmas * sigma;
    Eigen::Vector3d c0;
    if (!ray_plane(m_meas_, plane, c0)) return fail(FlangeStatus::fit_failed, "the camera ray misses the LiDAR plane");

    RimParams rp = params_.rim;
    rp.face_threshold_m = band;
    Plane<Scalar> plane_s = plane.template cast<Scalar>();
    // A first, generous gate round the camera's centre keeps other surfaces near the plane out.
    RimGate<Scalar> gate0;
    const double ro = params_.candidates.geometry.outer_radius_m(), rh = params_.candidates.geometry.hole_radius_m();
    const double g0 = 0.3 * ro + 0.01;
    gate0.center = c0.cast<Scalar>();
    gate0.r_min = Scalar(std::max(0.0, rh - g0));
    gate0.r_max = Scalar(ro + g0);
    RimStats rs = rim_.extract(cloud, IndexSpan(wide_.data(), wide_.size()), plane_s, rp,
                               Span<const std::uint8_t>(interior_.data(), interior_.size()), rims_, &face_, &gate0);
    if (params_.candidates.geometry.hole_radius_m() <= 0.0) drop_inner_rims();
    record_rims(rs);
    if (face_.size() < 3) return fail(FlangeStatus::too_few_face_points, "too few LiDAR points on the flange face");

    if (params_.method == FlangeFitMethod::camera_ray) return camera_ray_fit(plane, c0, rs);
    return joint_fit(cloud, plane, c0, rs);
  }

  const FlangeLocation& result() const { return result_; }
  const FlangeCandidateResult& candidates() const { return selector_.result(); }
  /// View indices of the ROI, the face points and the rim points of the last call.
  const std::vector<std::uint32_t>& roi() const { return roi_; }
  const std::vector<std::uint32_t>& face() const { return face_; }
  const std::vector<RimPoint<Scalar>>& rims() const { return rims_; }
  const ProjectedPoints<Scalar>& projected() const { return projected_; }
  /// Statistics of the last rim extraction (rim/fused/camera_ray).
  const RimStats& rim_stats() const { return rim_stats_; }

 private:
  const FlangeLocation& fail(FlangeStatus s, const char* why) {
    result_.status = s;
    result_.reason = why;
    return result_;
  }

  bool ray_plane(const Eigen::Vector2d& m, const Plane<double>& plane, Eigen::Vector3d& out) const {
    const Eigen::Vector3d d = T_lidar_cam_.linear() * Eigen::Vector3d(m.x(), m.y(), 1.0);
    const double nd = plane.normal.dot(d);
    if (!(std::abs(nd) > 1e-9)) return false;
    const double t = -plane.signed_distance(ray_origin_) / nd;
    if (!(t > 0.0)) return false;
    out = ray_origin_ + t * d;
    return true;
  }

  void drop_inner_rims() {
    rims_.erase(std::remove_if(rims_.begin(), rims_.end(), [](const RimPoint<Scalar>& p) { return p.kind == RimKind::inner; }),
                rims_.end());
  }

  void record_rims(const RimStats& rs) {
    rim_stats_ = rs;
    result_.rings = rs.rings_with_face;
    result_.rim_points = rims_.size();
    result_.outer_rim_points = result_.inner_rim_points = 0;
    for (const auto& p : rims_) (p.kind == RimKind::outer ? result_.outer_rim_points : result_.inner_rim_points)++;
  }

  FlangeCameraObservation camera_observation(bool present) const {
    FlangeCameraObservation o;
    o.present = present;
    o.center_normalized = m_meas_;
    o.sigma_normalized = params_.fit.camera_sigma_px / camera_.mean_focal();
    o.T_cam_lidar = T_cam_lidar_;
    const FlangeImageCenter& tgt = params_.target == FlangeTarget::right ? selector_.result().flanges[1]
                                                                          : selector_.result().flanges[0];
    o.outer_share = tgt.outer_weight_share;
    o.perspective_correction = params_.perspective_correction;
    return o;
  }

  /// Points of the plane beyond the outer edge (see FlangeLocatorParams::outside_margin_m): the
  /// projected points within outside_outer_radii × the outer pixel radius of the target.
  bool plane_goes_on(const Eigen::Vector3d& c, const Eigen::Vector3d& n) const {
    const double ro = params_.candidates.geometry.outer_radius_m();
    const double r0 = ro + params_.outside_margin_m, r1 = params_.outside_outer_radii * ro;
    if (!(r1 > r0)) return false;
    const double band = params_.face_band_sigmas * params_.fit.range_sigma_m;
    const double px_r2 = std::pow(1.1 * params_.outside_outer_radii * result_.outer_radius_px, 2);
    std::size_t count = 0;
    for (std::size_t k = 0; k < projected_.size(); ++k) {
      const double du = double(projected_.pixel[k].x()) - result_.target_px.x();
      const double dv = double(projected_.pixel[k].y()) - result_.target_px.y();
      if (du * du + dv * dv > px_r2) continue;
      const Eigen::Vector3d p = cloud_.point<double>(projected_.index[k]);
      const double h = n.dot(p - c);
      if (!p.allFinite() || std::abs(h) > band) continue;
      const double rho = ((p - c) - h * n).norm();
      count += rho >= r0 && rho <= r1;
    }
    const double limit = std::max(double(params_.outside_min_points), params_.outside_max_share * double(face_.size()));
    return double(count) > limit;
  }

  void finish(const Eigen::Vector3d& c_lidar, const Eigen::Vector3d& n_lidar, const Plane<double>& plane) {
    FlangeLocation& r = result_;
    r.center_lidar = c_lidar;
    r.normal_lidar = n_lidar.dot(c_lidar) > 0 ? Eigen::Vector3d(-n_lidar) : n_lidar;
    r.center_cam = T_cam_lidar_ * c_lidar;
    r.normal_cam = T_cam_lidar_.linear() * r.normal_lidar;
    if (params_.clamp_depth_to_roi && !roi_.empty()) {
      // Paper Alg. 1 step 44: the camera z of the centre into the ROI's depth range.
      double zmin = std::numeric_limits<double>::infinity(), zmax = -zmin;
      for (const std::uint32_t i : roi_) {
        const double z = (T_cam_lidar_ * cloud_.point<double>(i)).z();
        zmin = std::min(zmin, z);
        zmax = std::max(zmax, z);
      }
      r.center_cam.z() = std::min(zmax, std::max(zmin, r.center_cam.z()));
      r.center_lidar = T_lidar_cam_ * r.center_cam;
    }
    free_radii(plane);
    r.status = FlangeStatus::ok;
    r.reason = "";
  }

  /// Diagnostic free-radius circles of the outer and the hole rim in the final plane.
  void free_radii(const Plane<double>& plane) {
    const PlaneFrame<double> frame = make_plane_frame(plane, result_.center_lidar);
    for (int kind = 0; kind < 2; ++kind) {
      st_.clear();
      for (const auto& rp : rims_) {
        if ((rp.kind == RimKind::outer) != (kind == 0)) continue;
        const Eigen::Vector3d g = rp.direction.template cast<double>();
        const double ng = plane.normal.dot(g);
        if (std::abs(ng) < 1e-6) continue;
        st_.push_back(frame.to_plane((-plane.offset / ng) * g));
      }
      if (st_.size() < 4) continue;
      const CircleFitResult<double> cf = fit_circle_geometric<double>(Span<const Eigen::Vector2d>(st_.data(), st_.size()));
      if (cf.status == FitStatus::ok || cf.status == FitStatus::not_converged)
        (kind == 0 ? result_.free_radius_m : result_.free_hole_radius_m) = cf.circle.radius;
    }
  }

  const FlangeLocation& paper_fit(const PointView& cloud, const Plane<double>& plane) {
    // Eq. (23): in-plane coordinates of the plane inliers (orthogonal projection), the origin at
    // their centroid's projection (the paper's P0 = (0, 0, −d/c) is undefined for vertical planes).
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    std::size_t n = 0;
    for (const std::uint32_t i : inliers_) {
      const Eigen::Vector3d p = cloud.point<double>(i);
      if (!p.allFinite()) continue;
      centroid += p;
      ++n;
    }
    if (n < 3) return fail(FlangeStatus::too_few_face_points, "too few plane inliers");
    centroid /= double(n);
    const PlaneFrame<double> frame = make_plane_frame(plane, centroid);
    st_.clear();
    for (const std::uint32_t i : inliers_) {
      const Eigen::Vector3d p = cloud.point<double>(i);
      if (p.allFinite()) st_.push_back(frame.to_plane(p));
    }
    // Eq. (24) with r fixed to the outer radius, started at the centroid (the ROI is centred on
    // the image centre, so that is the natural first guess).
    const Eigen::Vector2d seed = Eigen::Vector2d::Zero();
    const CircleFitResult<double> cf = fit_circle_fixed_radius<double>(Span<const Eigen::Vector2d>(st_.data(), st_.size()),
                                                                       result_.radius_m, CircleFitParams{}, &seed);
    if (cf.status != FitStatus::ok && cf.status != FitStatus::not_converged)
      return fail(FlangeStatus::fit_failed, cf.reason);
    result_.inliers = n;
    result_.face_rms_m = 0;
    result_.rim_rms_m = cf.rms;
    result_.iterations = cf.iterations;
    finish(frame.from_plane(cf.circle.center), plane.normal, plane);  // eq. (25)
    result_.free_radius_m = std::numeric_limits<double>::quiet_NaN();
    result_.free_hole_radius_m = std::numeric_limits<double>::quiet_NaN();
    return result_;
  }

  const FlangeLocation& camera_ray_fit(const Plane<double>& plane, Eigen::Vector3d c, const RimStats& rs) {
    if (rs.rings_with_face < 2)
      return fail(FlangeStatus::single_scanline, "one scanline across the face: the plane's tilt is undetermined");
    FlangeCameraObservation obs = camera_observation(true);
    for (int it = 0; it < 3; ++it) {
      const Eigen::Vector2d delta = detail::perspective_offset(obs, c, plane.normal, params_.candidates.geometry.outer_radius_m(),
                                                               params_.candidates.geometry.hole_radius_m());
      if (!ray_plane(m_meas_ - delta, plane, c)) return fail(FlangeStatus::fit_failed, "the camera ray misses the LiDAR plane");
    }
    if (plane_goes_on(c, plane.normal))
      return fail(FlangeStatus::inconsistent, "the plane continues beyond the flange's outer edge: not a flange face");
    result_.inliers = face_.size();
    finish(c, plane.normal, plane);
    return result_;
  }

  FlangeFitResult run_fit(const PointView& cloud, const Eigen::Vector3d& c0, const Eigen::Vector3d& n0, bool camera,
                          bool tilt_prior = false) {
    FlangeFitParams fp = params_.fit;
    if (tilt_prior && params_.single_scanline_tilt_sigma_rad > 0.0) {
      fp.tilt_prior_sigma_rad = params_.single_scanline_tilt_sigma_rad;
      fp.tilt_prior_axis = Eigen::Vector3d::UnitZ();
    }
    FlangeFitProblem<Scalar> pb;
    pb.view = cloud;
    pb.face = Span<const std::uint32_t>(face_.data(), face_.size());
    pb.rims = Span<const RimPoint<Scalar>>(rims_.data(), rims_.size());
    pb.outer_radius_m = params_.candidates.geometry.outer_radius_m();
    pb.hole_radius_m = params_.candidates.geometry.hole_radius_m();
    pb.camera = camera_observation(camera);
    return fit_flange(pb, c0, n0, fp);
  }

  /// Initial normals for a single scanline: the plane's normal turned by ±angle about the line.
  void line_direction(const PointView& cloud, Eigen::Vector3d& dir) const {
    Eigen::Vector3d a = cloud.point<double>(face_.front()), b = a;
    double best = -1;
    for (const std::uint32_t i : face_) {
      const Eigen::Vector3d p = cloud.point<double>(i);
      const double d = (p - a).squaredNorm();
      if (d > best) {
        best = d;
        b = p;
      }
    }
    dir = (b - a).norm() > 0 ? Eigen::Vector3d((b - a).normalized()) : Eigen::Vector3d::UnitY();
  }

  const FlangeLocation& joint_fit(const PointView& cloud, Plane<double> plane, const Eigen::Vector3d& c0, RimStats rs) {
    const bool camera = params_.method == FlangeFitMethod::fused;
    const double ro = params_.candidates.geometry.outer_radius_m(), rh = params_.candidates.geometry.hole_radius_m();
    if (!camera && rs.rings_with_face < 2)
      return fail(FlangeStatus::single_scanline, "one scanline across the face: its tilt is undetermined without the camera");
    if (rims_.size() < params_.min_rim_points && !camera)
      return fail(FlangeStatus::too_few_rim_points, "too few rim points on the flange's edges");
    Eigen::Vector3d n0 = plane.normal;
    if (rs.rings_with_face < 2) {
      // One scanline: start from the normal facing the camera ray, perpendicular to the line.
      Eigen::Vector3d l;
      line_direction(cloud, l);
      const Eigen::Vector3d v = -ray_dir_;
      n0 = (v - v.dot(l) * l).normalized();
    }
    FlangeFitResult fr = run_fit(cloud, c0, n0, camera, rs.rings_with_face < 2);
    // Gate the face to the annulus round the solution and fit again (twice at most).
    RimParams rp = params_.rim;
    rp.face_threshold_m = params_.face_band_sigmas * params_.fit.range_sigma_m;
    for (int pass = 0; pass < 2 && (fr.ok() || fr.status == FitStatus::not_converged); ++pass) {
      RimGate<Scalar> gate;
      gate.center = fr.center.cast<Scalar>();
      gate.r_min = Scalar(std::max(0.0, rh - params_.gate_margin_m));
      gate.r_max = Scalar(ro + params_.gate_margin_m);
      const Plane<double> pl = Plane<double>::from_point_normal(fr.center, fr.normal);
      const std::size_t before = face_.size() + rims_.size();
      rs = rim_.extract(cloud, IndexSpan(wide_.data(), wide_.size()), pl.template cast<Scalar>(), rp,
                        Span<const std::uint8_t>(interior_.data(), interior_.size()), rims_, &face_, &gate);
      if (rh <= 0.0) drop_inner_rims();
      record_rims(rs);
      if (face_.size() < 3) return fail(FlangeStatus::too_few_face_points, "too few LiDAR points on the flange face");
      fr = run_fit(cloud, fr.center, fr.normal, camera, rs.rings_with_face < 2);
      if (face_.size() + rims_.size() == before && pass > 0) break;
    }
    if (!camera && rs.rings_with_face < 2)
      return fail(FlangeStatus::single_scanline, "one scanline across the face: its tilt is undetermined without the camera");
    if (!camera && rims_.size() < params_.min_rim_points)
      return fail(FlangeStatus::too_few_rim_points, "too few rim points on the flange's edges");
    if (fr.status == FitStatus::degenerate || fr.status == FitStatus::invalid_params || fr.status == FitStatus::too_few_points)
      return fail(FlangeStatus::fit_failed, fr.reason);
    if (camera && rs.rings_with_face < 2) {
      // Mirror ambiguity: the tilt about the scanline. Fit from both sides.
      Eigen::Vector3d l;
      line_direction(cloud, l);
      FlangeFitResult side[2];
      for (int s = 0; s < 2; ++s) {
        const Eigen::Vector3d ns = Eigen::AngleAxisd((s ? -1.0 : 1.0) * 0.5, l) * fr.normal;
        side[s] = run_fit(cloud, fr.center, ns, true, true);
      }
      double spread = 0;
      for (const FlangeFitResult& f : side)
        if (f.ok() || f.status == FitStatus::not_converged) spread = std::max(spread, (f.center - fr.center).norm());
      if (spread > params_.max_ambiguity_m)
        return fail(FlangeStatus::ambiguous, "one scanline across the face: two mirror poses fit equally well");
    }
    if (fr.rim_used > 0 && fr.rim_nrms > params_.max_normalized_rms)
      return fail(FlangeStatus::inconsistent, "the rim points do not lie on circles of the flange's radii");
    if (fr.face_used > 0 && fr.face_nrms > params_.max_normalized_rms)
      return fail(FlangeStatus::inconsistent, "the face points do not lie on one plane within the range noise");
    if (rs.rings_with_face < 2 && fr.face_used < params_.min_single_scanline_face_points)
      return fail(FlangeStatus::poorly_constrained, "one scanline with too few face points: the face's yaw is undetermined");
    if (fr.center_sigma_max() > params_.max_center_sigma_m)
      return fail(FlangeStatus::poorly_constrained, "the data leave the centre uncertain beyond max_center_sigma_m");
    if (!camera) {
      Eigen::Vector2d px;
      const Eigen::Vector3d pc = T_cam_lidar_ * fr.center;
      if (!camera_.project(pc, px) ||
          (px - result_.target_px).norm() > params_.max_image_disagreement_outer_radii * result_.outer_radius_px)
        return fail(FlangeStatus::inconsistent, "the LiDAR centre does not project onto the camera's flange");
    }
    if (plane_goes_on(fr.center, fr.normal.normalized()))
      return fail(FlangeStatus::inconsistent, "the plane continues beyond the flange's outer edge: not a flange face");
    result_.inliers = fr.face_used;
    result_.face_rms_m = fr.face_rms_m;
    result_.rim_rms_m = fr.rim_rms_m;
    result_.iterations = fr.iterations;
    const Eigen::Matrix3d R = T_cam_lidar_.linear();
    result_.center_covariance_cam = R * fr.center_covariance * R.transpose();
    finish(fr.center, fr.normal, Plane<double>::from_point_normal(fr.center, fr.normal));
    return result_;
  }

  FlangeLocatorParams params_;
  Status params_status_;
  PinholeCamera<double> camera_;
  Rigid3d T_cam_lidar_ = Rigid3d::Identity(), T_lidar_cam_ = Rigid3d::Identity();
  Status camera_status_{ErrorCode::invalid_argument, "no camera"};
  LidarCameraProjector<Scalar> projector_;
  FlangeCandidateSelector<Scalar> selector_;
  FlangeCandidateParams candidate_params_;  ///< params_.candidates with the face test's σ = fit.range_sigma_m
  FlangeFaceTest<Scalar> face_test_;
  ProjectedPoints<Scalar> projected_;
  PlaneRansacWorkspace<Scalar> ransac_ws_;
  RimExtractor<Scalar> rim_;
  std::vector<std::uint32_t> roi_, wide_, wide_k_, inliers_, face_, seed_, seed_inliers_;
  std::vector<double> depth_scratch_;
  std::vector<std::uint8_t> interior_;
  std::vector<RimPoint<Scalar>> rims_;
  RimStats rim_stats_;
  std::vector<Eigen::Vector2d> st_;
  Eigen::Vector2d m_meas_ = Eigen::Vector2d::Zero();
  Eigen::Vector3d ray_origin_ = Eigen::Vector3d::Zero(), ray_dir_ = Eigen::Vector3d::UnitX();
  PointView cloud_;
  FlangeLocation result_;
};

}  // namespace lidarloc
