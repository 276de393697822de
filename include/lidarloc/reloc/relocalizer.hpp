#pragma once
/// @file
/// Relocalizer — kidnapped-robot relocalization of a 2D laser scan on an occupancy map, after
/// paper 001 (Gaussian-historical relocalization with IMU-LiDAR likelihood-field matching), with a
/// global branch-and-bound fallback (Hess et al. 2016). Per request:
///  1. preprocessing: scan → end points (laser frame), dynamic beams removed against the previous
///     scans (§2.1.3, dynamic_filter.hpp), features (§2.1.4, scan_features.hpp), mapped into the
///     robot base frame through the laser mount (eq. (11));
///  2. stage "prior": the 3σ ellipse of the pose history × the yaw window — IMU yaw ± 30° when an
///     IMU yaw is given (§2.2), else the history's 3σ yaw interval — searched exhaustively and
///     coarse-to-fine on the likelihood field (branch_and_bound.hpp), then refined by Gauss–Newton
///     on the smoothed field and polished on the point-to-surface distance (field_refinement.hpp);
///  3. stage "spiral": if the best score is below threshold, the region grows ring by ring with the
///     adaptive step L_k = L_0·r^−k (L_0 = 0.5 m, r = 0.8), each ring searched the same way
///     (excluding what was already searched) until a pose scores enough;
///  4. stage "global" (beyond the paper): a branch-and-bound search of the whole map (all yaws, or
///     the IMU window) on a coarser field, its best distinct optima re-searched locally on the fine
///     field and refined — without a prior, when the spiral fails, and as the cross-check of a
///     prior or spiral answer (a stale history holds look-alikes; only places that could compete
///     with that answer are searched for, which prunes the search);
///  5. validation: inside the map, on a free cell clear of obstacles by robot_radius_m, consistent
///     with the IMU yaw (§2.2, "validated twice"), and beams not through walls (free space);
///  6. decision (beyond the paper): every validated pose is a candidate place; the neighbourhood of
///     the best is probed for a local rival, the places are ranked over all frames of the request
///     (the scan and the previous scans), and a distinct place within the ambiguity margin of the
///     best makes the answer `ambiguous` (the candidates are returned) — unless the history's own
///     trusted answer is among the tied places and the history tells them apart.
/// The score is the mean hit value exp(−d²/2σ²) of all static end points at the pose (1 = every
/// end point on an occupied cell); candidates rank by score × free-space consistency.
///
/// Frames: T_map_base (map frame, REP-103); the scan in the laser frame; T_base_laser the mount.
/// Heap: build() allocates the fields and pyramids (≈ 10 bytes per cell per level); relocalize()
/// reuses its buffers, so after a first request of the same size it allocates nothing.
/// Thread safety: one Relocalizer per thread (requests mutate its workspace); build once per map.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/grid_index.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/grid2d/branch_and_bound.hpp"
#include "lidarloc/reloc/dynamic_filter.hpp"
#include "lidarloc/reloc/field_refinement.hpp"
#include "lidarloc/grid2d/likelihood_field.hpp"
#include "lidarloc/grid2d/likelihood_pyramid.hpp"
#include "lidarloc/core/occupancy_grid.hpp"
#include "lidarloc/reloc/pose_history.hpp"
#include "lidarloc/reloc/reloc_candidate.hpp"
#include "lidarloc/reloc/scan_features.hpp"
#include "lidarloc/core/laser_scan.hpp"

namespace lidarloc {

struct RelocalizerParams {
  LikelihoodFieldParams field;               ///< fine field, at the map's resolution
  double coarse_resolution_m = 0.10;         ///< m, grid of the global stage (an integer multiple of the map's)
  double coarse_sigma_hit_m = 0.15;          ///< m, σ_hit of the coarse field
  int pyramid_levels = 8;                    ///< max-pooled levels (blocks up to 2^(levels−1) cells)
  BranchAndBoundParams search;               ///< rotation step; min_score / max_results set per stage
  double search_min_score = 0.40;            ///< lattice score a prior/spiral candidate needs
  double accept_score = 0.60;                ///< final score needed by the prior stage
  /// Final score needed by the spiral stage. Higher than the prior's: the rings cover ever more
  /// of the map, so a merely plausible pose there is more often a look-alike place (measured in
  /// docs/benchmarks.md); what fails here falls through to the global stage.
  double spiral_accept_score = 0.85;
  double global_search_min_score = 0.35;     ///< coarse-field lattice score a global candidate needs
  double global_accept_score = 0.50;         ///< final score needed by the global stage
  int global_candidates = 12;                ///< distinct coarse optima re-searched on the fine field
  bool use_history = true;                   ///< ablation switch: ignore the pose history
  bool use_imu = true;                       ///< ablation switch: ignore the IMU yaw
  double imu_yaw_window_rad = 0.5235987755982988;  ///< ±30° around the IMU yaw (paper §2.2)
  double imu_consistency_rad = 0.0872664625997165; ///< refined yaw may leave the window by ≤ 5°
  bool enable_spiral = true;
  double spiral_initial_step_m = 0.5;        ///< L_0
  double spiral_decay = 0.8;                 ///< r of L_k = L_0·r^−k
  int spiral_max_rings = 8;
  /// Beyond the paper: a pose the spiral accepts is checked against the global search (see
  /// prior_global_check); off = the spiral's pose is returned as the paper does.
  bool spiral_global_check = true;
  /// Beyond the paper: a pose the prior stage accepts is checked against the global search too, and
  /// the whole map decides (the better place, or `ambiguous`). A stale history (the robot was
  /// carried off) often holds a look-alike that reaches accept_score, so the prior cannot win by
  /// default. Unless it is *trusted*: consistent with the history — found in its 3σ region (the
  /// prior stage) with a yaw inside its 3σ yaw interval (with an IMU the prior stage searches the
  /// IMU window instead: a look-alike in a stale region comes with the robot's new heading, not the
  /// history's) — and scoring at least prior_trust_score on the scan's own points. A trusted answer
  /// is returned without the check (check_trusted_prior = false) or, checked, breaks ties that the
  /// history can tell apart. Off: the prior stage's answer is returned as the paper does (for a
  /// tracking loop, whose history is its own last answers). Costs in docs/benchmarks.md.
  bool prior_global_check = true;
  bool check_trusted_prior = false;
  double prior_trust_score = 0.80;
  /// How far below a stage answer's rank (less twice the ambiguity margin) the coarse lattice score
  /// of a competing place may lie when the global search checks that answer (measured: a validated
  /// place's coarse score is a median 0.10–0.17 above its final rank, more than 0.2 below it for
  /// 0.6–2 % of them; docs/algorithms/reloc.md). 1 = search as without a stage answer.
  double cross_check_allowance = 0.2;
  /// Two distinct places (RelocCandidate, see candidate_separation_*) whose ranks (score ×
  /// free-space consistency) differ by less than max(ambiguity_margin, ambiguity_misfit_fraction ×
  /// (1 − best rank)) make the answer `ambiguous` (no pose; the candidates are returned). The
  /// relative term: the spread of a rank grows with the fraction of the scan that the map does not
  /// explain (people, clutter), so a weak best needs a wider gap. Both chosen from the measured
  /// gaps between the best and the runner-up of right and wrong answers (docs/algorithms/reloc.md).
  /// 0 and 0 = never ambiguous.
  double ambiguity_margin = 0.01;
  double ambiguity_misfit_fraction = 0.25;
  /// Before deciding, the neighbourhood of the best pose (± local_probe_radius_m, yaw ±
  /// candidate_separation_rad, beyond candidate_separation_m) is searched for a distinct local
  /// optimum: along a corridor a pose 0.3–0.7 m off can explain a short scan as well as the true
  /// one, and a whole-map search keeps only optima ≥ 1 m apart. 0 = no probe.
  double local_probe_radius_m = 1.0;
  /// Rank the validated places over every frame of the request — the scan and each previous scan
  /// (same place, other people), each filtered against the others — instead of the scan alone.
  bool rank_with_previous_scans = true;
  bool enable_global = true;
  bool use_dynamic_filter = true;            ///< ablation switch
  /// The dynamic filter's revealed-background exception without the stabilisation frames: a beam
  /// whose range never shrank against any previous scan (an obstacle only ever shortens a beam)
  /// sees the background and is kept. Requiring the newest frame to agree as well dropped the
  /// background behind every person of the newest frame — 30–45 % of a 180° scan's beams at 15 %
  /// people (docs/algorithms/reloc.md).
  DynamicFilterParams dynamic = [] {
    DynamicFilterParams d;
    d.stable_frames = 0;
    return d;
  }();
  bool use_features = true;                  ///< ablation switch (prior and spiral stages)
  /// Features in the global stage too. Off by default: measured, corner-heavy point sets make the
  /// whole-map optimum ambiguous (docs/algorithms/reloc.md); evenly thinned points are used.
  bool global_use_features = false;
  ScanFeatureParams features;
  std::size_t max_points = 400;              ///< points searched/refined (evenly thinned beyond)
  std::size_t global_max_points = 100;       ///< points of the coarse global search
  std::size_t min_points = 10;               ///< fewer static end points: too_few_points
  FieldRefinementParams refinement;
  /// Final point-to-surface polish of every refined pose (field_refinement.hpp): the yaw of a
  /// short-range partial scan, which the smoothed field leaves a few degrees off.
  DistancePolishParams polish;
  /// Free-space check (beyond the paper; the likelihood field alone ignores it): a beam that
  /// crosses an occupied cell more than free_space_tolerance_m before its end point contradicts
  /// the pose. Candidates are ranked by score × consistency and need min_free_space_consistency.
  double free_space_tolerance_m = 0.3;
  double min_free_space_consistency = 0.6;
  std::size_t free_space_beams = 180;        ///< beams checked per candidate (evenly chosen)
  double robot_radius_m = 0.10;              ///< m, clearance from occupied cells at the pose
  /// Validated poses closer than this (m) and with yaws closer than candidate_separation_rad are
  /// one place in RelocalizationResult::candidates (and for runner_up_score). Just above the
  /// 0.2 m an answer is meant to be good to: a rival farther off that scores as well means the
  /// scan cannot place the robot that precisely.
  double candidate_separation_m = 0.25;
  double candidate_separation_rad = 0.3490658503988659;  ///< 20°
  bool allow_unknown_cells = false;          ///< may the robot stand on an unknown cell?

