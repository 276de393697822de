#pragma once
/// @file
/// ScanOdometry — incremental pose tracking by PLICP scan matching against keyframes (the
/// laser_scan_matcher scheme of the paper in ../papers (004), §3.5, with its Table 4.1 matcher).
///
/// Each scan is matched to the current keyframe (not to the previous scan, so small per-scan
/// errors do not accumulate while the robot stands or creeps); a new keyframe is taken when the
/// robot has moved `keyframe_distance_m` or turned `keyframe_angle_deg` since the last one. The
/// initial guess is the wheel-odometry increment when given, else a constant-velocity prediction.
/// With `local_map_keyframes` > 1 the reference is the last K keyframes drawn into one full-circle
/// PolarScan around the newest keyframe (nearest point per bin, so hidden surfaces drop out):
/// more overlap after turns, and surfaces seen from several places.
///
/// Frames: T_world_base is the robot base in the world frame (the frame of the first pose, or of
/// `initial_pose`); T_base_laser is the laser mount; wheel odometry is T_odom_base in its own odom
/// frame (only its increments are used).
///
/// Heap: keyframe buffers grow to the largest scan, then are reused; the matcher allocates nothing
/// after warm-up. Not thread-safe.

#include <cmath>
#include <cstddef>
#include <vector>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/laser_scan.hpp"
#include "lidarloc/scan2d/plicp.hpp"
#include "lidarloc/scan2d/polar_scan.hpp"

namespace lidarloc {

struct ScanOdometryParams {
  PlicpParams plicp;                   ///< Table 4.1 defaults
  double keyframe_distance_m = 0.10;   ///< laser_scan_matcher kf_dist_linear
  double keyframe_angle_deg = 10.0;    ///< laser_scan_matcher kf_dist_angular
  int local_map_keyframes = 1;         ///< keyframes drawn into the reference (1 = last keyframe only)
  double local_map_resolution_deg = 0.5;  ///< bin width of the rendered local map (when K > 1)
  double local_map_range_max_m = 30.0;    ///< points farther from the newest keyframe are not drawn
  /// > 0: incremental mapping. Every keyframe is kept; after the odometry match, the scan is also
  /// matched to the *old* keyframes (older than the newest map_min_age_keyframes) within this
  /// distance, drawn oldest first into one reference. A good match (mean error and overlap below)
  /// re-anchors the pose and the recent keyframe chain on that map, so a revisited place registers
  /// to what was built at the first visit instead of to the drifted chain. 0: off (pure odometry).
  double map_radius_m = 0.0;
  int map_min_age_keyframes = 100;      ///< keyframes newer than this are the chain, not the map
  int map_max_keyframes = 200;          ///< at most this many map keyframes drawn (evenly thinned)
  double map_occlusion_margin_m = 0.2;  ///< a later point replaces an earlier one only if nearer by this
  double map_accept_mean_error_m = 0.03;   ///< accept a map match up to this mean residual
  double map_accept_min_overlap = 0.6;     ///< …and with at least this fraction of points matched
  /// Coarse stage of the map match (widens the basin for the drift accumulated since the first
  /// visit): this correspondence distance and these max corrections, then a fine match with
  /// `plicp`. ≤ 0: no coarse stage.
  /// Fraction of an accepted map correction applied per scan (1: snap at once; < 1 spreads it over
  /// a few scans and averages the map-match noise).
  double map_correction_gain = 0.3;
  double map_coarse_correspondence_dist_m = 1.0;
  double map_coarse_max_linear_correction_m = 1.0;
  double map_coarse_max_angular_correction_deg = 20.0;
  bool use_wheel_odometry = true;      ///< initial guess from the odometry increment when given
  bool constant_velocity = true;       ///< without odometry: predict the last motion again

