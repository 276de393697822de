#pragma once
/// @file
/// Tracker — pose tracking over a stream of scans with wheel odometry on an occupancy map, that
/// notices when the robot has been carried away (a kidnapping while driving) and relocalizes
/// without answering confidently wrong. Built on a Relocalizer (relocalizer.hpp): paper 001's
/// loop (the last accepted poses as a Gaussian prior, the Mahalanobis trigger) plus odometry
/// fusion and a multi-hypothesis recovery (beyond the paper). Per scan with an odometry increment:
///
///  tracking — the prediction x⁻ = x ∘ Δodom, P⁻ = F P Fᵀ + Q(Δodom). The match z: the prediction
///    refined on the fine field with the scan and the last track_submap_scans accepted scans placed
///    by odometry (Relocalizer::match_around, zero window); if that does not fit, the best pose of
///    the box ± track_window_m × ± track_window_rad around x⁻ with the scan alone. z fits when, for
///    the scan alone, mean hit ≥ track_min_score, free-space consistency ≥ min_free_space_consistency,
///    rank ≥ score_drop_ratio × the median rank of the last reference_scans accepted scans, and the
///    paper's trigger does not fire: d_M (eq. 2) of z from the last accepted poses moved by the
///    odometry since (eq. 1, PoseHistory; Σ plus the matcher's scatter diag(match σ²)) ≤
///    history.trigger_threshold. A fit weaker than doubt_ratio × the reference for doubt_scans scans
///    is verified: a global search over those scans (placed by odometry) that finds another place
///    doubt_margin better means the robot was carried off. A fitting z is fused, x = x⁻ + K(z − x⁻),
///    K = P⁻(P⁻ + R)⁻¹, R = diag(match σ²), and answered (`tracking`, stage `prior`); an unfitting
///    scan is answered `suspect` (no pose; x = x⁻) — one noisy scan is not a kidnapping,
///    lost_after consecutive ones are: the tracker relocalizes.
///  relocalizing — hypotheses: the dead-reckoned pose and the distinct candidates
///    (RelocalizationResult::candidates) of the relocalizer's global search with global_candidates
///    coarse optima, run every global_every scans (and whenever no hypothesis is left) on the scan
///    plus a submap — the end points of the scans since the first unfitting one (≤ submap_scans,
///    thinned to submap_points_per_scan each) placed in the current base frame by the odometry: a
///    wider view than one short-range scan. Each scan, every hypothesis is moved by the odometry
///    increment and searched locally (± hypothesis_window) with the same points; its rank is score ×
///    free-space consistency. Hypotheses of the same place merge; one ranking below prune_rank, or
///    prune_margin below the best, for prune_after consecutive scans, or prune_evidence behind in
///    accumulated evidence, is dropped. The best is committed (`tracking` again, stage `global`, or
///    `prior` for the dead-reckoned pose) only when it has won clearly over several scans: ranked
///    ≥ commit_rank and commit_margin above every other on commit_scans consecutive scans, or
///    gathered commit_evidence less deficit than every other (each scan adds to a hypothesis's
///    deficit the best scan-only rank minus its own). Until then: `ambiguous` (others within the
///    margin), `relocalizing` (a leader, not yet for long enough) or `lost` (no hypothesis), with
///    the hypotheses as candidates, best first.
///  Without an odometry increment (requests without odometry, the first scan) nothing can be
///    predicted: relocalize() with the accepted poses as the prior answers (the paper's loop).
///  A request with a history re-seeds the tracker: its newest pose (refined, else the best of the
///    tracking window) when the scan fits there, else relocalize()'s answer or candidates.
///
/// Frames: T_map_base (map frame), T_odom_base (any fixed odometry frame: only increments are
/// used), the scan in the laser frame, T_base_laser the mount.
/// Heap: init() sizes every buffer (the submap ring; hypotheses and results are fixed-capacity);
/// track() allocates only while the relocalizer's scan-size-dependent buffers grow (first scans).
/// Thread safety: a tracker drives its own Relocalizer's workspace: one tracker (and relocalizer)
/// per thread; the relocalizer must outlive the tracker and not be used by others meanwhile.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/reloc/pose_history.hpp"
#include "lidarloc/reloc/reloc_candidate.hpp"
#include "lidarloc/reloc/relocalizer.hpp"
#include "lidarloc/core/laser_scan.hpp"