  Status validate() const {
    if (Status s = field.validate(); !s.ok()) return s;
    if (Status s = search.validate(); !s.ok()) return s;
    if (Status s = dynamic.validate(); !s.ok()) return s;
    if (Status s = features.validate(); !s.ok()) return s;
    if (Status s = refinement.validate(); !s.ok()) return s;
    if (Status s = polish.validate(); !s.ok()) return s;
    if (!(ambiguity_margin >= 0 && ambiguity_margin <= 1) || !(ambiguity_misfit_fraction >= 0 && ambiguity_misfit_fraction <= 1) ||
        !(prior_trust_score >= 0 && prior_trust_score <= 1))
      return {ErrorCode::invalid_argument,
              "RelocalizerParams.ambiguity_margin / ambiguity_misfit_fraction / prior_trust_score must be in [0, 1]"};
    if (!(cross_check_allowance >= 0 && cross_check_allowance <= 1))
      return {ErrorCode::invalid_argument, "RelocalizerParams.cross_check_allowance must be in [0, 1]"};
    if (!(local_probe_radius_m >= 0) || !std::isfinite(local_probe_radius_m))
      return {ErrorCode::invalid_argument, "RelocalizerParams.local_probe_radius_m must be >= 0"};
    if (!(coarse_resolution_m > 0)) return {ErrorCode::invalid_argument, "RelocalizerParams.coarse_resolution_m must be > 0"};
    if (!(coarse_sigma_hit_m > 0)) return {ErrorCode::invalid_argument, "RelocalizerParams.coarse_sigma_hit_m must be > 0"};
    if (pyramid_levels < 1 || pyramid_levels > 12)
      return {ErrorCode::invalid_argument, "RelocalizerParams.pyramid_levels must be in [1, 12]"};
    for (double v : {search_min_score, accept_score, spiral_accept_score, global_search_min_score, global_accept_score})
      if (!(v >= 0 && v <= 1)) return {ErrorCode::invalid_argument, "RelocalizerParams: scores must be in [0, 1]"};
    if (global_candidates < 1 || global_candidates > 32)
      return {ErrorCode::invalid_argument, "RelocalizerParams.global_candidates must be in [1, 32]"};
    if (!(imu_yaw_window_rad > 0) || !(imu_consistency_rad >= 0))
      return {ErrorCode::invalid_argument, "RelocalizerParams.imu_yaw_window_rad must be > 0"};
    if (!(spiral_initial_step_m > 0) || !(spiral_decay > 0) || spiral_max_rings < 0)
      return {ErrorCode::invalid_argument, "RelocalizerParams: spiral_initial_step_m, spiral_decay > 0"};
    if (max_points < 3 || global_max_points < 3)
      return {ErrorCode::invalid_argument, "RelocalizerParams.max_points / global_max_points must be >= 3"};
    if (!(robot_radius_m >= 0)) return {ErrorCode::invalid_argument, "RelocalizerParams.robot_radius_m must be >= 0"};
    if (!(candidate_separation_m > 0) || !(candidate_separation_rad > 0) || !std::isfinite(candidate_separation_m))
      return {ErrorCode::invalid_argument, "RelocalizerParams.candidate_separation_m / _rad must be > 0"};
    if (!(free_space_tolerance_m > 0) || !(min_free_space_consistency >= 0 && min_free_space_consistency <= 1) ||
        free_space_beams < 1)
      return {ErrorCode::invalid_argument, "RelocalizerParams: free_space_tolerance_m > 0, consistency in [0, 1]"};
    return {};
  }
};

enum class RelocStage : std::uint8_t { none = 0, prior, spiral, global };
inline const char* to_string(RelocStage s) {
  switch (s) {
    case RelocStage::none: return "none";
    case RelocStage::prior: return "prior";
    case RelocStage::spiral: return "spiral";
    case RelocStage::global: return "global";
  }
  return "unknown";
}

/// `ambiguous`: distinct places explain the scan about equally well (RelocalizationResult::
/// candidates lists them, best first); no pose is returned — wait for more evidence.
enum class RelocStatus : std::uint8_t { ok = 0, not_built, invalid_request, too_few_points, not_found, ambiguous };
inline const char* to_string(RelocStatus s) {
  switch (s) {
    case RelocStatus::ok: return "ok";
    case RelocStatus::not_built: return "not_built";
    case RelocStatus::invalid_request: return "invalid_request";
    case RelocStatus::too_few_points: return "too_few_points";
    case RelocStatus::not_found: return "not_found";
    case RelocStatus::ambiguous: return "ambiguous";
  }
  return "unknown";
}

template <typename Scalar>
struct RelocalizationRequest {
  const LaserScan* scan = nullptr;        ///< required
  Pose2<Scalar> T_base_laser;             ///< laser mount on the robot base
  Span<const LaserScan> previous_scans;   ///< oldest first, same sensor standing still (dynamic filter)
  /// Extra end points in the current base frame, e.g. earlier scans placed by odometry (a local
  /// submap: a wider view makes a place less ambiguous). Searched and scored with the scan's
  /// points; not used by the dynamic filter or the features. Non-finite points are skipped.
  Span<const Eigen::Matrix<Scalar, 2, 1>> extra_points_base;
  /// Optional, parallel to extra_points_base (same size, or empty = unknown): the sensor origin of
  /// each extra point in the current base frame. With it, the extra beams join the free-space
  /// check (a wider view also sees through more of a look-alike's walls).
  Span<const Eigen::Matrix<Scalar, 2, 1>> extra_origins_base;
  const PoseHistory<Scalar>* history = nullptr;  ///< accepted poses before the kidnapping (optional)
  bool has_imu_yaw = false;
  Scalar imu_yaw = 0;                     ///< rad, map frame (e.g. imu_yaw_prior(last yaw, pre-integration))
  Scalar imu_yaw_sigma = 0;               ///< rad, 1σ of imu_yaw (widens the consistency check)
  /// Distinct coarse optima the global stage re-searches for this request (1–32; 0 = the
  /// params' global_candidates) — e.g. more for a tracker that keeps several hypotheses.
  int global_candidates = 0;
};

template <typename Scalar>
struct RelocalizationResult {
  RelocStatus status = RelocStatus::not_found;
  const char* reason = "";
  RelocStage stage = RelocStage::none;
  Pose2<Scalar> T_map_base;
  double score = 0.0;                     ///< mean hit of the static end points at T_map_base
  double lattice_score = 0.0;             ///< the search's score of the chosen lattice pose
  double free_space_consistency = 0.0;    ///< fraction of checked beams not crossing occupied cells
  /// Best score × consistency of a validated alternative more than 1 m away (global stage; 0 =
  /// none): close to score × consistency means the place is ambiguous for this scan.
  double runner_up_score = 0.0;
  Eigen::Matrix<Scalar, 3, 3> covariance = Eigen::Matrix<Scalar, 3, 3>::Zero();  ///< x, y, yaw
  /// Distinct validated places, best first (rank = score × free_space_consistency): for an `ok`
  /// result candidates[0] is the answer and the rest are runner-ups; for `ambiguous` the places
  /// that could not be told apart. Fixed capacity (no heap); entries beyond candidate_count unused.
  RelocCandidateArray<Scalar> candidates{};
  std::size_t candidate_count = 0;
  // Work done.
  std::size_t beams = 0, valid_points = 0, dynamic_removed = 0, static_points = 0, feature_points = 0;
  std::size_t extra_points = 0;          ///< finite extra points used
  bool prior_trusted = false;            ///< the prior stage's answer was consistent and high-scoring
  std::size_t points_searched = 0;
  double reduction_ratio = 0.0;           ///< of the feature step
  bool used_history = false, used_imu = false, used_dynamic_filter = false;
  int spiral_rings = 0;
  std::size_t nodes_scored = 0, leaves_scored = 0, rotations = 0, refinements = 0;
  double best_prior_score = 0.0, best_spiral_score = 0.0, best_global_score = 0.0;  ///< lattice, 0 = none
  bool ok() const { return status == RelocStatus::ok; }
};

/// One pose refined by Relocalizer::match_around.
template <typename Scalar>
struct LocalMatch {
  Pose2<Scalar> T_map_base;
  double score = 0.0;                   ///< mean hit of the static end points (0: no valid pose)
  double free_space_consistency = 0.0;  ///< fraction of checked beams not crossing occupied cells
  Eigen::Matrix<Scalar, 3, 3> covariance = Eigen::Matrix<Scalar, 3, 3>::Zero();  ///< x, y, yaw
  double rank() const { return score * free_space_consistency; }  ///< the relocalizer's ranking
};

template <typename Scalar>
class Relocalizer {
 public:
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Pose = Pose2<Scalar>;
  using Request = RelocalizationRequest<Scalar>;
  using Result = RelocalizationResult<Scalar>;