  Status validate() const {
    Status st = plicp.validate();
    if (!st.ok()) return st;
    if (!(keyframe_distance_m >= 0)) return {ErrorCode::invalid_argument, "ScanOdometryParams.keyframe_distance_m must be >= 0"};
    if (!(keyframe_angle_deg >= 0)) return {ErrorCode::invalid_argument, "ScanOdometryParams.keyframe_angle_deg must be >= 0"};
    if (local_map_keyframes < 1 || local_map_keyframes > 1000)
      return {ErrorCode::invalid_argument, "ScanOdometryParams.local_map_keyframes must be in [1, 1000]"};
    if (!(local_map_resolution_deg > 0.01 && local_map_resolution_deg <= 10))
      return {ErrorCode::invalid_argument, "ScanOdometryParams.local_map_resolution_deg must be in (0.01, 10]"};
    if (!(local_map_range_max_m > 0)) return {ErrorCode::invalid_argument, "ScanOdometryParams.local_map_range_max_m must be > 0"};
    if (!(map_radius_m >= 0)) return {ErrorCode::invalid_argument, "ScanOdometryParams.map_radius_m must be >= 0"};
    if (map_max_keyframes < 1) return {ErrorCode::invalid_argument, "ScanOdometryParams.map_max_keyframes must be >= 1"};
    if (map_min_age_keyframes < 1) return {ErrorCode::invalid_argument, "ScanOdometryParams.map_min_age_keyframes must be >= 1"};
    if (!(map_accept_mean_error_m > 0)) return {ErrorCode::invalid_argument, "ScanOdometryParams.map_accept_mean_error_m must be > 0"};
    if (!(map_correction_gain > 0 && map_correction_gain <= 1))
      return {ErrorCode::invalid_argument, "ScanOdometryParams.map_correction_gain must be in (0, 1]"};
    if (!std::isfinite(map_coarse_correspondence_dist_m))
      return {ErrorCode::invalid_argument, "ScanOdometryParams.map_coarse_correspondence_dist_m must be a number"};
    if (!(map_coarse_max_linear_correction_m > 0) || !(map_coarse_max_angular_correction_deg > 0 && map_coarse_max_angular_correction_deg <= 180))
      return {ErrorCode::invalid_argument, "ScanOdometryParams.map_coarse_max_*_correction must be > 0 (angle <= 180)"};
    if (!(map_accept_min_overlap >= 0 && map_accept_min_overlap <= 1))
      return {ErrorCode::invalid_argument, "ScanOdometryParams.map_accept_min_overlap must be in [0, 1]"};
    if (!(map_occlusion_margin_m >= 0)) return {ErrorCode::invalid_argument, "ScanOdometryParams.map_occlusion_margin_m must be >= 0"};
    return {};
  }
};

enum class ScanOdometryStatus {
  initialized,    ///< first scan: it became the first keyframe at the initial pose
  matched,        ///< matched to the keyframe; pose from the match
  predicted,      ///< the match failed; pose from the prediction (odometry / constant velocity)
  invalid_input,  ///< bad parameters or scan; nothing changed
};

inline const char* to_string(ScanOdometryStatus s) {
  switch (s) {
    case ScanOdometryStatus::initialized: return "initialized";
    case ScanOdometryStatus::matched: return "matched";
    case ScanOdometryStatus::predicted: return "predicted";
    case ScanOdometryStatus::invalid_input: return "invalid_input";
  }
  return "unknown";
}

struct ScanOdometryResult {
  ScanOdometryStatus status = ScanOdometryStatus::invalid_input;
  const char* reason = "";
  Pose2d T_world_base;
  bool new_keyframe = false;
  PlicpResult<double> match;  ///< the match of this scan to the keyframe chain
  bool map_tried = false;     ///< a map match was attempted (mapping on, old keyframes near)
  bool map_accepted = false;  ///< …and re-anchored the pose
  PlicpResult<double> map_match;  ///< that match (status invalid_input when not tried)
};

class ScanOdometry {
 public:
  explicit ScanOdometry(const ScanOdometryParams& params = {}) : params_(params), matcher_(params.plicp) {}

  const ScanOdometryParams& params() const { return params_; }
  const Pose2d& pose() const { return T_world_base_; }
  std::size_t keyframe_count() const { return keyframes_made_; }
  std::size_t map_corrections() const { return map_corrections_; }

  /// Forgets everything; the next scan starts at `initial_pose`.
  void reset(const Pose2d& initial_pose = Pose2d()) {
    initialized_ = false;
    initial_pose_ = initial_pose;
    keyframes_made_ = 0;
    map_corrections_ = 0;
    keyframes_.clear();
    map_ref_valid_ = false;
    map_state_ = MapState::none;
  }