namespace lidarloc {

/// Capacity of the tracker's hypothesis set (and of TrackerResult::candidates).
inline constexpr std::size_t kMaxTrackerHypotheses = 16;

struct TrackerParams {
  /// The Gaussian model of the accepted poses (paper 001 eq. 1–2: the last `capacity`, clamped) for
  /// the trigger d_M > trigger_threshold.
  PoseHistoryParams history;
  /// The trigger's Σ is the history's plus the matcher's own scatter of one scan's pose (1σ): moved
  /// by odometry, the accepted poses nearly coincide or lie on a line, and Σ alone would call every
  /// ordinary match a jump (or be singular across the line).
  double match_sigma_m = 0.05;
  double match_sigma_rad = 0.035;       ///< rad (2°)
  // Tracking.
  /// The tracked pose is the Kalman fusion of the odometry prediction and the scan match (match
  /// covariance diag(match σ²)), so that one scan cannot pull the pose along a direction it barely
  /// constrains (a corridor's axis, a row of look-alike doors) faster than the odometry allows.
  bool fuse_odometry = true;
  /// The odometry increment's 1σ per scan: σ_xy = per_m · distance + floor (along and across),
  /// σ_yaw = per_rad · |turn| + rad_per_m · distance + floor — generous for wheel odometry.
  double odom_sigma_per_m = 0.1;
  double odom_sigma_rad_per_rad = 0.1;
  double odom_sigma_rad_per_m = 0.05;
  double odom_sigma_floor_m = 0.005;
  double odom_sigma_floor_rad = 0.0035;
  double track_window_m = 0.3;          ///< m, half width of the search box around the prediction
  double track_window_rad = 0.1745;     ///< rad (10°), yaw half width around the prediction
  double search_min_score = 0.2;        ///< lattice score a local search needs to return a pose
  /// Earlier accepted scans (placed by odometry) matched with the scan while tracking — a wider
  /// view that steadies the pose in corridors and among people; the fit tests use the scan alone.
  std::size_t track_submap_scans = 10;
  double track_min_score = 0.5;         ///< mean hit a tracked scan needs
  double min_free_space_consistency = 0.6;  ///< beams not crossing occupied cells (0: off, and not in the rank)
  double score_drop_ratio = 0.6;        ///< rank below this × the reference rank: the scan does not fit
  /// A fit whose rank is below this × the reference rank is verified: when the global search over
  /// the scans since the fit weakened finds another place ranking doubt_margin above the tracked
  /// pose, the scan does not fit (a kidnapping into a place that resembles the old one a little).
  /// The margin is wide: a look-alike of a blurred or repetitive map often ranks a little higher
  /// than the true place; what the odometry carried there must be clearly beaten.
  double doubt_ratio = 0.8;
  double doubt_margin = 0.15;
  /// Consecutive weakened fits before the verification (answered with the tracked pose meanwhile):
  /// one weak scan is noise, and a look-alike seldom stays ahead while the robot drives on.
  int doubt_scans = 3;
  std::size_t reference_scans = 10;     ///< accepted scans whose median rank is the reference
  int lost_after = 3;                   ///< consecutive unfitting scans that mean the pose is lost
  // Relocalizing.
  double hypothesis_window_m = 0.2;     ///< m, local search half width per hypothesis (with odometry)
  double hypothesis_window_rad = 0.1;   ///< rad
  std::size_t submap_scans = 25;        ///< earlier scans in the relocalization submap (5 s at 5 Hz)
  std::size_t submap_points_per_scan = 100;  ///< end points kept per submap scan (evenly thinned)
  int global_every = 1;                 ///< scans between global searches while relocalizing
  /// Distinct coarse optima each global search re-searches (RelocalizationRequest::
  /// global_candidates): more than a single request's default, since look-alike places (rooms
  /// of an office) are what the hypotheses must tell apart.
  int global_candidates = 16;
  double prune_rank = 0.35;             ///< a hypothesis ranking below this gets a strike
  double prune_margin = 0.2;            ///< … and one ranking this far below the best
  int prune_after = 2;                  ///< consecutive strikes that drop a hypothesis
  double commit_rank = 0.55;            ///< rank the winner needs
  double commit_margin = 0.05;          ///< its lead over every other hypothesis
  int commit_scans = 3;                 ///< consecutive scans it must lead to be committed
  /// Or: accumulated evidence. Each scan, a hypothesis's deficit grows by the best scan-only rank
  /// of that scan minus its own (the scan alone: the submap's scans were counted before); one
  /// alive for commit_scans scans whose deficit is at least commit_evidence below every other's
  /// (and ranking ≥ commit_rank) is committed — places a single scan cannot tell apart are told
  /// apart by what the robot sees while it drives on.
  double commit_evidence = 0.3;
  double prune_evidence = 0.6;          ///< a hypothesis this far behind the least deficit is dropped
  double same_place_m = 0.5;            ///< hypotheses closer than this (and same_place_rad) merge
  double same_place_rad = 0.35;         ///< rad (20°)

