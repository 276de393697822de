#pragma once
/// @file
/// ScanOdometry — incremental pose tracking by PLICP scan matching against keyframes (the
/// laser_scan_matcher scheme of the paper in ../papers (004), §3.5, with its Table 4.1 matcher).
///
/// Each scan is matched to the current keyframe (not to the previous scan, so small per-scan
/// errors do not accumulate while the robot stands or creeps); a new keyframe is taken when the
/// robot has moved `keyframe_distance_m` or turned `keyframe_angle_deg` since the last one. The
/// initial guess is the wheel-odometry increment when given, else a constant-velocity prediction.
///
/// A match is accepted only after checks (docs/algorithms/scan2d.md, "Recovery"): PLICP converged
/// within its window, enough of the scan matched, the mean residual near the stream's own level
/// (the median of the recent accepted residuals). A rejected match is retried before the
/// prediction is used — PLICP with wider windows, then an exhaustive correlative search around the
/// prediction (correlative_scan_matcher.hpp) and PLICP from its answer — and without wheel
/// odometry every scan is first located by a small correlative search around the constant-velocity
/// prediction (Cartographer's online correlative matching). Only when every attempt is rejected is
/// the prediction used, and the result says so (`predicted`, counted in predictions()).
///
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

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/laser_scan.hpp"
#include "lidarloc/scan2d/correlative_scan_matcher.hpp"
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

  // Acceptance of a chain match, and its recovery (docs/algorithms/scan2d.md, "Recovery").
  /// A match is usable only when PLICP converged within its window, at least this fraction of
  /// the scan's points kept a correspondence, and its mean residual is at most
  /// accept_residual_ratio × the stream's residual level (the median of the last accepted
  /// matches' mean residuals; limits never below accept_residual_floor_m). Above
  /// retry_residual_ratio × the level it is usable but suspect: the retries run, and the best
  /// candidate wins.
  double accept_min_valid_fraction = 0.3;
  double retry_residual_ratio = 3.0;
  double accept_residual_ratio = 6.0;
  double accept_residual_floor_m = 0.01;  ///< m
  /// A rejected match is retried before the prediction is used: (1) PLICP from the prediction
  /// with the wider windows below (csm's defaults: 2 m / 90°), (2) a correlative search around the
  /// prediction (`correlative`: window, grid) and PLICP from its answer. false: no retry (the
  /// rejected match's prediction is used, as before).
  bool recover = true;
  double retry_max_linear_correction_m = 2.0;
  double retry_max_angular_correction_deg = 90.0;
  /// The grid of the correlative searches (2.5 cm cells, σ = 5 cm); retry (2) searches the wider
  /// windows above around the prediction.
  CorrelativeScanMatcherParams correlative;
  /// Without wheel odometry the constant-velocity prediction is only a rough prior: each scan is
  /// first located by the correlative search in `tracking_window` around it, and PLICP starts
  /// from that answer (Cartographer's online correlative scan matching, for sensors without
  /// odometry); the retries follow if it is rejected.
  bool correlative_without_odometry = true;
  CorrelativeSearchWindow tracking_window{0.3, 20.0, 0.1, 5, 1024};
  double recovery_prior_weight = 0.1;  ///< retry (2)'s prior towards the prediction (CorrelativeSearchWindow::prior_weight)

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
    if (!(accept_min_valid_fraction >= 0 && accept_min_valid_fraction <= 1))
      return {ErrorCode::invalid_argument, "ScanOdometryParams.accept_min_valid_fraction must be in [0, 1]"};
    if (!(retry_residual_ratio >= 1) || !std::isfinite(retry_residual_ratio))
      return {ErrorCode::invalid_argument, "ScanOdometryParams.retry_residual_ratio must be >= 1 and finite"};
    if (!(accept_residual_ratio >= retry_residual_ratio) || !std::isfinite(accept_residual_ratio))
      return {ErrorCode::invalid_argument, "ScanOdometryParams.accept_residual_ratio must be >= retry_residual_ratio and finite"};
    if (!(accept_residual_floor_m > 0) || !std::isfinite(accept_residual_floor_m))
      return {ErrorCode::invalid_argument, "ScanOdometryParams.accept_residual_floor_m must be > 0 and finite"};
    if (!(retry_max_linear_correction_m > 0) || !std::isfinite(retry_max_linear_correction_m))
      return {ErrorCode::invalid_argument, "ScanOdometryParams.retry_max_linear_correction_m must be > 0 and finite"};
    if (!(retry_max_angular_correction_deg > 0 && retry_max_angular_correction_deg <= 180))
      return {ErrorCode::invalid_argument, "ScanOdometryParams.retry_max_angular_correction_deg must be in (0, 180]"};
    if (Status cs = correlative.validate(); !cs.ok()) return cs;
    if (Status cs = tracking_window.validate(); !cs.ok()) return cs;
    if (!(recovery_prior_weight >= 0 && recovery_prior_weight <= 1))
      return {ErrorCode::invalid_argument, "ScanOdometryParams.recovery_prior_weight must be in [0, 1]"};
    return {};
  }
};