  /// Processes one scan. `T_odom_base` (optional) is the wheel-odometry pose at the scan's time.
  ScanOdometryResult update(const LaserScan& scan, const Pose2d& T_base_laser, const Pose2d* T_odom_base = nullptr) {
    ScanOdometryResult res;
    const Status pst = params_.validate();
    if (!pst.ok()) return invalid_(res, "parameters invalid (ScanOdometryParams::validate)");
    if (!T_base_laser.is_finite() || (T_odom_base && !T_odom_base->is_finite()))
      return invalid_(res, "mount or odometry pose not finite");
    if (!current_.assign(scan).ok()) return invalid_(res, "scan metadata invalid (LaserScan::validate)");
    matcher_.set_params(params_.plicp);

    if (!initialized_) {
      initialized_ = true;
      T_world_base_ = initial_pose_;
      last_motion_ = Pose2d();
      if (T_odom_base) last_odom_ = *T_odom_base;
      have_last_odom_ = T_odom_base != nullptr;
      make_keyframe_(T_base_laser);
      res.status = ScanOdometryStatus::initialized;
      res.reason = "first scan";
      res.T_world_base = T_world_base_;
      res.new_keyframe = true;
      return res;
    }

    // Prediction of the base pose.
    Pose2d motion;  // T_prevbase_base
    if (params_.use_wheel_odometry && T_odom_base && have_last_odom_) motion = last_odom_.between(*T_odom_base);
    else if (params_.constant_velocity) motion = last_motion_;
    const Pose2d T_world_base_pred = T_world_base_ * motion;
    if (T_odom_base) {
      last_odom_ = *T_odom_base;
      have_last_odom_ = true;
    }

    // 1. Odometry: match to the keyframe chain.
    const Pose2d guess = T_world_ref_.inverse() * (T_world_base_pred * T_base_laser);  // T_ref_laser
    res.match = matcher_.match(reference_, current_, guess);
    Pose2d T_world_base_new;
    if (res.match.ok()) {
      T_world_base_new = T_world_ref_ * res.match.T_ref_sens * T_base_laser.inverse();
      res.status = ScanOdometryStatus::matched;
      res.reason = "matched";
    } else {
      T_world_base_new = T_world_base_pred;
      res.status = ScanOdometryStatus::predicted;
      res.reason = res.match.reason;
    }

    // 2. Mapping: register to the old keyframes near here; a good match re-anchors the chain.
    if (map_ref_valid_) {
      res.map_tried = true;
      Pose2d g = T_world_mapref_.inverse() * (T_world_base_new * T_base_laser);
      const Pose2d g0 = g;
      if (params_.map_coarse_correspondence_dist_m > 0) {
        PlicpParams coarse = params_.plicp;
        coarse.max_correspondence_dist_m = params_.map_coarse_correspondence_dist_m;
        coarse.max_linear_correction_m = params_.map_coarse_max_linear_correction_m;
        coarse.max_angular_correction_deg = params_.map_coarse_max_angular_correction_deg;
        coarse.compute_covariance = false;
        matcher_.set_params(coarse);
        const auto cm = matcher_.match(map_ref_, current_, g);
        matcher_.set_params(params_.plicp);
        if (cm.ok()) g = cm.T_ref_sens;
      }
      res.map_match = matcher_.match(map_ref_, current_, g);
      const auto& mm = res.map_match;
      const Pose2d moved = g0.between(mm.T_ref_sens);
      const bool within = std::hypot(moved.x, moved.y) <= std::max(params_.plicp.max_linear_correction_m, params_.map_coarse_max_linear_correction_m) &&
                          std::abs(moved.yaw) <= deg_to_rad(std::max(params_.plicp.max_angular_correction_deg, params_.map_coarse_max_angular_correction_deg));
      const bool overlap = double(mm.valid_correspondences) >= params_.map_accept_min_overlap * double(mm.sensor_points);
      const bool agrees = mm.ok() && within && mm.mean_error_m <= params_.map_accept_mean_error_m;
      if (agrees && overlap) {
        Pose2d corrected = T_world_mapref_ * mm.T_ref_sens * T_base_laser.inverse();
        if (params_.map_correction_gain < 1.0) {
          const Pose2d d = T_world_base_new.between(corrected);  // in the base frame
          const double a = params_.map_correction_gain;
          corrected = T_world_base_new * Pose2d(a * d.x, a * d.y, a * d.yaw);
        }
        reanchor_(corrected * T_world_base_new.inverse());
        T_world_base_new = corrected;
        res.map_accepted = true;
        ++map_corrections_;
        map_state_ = MapState::anchored;
      } else {
        // Only a real disagreement (the map overlaps the scan but does not fit it) keeps the new
        // keyframes out of the map; too little overlap just means the map does not cover this yet.
        map_state_ = overlap && !agrees ? MapState::rejected : MapState::none;
      }
    } else {
      map_state_ = MapState::none;
    }
    last_motion_ = T_world_base_.between(T_world_base_new);
    T_world_base_ = T_world_base_new;

    // New keyframe once far enough from the current one (or when the match failed: the old
    // reference no longer explains the scan).
    const Pose2d T_kf_base = T_world_kf_base_.between(T_world_base_);
    const bool far = std::hypot(T_kf_base.x, T_kf_base.y) >= params_.keyframe_distance_m ||
                     std::abs(T_kf_base.yaw) >= deg_to_rad(params_.keyframe_angle_deg);
    if (far || res.status == ScanOdometryStatus::predicted) {
      make_keyframe_(T_base_laser);
      res.new_keyframe = true;
    }
    res.T_world_base = T_world_base_;
    return res;
  }

 private:
  struct Keyframe {
    std::vector<Eigen::Vector2d> points;  // laser frame
    Pose2d T_world_laser;
    // May serve as map later: made in new territory or while anchored to the map — not while the
    // map disagreed (that would draw a drifted copy of the place into the map).
    bool map_eligible = true;
  };
  enum class MapState { none, anchored, rejected };