  Status validate() const {
    if (Status s = history.validate(); !s.ok()) return s;
    const auto bad = [](const char* what) { return Status{ErrorCode::invalid_argument, what}; };
    if (!(match_sigma_m > 0 && match_sigma_m <= 10) || !(match_sigma_rad > 0 && match_sigma_rad <= pi_v<double>))
      return bad("TrackerParams.match_sigma_m / _rad must be in (0, 10] / (0, pi]");
    for (double v : {odom_sigma_per_m, odom_sigma_rad_per_rad, odom_sigma_rad_per_m, odom_sigma_floor_m, odom_sigma_floor_rad})
      if (!(v >= 0 && v <= 10)) return bad("TrackerParams.odom_sigma_*: each must be in [0, 10]");
    if (!(track_window_m > 0 && track_window_m <= 100) || !(track_window_rad > 0 && track_window_rad <= pi_v<double>))
      return bad("TrackerParams.track_window_m / _rad must be in (0, 100] / (0, pi]");
    if (!(hypothesis_window_m > 0 && hypothesis_window_m <= 100) || !(hypothesis_window_rad > 0 && hypothesis_window_rad <= pi_v<double>))
      return bad("TrackerParams.hypothesis_window_m / _rad must be in (0, 100] / (0, pi]");
    for (double v : {search_min_score, track_min_score, min_free_space_consistency, score_drop_ratio, doubt_ratio, doubt_margin, prune_rank,
                     prune_margin, commit_rank, commit_margin})
      if (!(v >= 0 && v <= 1)) return bad("TrackerParams: scores, ratios and margins must be in [0, 1]");
    if (!(commit_evidence > 0 && commit_evidence <= 1000) || !(prune_evidence >= commit_evidence && prune_evidence <= 1000))
      return bad("TrackerParams: need 0 < commit_evidence <= prune_evidence <= 1000");
    if (reference_scans < 1 || reference_scans > 1000) return bad("TrackerParams.reference_scans must be in [1, 1000]");
    if (lost_after < 1 || lost_after > 1000) return bad("TrackerParams.lost_after must be in [1, 1000]");
    if (submap_scans > 1000 || track_submap_scans > 1000 || submap_points_per_scan > 100000)
      return bad("TrackerParams.submap_scans, track_submap_scans <= 1000, submap_points_per_scan <= 100000");
    if (global_every < 1 || global_every > 1000) return bad("TrackerParams.global_every must be in [1, 1000]");
    if (global_candidates < 1 || global_candidates > 32) return bad("TrackerParams.global_candidates must be in [1, 32]");
    if (prune_after < 1 || prune_after > 1000) return bad("TrackerParams.prune_after must be in [1, 1000]");
    if (doubt_scans < 1 || doubt_scans > 1000) return bad("TrackerParams.doubt_scans must be in [1, 1000]");
    if (commit_scans < 1 || commit_scans > 1000) return bad("TrackerParams.commit_scans must be in [1, 1000]");
    if (!(same_place_m > 0 && same_place_m <= 100) || !(same_place_rad > 0 && same_place_rad <= pi_v<double>))
      return bad("TrackerParams.same_place_m / _rad must be in (0, 100] / (0, pi]");
    return {};
  }
};

/// `tracking` is the only status with a pose; the others say why there is none.
enum class TrackerStatus : std::uint8_t {
  tracking = 0,     ///< the pose fits the scan (tracked, committed, or seeded by a prior)
  suspect,          ///< the scan does not fit the tracked pose (not yet lost)
  relocalizing,     ///< lost; a hypothesis leads, not yet for commit_scans scans
  ambiguous,        ///< lost; other hypotheses rank within commit_margin of the best
  lost,             ///< lost; no hypothesis (the global search found no place)
  invalid_request,
  too_few_points,
  not_built         ///< init() with a built Relocalizer first
};

inline const char* to_string(TrackerStatus s) {
  switch (s) {
    case TrackerStatus::tracking: return "tracking";
    case TrackerStatus::suspect: return "suspect";
    case TrackerStatus::relocalizing: return "relocalizing";
    case TrackerStatus::ambiguous: return "ambiguous";
    case TrackerStatus::lost: return "lost";
    case TrackerStatus::invalid_request: return "invalid_request";
    case TrackerStatus::too_few_points: return "too_few_points";
    case TrackerStatus::not_built: return "not_built";
  }
  return "unknown";
}

template <typename Scalar>
struct TrackerRequest {
  const LaserScan* scan = nullptr;        ///< required
  Pose2<Scalar> T_base_laser;             ///< laser mount on the robot base
  bool has_odom = false;
  Pose2<Scalar> T_odom_base;              ///< wheel odometry at the scan (only increments are used)
  /// A prior (accepted poses, e.g. the start): re-seeds the tracker through relocalize().
  const PoseHistory<Scalar>* history = nullptr;
  Span<const LaserScan> previous_scans;   ///< passed to every relocalizer call (dynamic filter)
  Span<const Eigen::Matrix<Scalar, 2, 1>> extra_points_base;  ///< passed to a seeding relocalize() only
  bool has_imu_yaw = false;               ///< passed to relocalize() (seeding and global searches)
  Scalar imu_yaw = 0;                     ///< rad, map frame
  Scalar imu_yaw_sigma = 0;               ///< rad
};

template <typename Scalar>
struct TrackerResult {
  TrackerStatus status = TrackerStatus::lost;
  const char* reason = "";
  RelocStage stage = RelocStage::none;    ///< of a tracking answer: prior (tracked), global (committed), or the seeding stage
  Pose2<Scalar> T_map_base;
  double score = 0.0;                     ///< mean hit of the matched points at T_map_base
  double free_space_consistency = 0.0;
  double runner_up_score = 0.0;           ///< rank of the best other hypothesis (at a commit or seeding)
  Eigen::Matrix<Scalar, 3, 3> covariance = Eigen::Matrix<Scalar, 3, 3>::Zero();  ///< x, y, yaw
  double mahalanobis = 0.0;               ///< tracking: d_M of this scan's match (eq. 2)
  bool triggered = false;                 ///< tracking: d_M > trigger threshold on this scan
  int unfit_scans = 0;                    ///< consecutive scans that did not fit the tracked pose
  /// Hypotheses (pose, score, consistency), best rank first; for a suspect scan its local match.
  std::array<RelocCandidate<Scalar>, kMaxTrackerHypotheses> candidates{};
  std::size_t candidate_count = 0;
  // Work done (of the relocalizer calls of this scan).
  std::size_t static_points = 0, dynamic_removed = 0, nodes_scored = 0, submap_points = 0;
  double reduction_ratio = 0.0;
  int spiral_rings = 0, global_searches = 0;
  bool ok() const { return status == TrackerStatus::tracking; }
};

template <typename Scalar>
class Tracker {
 public:
  using Pose = Pose2<Scalar>;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Request = TrackerRequest<Scalar>;
  using Result = TrackerResult<Scalar>;

  Tracker() = default;

  /// Binds a built relocalizer (borrowed; see the thread-safety note), sizes the buffers, resets.
  Status init(Relocalizer<Scalar>& relocalizer, const TrackerParams& params = {}) {
    rel_ = nullptr;
    if (Status s = params.validate(); !s.ok()) return s;
    if (!relocalizer.built()) return {ErrorCode::invalid_argument, "Tracker: the relocalizer is not built"};
    rel_ = &relocalizer;
    params_ = params;
    accepted_.assign(params.history.capacity, Accepted{});
    reference_.assign(params.reference_scans, 0.0);
    reference_sorted_.assign(params.reference_scans, 0.0);
    history_ = PoseHistory<Scalar>(params.history);
    const std::size_t slots = std::max(params.submap_scans, params.track_submap_scans);
    submap_.assign(slots * params.submap_points_per_scan, Vec2::Zero());
    slots_.assign(slots, Slot{});
    extra_.reserve(submap_.size());
    reset();
    return {};
  }

  /// Forgets the pose, the hypotheses and the submap: the next scan starts with a global search.
  void reset() {
    mode_ = Mode::lost;
    accepted_count_ = accepted_head_ = reference_count_ = reference_head_ = 0;
    hyp_count_ = 0;
    unfit_ = doubt_ = 0;
    have_odom_ = false;
    for (Slot& s : slots_) s = Slot{};
    scans_ = 0;
    submap_first_ = 0;
    last_global_ = 0;
  }

  const TrackerParams& params() const { return params_; }
  /// Whether the tracker holds a pose (tracking or suspect), as opposed to relocalizing.
  bool has_pose() const { return mode_ == Mode::tracking; }