  Relocalizer() = default;

  /// Precomputes everything that depends only on the map (fields, pyramids, valid-cell masks).
  Status build(const OccupancyGrid& grid, const RelocalizerParams& params) {
    built_ = false;
    if (Status s = params.validate(); !s.ok()) return s;
    if (grid.empty()) return {ErrorCode::empty_input, "Relocalizer: the map is empty"};
    params_ = params;
    if (Status s = fine_.build(grid, params.field); !s.ok()) return s;
    grid_ = grid;
    factor_ = std::max(1, int(std::lround(params.coarse_resolution_m / grid.resolution())));
    const OccupancyGrid coarse = coarsen(grid, factor_);
    LikelihoodFieldParams cp = params.field;
    cp.sigma_hit_m = params.coarse_sigma_hit_m;
    cp.max_distance_m = std::max(params.field.max_distance_m, 3 * cp.sigma_hit_m);
    if (Status s = coarse_.build(coarse, cp); !s.ok()) return s;
    const int levels = params.pyramid_levels;
    fine_pyr_.build(fine_, levels);
    coarse_pyr_.build(coarse_, levels);
    // Valid robot cells: free (or unknown if allowed) and clear of obstacles by robot_radius_m.
    const std::size_t n = grid.cell_count();
    std::vector<std::uint8_t> ok(n), cok(coarse.cell_count(), 0);
    for (int iy = 0; iy < grid.height(); ++iy)
      for (int ix = 0; ix < grid.width(); ++ix) {
        const std::size_t i = grid.index(ix, iy);
        ok[i] = cell_valid(ix, iy) ? 1 : 0;
        if (ok[i]) cok[coarse.index(ix / factor_, iy / factor_)] = 1;
      }
    fine_ok_.build_from_bytes(std::move(ok), grid.width(), grid.height(), levels);
    const Eigen::Vector2d extent(grid.width() * grid.resolution(), grid.height() * grid.resolution());
    grid_centre_ = grid.T_map_grid() * Eigen::Vector2d(0.5 * extent);
    grid_radius_ = 0.5 * extent.norm();
    coarse_ok_.build_from_bytes(std::move(cok), coarse.width(), coarse.height(), levels);
    dynamic_filter_ = DynamicFilter(params.dynamic);
    features_ = ScanFeatureExtractor<Scalar>(params.features);
    built_ = true;
    return {};
  }