  ScanOdometryResult& invalid_(ScanOdometryResult& r, const char* why) const {
    r.status = ScanOdometryStatus::invalid_input;
    r.reason = why;
    r.T_world_base = T_world_base_;
    return r;
  }

  bool mapping_() const { return params_.map_radius_m > 0; }

  // Moves the recent chain (the keyframes not yet part of the map) by C (world ← world).
  void reanchor_(const Pose2d& C) {
    T_world_ref_ = C * T_world_ref_;
    T_world_kf_base_ = C * T_world_kf_base_;
    const std::size_t age = std::size_t(params_.map_min_age_keyframes);
    const std::size_t from = keyframes_.size() > age ? keyframes_.size() - age : 0;
    for (std::size_t i = from; i < keyframes_.size(); ++i)
      keyframes_[i].T_world_laser = C * keyframes_[i].T_world_laser;
  }

  void begin_full_circle_(PolarScan<double>& ref) const {
    const double inc = deg_to_rad(params_.local_map_resolution_deg);
    const auto bins = std::size_t(std::lround(2.0 * pi_v<double> / inc));
    ref.begin_render(bins, -pi_v<double>, 2.0 * pi_v<double> / double(bins), 0.0, params_.local_map_range_max_m);
  }

  void make_keyframe_(const Pose2d& T_base_laser) {
    ++keyframes_made_;
    T_world_kf_base_ = T_world_base_;
    T_world_ref_ = T_world_base_ * T_base_laser;
    const std::size_t K = std::size_t(params_.local_map_keyframes);
    if (K <= 1 && !mapping_()) {
      std::swap(reference_, current_);
      return;
    }
    // Keep this keyframe: all of them when mapping, else the last K.
    if (!mapping_() && keyframes_.size() >= K) keyframes_.erase(keyframes_.begin());
    keyframes_.emplace_back();
    Keyframe& kf = keyframes_.back();
    kf.points.clear();
    for (std::size_t k = 0; k < current_.size(); ++k)
      if (current_.valid(k)) kf.points.push_back(current_.point(k));
    kf.T_world_laser = T_world_ref_;
    kf.map_eligible = map_state_ != MapState::rejected;

    // The chain reference: the last K keyframes, oldest first, around the newest.
    const double margin = params_.map_occlusion_margin_m;
    begin_full_circle_(reference_);
    const Pose2d T_ref_world = T_world_ref_.inverse();
    const std::size_t n = keyframes_.size();
    for (std::size_t i = n > K ? n - K : 0; i < n; ++i)
      reference_.render(keyframes_[i].points.data(), keyframes_[i].points.size(), T_ref_world * keyframes_[i].T_world_laser, margin);
    reference_.end_render();

    // The map reference: old keyframes near here, oldest first (the first visit wins).
    map_ref_valid_ = false;
    if (!mapping_()) return;
    const std::size_t age = std::size_t(params_.map_min_age_keyframes);
    if (n <= age) return;
    selected_.clear();
    const double r2 = params_.map_radius_m * params_.map_radius_m;
    for (std::size_t i = 0; i + age < n; ++i) {
      if (!keyframes_[i].map_eligible) continue;
      const Pose2d& P = keyframes_[i].T_world_laser;
      const double dx = P.x - T_world_ref_.x, dy = P.y - T_world_ref_.y;
      if (dx * dx + dy * dy <= r2) selected_.push_back(i);
    }
    if (selected_.empty()) return;
    T_world_mapref_ = T_world_ref_;
    begin_full_circle_(map_ref_);
    const std::size_t cap = std::size_t(params_.map_max_keyframes);
    const double step = selected_.size() > cap ? double(selected_.size()) / double(cap) : 1.0;
    for (double f = 0; std::size_t(f) < selected_.size(); f += step) {
      const Keyframe& m = keyframes_[selected_[std::size_t(f)]];
      map_ref_.render(m.points.data(), m.points.size(), T_ref_world * m.T_world_laser, margin);
    }
    map_ref_.end_render();
    map_ref_valid_ = map_ref_.valid_count() >= 20;
  }

  ScanOdometryParams params_;
  PlicpMatcher<double> matcher_;
  PolarScan<double> reference_, current_, map_ref_;
  std::vector<Keyframe> keyframes_;
  std::vector<std::size_t> selected_;
  bool initialized_ = false;
  bool have_last_odom_ = false;
  bool map_ref_valid_ = false;
  MapState map_state_ = MapState::none;
  Pose2d initial_pose_, T_world_base_, T_world_kf_base_, T_world_ref_, T_world_mapref_, last_odom_, last_motion_;
  std::size_t keyframes_made_ = 0, map_corrections_ = 0;
};

}  // namespace lidarloc