  Result track(const Request& req) {
    Result out;
    if (rel_ == nullptr || !rel_->built()) return fail(out, TrackerStatus::not_built, "call init() with a built relocalizer");
    if (req.scan == nullptr) return fail(out, TrackerStatus::invalid_request, "no scan");
    if (!req.T_base_laser.is_finite()) return fail(out, TrackerStatus::invalid_request, "non-finite laser mount");
    if (req.has_odom && !req.T_odom_base.is_finite()) return fail(out, TrackerStatus::invalid_request, "non-finite odometry");
    ++scans_;
    scan_to_points(*req.scan, req.T_base_laser, scan_pts_);
    const bool motion_known = req.has_odom && have_odom_;
    const Pose delta = motion_known ? last_odom_.between(req.T_odom_base) : Pose();
    if (req.history != nullptr && !req.history->empty()) {
      seed(req, out);
    } else if (!motion_known) {
      paper_step(req, out);
    } else if (mode_ == Mode::tracking) {
      track_step(req, delta, out);
    } else {
      for (std::size_t i = 0; i < hyp_count_; ++i) hyps_[i].T = hyps_[i].T * delta;
      relocalize_step(req, out);
    }
    if (out.status != TrackerStatus::invalid_request && out.status != TrackerStatus::not_built) {
      remember_scan(req, out.ok());
      have_odom_ = req.has_odom;
      last_odom_ = req.T_odom_base;
    }
    return out;
  }

 private:
  enum class Mode : std::uint8_t { lost, tracking };
  struct Accepted {
    Pose T;
    Pose odom;
    bool has_odom = false;
  };
  struct Hypothesis {
    Pose T;
    double score = 0, free_space = 0;
    Eigen::Matrix<Scalar, 3, 3> covariance = Eigen::Matrix<Scalar, 3, 3>::Zero();
    int strikes = 0, lead = 0, age = 0;
    double deficit = 0;    // accumulated evidence against it (see commit_evidence)
    double scan_rank = 0;  // this scan's rank on the scan alone
    bool tracked = false;  // the dead-reckoned pose of the lost track
    double rank = 0;       // rank_of(score, free_space)
  };
  struct Slot {  // one earlier scan of the submap
    std::size_t scan = 0;  // 1-based scan counter; 0 = empty
    Pose odom;
    std::size_t count = 0;
    bool accepted = false;  // answered with a pose
  };

  static Result& fail(Result& r, TrackerStatus s, const char* why) {
    r.status = s;
    r.reason = why;
    return r;
  }

  /// The rank of a fit: score × free-space consistency, the relocalizer's.
  static double rank_of(double score, double free_space) { return score * free_space; }
  static double rank_of(const LocalMatch<Scalar>& m) { return rank_of(m.score, m.free_space_consistency); }

  static void answer(Result& out, RelocStage stage, const Pose& T, double score, double free_space,
                     const Eigen::Matrix<Scalar, 3, 3>& covariance) {
    out.status = TrackerStatus::tracking;
    out.reason = "";
    out.stage = stage;
    out.T_map_base = T;
    out.score = score;
    out.free_space_consistency = free_space;
    out.covariance = covariance;
  }

  /// The request's scan, mount, previous scans and IMU yaw (match_around ignores the yaw).
  RelocalizationRequest<Scalar> base_request(const Request& req) const {
    RelocalizationRequest<Scalar> r;
    r.scan = req.scan;
    r.T_base_laser = req.T_base_laser;
    r.previous_scans = req.previous_scans;
    r.has_imu_yaw = req.has_imu_yaw;
    r.imu_yaw = req.imu_yaw;
    r.imu_yaw_sigma = req.imu_yaw_sigma;
    return r;
  }

  /// The relocalizer's global search (no prior) over rq's points, with global_candidates optima.
  RelocalizationResult<Scalar> global_search(RelocalizationRequest<Scalar> rq, Result& out) {
    rq.history = nullptr;
    rq.global_candidates = params_.global_candidates;
    ++out.global_searches;
    RelocalizationResult<Scalar> g = rel_->relocalize(rq);
    add_work(out, g);
    return g;
  }

  static void add_work(Result& out, const RelocalizationResult<Scalar>& r) {
    out.static_points = r.static_points;
    out.dynamic_removed = r.dynamic_removed;
    out.reduction_ratio = r.reduction_ratio;
    out.spiral_rings = std::max(out.spiral_rings, r.spiral_rings);
    out.nodes_scored += r.nodes_scored;
  }

  /// Maps a failed relocalizer request; true when it failed.
  static bool request_failed(const RelocalizationResult<Scalar>& r, Result& out) {
    if (r.status == RelocStatus::invalid_request) return fail(out, TrackerStatus::invalid_request, r.reason), true;
    if (r.status == RelocStatus::too_few_points) return fail(out, TrackerStatus::too_few_points, r.reason), true;
    if (r.status == RelocStatus::not_built) return fail(out, TrackerStatus::not_built, r.reason), true;
    return false;
  }

  /// A request with a prior re-seeds the tracker. The prior's newest pose refined in place — or
  /// the best pose of the tracking window around it — is kept when the scan fits there, as a
  /// tracked pose would be (the best lattice pose of a wide prior region — a single pose's is
  /// ±1.5 m — can be a look-alike next to the true place); otherwise relocalize() decides: its
  /// answer is tracked from, its candidates become hypotheses.
  void seed(const Request& req, Result& out) {
    RelocalizationRequest<Scalar> rq = base_request(req);
    rq.history = req.history;
    rq.extra_points_base = req.extra_points_base;
    // The newest pose refined in place, then the best of the tracking window around it.
    const Pose newest = req.history->latest();
    LocalMatch<Scalar> m;
    for (int pass = 0; pass < 2; ++pass) {
      const double h = pass == 0 ? 0.0 : params_.track_window_m, hy = pass == 0 ? 0.0 : params_.track_window_rad;
      const RelocalizationResult<Scalar>& lr =
          rel_->match_around(rq, Span<const Pose>(&newest, 1), h, hy, params_.search_min_score, &m);
      add_work(out, lr);
      if (request_failed(lr, out)) return;
      if (m.score >= params_.track_min_score && m.free_space_consistency >= params_.min_free_space_consistency) {
        commit(m.T_map_base, req);
        answer(out, RelocStage::prior, m.T_map_base, m.score, m.free_space_consistency, m.covariance);
        return;
      }
    }
    const RelocalizationResult<Scalar>& r = rel_->relocalize(rq);
    add_work(out, r);
    if (request_failed(r, out)) return;
    if (r.ok()) {
      commit(r.T_map_base, req);
      answer(out, r.stage, r.T_map_base, r.score, r.free_space_consistency, r.covariance);
      out.runner_up_score = r.runner_up_score;
      return;
    }
    lose_to(r, req, out);
  }