  bool built() const { return built_; }
  const RelocalizerParams& params() const { return params_; }
  const LikelihoodField& field() const { return fine_; }
  const LikelihoodField& coarse_field() const { return coarse_; }
  const OccupancyGrid& grid() const { return grid_; }

  /// Static end points of the last request in the base frame (after the dynamic filter, before
  /// features) — e.g. to draw them or to check alignment.
  const std::vector<Vec2>& static_points() const { return static_base_; }

  /// Whether a robot pose passes the map part of the validation (inside, free, clear).
  bool pose_valid(const Pose& T_map_base) const {
    const Eigen::Vector2i c = grid_.cell_of(T_map_base.translation());
    return grid_.in_bounds(c.x(), c.y()) && fine_ok_.level(0).value(c.x(), c.y()) != 0;
  }

  /// Local matches of one request around given poses — for a tracker that follows several pose
  /// hypotheses with the same scan (reloc/tracker.hpp; beyond the paper). The request's points are
  /// prepared as relocalize() prepares them (its history and IMU yaw are not used); then around
  /// each poses[i] the fine field is searched exhaustively by branch and bound over the box
  /// ± half_width_m × yaw ± half_yaw_rad, and the best lattice pose scoring ≥ min_score is refined
  /// as relocalize() refines (Gauss–Newton, then the point-to-surface polish; a zero window — both
  /// half widths ≤ 0 — refines poses[i] itself, without the lattice search). out[i] (poses.size() entries) receives the refined pose, its mean hit (all
  /// static points, extra points included), free-space consistency and covariance; score and
  /// consistency are 0 (pose = poses[i]) when the window holds no valid pose scoring min_score.
  /// No acceptance threshold: the caller decides. The result carries the status (ok, or why the
  /// request failed) and the work done; its pose fields are not set.
  Result match_around(const Request& req, Span<const Pose> poses, double half_width_m, double half_yaw_rad,
                      double min_score, LocalMatch<Scalar>* out) {
    Result res;
    for (std::size_t i = 0; i < poses.size(); ++i) out[i] = LocalMatch<Scalar>{poses[i]};
    if (!start_request(req, res)) return res;
    BranchAndBoundParams bp = params_.search;
    bp.min_score = std::clamp(min_score, 0.0, 1.0);
    bp.max_results = 1;
    const bool refine_only = !(half_width_m > 0) && !(half_yaw_rad > 0);
    const int r = std::max(0, ceil_index<int>(half_width_m / fine_.resolution()));
    for (std::size_t i = 0; i < poses.size(); ++i) {
      if (!poses[i].is_finite()) continue;
      Pose start = poses[i];
      if (!refine_only) {
        const Eigen::Vector2i c = fine_.cell_of(poses[i].translation());
        SearchRegion box;
        box.window = CellBox{c.x() - r, c.y() - r, c.x() + r, c.y() + r}.intersect(full_window(fine_));
        if (box.window.empty()) continue;
        const double yc = double(poses[i].yaw);
        matcher_.match(fine_pyr_, &fine_ok_, fine_.resolution(), fine_.T_map_grid(), pts_, wq_,
                       yc - std::max(0.0, half_yaw_rad), yc + std::max(0.0, half_yaw_rad), box, bp, bb_);
        add_work(res, bb_);
        if (!bb_.found) continue;
        start = bb_.T_map_base.template cast<Scalar>();
      }
      ++res.refinements;
      const FieldRefinementResult<Scalar> fr = refine_on_field(fine_, pts_, w_, start, params_.refinement);
      const FieldRefinementResult<Scalar> pr = polish_on_distance(fine_, polish_pts_, fr.T_map_base, params_.polish);
      const bool polished = pose_valid(pr.T_map_base) && pr.iterations > 0;  // as refine_and_check
      const Pose T = polished ? pr.T_map_base : pose_valid(fr.T_map_base) ? fr.T_map_base : start;
      if (!pose_valid(T)) continue;
      out[i] = LocalMatch<Scalar>{T, fine_.mean_hit(static_base_, T), free_space_consistency(T),
                                  polished ? pr.covariance : fr.covariance};
    }
    res.status = RelocStatus::ok;
    res.stage = RelocStage::prior;
    return res;
  }

  Result relocalize(const Request& req) {
    Result res;
    if (!start_request(req, res)) return res;

    const bool imu = params_.use_imu && req.has_imu_yaw;
    const bool hist = params_.use_history && req.history != nullptr && !req.history->empty();
    res.used_imu = imu;
    res.used_history = hist;
    const double imu_lo = double(req.imu_yaw) - params_.imu_yaw_window_rad;
    const double imu_hi = double(req.imu_yaw) + params_.imu_yaw_window_rad;

    // Stages prior and spiral: the history's region and the rings around it.
    const RelocStage stage = hist ? search_history(req, imu, imu_lo, imu_hi, res) : RelocStage::none;
    if (stage != RelocStage::none) {
      stage_answer_ = answer_of(res);
      // Found in the history's region (the prior stage), with the history's heading, and scoring well.
      res.prior_trusted = stage == RelocStage::prior && scan_score(res.T_map_base) >= params_.prior_trust_score &&
                          req.history->search_region().yaw_contains(res.T_map_base.yaw);
      const bool check = params_.enable_global &&
                         (stage == RelocStage::prior ? params_.prior_global_check && (params_.check_trusted_prior || !res.prior_trusted)
                                                     : params_.spiral_global_check);
      if (!check) {
        rank_with_previous_scans(req, res);
        res.runner_up_score = runner_up(res);
        return finish(res, stage);
      }
    }
    // Stage global: the whole map (all yaws, or the IMU window) decides. Checking a stage's answer,
    // only places that could come within twice the ambiguity margin of it matter (decide()), and a
    // place's coarse lattice score seldom falls more than cross_check_allowance below its final
    // rank: the coarse search may start pruning there, which is what makes the check cheap.
    double min_coarse = params_.global_search_min_score;
    if (stage != RelocStage::none) {
      const RelocCandidate<Scalar> staged{res.T_map_base, res.score, res.free_space_consistency};
      min_coarse = std::max(min_coarse, staged.rank() - 2 * ambiguity_margin(staged) - params_.cross_check_allowance);
    }
    if (params_.enable_global)
      try_global(req, imu ? imu_lo : -pi_v<double>, imu ? imu_hi : pi_v<double>, min_coarse, res);
    return decide(req, res, stage);
  }

 private:
  /// Checks a request and prepares its points; false (res says why) when it cannot be searched.
  bool start_request(const Request& req, Result& res) {
    if (!built_) return fail(res, RelocStatus::not_built, "call build() with a map first"), false;
    if (req.scan == nullptr) return fail(res, RelocStatus::invalid_request, "no scan"), false;
    if (!req.scan->validate().ok()) return fail(res, RelocStatus::invalid_request, "invalid LaserScan metadata"), false;
    if (!req.T_base_laser.is_finite()) return fail(res, RelocStatus::invalid_request, "non-finite laser mount"), false;
    if (req.has_imu_yaw && !std::isfinite(double(req.imu_yaw)))
      return fail(res, RelocStatus::invalid_request, "non-finite IMU yaw"), false;
    if (!req.extra_origins_base.empty() && req.extra_origins_base.size() != req.extra_points_base.size())
      return fail(res, RelocStatus::invalid_request, "extra_origins_base must be empty or parallel to extra_points_base"), false;
    prepare_points(req, res);
    if (res.static_points < params_.min_points)
      return fail(res, RelocStatus::too_few_points, "too few static end points"), false;
    return true;
  }