enum class ScanOdometryStatus {
  initialized,    ///< first scan: it became the first keyframe at the initial pose
  matched,        ///< matched to the keyframe; pose from the match
  predicted,      ///< every match was rejected; pose from the prediction (odometry / constant velocity)
  invalid_input,  ///< bad parameters or scan; nothing changed
};

/// Which attempt gave the accepted chain match (ScanOdometryParams::recover).
enum class ScanMatchStage {
  none,         ///< no match accepted (first scan, prediction used, invalid input)
  plicp,        ///< PLICP from the prediction with the configured windows
  tracking,     ///< without odometry, first: correlative search in tracking_window, PLICP from its answer
  wide_window,  ///< retry 1: PLICP from the prediction with the wider windows
  correlative,  ///< retry 2: correlative search in the wider windows, then PLICP from its answer
};

inline const char* to_string(ScanMatchStage s) {
  switch (s) {
    case ScanMatchStage::none: return "none";
    case ScanMatchStage::plicp: return "plicp";
    case ScanMatchStage::tracking: return "tracking";
    case ScanMatchStage::wide_window: return "wide_window";
    case ScanMatchStage::correlative: return "correlative";
  }
  return "unknown";
}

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
  bool odometry_used = false;          ///< the prediction came from wheel odometry (else constant velocity)
  ScanMatchStage stage = ScanMatchStage::none;  ///< the attempt that was accepted
  int attempts = 0;                    ///< chain matches tried (1 + retries)
  bool recovered = false;              ///< the first attempt was rejected, a retry's match accepted
  const char* first_rejection = "";    ///< why the first attempt was rejected ("" when it was accepted)
  double residual_limit_m = 0;         ///< the mean-residual limit the attempts were held to
  CorrelativeScanMatchResult correlative;  ///< retry 2's search (found = false when not run)
  double candidate_score = -1;         ///< retries: the winner's score on the local grid (−1: none)
  PlicpResult<double> match;  ///< the accepted match of this scan to the keyframe chain (else the last attempt)
  bool map_tried = false;     ///< a map match was attempted (mapping on, old keyframes near)
  bool map_accepted = false;  ///< …and re-anchored the pose
  PlicpResult<double> map_match;  ///< that match (status invalid_input when not tried)
};

class ScanOdometry {
 public:
  explicit ScanOdometry(const ScanOdometryParams& params = {})
      : params_(params), matcher_(params.plicp), correlative_(params.correlative) {}

  const ScanOdometryParams& params() const { return params_; }
  const Pose2d& pose() const { return T_world_base_; }
  std::size_t keyframe_count() const { return keyframes_made_; }
  std::size_t map_corrections() const { return map_corrections_; }
  /// Scans whose pose is the prediction (every attempt rejected), since reset.
  std::size_t predictions() const { return predictions_; }
  /// Scans whose accepted match came from `s`, since reset.
  std::size_t accepted(ScanMatchStage s) const { return accepted_[std::size_t(s)]; }
  /// Scans whose first attempt was rejected and a retry's match accepted, since reset.
  std::size_t recoveries() const { return recoveries_; }
  /// The current residual level (median of the last accepted matches' mean residuals; 0 before any).
  double residual_level() const { return residual_level_(); }