  /// Without an odometry increment (a stream without "odom", or its first scan) nothing can be
  /// predicted or moved: the paper's loop — relocalize() with the accepted poses as the prior
  /// (stages prior → spiral → global; none without a pose) — answers; `ambiguous` answers become
  /// the hypotheses.
  void paper_step(const Request& req, Result& out) {
    RelocalizationRequest<Scalar> rq = base_request(req);
    if (accepted_count_ > 0) {  // the loop's prior outlives its not-found answers
      moved_history(req);
      rq.history = &history_;
    }
    const RelocalizationResult<Scalar>& r = rel_->relocalize(rq);
    add_work(out, r);
    if (request_failed(r, out)) return;
    if (r.ok()) {
      if (accepted_count_ > 0) {
        if (mode_ != Mode::tracking) P_ = match_covariance();
        mode_ = Mode::tracking;
        hyp_count_ = 0;
        unfit_ = doubt_ = 0;
        pose_ = r.T_map_base;
        add_accepted(r.T_map_base, req);
      } else {
        commit(r.T_map_base, req);
      }
      answer(out, r.stage, r.T_map_base, r.score, r.free_space_consistency, r.covariance);
      out.runner_up_score = r.runner_up_score;
      return;
    }
    lose_to(r, req, out);
  }

  /// relocalize() gave no pose: its candidates (when ambiguous) are the hypotheses from now on.
  void lose_to(const RelocalizationResult<Scalar>& r, const Request& req, Result& out) {
    mode_ = Mode::lost;
    hyp_count_ = 0;
    submap_first_ = scans_;
    for (std::size_t i = 0; i < r.candidate_count; ++i) add_hypothesis(r.candidates[i], false);
    finish_relocalizing(out, req);
  }

  /// Poses from the start of the tracked run, moved to now by the odometry (when known).
  void moved_history(const Request& req) {
    history_.clear();
    for (std::size_t i = 0; i < accepted_count_; ++i) {
      const Accepted& a = accepted_[(accepted_head_ + accepted_.size() - accepted_count_ + i) % accepted_.size()];
      history_.add(a.has_odom && req.has_odom ? a.T * a.odom.between(req.T_odom_base) : a.T);
    }
  }

  void track_step(const Request& req, const Pose& delta, Result& out) {
    const Pose predicted = pose_ * delta;
    const Eigen::Matrix3d P_pred = predict_covariance(delta);
    moved_history(req);
    const double half = params_.track_window_m, half_yaw = params_.track_window_rad;
    build_submap(req, scans_ > params_.track_submap_scans ? scans_ - params_.track_submap_scans : 1, true);
    out.submap_points = extra_.size();
    RelocalizationRequest<Scalar> rq = base_request(req);
    rq.extra_points_base = Span<const Vec2>(extra_.data(), extra_.size());
    pose_ = predicted;  // dead reckoning unless a match is accepted
    P_ = P_pred;
    // First the prediction itself refined with the scan and the submap (along directions the scan
    // cannot fix, such as the axis of a corridor, it stays with the odometry); if that does not
    // fit, the search box with the scan alone: the submap, placed by the same odometry, would hold
    // the match at a wrong prediction, and the trigger is to judge where the scan itself fits.
    LocalMatch<Scalar> m;
    bool fits = false;
    for (int pass = 0; pass < 2 && !fits; ++pass) {
      const double h = pass == 0 ? 0.0 : half, hy = pass == 0 ? 0.0 : half_yaw;
      if (pass == 1) rq.extra_points_base = {};
      const RelocalizationResult<Scalar>& r =
          rel_->match_around(rq, Span<const Pose>(&predicted, 1), h, hy, params_.search_min_score, &m);
      add_work(out, r);
      if (request_failed(r, out)) return;
      m.score = rel_->field().mean_hit(scan_pts_, m.T_map_base);  // the scan alone decides the fit
      fits = fits_track(m, out);
    }
    bool better_elsewhere = false;
    if (fits && rank_of(m) < params_.doubt_ratio * reference_rank()) {
      if (doubt_ == 0) doubt_first_ = scans_;
      if (++doubt_ >= params_.doubt_scans) {  // verified over the weak scans (this one and before)
        better_elsewhere = better_place_elsewhere(req, m.T_map_base, out);
        doubt_ = 0;
        if (better_elsewhere) {
          fits = false;
          unfit_ = std::max(unfit_, params_.lost_after - 1);  // lost now
        }
      }
    } else if (fits) {
      doubt_ = 0;
    }
    if (fits) {
      unfit_ = 0;
      add_reference(rank_of(m));
      pose_ = params_.fuse_odometry ? fuse(predicted, P_pred, m.T_map_base) : m.T_map_base;
      add_accepted(pose_, req);
      const double score = rel_->field().mean_hit(scan_pts_, pose_);
      answer(out, RelocStage::prior, pose_, score, m.free_space_consistency,
             params_.fuse_odometry ? Eigen::Matrix<Scalar, 3, 3>(P_.template cast<Scalar>()) : m.covariance);
      return;
    }
    // The robot may have been carried off before this scan (or before the doubts began).
    if (unfit_ == 0 || better_elsewhere) submap_first_ = better_elsewhere || doubt_ > 0 ? doubt_first_ : scans_;
    ++unfit_;
    out.unfit_scans = unfit_;
    if (unfit_ < params_.lost_after) {
      out.candidates[0] = RelocCandidate<Scalar>{m.T_map_base, m.score, m.free_space_consistency};
      out.candidate_count = 1;
      fail(out, TrackerStatus::suspect,
           out.triggered       ? "the scan's match jumped away from the tracked poses (Mahalanobis trigger)"
           : better_elsewhere ? "another place fits the scans since the fit weakened clearly better"
                              : "the scan does not fit the tracked pose");
      return;
    }
    // Lost: the dead-reckoned pose becomes one hypothesis among the global search's.
    mode_ = Mode::lost;
    hyp_count_ = 0;
    Hypothesis& h = hyps_[hyp_count_++];
    h = Hypothesis{};
    h.T = predicted;
    h.tracked = true;
    relocalize_step(req, out);
  }