  /// The fields of a result that describe its pose.
  struct Answer {
    Pose T;
    double score = 0, consistency = 0, lattice = 0;
    Eigen::Matrix<Scalar, 3, 3> covariance = Eigen::Matrix<Scalar, 3, 3>::Zero();
  };
  static Answer answer_of(const Result& r) {
    return {r.T_map_base, r.score, r.free_space_consistency, r.lattice_score, r.covariance};
  }
  static void restore(Result& r, const Answer& a) {
    r.T_map_base = a.T;
    r.score = a.score;
    r.free_space_consistency = a.consistency;
    r.lattice_score = a.lattice;
    r.covariance = a.covariance;
  }

  static Result& fail(Result& r, RelocStatus s, const char* why) {
    r.status = s;
    r.reason = why;
    return r;
  }
  Result& finish(Result& r, RelocStage stage) {
    r.status = RelocStatus::ok;
    r.stage = stage;
    r.reason = "";
    return r;
  }
  bool same_place(const RelocCandidate<Scalar>& a, const RelocCandidate<Scalar>& b) const {
    return lidarloc::same_place(a, b, params_.candidate_separation_m, params_.candidate_separation_rad);
  }
  /// Best rank among the candidates after the first (the answer).
  static double runner_up(const Result& r) {
    double best = 0;
    for (std::size_t i = 1; i < r.candidate_count; ++i) best = std::max(best, r.candidates[i].rank());
    return best;
  }

  /// The prior stage (3σ ellipse) and, when it fails, the spiral rings; the stage that accepted
  /// a pose (res holds it), or none.
  RelocStage search_history(const Request& req, bool imu, double imu_lo, double imu_hi, Result& res) {
    const SearchEllipse<Scalar> e = req.history->search_region();
    double ylo = double(e.yaw_center - e.yaw_half_width), yhi = double(e.yaw_center + e.yaw_half_width);
    if (imu) {
      ylo = imu_lo;
      yhi = imu_hi;
    }
    const CellEllipse ell = ellipse_in_cells(e);
    SearchRegion region;
    region.window = ell.bounding_box().intersect(full_window(fine_));
    region.use_include_ellipse = true;
    region.include_ellipse = ell;
    if (try_region(req, region, ylo, yhi, params_.accept_score, res, res.best_prior_score)) return RelocStage::prior;
    if (!params_.enable_spiral) return RelocStage::none;
    // Square rings around the prior mean, L_k = L0 · r^−k wide.
    double hx = ell.half_x + 0.5, hy = ell.half_y + 0.5;  // cells
    CellBox inner = ell.bounding_box();
    const double res_m = fine_.resolution();
    for (int k = 0; k < params_.spiral_max_rings; ++k) {
      const double Lk = params_.spiral_initial_step_m * std::pow(params_.spiral_decay, -double(k));
      hx += Lk / res_m;
      hy += Lk / res_m;
      SearchRegion ring;
      const CellBox outer{floor_index<int>(ell.cx - hx), floor_index<int>(ell.cy - hy), ceil_index<int>(ell.cx + hx),
                          ceil_index<int>(ell.cy + hy)};
      ring.window = outer.intersect(full_window(fine_));
      if (k == 0) {
        ring.use_exclude_ellipse = true;
        ring.exclude_ellipse = ell;
      } else {
        ring.use_exclude_box = true;
        ring.exclude_box = inner;
      }
      inner = outer;
      res.spiral_rings = k + 1;
      if (ring.window.empty()) break;
      double best = 0;
      const bool hit = try_region(req, ring, ylo, yhi, params_.spiral_accept_score, res, best);
      res.best_spiral_score = std::max(res.best_spiral_score, best);
      if (hit) return RelocStage::spiral;
      if (outer.contains_box(0, 0, fine_.width() - 1, fine_.height() - 1)) break;  // the map is covered
    }
    return RelocStage::none;
  }

  /// The whole map has been searched: res holds the best-ranked validated pose (candidates[0]).
  /// After a probe of its neighbourhood and the ranking over all frames, a distinct place within
  /// the ambiguity margin of the best makes the answer ambiguous. A trusted answer of the history
  /// (prior_trusted) counts as evidence for its place when the history tells that place from every
  /// rival that matters (they fail its Mahalanobis test): within the margin of the best it wins,
  /// and a rival must beat it by more than twice the margin to be the answer (in between:
  /// ambiguous). The history's stage keeps the credit when the answer is its place.
  Result& decide(const Request& req, Result& res, RelocStage stage) {
    if (res.candidate_count == 0) return fail(res, RelocStatus::not_found, "no pose reached the acceptance score");
    probe_neighbourhood(req, res);
    rank_with_previous_scans(req, res);
    const double best = res.candidates[0].rank();
    const double margin = ambiguity_margin(res.candidates[0]);
    const auto within = [&](const RelocCandidate<Scalar>& c, double m) { return m > 0 && c.rank() >= best - m; };
    const bool tie = res.candidate_count >= 2 && within(res.candidates[1], margin);
    RelocCandidate<Scalar> staged{stage_answer_.T, stage_answer_.score, stage_answer_.consistency};
    if (stage != RelocStage::none) evaluate_frames(staged);
    const bool stage_is_best = stage != RelocStage::none && same_place(res.candidates[0], staged);
    res.runner_up_score = runner_up(res);
    if (res.prior_trusted && !stage_is_best && within(staged, 2 * margin)) {
      // The places that rank near or above the history's own: can the history tell them apart?
      bool history_decides = true;
      std::size_t at = res.candidate_count;  // the staged place's entry
      for (std::size_t i = 0; i < res.candidate_count; ++i) {
        if (same_place(res.candidates[i], staged)) {
          if (at == res.candidate_count) at = i;
        } else if (res.candidates[i].rank() >= staged.rank() - margin &&
                   !req.history->needs_relocalization(res.candidates[i].T_map_base)) {
          history_decides = false;
        }
      }
      if (history_decides && !within(staged, margin))
        return fail(res, RelocStatus::ambiguous, "a place elsewhere scores better than the history's, but not clearly");
      if (history_decides) {
        if (at == res.candidate_count) at = res.candidate_count - 1;  // (its entry fell off a full list)
        for (std::size_t j = at; j > 0; --j) {
          res.candidates[j] = res.candidates[j - 1];
          details_[j] = details_[j - 1];
        }
        res.candidates[0] = staged;
        details_[0] = Detail{stage_answer_.lattice, stage_answer_.covariance};
        restore(res, stage_answer_);
        res.score = staged.score;
        res.free_space_consistency = staged.free_space_consistency;
        res.runner_up_score = runner_up(res);
        return finish(res, RelocStage::prior);
      }
    }
    if (tie) {
      // The history's own place, best but tied: the history decides if it tells the rivals apart.
      bool history_decides = res.prior_trusted && stage_is_best;
      for (std::size_t i = 1; i < res.candidate_count && history_decides; ++i)
        if (within(res.candidates[i], margin) && !same_place(res.candidates[i], staged) &&
            !req.history->needs_relocalization(res.candidates[i].T_map_base))
          history_decides = false;
      if (!history_decides)
        return fail(res, RelocStatus::ambiguous, "distinct places explain the scan within the ambiguity margin");
    }
    return finish(res, stage_is_best ? stage : RelocStage::global);
  }