  /// Forgets everything; the next scan starts at `initial_pose`.
  void reset(const Pose2d& initial_pose = Pose2d()) {
    initialized_ = false;
    initial_pose_ = initial_pose;
    keyframes_made_ = 0;
    map_corrections_ = 0;
    predictions_ = 0;
    recoveries_ = 0;
    accepted_ = {};
    residual_count_ = 0;
    residual_next_ = 0;
    correlative_stale_ = true;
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
    res.odometry_used = params_.use_wheel_odometry && T_odom_base && have_last_odom_;
    if (res.odometry_used) motion = last_odom_.between(*T_odom_base);
    else if (params_.constant_velocity) motion = last_motion_;
    const Pose2d T_world_base_pred = T_world_base_ * motion;
    if (T_odom_base) {
      last_odom_ = *T_odom_base;
      have_last_odom_ = true;
    }

    // 1. Odometry: match to the keyframe chain, retried before the prediction is used.
    const Pose2d guess = T_world_ref_.inverse() * (T_world_base_pred * T_base_laser);  // T_ref_laser
    Pose2d T_world_base_new;
    if (match_chain_(guess, !res.odometry_used && params_.correlative_without_odometry, res)) {
      T_world_base_new = T_world_ref_ * res.match.T_ref_sens * T_base_laser.inverse();
      res.status = ScanOdometryStatus::matched;
      res.reason = "matched";
      ++accepted_[std::size_t(res.stage)];
      recoveries_ += res.recovered;
    } else {
      T_world_base_new = T_world_base_pred;
      res.status = ScanOdometryStatus::predicted;
      res.reason = res.first_rejection;
      ++predictions_;
    }

    // The robot's motion since the last scan, for the constant-velocity prediction: the chain's,
    // without the map correction below (a correction is not motion; repeated as a prediction it
    // would overshoot).
    const Pose2d chain_motion = T_world_base_.between(T_world_base_new);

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
    last_motion_ = chain_motion;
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

  // Why `m` fails the hard checks (converged within its window, enough of the scan matched), or
  // nullptr.
  const char* invalid_match_(const PlicpResult<double>& m, double hard_limit) const {
    if (!m.ok()) return m.reason;
    if (double(m.valid_correspondences) < params_.accept_min_valid_fraction * double(m.sensor_points))
      return "too few of the scan's points matched (accept_min_valid_fraction)";
    if (hard_limit > 0 && m.mean_error_m > hard_limit) return "mean residual far above the stream's level (accept_residual_ratio)";
    return nullptr;
  }

  // The chain match with its retries (ScanOdometryParams::recover): true when one was accepted
  // (res.match, res.stage); false: res.first_rejection says why the first attempt was refused.
  //
  // Attempts, in order: PLICP from the prediction; PLICP with the wider windows; the correlative
  // search around the prediction, PLICP from its answer. Without wheel odometry
  // (correlative_without_odometry) the correlative attempt comes first. The first attempt that
  // passes every check is taken. When none does, the one whose pose explains the scan best on the
  // local likelihood grid (every point, no trimming: one scale for all) is taken if it passes the
  // hard checks — a residual above the level only triggers the retries (a scan can be noisier
  // than the last ones and still be right). Else the prediction is used.
  bool match_chain_(const Pose2d& guess, bool correlative_first, ScanOdometryResult& res) {
    const double level = residual_level_();
    const double limit = level > 0 ? std::max(params_.accept_residual_floor_m, params_.retry_residual_ratio * level) : 0.0;
    const double hard = level > 0 ? std::max(params_.accept_residual_floor_m, params_.accept_residual_ratio * level) : 0.0;
    res.residual_limit_m = limit;
    res.attempts = 0;
    gather_valid_(current_, cur_points_);  // the scan's points, for the correlative search and scores
    static constexpr ScanMatchStage with_odometry[] = {ScanMatchStage::plicp, ScanMatchStage::wide_window, ScanMatchStage::correlative};
    static constexpr ScanMatchStage without[] = {ScanMatchStage::tracking, ScanMatchStage::plicp, ScanMatchStage::wide_window,
                                                 ScanMatchStage::correlative};
    const ScanMatchStage* order = correlative_first ? without : with_odometry;
    const int tries = params_.recover ? (correlative_first ? 4 : 3) : 1;
    PlicpResult<double>* best = nullptr;
    ScanMatchStage best_stage = ScanMatchStage::none;
    double best_score = -1.0;
    for (int t = 0; t < tries; ++t) {
      const ScanMatchStage stage = order[t];
      PlicpResult<double>& m = attempts_[t];
      ++res.attempts;
      attempt_(stage, guess, m, res);
      const char* why = invalid_match_(m, hard);
      if (!why && limit > 0 && m.mean_error_m > limit) why = "mean residual above the stream's level (retry_residual_ratio)";
      if (!why) {  // passes every check
        accept_(m, stage, res);
        return true;
      }
      if (t == 0) {
        res.first_rejection = why;
        res.match = m;
      }
      if (invalid_match_(m, hard) || !params_.recover) continue;
      if (!correlative_ready_()) continue;
      const double sc = correlative_.score(cur_points_.data(), cur_points_.size(), m.T_ref_sens);
      if (sc > best_score) best = &m, best_stage = stage, best_score = sc;
    }
    res.candidate_score = best_score;
    if (!best) return false;
    accept_(*best, best_stage, res);
    return true;
  }

  void accept_(const PlicpResult<double>& m, ScanMatchStage stage, ScanOdometryResult& res) {
    res.match = m;
    res.stage = stage;
    res.recovered = res.attempts > 1 && &m != &attempts_[0];
    note_residual_(m.mean_error_m);
  }

  // One attempt of match_chain_ into m.
  void attempt_(ScanMatchStage stage, const Pose2d& guess, PlicpResult<double>& m, ScanOdometryResult& res) {
    if (stage == ScanMatchStage::plicp) {
      m = matcher_.match(reference_, current_, guess);
      return;
    }
    if (stage == ScanMatchStage::wide_window) {
      // The same start, the wider windows (a correct answer beyond the configured window).
      PlicpParams wide = params_.plicp;
      wide.max_linear_correction_m = std::max(wide.max_linear_correction_m, params_.retry_max_linear_correction_m);
      wide.max_angular_correction_deg = std::max(wide.max_angular_correction_deg, params_.retry_max_angular_correction_deg);
      matcher_.set_params(wide);
      m = matcher_.match(reference_, current_, guess);
      matcher_.set_params(params_.plicp);
      return;
    }
    // Exhaustive correlative search around the prediction, PLICP from its answer.
    const CorrelativeSearchWindow window = stage == ScanMatchStage::tracking
                                               ? params_.tracking_window
                                               : CorrelativeSearchWindow{params_.retry_max_linear_correction_m, params_.retry_max_angular_correction_deg,
                                                                         params_.recovery_prior_weight, 0, 1024};
    m = PlicpResult<double>{};
    m.reason = "correlative search: no reference grid";
    if (!correlative_ready_()) return;
    if (!correlative_.match(cur_points_.data(), cur_points_.size(), guess, window, res.correlative)) {
      m.reason = res.correlative.reason;
      return;
    }
    m = matcher_.match(reference_, current_, res.correlative.T_ref_sens);
    // The refined answer must stay in the searched window (else it is another basin's answer).
    const Pose2d moved = guess.between(m.T_ref_sens);
    const double lim = window.linear_m + params_.correlative.resolution_m;
    if (m.ok() && !(std::abs(moved.x) <= lim && std::abs(moved.y) <= lim &&
                    std::abs(angle_diff(m.T_ref_sens.yaw, guess.yaw)) <= deg_to_rad(window.angular_deg) + 1e-9)) {
      m.status = PlicpStatus::correction_exceeded;
      m.reason = "refined correlative answer left the searched window";
    }
  }

  // The local likelihood grid of the current reference, drawn on first use after a keyframe.
  bool correlative_ready_() {
    if (!correlative_stale_) return correlative_.has_reference();
    correlative_stale_ = false;
    gather_valid_(reference_, ref_points_);
    return correlative_.set_reference(ref_points_.data(), ref_points_.size());
  }

  static void gather_valid_(const PolarScan<double>& s, std::vector<Eigen::Vector2d>& out) {
    out.clear();
    for (std::size_t k = 0; k < s.size(); ++k)
      if (s.valid(k)) out.push_back(s.point(k));
  }

  // Residual level: the median of the last kResidualWindow accepted matches' mean residuals.
  void note_residual_(double e) {
    if (!std::isfinite(e)) return;
    residuals_[residual_next_] = e;
    residual_next_ = (residual_next_ + 1) % kResidualWindow;
    residual_count_ = std::min(residual_count_ + 1, kResidualWindow);
  }
  double residual_level_() const {
    if (residual_count_ < kResidualMin) return 0.0;
    std::array<double, kResidualWindow> tmp;
    std::copy(residuals_.begin(), residuals_.begin() + std::ptrdiff_t(residual_count_), tmp.begin());
    const std::size_t mid = residual_count_ / 2;
    std::nth_element(tmp.begin(), tmp.begin() + std::ptrdiff_t(mid), tmp.begin() + std::ptrdiff_t(residual_count_));
    return tmp[mid];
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
    correlative_stale_ = true;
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

  // The residual level needs a few accepted matches before it is used (until then no residual
  // limit: only convergence, window and valid fraction decide).
  static constexpr std::size_t kResidualWindow = 64, kResidualMin = 8;

  ScanOdometryParams params_;
  PlicpMatcher<double> matcher_;
  CorrelativeScanMatcher correlative_;
  bool correlative_stale_ = true;  // the reference changed since its grid was drawn
  std::array<PlicpResult<double>, 4> attempts_;  // one per ScanMatchStage tried
  std::vector<Eigen::Vector2d> ref_points_, cur_points_;
  std::array<double, kResidualWindow> residuals_{};
  std::size_t residual_count_ = 0, residual_next_ = 0;
  std::size_t predictions_ = 0, recoveries_ = 0;
  std::array<std::size_t, 5> accepted_{};  // per ScanMatchStage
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