  /// P ⊕ the odometry increment's noise: P' = F P Fᵀ + Q, F the Jacobian of pose ∘ delta in the
  /// pose (the yaw's effect on the moved translation), Q the increment's σ (isotropic in the plane,
  /// so the same in the map frame).
  Eigen::Matrix3d predict_covariance(const Pose& delta) const {
    const double d = std::hypot(double(delta.x), double(delta.y)), turn = std::abs(double(delta.yaw));
    const double st = params_.odom_sigma_per_m * d + params_.odom_sigma_floor_m;
    const double sr = params_.odom_sigma_rad_per_rad * turn + params_.odom_sigma_rad_per_m * d + params_.odom_sigma_floor_rad;
    const double c = std::cos(double(pose_.yaw)), sn = std::sin(double(pose_.yaw));
    Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
    F(0, 2) = -(sn * double(delta.x) + c * double(delta.y));
    F(1, 2) = c * double(delta.x) - sn * double(delta.y);
    const Eigen::Matrix3d Q = Eigen::Vector3d(st * st, st * st, sr * sr).asDiagonal();
    return F * P_ * F.transpose() + Q;
  }

  Eigen::Matrix3d match_covariance() const {
    const double t = params_.match_sigma_m * params_.match_sigma_m, r = params_.match_sigma_rad * params_.match_sigma_rad;
    return Eigen::Vector3d(t, t, r).asDiagonal();
  }

  /// The Kalman update of the prediction with a scan match z of covariance diag(match σ²) (the
  /// yaw innovation wrapped); P_ becomes the posterior.
  Pose fuse(const Pose& predicted, const Eigen::Matrix3d& P_pred, const Pose& z) {
    const Eigen::Matrix3d K = P_pred * (P_pred + match_covariance()).inverse();
    const Eigen::Vector3d v(double(z.x - predicted.x), double(z.y - predicted.y),
                            angle_diff(double(z.yaw), double(predicted.yaw)));
    const Eigen::Vector3d x = K * v;
    P_ = (Eigen::Matrix3d::Identity() - K) * P_pred;
    P_ = 0.5 * (P_ + P_.transpose());
    return Pose(predicted.x + Scalar(x(0)), predicted.y + Scalar(x(1)), predicted.yaw + Scalar(x(2)));
  }

  /// Whether a tracking match fits: score, free space, no drop against the recent scans, and no
  /// jump away from the moved history (the trigger; d_M recorded in out).
  bool fits_track(const LocalMatch<Scalar>& m, Result& out) {
    out.mahalanobis = mahalanobis(m.T_map_base);
    out.triggered = !(out.mahalanobis <= params_.history.trigger_threshold);
    return m.score > 0 && m.score >= params_.track_min_score &&
           m.free_space_consistency >= params_.min_free_space_consistency &&
           rank_of(m) >= params_.score_drop_ratio * reference_rank() && !out.triggered;
  }

  /// The verification of a weakened fit: the global search over the scans since the doubts began
  /// (placed by odometry) — does a different place rank doubt_margin above the tracked pose?
  bool better_place_elsewhere(const Request& req, const Pose& T, Result& out) {
    build_submap(req, doubt_first_, false);
    RelocalizationRequest<Scalar> rq = base_request(req);
    rq.extra_points_base = Span<const Vec2>(extra_.data(), extra_.size());
    const RelocalizationResult<Scalar> g = global_search(rq, out);
    if (g.candidate_count == 0) return false;
    LocalMatch<Scalar> here;
    const RelocalizationResult<Scalar>& r = rel_->match_around(rq, Span<const Pose>(&T, 1), 0.0, 0.0, 0.0, &here);
    add_work(out, r);
    for (std::size_t i = 0; i < g.candidate_count; ++i)
      if (!same_place(g.candidates[i].T_map_base, T) &&
          rank_of(g.candidates[i].score, g.candidates[i].free_space_consistency) > rank_of(here) + params_.doubt_margin)
        return true;
    return false;
  }

  /// d_M of eq. (2) against the moved history, Σ = Σ_history + diag(match σ²).
  double mahalanobis(const Pose& p) const {
    if (history_.empty()) return std::numeric_limits<double>::infinity();
    const Pose mu = history_.mean();
    Eigen::Matrix3d c = history_.covariance().template cast<double>();
    c(0, 0) += params_.match_sigma_m * params_.match_sigma_m;
    c(1, 1) += params_.match_sigma_m * params_.match_sigma_m;
    c(2, 2) += params_.match_sigma_rad * params_.match_sigma_rad;
    const Eigen::Vector3d d(double(p.x - mu.x), double(p.y - mu.y), angle_diff(double(p.yaw), double(mu.yaw)));
    return std::sqrt(std::max(0.0, d.dot(c.ldlt().solve(d))));
  }