  /// Mean hit of the scan's own static end points at T (without the extra points, whose unfiltered
  /// people and odometry error say nothing about how well the scan fits).
  double scan_score(const Pose& T) const {
    double sum = 0;
    for (std::size_t i = 0; i < scan_points_; ++i) sum += fine_.hit_at<Scalar>(T * static_base_[i]);
    return scan_points_ > 0 ? sum / double(scan_points_) : 0.0;
  }
  /// 1 − the rank of a candidate on the scan's own end points: the noise scale of the ranks.
  double scan_misfit(const RelocCandidate<Scalar>& c) const {
    if (scan_points_ == static_base_.size()) return 1.0 - c.rank();
    return 1.0 - scan_score(c.T_map_base) * c.free_space_consistency;
  }
  /// The rank gap that a distinct place must exceed to be told from the best one c.
  double ambiguity_margin(const RelocCandidate<Scalar>& c) const {
    return std::max(params_.ambiguity_margin, params_.ambiguity_misfit_fraction * scan_misfit(c));
  }

  /// Score and free-space consistency of a candidate as the means over the request's frames: the
  /// scan (with the extra points) and each previous scan (the robot stood still; people differ
  /// from frame to frame, so a rival that happens to explain this frame's people or clutter does
  /// not in the others).
  void evaluate_frames(RelocCandidate<Scalar>& c) const {
    if (frames_ == 0) return;
    double s = c.score, f = c.free_space_consistency;
    const Eigen::Vector2d o = (c.T_map_base * laser_origin_base_).template cast<double>();
    for (std::size_t m = 0; m < frames_; ++m) {
      const std::vector<Vec2>& pts = prev_pts_[m];
      s += fine_.mean_hit(pts, c.T_map_base);
      const std::size_t n = pts.size(), k = std::min(n, params_.free_space_beams);
      std::size_t ok = 0;
      for (std::size_t j = 0; j < k; ++j) ok += beam_clear(o, (c.T_map_base * pts[(j * n) / k]).template cast<double>()) ? 1u : 0u;
      f += k > 0 ? double(ok) / double(k) : 1.0;
    }
    c.score = s / double(frames_ + 1);
    c.free_space_consistency = f / double(frames_ + 1);
  }

  /// The candidates ranked over all frames of the request (evaluate_frames), best first; res's
  /// pose fields follow the new first.
  void rank_with_previous_scans(const Request& req, Result& res) {
    prepare_previous_frames(req, res);
    if (frames_ == 0 || res.candidate_count == 0) return;
    for (std::size_t i = 0; i < res.candidate_count; ++i) evaluate_frames(res.candidates[i]);
    for (std::size_t i = 1; i < res.candidate_count; ++i)  // insertion sort, stable
      for (std::size_t j = i; j > 0 && res.candidates[j].rank() > res.candidates[j - 1].rank(); --j) {
        std::swap(res.candidates[j], res.candidates[j - 1]);
        std::swap(details_[j], details_[j - 1]);
      }
    res.T_map_base = res.candidates[0].T_map_base;
    res.score = res.candidates[0].score;
    res.free_space_consistency = res.candidates[0].free_space_consistency;
    res.lattice_score = details_[0].lattice;
    res.covariance = details_[0].covariance;
  }

  /// Static end points (base frame) of each previous scan the dynamic filter compared with, each
  /// filtered against the other frames (the scan included); frames_ = how many.
  void prepare_previous_frames(const Request& req, Result& res) {
    frames_ = 0;
    if (!params_.rank_with_previous_scans || !res.used_dynamic_filter) return;
    const std::size_t M = std::min(req.previous_scans.size(), params_.dynamic.max_history);
    const std::size_t first = req.previous_scans.size() - M;
    if (prev_pts_.size() < M) prev_pts_.resize(M);
    others_.resize(M);
    for (std::size_t m = 0; m < M; ++m) {
      std::size_t o = 0;
      for (std::size_t q = 0; q < M; ++q)
        if (q != m) others_[o++] = req.previous_scans[first + q];
      others_[o++] = *req.scan;
      const LaserScan& scan = req.previous_scans[first + m];
      dynamic_filter_.filter(scan, Span<const LaserScan>(others_.data(), o), prev_dyn_);
      std::vector<Vec2>& pts = prev_pts_[m];
      pts.clear();
      if (prev_dyn_.status != DynamicFilterStatus::ok) return;  // (cannot happen: the scan's own filter passed)
      for (std::size_t k = 0; k < scan.size(); ++k) {
        const float r = scan.ranges[k];
        if (!scan.is_valid_range(r) || prev_dyn_.dynamic[k]) continue;
        const double a = double(scan.angle_min) + double(k) * double(scan.angle_increment);
        pts.push_back(req.T_base_laser * Vec2(Scalar(r * std::cos(a)), Scalar(r * std::sin(a))));
      }
    }
    frames_ = M;
  }

  /// A fine search of the best candidate's neighbourhood (± local_probe_radius_m, yaw ±
  /// candidate_separation_rad) outside the box of its own place; the refined optimum joins the
  /// candidates (or merges into the best when it converges back).
  void probe_neighbourhood(const Request& req, Result& res) {
    if (!(params_.local_probe_radius_m > 0)) return;
    const Pose c = res.candidates[0].T_map_base;
    const Eigen::Vector2i cc = fine_.cell_of(c.translation());
    const int r = ceil_index<int>(params_.local_probe_radius_m / fine_.resolution());
    const int s = floor_index<int>(params_.candidate_separation_m / fine_.resolution());
    SearchRegion region;
    region.window = CellBox{cc.x() - r, cc.y() - r, cc.x() + r, cc.y() + r}.intersect(full_window(fine_));
    region.use_exclude_box = true;
    region.exclude_box = CellBox{cc.x() - s, cc.y() - s, cc.x() + s, cc.y() + s};
    BranchAndBoundParams bp = params_.search;
    bp.min_score = std::min(params_.search_min_score, params_.global_search_min_score);
    bp.max_results = 1;
    bp.max_rotations = std::min(bp.max_rotations, kProbeMaxRotations);  // (absurd ranges make the step tiny)
    const double yaw = double(c.yaw), dy = params_.candidate_separation_rad;
    matcher_.match(fine_pyr_, &fine_ok_, fine_.resolution(), fine_.T_map_grid(), pts_, wq_, yaw - dy, yaw + dy, region,
                   bp, bb_);
    add_work(res, bb_);
    if (bb_.found) refine_and_check(req, bb_.T_map_base, bb_.score, params_.global_accept_score, res);
  }

  bool cell_valid(int ix, int iy) const {
    const CellState s = grid_.state(ix, iy);
    if (s == CellState::occupied) return false;
    if (s == CellState::unknown && !params_.allow_unknown_cells) return false;
    return double(fine_.distance_m(ix, iy)) >= params_.robot_radius_m - 1e-9;
  }

  static CellBox full_window(const LikelihoodField& f) { return {0, 0, f.width() - 1, f.height() - 1}; }