  /// End points of the earlier scans since scan `first` (only those answered with a pose when
  /// accepted_only) in the current base frame, placed by the odometry.
  void build_submap(const Request& req, std::size_t first, bool accepted_only) {
    extra_.clear();
    if (!req.has_odom) return;
    for (std::size_t s = 0; s < slots_.size(); ++s) {
      const Slot& slot = slots_[s];
      if (slot.scan == 0 || slot.scan < first || slot.scan >= scans_ || (accepted_only && !slot.accepted)) continue;
      const Pose T_now_then = req.T_odom_base.between(slot.odom);
      const Vec2* p = submap_.data() + s * params_.submap_points_per_scan;
      for (std::size_t i = 0; i < slot.count; ++i) extra_.push_back(T_now_then * p[i]);
    }
  }

  void relocalize_step(const Request& req, Result& out) {
    // The scans since the first unfitting one (the robot may have been carried off before it).
    build_submap(req, std::max(submap_first_, scans_ > params_.submap_scans ? scans_ - params_.submap_scans : 1), false);
    out.submap_points = extra_.size();
    RelocalizationRequest<Scalar> rq = base_request(req);
    rq.extra_points_base = Span<const Vec2>(extra_.data(), extra_.size());
    // Every hypothesis searched locally with the scan and the submap.
    if (hyp_count_ > 0) {
      for (std::size_t i = 0; i < hyp_count_; ++i) poses_[i] = hyps_[i].T;
      const RelocalizationResult<Scalar>& r =
          rel_->match_around(rq, Span<const Pose>(poses_.data(), hyp_count_), params_.hypothesis_window_m,
                             params_.hypothesis_window_rad, params_.search_min_score, matches_.data());
      add_work(out, r);
      if (request_failed(r, out)) return;
      for (std::size_t i = 0; i < hyp_count_; ++i) {
        Hypothesis& h = hyps_[i];
        const LocalMatch<Scalar>& m = matches_[i];
        h.T = m.T_map_base;
        h.score = m.score;
        h.free_space = m.free_space_consistency;
        h.rank = rank_of(m);
        h.covariance = m.covariance;
      }
    }
    // New places from the global search.
    if (hyp_count_ == 0 || scans_ - last_global_ >= std::size_t(params_.global_every)) {
      last_global_ = scans_;
      const RelocalizationResult<Scalar> g = global_search(rq, out);
      if (request_failed(g, out)) return;
      for (std::size_t i = 0; i < g.candidate_count; ++i) add_hypothesis(g.candidates[i], false);
    }
    accumulate_evidence();
    merge_and_prune();
    finish_relocalizing(out, req);
  }

  /// The deficits (see commit_evidence). A new hypothesis starts level with the least deficit:
  /// it must earn its lead, and until it falls behind it holds up everyone else's commit.
  void accumulate_evidence() {
    double least = std::numeric_limits<double>::infinity(), best = 0;
    for (std::size_t i = 0; i < hyp_count_; ++i) {
      Hypothesis& h = hyps_[i];
      if (h.age > 0) least = std::min(least, h.deficit);
      h.scan_rank = rank_of(rel_->field().mean_hit(scan_pts_, h.T), h.free_space);
      best = std::max(best, h.scan_rank);
    }
    for (std::size_t i = 0; i < hyp_count_; ++i) {
      Hypothesis& h = hyps_[i];
      if (h.age == 0) h.deficit = std::isfinite(least) ? least : 0.0;
      h.deficit += best - h.scan_rank;
      ++h.age;
    }
  }

  /// Adds a place unless a hypothesis of the same place exists (that one is kept: it has history);
  /// a full set gives up its worst hypothesis for a better one.
  void add_hypothesis(const RelocCandidate<Scalar>& c, bool tracked) {
    for (std::size_t i = 0; i < hyp_count_; ++i)
      if (same_place(hyps_[i].T, c.T_map_base)) return;
    Hypothesis h;
    h.T = c.T_map_base;
    h.score = c.score;
    h.free_space = c.free_space_consistency;
    h.rank = rank_of(c.score, c.free_space_consistency);
    h.tracked = tracked;
    if (hyp_count_ < hyps_.size()) {
      hyps_[hyp_count_++] = h;
      return;
    }
    std::size_t worst = 0;
    for (std::size_t i = 1; i < hyp_count_; ++i)
      if (hyps_[i].rank < hyps_[worst].rank) worst = i;
    if (h.rank > hyps_[worst].rank) hyps_[worst] = h;
  }

  bool same_place(const Pose& a, const Pose& b) const {
    return double((a.translation() - b.translation()).norm()) <= params_.same_place_m &&
           std::abs(angle_diff(double(a.yaw), double(b.yaw))) <= params_.same_place_rad;
  }

  void remove_hypothesis(std::size_t i) {
    for (std::size_t j = i; j + 1 < hyp_count_; ++j) hyps_[j] = hyps_[j + 1];
    --hyp_count_;
  }

  void merge_and_prune() {
    // Best first; an insertion sort is stable (on ties the older hypothesis stays ahead) and,
    // unlike std::stable_sort, needs no buffer from the heap.
    for (std::size_t i = 1; i < hyp_count_; ++i)
      for (std::size_t j = i; j > 0 && hyps_[j].rank > hyps_[j - 1].rank; --j) std::swap(hyps_[j], hyps_[j - 1]);
    for (std::size_t i = 0; i < hyp_count_; ++i)
      for (std::size_t j = hyp_count_; j-- > i + 1;)
        if (same_place(hyps_[i].T, hyps_[j].T)) {
          Hypothesis& a = hyps_[i];
          const Hypothesis& b = hyps_[j];
          a.tracked = a.tracked || b.tracked;
          a.lead = std::max(a.lead, b.lead);
          a.age = std::max(a.age, b.age);
          a.deficit = std::min(a.deficit, b.deficit);
          remove_hypothesis(j);
        }
    const double best = hyp_count_ ? hyps_[0].rank : 0.0;
    const double least = least_deficit();
    for (std::size_t i = hyp_count_; i-- > 0;) {
      Hypothesis& h = hyps_[i];
      const bool weak = h.rank < params_.prune_rank || h.rank < best - params_.prune_margin;
      h.strikes = weak ? h.strikes + 1 : 0;
      if (h.strikes >= params_.prune_after || h.deficit - least > params_.prune_evidence) remove_hypothesis(i);
    }
  }