  CellEllipse ellipse_in_cells(const SearchEllipse<Scalar>& e) const {
    const Eigen::Vector2d c = grid_.T_grid_map() * e.center.template cast<double>() / fine_.resolution();
    const Eigen::Matrix2d R = grid_.T_grid_map().rotation();
    const Eigen::Matrix2d cov = R * e.covariance.template cast<double>() * R.transpose() /
                                (fine_.resolution() * fine_.resolution());
    return CellEllipse::from_covariance(c, cov, double(e.k));
  }

  /// Scan → static end points (base frame) → features → the point sets of the two searches.
  void prepare_points(const Request& req, Result& res) {
    const LaserScan& scan = *req.scan;
    res.beams = scan.size();
    const DynamicFilterResult* dyn = nullptr;
    if (params_.use_dynamic_filter && !req.previous_scans.empty()) {
      dynamic_filter_.filter(scan, req.previous_scans, dyn_result_);
      if (dyn_result_.status == DynamicFilterStatus::ok) {
        dyn = &dyn_result_;
        res.used_dynamic_filter = true;
      }
    }
    laser_pts_.clear();
    beam_idx_.clear();
    for (std::size_t k = 0; k < scan.size(); ++k) {
      const float r = scan.ranges[k];
      if (!scan.is_valid_range(r)) continue;
      ++res.valid_points;
      if (dyn && dyn->dynamic[k]) {
        ++res.dynamic_removed;
        continue;
      }
      const double a = double(scan.angle_min) + double(k) * double(scan.angle_increment);
      laser_pts_.emplace_back(Scalar(r * std::cos(a)), Scalar(r * std::sin(a)));
      beam_idx_.push_back(int(k));
    }
    laser_origin_base_ = req.T_base_laser.translation();
    scan_points_ = laser_pts_.size();
    static_base_.clear();
    for (const Vec2& p : laser_pts_) static_base_.push_back(req.T_base_laser * p);
    extra_origins_.clear();
    extra_have_origins_ = !req.extra_origins_base.empty();
    for (std::size_t i = 0; i < req.extra_points_base.size(); ++i) {
      const Vec2& p = req.extra_points_base[i];
      if (!p.allFinite() || (extra_have_origins_ && !req.extra_origins_base[i].allFinite())) continue;
      static_base_.push_back(p);
      if (extra_have_origins_) extra_origins_.push_back(req.extra_origins_base[i]);
    }
    res.extra_points = static_base_.size() - scan_points_;
    res.static_points = static_base_.size();
    // Feature selection (in the laser frame, where ranges are the beams' own).
    sel_.clear();
    sel_w_.clear();
    if (params_.use_features) {
      features_.extract(laser_pts_, beam_idx_, feats_);
      res.reduction_ratio = feats_.reduction_ratio;
      for (std::size_t k = 0; k < feats_.kept.size(); ++k) {
        sel_.push_back(feats_.kept[k]);
        sel_w_.push_back(feats_.weights[k]);
      }
      for (std::size_t i = scan_points_; i < static_base_.size(); ++i) {
        sel_.push_back(std::uint32_t(i));
        sel_w_.push_back(1.f);
      }
    } else {
      for (std::size_t i = 0; i < static_base_.size(); ++i) {
        sel_.push_back(std::uint32_t(i));
        sel_w_.push_back(1.f);
      }
    }
    res.feature_points = sel_.size();
    thin(sel_, sel_w_, params_.max_points, pts_, w_, wq_);
    all_.resize(static_base_.size());
    all_w_.assign(static_base_.size(), 1.f);
    for (std::size_t i = 0; i < all_.size(); ++i) all_[i] = std::uint32_t(i);
    if (params_.global_use_features || !params_.use_features)
      thin(sel_, sel_w_, params_.global_max_points, gpts_, gw_, gwq_);
    else
      thin(all_, all_w_, params_.global_max_points, gpts_, gw_, gwq_);
    thin(all_, all_w_, params_.max_points, polish_pts_, polish_w_, polish_wq_);  // every static point counts
    res.points_searched = pts_.size();
  }

  /// Evenly thinned copy of the selected points (base frame) with float and integer weights.
  void thin(const std::vector<std::uint32_t>& sel, const std::vector<float>& sel_w, std::size_t max_n,
            std::vector<Vec2>& pts, std::vector<float>& w, std::vector<std::uint16_t>& wq) const {
    pts.clear();
    w.clear();
    wq.clear();
    const std::size_t n = sel.size();
    if (n == 0) return;
    const std::size_t m = std::min(n, max_n);
    for (std::size_t j = 0; j < m; ++j) {
      const std::size_t i = (j * n) / m;  // evenly spaced, keeps the angular order
      pts.push_back(static_base_[sel[i]]);
      w.push_back(sel_w[i]);
      wq.push_back(std::uint16_t(std::max(1L, std::lround(double(sel_w[i]) * 4.0))));
    }
  }

  void add_work(Result& res, const BranchAndBoundResult& b) {
    res.nodes_scored += b.nodes_scored;
    res.leaves_scored += b.leaves_scored;
    res.rotations += b.rotations;
  }

  /// Refines a lattice pose (smoothed field, then the point-to-surface polish) and validates it;
  /// a valid pose joins the candidates, and becomes res's pose when it ranks best. True if valid.
  bool refine_and_check(const Request& req, const Pose2d& lattice, double lattice_score, double accept, Result& res) {
    ++res.refinements;
    const Pose start = lattice.template cast<Scalar>();
    const FieldRefinementResult<Scalar> r = refine_on_field(fine_, pts_, w_, start, params_.refinement);
    const FieldRefinementResult<Scalar> p = polish_on_distance(fine_, polish_pts_, r.T_map_base, params_.polish);
    const bool polished = pose_valid(p.T_map_base) && p.iterations > 0;
    Pose T = polished ? p.T_map_base : r.T_map_base;
    if (!pose_valid(T)) T = start;  // refinement moved it off the valid cells: keep the lattice pose
    if (!pose_valid(T)) return false;
    if (params_.use_imu && req.has_imu_yaw) {
      const double tol = params_.imu_yaw_window_rad +
                         std::max(params_.imu_consistency_rad, 3.0 * double(req.imu_yaw_sigma));
      if (std::abs(angle_diff(double(T.yaw), double(req.imu_yaw))) > tol) return false;
    }
    const double score = fine_.mean_hit(static_base_, T);
    if (score < accept) return false;
    const double consistency = free_space_consistency(T);
    if (consistency < params_.min_free_space_consistency) return false;
    const Detail detail{lattice_score, polished ? p.covariance : r.covariance};
    insert_candidate(res.candidates, res.candidate_count, RelocCandidate<Scalar>{T, score, consistency},
                     params_.candidate_separation_m, params_.candidate_separation_rad, &details_, detail);
    if (!(score * consistency > res.score * res.free_space_consistency)) return true;
    res.T_map_base = T;
    res.score = score;
    res.free_space_consistency = consistency;
    res.lattice_score = lattice_score;
    res.covariance = detail.covariance;
    return true;
  }

  /// Whether the beam from o to its end point e crosses no occupied cell more than
  /// free_space_tolerance_m before e (steps of half a cell).
  bool beam_clear(const Eigen::Vector2d& o, const Eigen::Vector2d& e) const {
    const Eigen::Vector2d d = e - o;
    const double norm = d.norm();
    // Beyond the grid nothing is occupied: the walk ends where the beam has left it for good.
    const double leave = (o - grid_centre_).norm() + grid_radius_;
    const double len = std::min(norm - params_.free_space_tolerance_m, leave);
    if (!(len > 0)) return true;
    const Eigen::Vector2d u = d / norm;
    const double step = 0.5 * grid_.resolution();
    for (double t = step; t < len; t += step) {
      const Eigen::Vector2i c = grid_.cell_of(Eigen::Vector2d(o + t * u));
      if (grid_.is_occupied(c.x(), c.y())) return false;
    }
    return true;
  }

  /// Fraction of (evenly chosen) static beams that do not cross an occupied cell more than
  /// free_space_tolerance_m before their end point, at pose T: up to free_space_beams of the
  /// scan's, and as many of the extra points' when their origins are known.
  double free_space_consistency(const Pose& T) const {
    const std::size_t n = scan_points_;
    const std::size_t n_extra = extra_have_origins_ ? extra_origins_.size() : 0;
    const std::size_t m = std::min(n, params_.free_space_beams), m_extra = std::min(n_extra, params_.free_space_beams);
    if (m + m_extra == 0) return 0.0;
    const Eigen::Vector2d o = (T * laser_origin_base_).template cast<double>();
    std::size_t ok = 0;
    for (std::size_t j = 0; j < m; ++j)
      ok += beam_clear(o, (T * static_base_[(j * n) / m]).template cast<double>()) ? 1u : 0u;
    for (std::size_t j = 0; j < m_extra; ++j) {
      const std::size_t i = (j * n_extra) / m_extra;
      ok += beam_clear((T * extra_origins_[i]).template cast<double>(),
                       (T * static_base_[scan_points_ + i]).template cast<double>())
                ? 1u
                : 0u;
    }
    return double(ok) / double(m + m_extra);
  }

  /// Searches a region of the fine field; accepts its best pose if it validates.
  bool try_region(const Request& req, const SearchRegion& region, double ylo, double yhi, double accept, Result& res,
                  double& best_lattice) {
    BranchAndBoundParams bp = params_.search;
    bp.min_score = params_.search_min_score;
    bp.max_results = 1;
    matcher_.match(fine_pyr_, &fine_ok_, fine_.resolution(), fine_.T_map_grid(), pts_, wq_, ylo, yhi, region, bp, bb_);
    add_work(res, bb_);
    if (!bb_.found) return false;
    best_lattice = std::max(best_lattice, bb_.score);
    return refine_and_check(req, bb_.T_map_base, bb_.score, accept, res);
  }

  /// Whole-map search on the coarse field, then a local fine search and refinement per optimum.
  bool try_global(const Request& req, double ylo, double yhi, double min_coarse_score, Result& res) {
    BranchAndBoundParams bp = params_.search;
    bp.min_score = std::min(1.0, min_coarse_score);
    bp.max_results = req.global_candidates > 0 ? std::min(req.global_candidates, 32) : params_.global_candidates;
    bp.min_separation_cells = std::max(2, int(std::lround(1.0 / coarse_.resolution())));
    SearchRegion all;
    all.window = full_window(coarse_);
    matcher_.match(coarse_pyr_, &coarse_ok_, coarse_.resolution(), coarse_.T_map_grid(), gpts_, gwq_, ylo, yhi, all,
                   bp, bb_);
    add_work(res, bb_);
    if (!bb_.found) return false;
    res.best_global_score = bb_.score;
    coarse_hits_ = bb_.candidates;
    const double coarse_step = bb_.angular_step_rad;
    bool accepted = false;
    for (const BranchAndBoundCandidate& c : coarse_hits_) {
      // Fine search around the coarse optimum: ± (factor + 2) cells, ± 1.5 coarse rotation steps.
      const Eigen::Vector2i fc = fine_.cell_of(c.T_map_base.translation());
      const int r = factor_ + 2;
      SearchRegion local;
      local.window = CellBox{fc.x() - r, fc.y() - r, fc.x() + r, fc.y() + r}.intersect(full_window(fine_));
      BranchAndBoundParams lp = params_.search;
      lp.min_score = std::min(params_.search_min_score, params_.global_search_min_score);
      lp.max_results = 1;
      const double yc = c.T_map_base.yaw;
      matcher_.match(fine_pyr_, &fine_ok_, fine_.resolution(), fine_.T_map_grid(), pts_, wq_, yc - 1.5 * coarse_step,
                     yc + 1.5 * coarse_step, local, lp, bb_);
      add_work(res, bb_);
      if (!bb_.found) continue;
      if (refine_and_check(req, bb_.T_map_base, bb_.score, params_.global_accept_score, res)) accepted = true;
    }
    return accepted;
  }

  /// Rotations of the neighbourhood probe at most: ±20° at the automatic step of a 5 m scan on a
  /// 5 cm grid is ≈ 70.
  static constexpr int kProbeMaxRotations = 128;

  RelocalizerParams params_;
  bool built_ = false;
  OccupancyGrid grid_;
  int factor_ = 2;
  LikelihoodField fine_, coarse_;
  LikelihoodPyramid fine_pyr_, coarse_pyr_, fine_ok_, coarse_ok_;
  // Per-request workspace (reused).
  DynamicFilter dynamic_filter_;
  DynamicFilterResult dyn_result_;
  ScanFeatureExtractor<Scalar> features_;
  ScanFeatures<Scalar> feats_;
  std::vector<Vec2> laser_pts_, static_base_, pts_, gpts_, polish_pts_;
  std::vector<Vec2> extra_origins_;  // sensor origin of static_base_[scan_points_ + i], when known
  bool extra_have_origins_ = false;
  Vec2 laser_origin_base_ = Vec2::Zero();
  std::size_t scan_points_ = 0;  // static_base_[0, scan_points_) come from the scan, the rest are extra
  std::vector<int> beam_idx_;
  std::vector<std::uint32_t> sel_, all_;
  std::vector<float> sel_w_, all_w_, w_, gw_, polish_w_;
  std::vector<std::uint16_t> wq_, gwq_, polish_wq_;
  BranchAndBoundMatcher matcher_;
  BranchAndBoundResult bb_;
  std::vector<BranchAndBoundCandidate> coarse_hits_;
  Eigen::Vector2d grid_centre_ = Eigen::Vector2d::Zero();  // map frame
  double grid_radius_ = 0;                                 // m, half the grid's diagonal
  Answer stage_answer_;  // the prior or spiral stage's pose, before the global search
  /// Per candidate (parallel to RelocalizationResult::candidates): what only the answer reports.
  struct Detail {
    double lattice = 0;
    Eigen::Matrix<Scalar, 3, 3> covariance = Eigen::Matrix<Scalar, 3, 3>::Zero();
  };
  std::array<Detail, kMaxRelocCandidates> details_{};
  // The previous scans' static points (rank_with_previous_scans).
  std::vector<LaserScan> others_;
  DynamicFilterResult prev_dyn_;
  std::vector<std::vector<Vec2>> prev_pts_;
  std::size_t frames_ = 0;
};

}  // namespace lidarloc