  double least_deficit() const {
    double least = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < hyp_count_; ++i) least = std::min(least, hyps_[i].deficit);
    return least;
  }

  /// The hypothesis whose deficit is commit_evidence below every other's (hyp_count_ if none).
  std::size_t evidence_winner() const {
    std::size_t w = 0;
    for (std::size_t i = 1; i < hyp_count_; ++i)
      if (hyps_[i].deficit < hyps_[w].deficit) w = i;
    for (std::size_t i = 0; i < hyp_count_; ++i)
      if (i != w && hyps_[i].deficit - hyps_[w].deficit < params_.commit_evidence) return hyp_count_;
    return hyps_[w].age >= params_.commit_scans && hyps_[w].rank >= params_.commit_rank ? w : hyp_count_;
  }

  /// The commit test and the answer of a relocalizing scan.
  void finish_relocalizing(Result& out, const Request& req) {
    for (std::size_t i = 0; i < hyp_count_; ++i)
      out.candidates[i] = RelocCandidate<Scalar>{hyps_[i].T, hyps_[i].score, hyps_[i].free_space};
    out.candidate_count = hyp_count_;
    if (hyp_count_ == 0) {
      fail(out, TrackerStatus::lost, "no place in the map fits the scans since the track was lost");
      return;
    }
    Hypothesis& b = hyps_[0];
    const double second = hyp_count_ > 1 ? hyps_[1].rank : 0.0;
    const bool leads = b.rank >= params_.commit_rank && b.rank - second >= params_.commit_margin;
    for (std::size_t i = 1; i < hyp_count_; ++i) hyps_[i].lead = 0;
    b.lead = leads ? b.lead + 1 : 0;
    const std::size_t w = b.lead >= params_.commit_scans ? 0 : evidence_winner();
    if (w < hyp_count_) {
      const Hypothesis& h = hyps_[w];
      answer(out, h.tracked ? RelocStage::prior : RelocStage::global, h.T, h.score, h.free_space, h.covariance);
      out.runner_up_score = w == 0 ? second : hyps_[0].rank;
      commit(h.T, req);
      return;
    }
    if (hyp_count_ > 1 && b.rank - second < params_.commit_margin)
      fail(out, TrackerStatus::ambiguous, "several places fit the scans about equally well");
    else
      fail(out, TrackerStatus::relocalizing, "a place leads, not yet clearly for long enough");
  }

  void commit(const Pose& T, const Request& req) {
    mode_ = Mode::tracking;
    pose_ = T;
    P_ = match_covariance();
    hyp_count_ = 0;
    unfit_ = doubt_ = 0;
    accepted_count_ = accepted_head_ = 0;
    reference_count_ = reference_head_ = 0;
    add_accepted(T, req);
  }

  void add_accepted(const Pose& T, const Request& req) {
    accepted_[accepted_head_] = Accepted{T, req.T_odom_base, req.has_odom};
    accepted_head_ = (accepted_head_ + 1) % accepted_.size();
    accepted_count_ = std::min(accepted_count_ + 1, accepted_.size());
  }

  void add_reference(double rank) {
    reference_[reference_head_] = rank;
    reference_head_ = (reference_head_ + 1) % reference_.size();
    reference_count_ = std::min(reference_count_ + 1, reference_.size());
  }

  /// Median rank of the recent accepted scans (0 until three are known: no drop test yet).
  double reference_rank() {
    if (reference_count_ < 3) return 0.0;
    std::copy(reference_.begin(), reference_.begin() + std::ptrdiff_t(reference_count_), reference_sorted_.begin());
    const auto mid = reference_sorted_.begin() + std::ptrdiff_t(reference_count_ / 2);
    std::nth_element(reference_sorted_.begin(), mid, reference_sorted_.begin() + std::ptrdiff_t(reference_count_));
    return *mid;
  }

  /// Keeps this scan's end points (base frame, evenly thinned) with its odometry for the submap.
  void remember_scan(const Request& req, bool accepted) {
    if (slots_.empty() || params_.submap_points_per_scan == 0) return;
    Slot& slot = slots_[scans_ % slots_.size()];
    slot = Slot{};
    if (!req.has_odom) return;
    slot.accepted = accepted;
    const std::size_t n = scan_pts_.size(), m = std::min(n, params_.submap_points_per_scan);
    Vec2* dst = submap_.data() + (scans_ % slots_.size()) * params_.submap_points_per_scan;
    for (std::size_t j = 0; j < m; ++j) dst[j] = scan_pts_[(j * n) / m];
    slot.scan = scans_;
    slot.odom = req.T_odom_base;
    slot.count = m;
  }

  Relocalizer<Scalar>* rel_ = nullptr;
  TrackerParams params_;
  Mode mode_ = Mode::lost;
  Pose pose_;
  Eigen::Matrix3d P_ = Eigen::Matrix3d::Zero();  // covariance of pose_ (x, y, yaw), map frame
  bool have_odom_ = false;
  Pose last_odom_;
  int unfit_ = 0;
  int doubt_ = 0;                 // consecutive weakened fits (see doubt_ratio)
  std::size_t doubt_first_ = 0;   // scan counter of the first of them
  std::size_t scans_ = 0, submap_first_ = 0, last_global_ = 0;
  std::vector<Accepted> accepted_;
  std::size_t accepted_count_ = 0, accepted_head_ = 0;
  std::vector<double> reference_, reference_sorted_;
  std::size_t reference_count_ = 0, reference_head_ = 0;
  PoseHistory<Scalar> history_;
  std::array<Hypothesis, kMaxTrackerHypotheses> hyps_{};
  std::size_t hyp_count_ = 0;
  std::array<Pose, kMaxTrackerHypotheses> poses_{};
  std::array<LocalMatch<Scalar>, kMaxTrackerHypotheses> matches_{};
  std::vector<Vec2> submap_, extra_, scan_pts_;
  std::vector<Slot> slots_;
};

}  // namespace lidarloc
