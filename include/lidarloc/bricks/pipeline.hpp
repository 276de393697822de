#pragma once
/// @file
/// BrickPipeline — the thesis's detection pipeline (paper 002, §3.1, Fig. 3.1) per LiDAR frame:
///   ground filter (local planes, ground_filter.hpp) → rings of the non-ground points (rings.hpp)
///   → split-and-merge line segments per ring (split_merge.hpp, Algorithm 1, §3.2) → brick class
///   by length and height (classify.hpp) → the segments into the symbolic map with low confidence
///   (symbolic_map.hpp, §2.5.1) → the EM pile detector per colour on the brick segments of the
///   last pile_history_frames frames (em_pile.hpp, Algorithm 4, §3.3), each observation cut to
///   one pile's length and the frame's piles kept from overlapping (pile_extent_check,
///   pile_overlap_check), accepted piles into the map with high confidence → the RANSAC brick fit on the accepted piles' segments of this
///   frame (pattern_ransac.hpp, §3.4.1) → the EM pattern fit on every brick cluster of the map,
///   confidences as priors (em_pattern.hpp, §3.4.2) → the UAV wall's pattern (k_destination) by
///   the same EM fitter on the wall clusters, its side from the wall segments' directions.
///
/// Inputs: a frame in the sensor frame and the sensor's pose in the map frame (the robot's
/// localization). The map persists across frames (reset() empties it).
/// Pattern estimate: the latest RANSAC fit once one was found (the thesis's precise detector),
/// else the EM fit when its confidence reaches min_em_confidence. The EM fit starts from the
/// previous estimate and still runs its escapes (φ + π, population). The EM φ is passed to RANSAC
/// as the prior direction that resolves the single-colour half-turn ambiguity (pattern_ransac.hpp).
///
/// Heap: the pipeline owns every buffer. After warm-up, a frame of no more points, segments and
/// map objects than seen before allocates nothing (the map's capacity is reserved up front; the
/// EM fitter's buffers grow with the map). Thread safety: one pipeline per thread. No exceptions.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include "lidarloc/bricks/brick_types.hpp"
#include "lidarloc/bricks/classify.hpp"
#include "lidarloc/bricks/colour_segments.hpp"
#include "lidarloc/bricks/detail/pile_footprint.hpp"
#include "lidarloc/segmentation/ground_filter.hpp"
#include "lidarloc/bricks/pattern_ransac.hpp"
#include "lidarloc/bricks/symbolic_map.hpp"
#include "lidarloc/core/grid_index.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/rigid3.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/estimation/em_pattern.hpp"
#include "lidarloc/estimation/em_pile.hpp"
#include "lidarloc/segmentation/rings.hpp"
#include "lidarloc/segmentation/split_merge.hpp"

namespace lidarloc {

/// Split-and-merge for the pipeline. Deviations from Table 4.1 (C = S = 0.07 m, IEPF chord),
/// measured on the simulated arena (docs/algorithms/bricks.md): with the VLP-16's ±3 cm range noise
/// seen head-on, neighbouring points of one face differ by > 0.07 m often enough to cut a 1.8 m
/// face into "red" and "green" pieces, and a noisy end point tilts the IEPF chord into extra
/// splits. C = 0.09 m (still below the 0.1 m gap between bricks) and the least-squares split line
/// cut the false piles of the arena runs by a factor of about three.
inline SplitMergeParams brick_split_defaults() {
  SplitMergeParams p;
  p.cluster_distance_m = 0.09;
  p.split_line = LineFitMethod::least_squares;
  return p;
}

struct BrickPipelineParams {
  GroundFilterParams ground{};
  RingSplitParams rings{};
  SplitMergeParams split = brick_split_defaults();
  BrickClassifyParams classify{};
  SymbolicMapParams map{};
  EmPileParams pile{};
  EmPatternParams pattern{};
  PatternRansacParams ransac{};
  double segment_confidence = 0.1;  ///< map confidence of one line segment ("low", §3.1)
  double pile_confidence = 1.0;     ///< map confidence of an accepted pile ("high", §3.1)
  /// Map clusters polled for the pattern fit: confidence at least this.
  double min_cluster_confidence = 0.1;
  double min_em_confidence = 0.5;  ///< EM estimate reported from this confidence on
  /// Beyond the thesis — two tests against the false bricks of its Table 4.2 (people, trees, a
  /// partly hidden wall). (1) Clearance: a pile is 0.4 m high, so a brick segment with a point of
  /// height in [clear_min_height_m, clear_max_height_m] within clear_cell_m (xy, map frame) of it
  /// is the foot of something taller (a wall, a person) and is dropped. The upper bound keeps tree
  /// crowns from vetoing. (2) Bulge: the chord of a 0.4 m trunk or a person (a cylinder) passes the
  /// straightness test (its sagitta is below S); the mean signed offset of its central half from
  /// the line, minus that of its outer half, reveals the arc. Bricks are flat: above max_bulge_m
  /// the segment is dropped. 0 disables either test.
  double clear_min_height_m = 0.6;
  double clear_max_height_m = 1.6;
  double clear_cell_m = 0.1;
  double max_bulge_m = 0.02;
  /// Brick segments farther than this from the sensor (xy) are dropped: beyond ~10 m one ring
  /// per ground cell cannot fix a slope, and the arena's ramps seen from afar pass for bricks
  /// (the failure of the thesis's §4.2). Two layers of a pile are visible only below ~6 m
  /// anyway (§3.1). ∞: no limit.
  double max_brick_range_m = 10.0;
  /// (3) Occlusion: a brick segment whose ring neighbour beyond an end (within
  /// occlusion_max_gap_rad of azimuth) is nearer to the sensor by more than occlusion_margin_m is
  /// partly hidden, so its length is only a lower bound (a hidden orange brick passes for a red
  /// one): dropped. 0 disables.
  double occlusion_margin_m = 0.15;
  double occlusion_max_gap_rad = deg_to_rad(1.0);
  /// Beyond the thesis — rule (e) of is_pile: within pile_radius_m of a pile of colour c, this
  /// frame's segments of c must be at least as many as those of any other colour. Partial faces
  /// (a ring crossing a brick's top edge) give pieces of brick length of the wrong colour; on a
  /// pile of another colour they can pass rules (a)–(d). The pattern's piles are ≥ 1.75 m apart (k_pile;
  /// ≥ 1.35 m with pile_gap_m = 0.1).
  bool require_dominant_colour = true;
  /// Beyond the thesis — once a pattern estimate exists (RANSAC, or EM at min_em_confidence), a
  /// pile farther than this from its colour's predicted centre μ + k_c v is rejected: the global
  /// model vetoes a wrong-coloured "pile" on a neighbouring pile, and a pile seen from one end
  /// whose centre (the visible faces' mean) lies 0.5–0.7 m off. 0.5 m: the pattern estimate is
  /// within 0.1 m (RANSAC: mm) in ≥ 97 % of the arena frames, and the piles' half-widths are
  /// 0.1–0.75 m (docs/algorithms/bricks.md; 1 m before, the pile radius). 0 disables.
  double pattern_gate_m = 0.5;
  /// Beyond the thesis — a pile's centre from its known footprint (footprint_center()): the
  /// detector's centre is the mean of the segments' midpoints, biased toward the faces in view when
  /// a pile is seen from one end (the 0.50–0.51 m off reports of docs/benchmarks.md). The pile's
  /// length L along its axis is known from its brick class and count (the pattern model): when
  /// the members span no more than L, the centre along the axis is the middle of their extent.
  /// false: the detector's centre.
  bool footprint_center = true;
  /// footprint_center() acts only when the members' directions agree (|Σ doubled-angle vectors| /
  /// Σ |d|², in [0, 1]; 1: all parallel): else the axis is unknown and the detector's centre stays.
  double footprint_min_coherence = 0.5;
  /// Beyond the thesis — a pile observation holds one pile (pile_extent_check): the members'
  /// endpoints must span no more than the pile's length L (known from the pattern model: red
  /// 1.5 m, green 1.3, blue 1.2, orange 1.8) plus pile_extent_tolerance_m along the pile's axis
  /// (detail::pile_footprint_window). A hypothesis spanning more combines segments of two piles —
  /// the red and green piles are 1.9 m apart and 0.5 m end to end (0.1 m in closer layouts), and
  /// partial faces of one pile give pieces of the other's brick length, which the 1 m pile radius
  /// and σ = 1 m EM gather into one observation between them — or of a pile and clutter. The
  /// detector then runs again on the members of the window of length L + tolerance that holds the
  /// most segment length (the pile with the most evidence); the rest are not this pile. The
  /// tolerance covers a face's endpoints beyond its brick (range noise, the split point) and
  /// stays below a neighbouring pile's nearest whole brick face at the closest gap (0.1 m + 0.3 m).
  bool pile_extent_check = true;
  double pile_extent_tolerance_m = 0.15;
  /// Beyond the thesis — piles do not overlap (pile_overlap_check): two piles of one frame whose
  /// footprints (length L along the axis, 0.2 m across) overlap by more than
  /// pile_overlap_tolerance_m on the line between their centres cannot both be right; the one
  /// with fewer members is dropped (both when equal). Catches an observation made of pieces at the
  /// junction of two adjacent piles (within one pile's length, so the extent check keeps it) next
  /// to the true neighbour. The tolerance absorbs two true neighbours' centre errors (≤ 0.1–0.2 m
  /// each on the arena) at the closest layouts (0.1 m between their ends).
  bool pile_overlap_check = true;
  double pile_overlap_tolerance_m = 0.3;
  /// Beyond the per-frame detector — evidence across frames: the pile detector runs on the
  /// brick segments classified in the last pile_history_frames frames (map frame), not on this
  /// frame's alone; the thesis runs it on the symbolic map, which accumulates (§3.1, §3.3). A face
  /// missed in this frame (cut by the range noise, the occlusion test, a person passing) is still
  /// evidence from the previous ones, so a pile that is in view is reported in more frames. 1:
  /// this frame only. The RANSAC fit still takes this frame's members only (its correspondences
  /// need one consistent view).
  std::uint32_t pile_history_frames = 3;
  /// The pile layout the pattern model assumes: the gap between neighbouring piles' ends (m;
  /// BrickPatternModel::mbzirc2020). kPileGapM = k_pile of Table 4.1.
  double pile_gap_m = kPileGapM;
  bool run_ransac = true;
  bool run_pattern_em = true;
  /// The UAV wall's own pattern (k_destination, Table 4.1): the same EM pattern fitter on the
  /// map's wall clusters with the wall's four segment centres as components; the half-turn
  /// ambiguity of the centres (k = ∓6/√2, ∓2/√2 is symmetric) is resolved by the directions of
  /// the wall segments seen (a W turned by π is an M: each segment's predicted direction turns
  /// by 90°). See fit_wall().
  bool run_wall_fit = true;
  std::uint32_t wall_direction_memory = 256;  ///< wall segments kept for the direction test
  /// Wall clusters used: confidence at least this (five detections at segment_confidence 0.1) —
  /// long straight structures elsewhere (the arena's fence, a row of trunks) give single ones.
  double wall_min_cluster_confidence = 0.5;
  std::uint32_t pattern_every_n_frames = 1;  ///< EM pattern fit period (deterministic: §4.3)
  /// The colour path (§3.6, Algorithm 6; colour_segments.hpp): used only in frames given an
  /// image, with a camera set (BrickPipeline::set_camera).
  BrickColourParams colour{};

  /// The thesis's values (Table 4.1) with the arena bounds set on the map and the pile detector.
  static BrickPipelineParams with_arena(double min_x, double max_x, double min_y, double max_y) {
    BrickPipelineParams p;
    p.map.min_x_m = p.pile.min_x_m = min_x;
    p.map.max_x_m = p.pile.max_x_m = max_x;
    p.map.min_y_m = p.pile.min_y_m = min_y;
    p.map.max_y_m = p.pile.max_y_m = max_y;
    return p;
  }
  const char* invalid_reason() const {
    if (const char* w = ground.invalid_reason()) return w;
    if (const char* w = rings.invalid_reason()) return w;
    if (const char* w = split.invalid_reason()) return w;
    if (const char* w = classify.invalid_reason()) return w;
    if (const char* w = map.invalid_reason()) return w;
    if (const char* w = pile.invalid_reason()) return w;
    if (const char* w = pattern.invalid_reason()) return w;
    if (const char* w = ransac.invalid_reason()) return w;
    if (!(segment_confidence > 0.0) || !std::isfinite(segment_confidence)) return "BrickPipelineParams::segment_confidence must be > 0";
    if (!(pile_confidence > 0.0) || !std::isfinite(pile_confidence)) return "BrickPipelineParams::pile_confidence must be > 0";
    if (!(min_cluster_confidence >= 0.0)) return "BrickPipelineParams::min_cluster_confidence must be >= 0";
    if (!(min_em_confidence >= 0.0 && min_em_confidence <= 1.0)) return "BrickPipelineParams::min_em_confidence must be in [0, 1]";
    if (!(clear_cell_m >= 0.0) || !(clear_max_height_m > clear_min_height_m))
      return "BrickPipelineParams: clear_cell_m >= 0 and clear_max_height_m > clear_min_height_m required";
    if (!(max_brick_range_m > 0.0)) return "BrickPipelineParams::max_brick_range_m must be > 0";
    if (!(pattern_gate_m >= 0.0)) return "BrickPipelineParams::pattern_gate_m must be >= 0";
    if (!(pile_gap_m >= 0.0 && pile_gap_m <= 5.0)) return "BrickPipelineParams::pile_gap_m must be in [0, 5] m";
    if (!(pile_extent_tolerance_m >= 0.0) || !std::isfinite(pile_extent_tolerance_m))
      return "BrickPipelineParams::pile_extent_tolerance_m must be >= 0";
    if (!(pile_overlap_tolerance_m >= 0.0) || !std::isfinite(pile_overlap_tolerance_m))
      return "BrickPipelineParams::pile_overlap_tolerance_m must be >= 0";
    if (!(footprint_min_coherence >= 0.0 && footprint_min_coherence <= 1.0))
      return "BrickPipelineParams::footprint_min_coherence must be in [0, 1]";
    if (!(max_bulge_m >= 0.0)) return "BrickPipelineParams::max_bulge_m must be >= 0";
    if (pattern_every_n_frames < 1) return "BrickPipelineParams::pattern_every_n_frames must be >= 1";
    if (pile_history_frames < 1 || pile_history_frames > 1000) return "BrickPipelineParams::pile_history_frames must be in [1, 1000]";
    if (!(wall_min_cluster_confidence >= 0.0)) return "BrickPipelineParams::wall_min_cluster_confidence must be >= 0";
    if (const char* w = colour.invalid_reason()) return w;
    if (wall_direction_memory < 1 || wall_direction_memory > 100000)
      return "BrickPipelineParams::wall_direction_memory must be in [1, 100000]";
    return nullptr;
  }
  Status validate() const {
    if (const char* why = invalid_reason()) return {ErrorCode::invalid_argument, why};
    return {};
  }
};

/// A classified line segment of the frame, map frame.
struct BrickSegment {
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();  ///< endpoints (map frame)
  Eigen::Vector2d mid = Eigen::Vector2d::Zero();  ///< xy midpoint (map frame)
  double length_m = 0.0;   ///< corrected length estimate
  double height_m = 0.0;   ///< mean height above the local ground
  BrickClass cls = BrickClass::none;
  int layer = 0;
  std::uint32_t segment = 0;  ///< index into BrickPipeline::line_segments()
  /// Colour path: a partial face assigned by its colour (pile evidence, not a RANSAC brick).
  bool partial = false;
};

/// A pile accepted by the EM pile detector in this frame.
struct BrickPile {
  BrickClass colour = BrickClass::red;
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  ///< map frame (footprint_center() applied)
  Eigen::Vector2d detector_center = Eigen::Vector2d::Zero();  ///< the pile detector's (EM + mean shift)
  std::uint32_t members = 0;                         ///< segments within the pile radius
  /// Unit direction of its row (map frame) from its members (detail::pile_axis); zero when their
  /// directions disagree (footprint_min_coherence).
  Eigen::Vector2d axis = Eigen::Vector2d::Zero();
};

enum class PatternSource : std::uint8_t { none, em, ransac };
inline const char* to_string(PatternSource s) {
  switch (s) {
    case PatternSource::none: return "none";
    case PatternSource::em: return "em";
    case PatternSource::ransac: return "ransac";
  }
  return "unknown";
}

struct BrickPatternEstimate {
  PatternSource source = PatternSource::none;
  Pose2d T_map_pattern;     ///< (x, y, φ): μ and the direction v of eq. 3.1
  double confidence = 0.0;  ///< EM: support in [0, 1]; RANSAC: 1
  std::uint32_t frame = 0;  ///< frame of the estimate
  bool valid() const { return source != PatternSource::none; }
};

enum class BrickPipelineStatus { ok = 0, invalid_params, invalid_pose, empty_input };
inline const char* to_string(BrickPipelineStatus s) {
  switch (s) {
    case BrickPipelineStatus::ok: return "ok";
    case BrickPipelineStatus::invalid_params: return "invalid_params";
    case BrickPipelineStatus::invalid_pose: return "invalid_pose";
    case BrickPipelineStatus::empty_input: return "empty_input";
  }
  return "unknown";
}

struct BrickFrameResult {
  BrickPipelineStatus status = BrickPipelineStatus::empty_input;
  const char* reason = "no points";
  std::uint32_t frame = 0;
  std::size_t points = 0, ground_points = 0, line_segments = 0;
  std::array<std::size_t, kBrickClassCount> per_class{};  ///< classified segments per class
  std::size_t rejected_clearance = 0, rejected_bulge = 0, rejected_range = 0, rejected_occluded = 0;  ///< brick-length segments dropped
  std::size_t piles = 0;
  std::size_t piles_rejected_colour = 0;  ///< rule (e)
  std::size_t piles_rejected_pattern = 0; ///< farther than pattern_gate_m from the predicted centre
  std::size_t piles_split = 0;            ///< hypotheses spanning more than one pile, cut to one (pile_extent_check)
  std::size_t piles_rejected_overlap = 0; ///< overlapping another pile of the frame (pile_overlap_check)
  /// Per colour: "" when a pile was accepted (or the detector did not run), else why not (too few segments, the detector's
  /// reason, rule (e), the pattern gate) — a diagnostic, static strings.
  std::array<const char*, kBrickColourCount> pile_reason{{"", "", "", ""}};
  /// Per colour: hypotheses the detector rejected, per is_pile rule (a)–(d) (PileRule order).
  std::array<std::array<std::uint32_t, 4>, kBrickColourCount> pile_rejected_by{};
  PatternRansacStatus ransac = PatternRansacStatus::empty_input;
  EmStatus em = EmStatus::empty_input;
  bool em_ran = false;
  double em_confidence = 0.0;
  PatternStart em_start = PatternStart::initial;
  BrickPatternEstimate pattern;  ///< the current estimate (see the file comment)
  BrickPatternEstimate pattern_em, pattern_ransac;  ///< the latest of each kind
  /// The UAV wall's pattern (x, y, φ as wall_segments_pattern_frame()), EM; invalid until its
  /// confidence reaches min_em_confidence. wall_votes: remembered wall segments agreeing with φ /
  /// with φ + π at the latest wall fit (a fit runs in frames with a wall segment).
  BrickPatternEstimate wall;
  std::uint32_t wall_votes_for = 0, wall_votes_against = 0;
  std::size_t map_objects = 0;
  /// The colour path (frames given an image): whether it ran, else why not ("" when no image was
  /// given), the points coloured (those of the segments whose class the colour can change:
  /// BrickPipeline::segment_heights), and what the colour did to the pieces of the segments.
  bool colour_used = false;
  const char* colour_reason = "";
  std::size_t coloured_points = 0;
  std::size_t colour_split_segments = 0;  ///< segments cut into several colour pieces
  std::size_t colour_confirmed = 0, colour_rejected_mismatch = 0, colour_rejected_not_paint = 0, colour_partial = 0;
  std::size_t colour_uncoloured = 0;      ///< brick-length pieces without colour (LiDAR-only decision)
  bool ok() const { return status == BrickPipelineStatus::ok; }
};

template <typename Scalar = float>
class BrickPipeline {
 public:
  using Segment = RingSegment<Scalar>;
  BrickPipeline() { reset(BrickPipelineParams{}); }
  explicit BrickPipeline(const BrickPipelineParams& p) { reset(p); }

  /// New parameters, empty map, no estimate.
  Status reset(const BrickPipelineParams& p) {
    params_ = p;
    status_ = p.validate();
    map_.reset(p.map);
    model_ = BrickPatternModel::mbzirc2020(p.pile_gap_m);
    for (std::size_t c = 0; c < kBrickColourCount; ++c)
      components_[c] = PatternComponent{std::uint32_t(c), model_.pile_offsets_m[c]};
    // Each pile's length along its axis: from its first brick's near end to its last brick's far end.
    for (std::size_t c = 0; c < kBrickColourCount; ++c) {
      double lo = 0.0, hi = 0.0;
      bool any = false;
      for (const PatternBrick& b : model_.bricks) {
        if (b.pile != c) continue;
        lo = any ? std::min(lo, b.along_m - 0.5 * b.length_m) : b.along_m - 0.5 * b.length_m;
        hi = any ? std::max(hi, b.along_m + 0.5 * b.length_m) : b.along_m + 0.5 * b.length_m;
        any = true;
      }
      pile_length_m_[c] = hi - lo;
    }
    em_est_ = ransac_est_ = BrickPatternEstimate{};
    frame_ = 0;
    history_.clear();
    if (status_.ok()) history_.reserve(std::size_t(p.pile_history_frames) * 64);
    for (std::size_t k = 0; k < wall_components_.size(); ++k)
      wall_components_[k] = PatternComponent{std::uint32_t(index_of(BrickClass::wall)), kWallOffsetsM[k]};
    wall_est_ = BrickPatternEstimate{};
    wall_dirs_.clear();
    wall_dir_next_ = 0;
    wall_votes_for_ = wall_votes_against_ = 0;
    if (status_.ok()) wall_dirs_.reserve(p.wall_direction_memory);
    return status_;
  }
  const BrickPipelineParams& params() const { return params_; }

  /// The camera of the colour path: intrinsics and LiDAR → camera extrinsics (p_cam = R p_lidar
  /// + t). An invalid camera is reported here and frames then fall back to LiDAR only.
  Status set_camera(const PinholeCamera<double>& camera, const Rigid3d& T_cam_lidar) {
    return colour_.set_camera(camera, T_cam_lidar);
  }

  /// One frame: `view` in the sensor frame, T_map_sensor the sensor's pose.
  BrickFrameResult process(const PointView& view, const Rigid3d& T_map_sensor) { return process(view, T_map_sensor, nullptr); }

  /// One frame with the camera image taken with it (the colour path, §3.6); nullptr or a frame
  /// the camera cannot colour (no camera set, another image size): LiDAR only, with the reason in
  /// BrickFrameResult::colour_reason.
  BrickFrameResult process(const PointView& view, const Rigid3d& T_map_sensor, const Image* image) {
    BrickFrameResult r;
    r.frame = frame_++;
    segments_.clear();
    piles_.clear();
    pile_member_segments_.clear();
    pile_member_begin_.assign(1, 0u);
    bricks_.clear();
    if (!status_.ok()) {
      r.status = BrickPipelineStatus::invalid_params;
      r.reason = params_.invalid_reason();
      return r;
    }
    if (!T_map_sensor.matrix().allFinite()) {
      r.status = BrickPipelineStatus::invalid_pose;
      r.reason = "T_map_sensor is not finite";
      return r;
    }
    const GroundFilterResult g = ground_.apply(view, params_.ground);
    r.points = g.points;
    r.ground_points = g.ground_points;
    if (!g.ok()) {
      r.status = g.status == GroundFilterStatus::invalid_params ? BrickPipelineStatus::invalid_params
                                                                 : BrickPipelineStatus::empty_input;
      r.reason = g.reason;
      finish(r);
      return r;
    }
    // Rings of the non-ground points, then lines per ring.
    keep_.clear();
    const auto& heights = ground_.heights();
    for (std::uint32_t i = 0; i < view.size(); ++i)
      if (!ground_.is_ground(i) && std::isfinite(double(heights[i]))) keep_.push_back(i);
    r.status = BrickPipelineStatus::ok;
    r.reason = "";
    if (!keep_.empty() && rings_.split(view, IndexSpan(keep_.data(), keep_.size()), params_.rings).ok()) {
      lines_.segment_rings(view, rings_, params_.split);
      index_rings(view.size());
    } else {
      lines_.clear();
    }
    r.line_segments = lines_.segments().size();
    segment_heights();
    colour_frame_ = false;
    if (image) {
      const char* why = colour_.colour_points(view, IndexSpan(colour_idx_.data(), colour_idx_.size()), *image, params_.colour);
      colour_frame_ = why == nullptr;
      r.colour_used = colour_frame_;
      r.colour_reason = why ? why : "";
      r.coloured_points = colour_.coloured_points();
    }
    collect_tall(view, T_map_sensor);
    classify(view, T_map_sensor, r);
    detect_piles(r);
    if (params_.run_pattern_em && (r.frame % params_.pattern_every_n_frames) == 0) fit_pattern_em(r);
    if (params_.run_ransac) fit_pattern_ransac(T_map_sensor, r);
    if (params_.run_wall_fit) fit_wall(r);
    finish(r);
    return r;
  }

  /// This frame's classified segments (class ≠ none).
  const std::vector<BrickSegment>& segments() const { return segments_; }
  /// This frame's accepted piles.
  const std::vector<BrickPile>& piles() const { return piles_; }
  /// The members of piles()[k] that are segments of this frame (indices into segments()); the
  /// others are from the previous pile_history_frames − 1 frames.
  Span<const std::uint32_t> pile_members(std::size_t k) const {
    if (k + 1 >= pile_member_begin_.size()) return {};
    return {pile_member_segments_.data() + pile_member_begin_[k], pile_member_begin_[k + 1] - pile_member_begin_[k]};
  }
  /// All line segments of this frame (sensor frame), classified or not; point indices via
  /// line_points().
  const std::vector<Segment>& line_segments() const { return lines_.segments(); }
  IndexSpan line_points(const Segment& s) const { return lines_.points(s); }
  const SymbolicMap& map() const { return map_; }
  const GroundFilter<Scalar>& ground() const { return ground_; }
  const BrickPatternEstimate& pattern() const { return current_; }
  /// The UAV wall's pattern estimate (valid once its EM confidence reached min_em_confidence).
  const BrickPatternEstimate& wall() const { return wall_est_; }
  const BrickPatternModel& model() const { return model_; }

 private:
  void finish(BrickFrameResult& r) {
    current_ = ransac_est_.valid() ? ransac_est_
                                   : (em_est_.valid() && em_est_.confidence >= params_.min_em_confidence ? em_est_
                                                                                                        : BrickPatternEstimate{});
    r.pattern = current_;
    r.pattern_em = em_est_;
    r.pattern_ransac = ransac_est_;
    r.wall = wall_est_.valid() && wall_est_.confidence >= params_.min_em_confidence ? wall_est_ : BrickPatternEstimate{};
    r.wall_votes_for = wall_votes_for_;
    r.wall_votes_against = wall_votes_against_;
    r.map_objects = map_.size();
  }

  std::uint64_t cell_key(double x, double y) const {
    const double inv = 1.0 / params_.clear_cell_m;
    const std::int64_t cx = floor_index<std::int64_t>(x * inv), cy = floor_index<std::int64_t>(y * inv);
    return (std::uint64_t(cx) << 32) ^ (std::uint64_t(cy) & 0xffffffffULL);
  }
  /// Map-frame cells of the points of "tall" height (see clear_min_height_m), sorted.
  void collect_tall(const PointView& view, const Rigid3d& T) {
    tall_.clear();
    if (!(params_.clear_cell_m > 0.0)) return;
    const auto& heights = ground_.heights();
    const Scalar lo = Scalar(params_.clear_min_height_m), hi = Scalar(params_.clear_max_height_m);
    visit_xyz(view, [&](const auto& xyz) {
      for (const std::uint32_t i : keep_) {
        if (!(heights[i] >= lo && heights[i] <= hi)) continue;
        const Eigen::Vector3d q = T * xyz.template operator[]<double>(i);
        tall_.push_back(cell_key(q.x(), q.y()));
      }
    });
    std::sort(tall_.begin(), tall_.end());
    tall_.erase(std::unique(tall_.begin(), tall_.end()), tall_.end());
  }
  /// Whether a tall point lies within a cell of the segment a–b (map frame).
  bool blocked(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
    if (tall_.empty()) return false;
    const double step = params_.clear_cell_m;
    const double len = (b - a).template head<2>().norm();
    // (capped, and saturated for absurd input: beyond 65 536 samples, i.e. kilometres at the default
    // cell, the walk samples more sparsely than a cell)
    const int n = std::max(1, std::min(1 << 16, ceil_index<int>(len / step)));
    for (int k = 0; k <= n; ++k) {
      const Eigen::Vector3d p = a + (b - a) * (double(k) / double(n));
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          if (std::binary_search(tall_.begin(), tall_.end(), cell_key(p.x() + dx * step, p.y() + dy * step))) return true;
    }
    return false;
  }
  /// Position of every kept point within its ring (for the occlusion test).
  void index_rings(std::size_t n) {
    ring_pos_.resize(n);
    for (std::size_t r = 0; r < rings_.ring_count(); ++r) {
      const IndexSpan ring = rings_.ring(r);
      for (std::uint32_t k = 0; k < ring.size(); ++k) ring_pos_[ring[k]] = k;
    }
  }
  bool occluded(const PointView& view, const Segment& s) const {
    const IndexSpan pts = lines_.points(s);
    if (pts.empty() || s.ring >= rings_.ring_count()) return false;
    const IndexSpan ring = rings_.ring(s.ring);
    const std::size_t m = ring.size();
    if (m < 3) return false;
    auto point = [&](std::uint32_t i) {
      return Eigen::Vector3d(view.x.get<double>(i), view.y.get<double>(i), view.z.get<double>(i));
    };
    auto nearer_neighbour = [&](std::uint32_t end, bool before) {
      const std::uint32_t pos = ring_pos_[end];
      const std::uint32_t nb = ring[before ? (pos + m - 1) % m : (pos + 1) % m];
      const Eigen::Vector3d pe = point(end), pn = point(nb);
      const double gap = std::abs(wrap_angle(std::atan2(pn.y(), pn.x()) - std::atan2(pe.y(), pe.x())));
      return gap <= params_.occlusion_max_gap_rad && pn.norm() < pe.norm() - params_.occlusion_margin_m;
    };
    return nearer_neighbour(pts[0], true) || nearer_neighbour(pts[pts.size() - 1], false);
  }
  /// |mean offset of the central half − mean offset of the outer half| from the chord (xy, m).
  double bulge(const PointView& view, const Segment& s) const {
    const Eigen::Vector2d a = s.a.template head<2>().template cast<double>();
    const Eigen::Vector2d d2 = (s.b - s.a).template head<2>().template cast<double>();
    const double len = d2.norm();
    if (!(len > 0.0)) return 0.0;
    const Eigen::Vector2d u = d2 / len, nrm(-u.y(), u.x());
    double sc = 0, so = 0;
    int nc = 0, no = 0;
    for (const std::uint32_t i : lines_.points(s)) {
      const Eigen::Vector2d p(view.x.get<double>(i), view.y.get<double>(i));
      const double t = (p - a).dot(u) / len, e = (p - a).dot(nrm);
      if (std::abs(t - 0.5) < 0.25) {
        sc += e;
        ++nc;
      } else {
        so += e;
        ++no;
      }
    }
    if (nc < 2 || no < 2) return 0.0;
    return std::abs(sc / nc - so / no);
  }

  /// Mean height above the local ground of every line segment (seg_h_), and colour_idx_: the
  /// points of the segments whose class can depend on colour. A segment too curved, of too few
  /// points or of a mean height outside the brick and wall windows gets no class from any of its
  /// colour pieces (they share its RMS and height, and have fewer points), so it needs no colour.
  void segment_heights() {
    const auto& heights = ground_.heights();
    const auto& segs = lines_.segments();
    seg_h_.resize(segs.size());
    seg_colour_.resize(segs.size());
    colour_idx_.clear();
    for (std::uint32_t k = 0; k < segs.size(); ++k) {
      const Segment& s = segs[k];
      const IndexSpan pts = lines_.points(s);
      double hsum = 0.0;
      for (const std::uint32_t i : pts) hsum += double(heights[i]);
      const double h = hsum / double(s.count);
      seg_h_[k] = h;
      // Kept for classify_coloured (the test is per segment, once).
      seg_colour_[k] = colour_candidate(s, h) ? 1 : 0;
      if (seg_colour_[k]) colour_idx_.insert(colour_idx_.end(), pts.begin(), pts.end());
    }
  }
  bool colour_candidate(const Segment& s, double h) const {
    const BrickClassifyParams& cp = params_.classify;
    return s.count >= cp.min_points && double(s.rms_m) <= cp.max_rms_m && h >= std::min(cp.brick_min_height_m, cp.wall_min_height_m) &&
           h <= std::max(cp.brick_max_height_m, cp.wall_max_height_m);
  }

  /// The segment tests of both paths (range, bulge, occlusion, clearance) on a classified piece
  /// a–b (sensor frame) of segment k, then the piece into segments_ and the map. Bulge and
  /// occlusion look at the whole segment (its arc, its ends): only for a piece that is the whole
  /// segment.
  void accept_segment(const PointView& view, const Rigid3d& T, std::uint32_t k, const typename Segment::Vec3& pa,
                      const typename Segment::Vec3& pb, bool whole, const BrickClassification& c, double h, bool partial,
                      BrickFrameResult& r) {
    const Segment& s = lines_.segments()[k];
    BrickSegment b;
    b.a = T * pa.template cast<double>();
    b.b = T * pb.template cast<double>();
    if (is_brick_colour(c.cls)) {
      const Scalar mx = Scalar(0.5) * (pa.x() + pb.x()), my = Scalar(0.5) * (pa.y() + pb.y());
      if (double(std::sqrt(mx * mx + my * my)) > params_.max_brick_range_m) {
        ++r.rejected_range;
        return;
      }
      if (whole && params_.max_bulge_m > 0.0 && bulge(view, s) > params_.max_bulge_m) {
        ++r.rejected_bulge;
        return;
      }
      if (whole && params_.occlusion_margin_m > 0.0 && occluded(view, s)) {
        ++r.rejected_occluded;
        return;
      }
      if (blocked(b.a, b.b)) {
        ++r.rejected_clearance;
        return;
      }
    }
    b.mid = 0.5 * (b.a.template head<2>() + b.b.template head<2>());
    b.length_m = c.length_m;
    b.height_m = h;
    b.cls = c.cls;
    b.layer = c.layer;
    b.segment = k;
    b.partial = partial;
    segments_.push_back(b);
    ++r.per_class[index_of(c.cls)];
    map_.insert(std::uint8_t(c.cls), b.mid, h, params_.segment_confidence, r.frame);
  }

  /// The colour path's classification of segment k (colour_segments.hpp, the rules there): its
  /// colour pieces, each classified by its length and then confirmed, rejected or assigned by its
  /// colour; the pipeline's segment tests as in classify().
  void classify_coloured(const PointView& view, const Rigid3d& T, std::uint32_t k, double h, BrickFrameResult& r) {
    const Segment& s = lines_.segments()[k];
    if (!seg_colour_[k]) return;  // no piece can get a class (segment_heights())
    const BrickColourParams& cp = params_.colour;
    const auto& pieces = colour_.pieces(view, lines_.points(s), cp);
    if (pieces.size() > 1) ++r.colour_split_segments;
    for (const auto& piece : pieces) {
      // One piece: the segment's own line endpoints and length (as the LiDAR-only path); a
      // piece of a split: its first and last point.
      const bool whole = pieces.size() == 1;
      const double length = whole ? double(s.length_m) : piece.length_m;
      BrickClassification c = classify_segment(length, piece.count, double(s.rms_m), h, params_.classify);
      bool partial = false;
      if (piece.has_colour && c.cls == BrickClass::none && c.rejection == BrickRejection::no_length_match && cp.assign_partial &&
          is_brick_colour(piece.colour) && cp.partial_colours[index_of(piece.colour)] && c.length_m >= cp.partial_min_length_m &&
          c.length_m <= params_.classify.length_m[index_of(piece.colour)] + params_.classify.max_err_m[index_of(piece.colour)] &&
          h >= params_.classify.brick_min_height_m && h <= params_.classify.brick_max_height_m) {
        c.cls = piece.colour;  // a partial face of a brick of this paint
        c.rejection = BrickRejection::accepted;
        partial = true;
        ++r.colour_partial;
      } else if (is_brick_colour(c.cls)) {
        if (!piece.has_colour) {
          ++r.colour_uncoloured;
        } else if (piece.colour == c.cls) {
          ++r.colour_confirmed;
        } else if (piece.colour == BrickClass::none) {
          if (cp.reject_not_paint) {
            ++r.colour_rejected_not_paint;
            continue;
          }
        } else if (cp.reject_mismatch) {
          ++r.colour_rejected_mismatch;
          continue;
        }
      }
      if (c.cls == BrickClass::none) continue;
      accept_segment(view, T, k, whole ? s.a : piece.a, whole ? s.b : piece.b, whole, c, h, partial, r);
    }
  }

  void classify(const PointView& view, const Rigid3d& T, BrickFrameResult& r) {
    const auto& segs = lines_.segments();
    for (std::uint32_t k = 0; k < segs.size(); ++k) {
      const Segment& s = segs[k];
      const double h = seg_h_[k];
      if (colour_frame_) {
        classify_coloured(view, T, k, h, r);
        continue;
      }
      const BrickClassification c =
          classify_segment(double(s.length_m), s.count, double(s.rms_m), h, params_.classify);
      if (c.cls == BrickClass::none) continue;
      accept_segment(view, T, k, s.a, s.b, true, c, h, false, r);
    }
  }

  /// This frame's brick segments into the pile history; entries older than pile_history_frames
  /// frames leave it (in place: no allocation once the history's size was seen).
  void update_history(std::uint32_t frame) {
    const std::uint32_t keep = params_.pile_history_frames;
    std::size_t w = 0;
    for (std::size_t k = 0; k < history_.size(); ++k)
      if (frame - history_[k].frame < keep) history_[w++] = history_[k];
    history_.resize(w);
    for (std::uint32_t k = 0; k < segments_.size(); ++k) {
      const BrickSegment& s = segments_[k];
      if (!is_brick_colour(s.cls)) continue;
      HistorySegment h;
      h.mid = s.mid;
      h.a = s.a.template head<2>();
      h.b = s.b.template head<2>();
      h.height_m = s.height_m;
      h.cls = s.cls;
      h.layer = s.layer;
      h.frame = frame;
      h.segment = k;
      history_.push_back(h);
    }
  }

  void detect_piles(BrickFrameResult& r) {
    update_history(r.frame);
    pile_member_segments_.clear();
    pile_member_begin_.assign(1, 0u);
    for (std::size_t c = 0; c < kBrickColourCount; ++c) {
      pile_xy_.clear();
      pile_h_.clear();
      pile_src_.clear();
      for (std::uint32_t k = 0; k < history_.size(); ++k)
        if (index_of(history_[k].cls) == c) {
          pile_xy_.push_back(history_[k].mid);
          pile_h_.push_back(history_[k].height_m);
          pile_src_.push_back(k);
        }
      if (pile_xy_.size() < params_.pile.min_segments) {
        r.pile_reason[c] = "fewer segments than min_segments";
        continue;
      }
      EmPileParams pp = params_.pile;
      // Rule (b) is waived for the single-stack piles (thesis §3.3: orange and blue).
      if (BrickClass(c) == BrickClass::blue || BrickClass(c) == BrickClass::orange) pp.min_unique_places = 1;
      EmPileResult<double> pr = pile_detector_.detect(Span<const Eigen::Vector2d>(pile_xy_.data(), pile_xy_.size()),
                                                      Span<const double>(pile_h_.data(), pile_h_.size()), Span<const double>(), pp);
      r.pile_rejected_by[c] = pr.rejected_by;
      if (!pr.found()) {
        r.pile_reason[c] = pr.reason;
        continue;
      }
      if (params_.pile_extent_check && !fits_one_pile(c)) {
        // More than one pile: the detector again on the window's members alone.
        ++r.piles_split;
        pr = pile_detector_.detect(Span<const Eigen::Vector2d>(pile_xy_.data(), pile_xy_.size()),
                                   Span<const double>(pile_h_.data(), pile_h_.size()), Span<const double>(), pp);
        if (!pr.found()) {
          r.pile_reason[c] = "the segments span more than one pile; the best-supported one alone is no pile";
          continue;
        }
      }
      if (params_.require_dominant_colour && !dominant(BrickClass(c), pr.center, pr.members)) {
        ++r.piles_rejected_colour;
        r.pile_reason[c] = "rule (e): another colour dominates";
        continue;
      }
      const Eigen::Vector2d center = params_.footprint_center ? footprint_center(c, pr.center) : pr.center;
      if (params_.pattern_gate_m > 0.0 && current_.valid() &&
          (center - model_.pile_center(current_.T_map_pattern, BrickClass(c))).norm() > params_.pattern_gate_m) {
        ++r.piles_rejected_pattern;
        r.pile_reason[c] = "pattern gate";
        continue;
      }
      BrickPile p;
      p.colour = BrickClass(c);
      p.center = center;
      p.detector_center = pr.center;
      p.members = std::uint32_t(pr.members);
      p.axis = member_axis();
      piles_.push_back(p);
      for (const std::uint32_t m : pile_detector_.members()) {
        const HistorySegment& h = history_[pile_src_[m]];
        if (h.frame == r.frame) pile_member_segments_.push_back(h.segment);  // RANSAC: this frame's view only
      }
      pile_member_begin_.push_back(std::uint32_t(pile_member_segments_.size()));
    }
    if (params_.pile_overlap_check) drop_overlapping_piles(r);
    // The accepted piles into the map (high confidence) and their members into the RANSAC input.
    for (std::size_t k = 0; k < piles_.size(); ++k) {
      map_.insert(std::uint8_t(index_of(piles_[k].colour)), piles_[k].center, 0.0, params_.pile_confidence, r.frame);
      for (const std::uint32_t m : pile_members(k)) {
        const BrickSegment& s = segments_[m];
        if (s.partial) continue;  // a partial face's midpoint is not its brick's face centre
        DetectedBrick d;
        d.xy = s.mid;
        d.colour = s.cls;
        d.layer = s.layer;
        bricks_.push_back(d);
      }
    }
    r.piles = piles_.size();
  }

  /// The row direction of the detector's members (pile_axis), zero when they disagree
  /// (footprint_min_coherence).
  Eigen::Vector2d member_axis() const {
    const Span<const std::uint32_t> members = pile_detector_.members();
    const auto endpoints = [&](std::size_t k, Eigen::Vector2d& a, Eigen::Vector2d& b) {
      const HistorySegment& h = history_[pile_src_[members[k]]];
      a = h.a;
      b = h.b;
    };
    double resultant = 0.0, weight = 0.0;
    const Eigen::Vector2d u = detail::pile_axis(members.size(), endpoints, resultant, weight);
    return weight > 0.0 && resultant >= params_.footprint_min_coherence * weight ? u : Eigen::Vector2d::Zero();
  }

  /// pile_overlap_check: piles of one frame cannot overlap. Each pile's footprint (its length L
  /// along its axis, kBrickWidthM across; the whole L in every direction when its axis is
  /// unknown) is projected on the line between two centres; when the projections overlap by more
  /// than pile_overlap_tolerance_m, the pile with fewer members goes (both when equal).
  void drop_overlapping_piles(BrickFrameResult& r) {
    const std::size_t n = piles_.size();
    if (n < 2) return;
    drop_.assign(n, 0u);
    const auto half_extent = [&](const BrickPile& p, const Eigen::Vector2d& e) {
      const double l = 0.5 * pile_length_m_[index_of(p.colour)];
      if (p.axis.isZero()) return l;
      return l * std::abs(p.axis.dot(e)) + 0.5 * kBrickWidthM * std::abs(p.axis.x() * e.y() - p.axis.y() * e.x());
    };
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j) {
        const Eigen::Vector2d d = piles_[j].center - piles_[i].center;
        const double dist = d.norm();
        const Eigen::Vector2d e = dist > 0.0 ? Eigen::Vector2d(d / dist) : Eigen::Vector2d::UnitX();
        if (!(dist < half_extent(piles_[i], e) + half_extent(piles_[j], e) - params_.pile_overlap_tolerance_m)) continue;
        if (piles_[i].members <= piles_[j].members) drop_[i] = 1;
        if (piles_[j].members <= piles_[i].members) drop_[j] = 1;
      }
    std::size_t w = 0, seg_w = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint32_t b0 = pile_member_begin_[k], b1 = pile_member_begin_[k + 1];
      if (drop_[k] != 0) {
        ++r.piles_rejected_overlap;
        r.pile_reason[index_of(piles_[k].colour)] = "overlaps the footprint of another pile of this frame with more members";
        continue;
      }
      piles_[w] = piles_[k];
      pile_member_begin_[w] = std::uint32_t(seg_w);
      for (std::uint32_t q = b0; q < b1; ++q) pile_member_segments_[seg_w++] = pile_member_segments_[q];
      ++w;
    }
    piles_.resize(w);
    pile_member_begin_[w] = std::uint32_t(seg_w);
    pile_member_begin_.resize(w + 1);
    pile_member_segments_.resize(seg_w);
  }

  /// The centre of pile c from its known footprint and its member segments (the detector's
  /// members, history entries). A pile is a row of bricks of length L = pile_length_m_[c] along
  /// its axis; its long faces give segments along the axis, so the axis is the members' mean
  /// direction (doubled-angle vectors (dx² − dy², 2 dx dy) summed: undirected, weighted by the
  /// squared length, so the 0.2 m end faces weigh little). Along the axis the centre is the middle
  /// of the members' extent (their endpoints projected on the axis), not the mean of their
  /// midpoints: a pile seen from one end gives many short pieces near that end (end faces and
  /// partial faces, several per ring and layer) and few long ones, and the mean sits at the seen
  /// end — the 0.50–0.51 m off reports. Members spanning more than L (clutter within the pile
  /// radius), or directions that disagree (footprint_min_coherence): the detector's centre.
  /// Across the axis the detector's centre stays (its bias there is below the brick depth, 0.2 m).
  ///
  /// Also measured on seeds 1–10 and dropped: with a partial extent, L/2 behind the end nearer the
  /// sensor (when the sensor was beyond that end) — 2 false red piles (0.79 m off, frame 0 of
  /// seeds 4 and 8: the two red bricks seen were not those at the end nearer the sensor).
  Eigen::Vector2d footprint_center(std::size_t c, const Eigen::Vector2d& center) const {
    const Span<const std::uint32_t> members = pile_detector_.members();
    const auto endpoints = [&](std::size_t k, Eigen::Vector2d& a, Eigen::Vector2d& b) {
      const HistorySegment& h = history_[pile_src_[members[k]]];
      a = h.a;
      b = h.b;
    };
    return detail::pile_footprint_center(members.size(), endpoints, center, pile_length_m_[c], params_.footprint_min_coherence);
  }

  /// pile_extent_check: do the detector's members fit into one pile of colour c? If not, the
  /// detector's input (pile_xy_, pile_h_, pile_src_) becomes the members of the best window
  /// (detail::pile_footprint_window), in place.
  bool fits_one_pile(std::size_t c) {
    const Span<const std::uint32_t> members = pile_detector_.members();
    const auto endpoints = [&](std::size_t k, Eigen::Vector2d& a, Eigen::Vector2d& b) {
      const HistorySegment& h = history_[pile_src_[members[k]]];
      a = h.a;
      b = h.b;
    };
    if (detail::pile_footprint_window(members.size(), endpoints, pile_length_m_[c], params_.pile_extent_tolerance_m, extent_keep_,
                                      extent_scratch_))
      return true;
    // extent_keep_ is ascending in k, members ascending in the input index: compact in place.
    for (std::size_t w = 0; w < extent_keep_.size(); ++w) extent_keep_[w] = members[extent_keep_[w]];
    for (std::size_t w = 0; w < extent_keep_.size(); ++w) {
      const std::uint32_t i = extent_keep_[w];
      pile_xy_[w] = pile_xy_[i];
      pile_h_[w] = pile_h_[i];
      pile_src_[w] = pile_src_[i];
    }
    pile_xy_.resize(extent_keep_.size());
    pile_h_.resize(extent_keep_.size());
    pile_src_.resize(extent_keep_.size());
    return false;
  }

  /// Rule (e) over the same evidence as the detector (the history).
  bool dominant(BrickClass c, const Eigen::Vector2d& center, std::size_t members) const {
    std::array<std::size_t, kBrickColourCount> n{};
    const double r2 = params_.pile.pile_radius_m * params_.pile.pile_radius_m;
    for (const HistorySegment& s : history_)
      if ((s.mid - center).squaredNorm() <= r2) ++n[index_of(s.cls)];
    for (std::size_t k = 0; k < kBrickColourCount; ++k)
      if (k != index_of(c) && n[k] > std::max(members, n[index_of(c)])) return false;
    return true;
  }

  void fit_pattern_em(BrickFrameResult& r) {
    em_xy_.clear();
    em_type_.clear();
    em_w_.clear();
    const auto& objs = map_.objects();
    for (const MapObject& o : objs) {
      if (!is_brick_colour(BrickClass(o.type)) || o.confidence < params_.min_cluster_confidence) continue;
      em_xy_.push_back(o.position);
      em_type_.push_back(o.type);
      em_w_.push_back(o.confidence);
    }
    if (em_xy_.empty()) {
      r.em = EmStatus::empty_input;
      return;
    }
    const Eigen::Vector2d* init_mu = nullptr;
    const double* init_phi = nullptr;
    Eigen::Vector2d mu0;
    double phi0 = 0.0;
    const BrickPatternEstimate& prev = ransac_est_.valid() ? ransac_est_ : em_est_;
    if (prev.valid()) {
      mu0 = prev.T_map_pattern.translation();
      phi0 = prev.T_map_pattern.yaw;
      init_mu = &mu0;
      init_phi = &phi0;
    }
    const EmPatternResult<double> e = em_.fit(
        Span<const Eigen::Vector2d>(em_xy_.data(), em_xy_.size()), Span<const std::uint32_t>(em_type_.data(), em_type_.size()),
        Span<const double>(em_w_.data(), em_w_.size()),
        Span<const PatternComponent>(components_.data(), components_.size()), params_.pattern, init_mu, init_phi);
    r.em = e.status;
    r.em_ran = true;
    if (!e.ok()) return;
    r.em_confidence = e.confidence;
    r.em_start = e.start;
    em_est_.source = PatternSource::em;
    em_est_.T_map_pattern = Pose2d(e.mu.x(), e.mu.y(), e.phi);
    em_est_.confidence = e.confidence;
    em_est_.frame = r.frame;
  }

  /// Direction (mod π) of segment k of the wall pattern posed at φ: φ ± 45° (even k: +45°).
  static double wall_segment_direction(double phi, std::size_t k) {
    return phi + (k % 2 == 0 ? 1.0 : -1.0) * 0.25 * pi_v<double>;
  }
  /// |a − b| of two undirected line directions, in [0, π/2].
  static double line_angle_diff(double a, double b) {
    const double d = std::abs(wrap_angle(2.0 * (a - b))) * 0.5;
    return d;
  }
  /// Wall segments of this frame whose direction agrees (within 20°) with the pose's prediction
  /// for the nearest segment centre (within 1.5 m), and those that disagree.
  void wall_votes(const Pose2d& T, std::uint32_t& agree, std::uint32_t& disagree) const {
    agree = disagree = 0;
    for (const WallDirection& w : wall_dirs_) {
      std::size_t best = 0;
      double best_d = 1e300;
      for (std::size_t k = 0; k < kWallOffsetsM.size(); ++k) {
        const double d = (T * Eigen::Vector2d(kWallOffsetsM[k], 0.0) - w.mid).norm();
        if (d < best_d) {
          best_d = d;
          best = k;
        }
      }
      if (best_d > 1.5) continue;
      const double diff = line_angle_diff(w.angle, wall_segment_direction(T.yaw, best));
      if (diff < deg_to_rad(20.0)) ++agree;
      else if (diff > deg_to_rad(70.0)) ++disagree;
    }
  }
  void fit_wall(BrickFrameResult& r) {
    // The map's wall clusters change only with a wall segment: no new evidence, no new fit.
    if (r.per_class[index_of(BrickClass::wall)] == 0) return;
    // Directions of this frame's wall segments into a ring buffer (no allocation: reserved).
    for (const BrickSegment& s : segments_) {
      if (s.cls != BrickClass::wall) continue;
      WallDirection w;
      w.mid = s.mid;
      w.angle = std::atan2(s.b.y() - s.a.y(), s.b.x() - s.a.x());
      if (wall_dirs_.size() < params_.wall_direction_memory) {
        wall_dirs_.push_back(w);
      } else {
        wall_dirs_[wall_dir_next_] = w;
        wall_dir_next_ = (wall_dir_next_ + 1) % params_.wall_direction_memory;
      }
    }
    em_xy_.clear();
    em_type_.clear();
    em_w_.clear();
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    double wsum = 0.0;
    for (const MapObject& o : map_.objects()) {
      if (BrickClass(o.type) != BrickClass::wall || o.confidence < params_.wall_min_cluster_confidence) continue;
      em_xy_.push_back(o.position);
      em_type_.push_back(o.type);
      em_w_.push_back(o.confidence);
      mean += o.confidence * o.position;
      wsum += o.confidence;
    }
    if (em_xy_.size() < 2) return;
    // Two starts, the better likelihood wins: the previous estimate (refined, no escapes), and
    // the clusters' weighted mean (the W's centre once its four segments are in the map) with
    // the fitter's population of directions. Warm starts alone stay in the local optimum of a W
    // shifted by one segment and turned by π (three of four centres explained, and the segment
    // directions agree with it too) when the first fit saw only three segments. A warm fit
    // that supports all four components (confidence 1) cannot be that optimum: the cold start
    // is skipped then.
    const Eigen::Vector2d mean_mu = mean / wsum;
    const double phi_zero = 0.0;
    const auto fit_from = [&](const Eigen::Vector2d* mu0, const double* phi0, const EmPatternParams& ep) {
      return wall_em_.fit(Span<const Eigen::Vector2d>(em_xy_.data(), em_xy_.size()),
                          Span<const std::uint32_t>(em_type_.data(), em_type_.size()), Span<const double>(em_w_.data(), em_w_.size()),
                          Span<const PatternComponent>(wall_components_.data(), wall_components_.size()), ep, mu0, phi0);
    };
    EmPatternResult<double> e;
    if (wall_est_.valid()) {
      EmPatternParams refine = params_.pattern;
      refine.flip_restart = false;
      refine.population = 1;
      const Eigen::Vector2d prev_mu = wall_est_.T_map_pattern.translation();
      const double prev_phi = wall_est_.T_map_pattern.yaw;
      e = fit_from(&prev_mu, &prev_phi, refine);
    }
    if (!e.ok() || e.confidence < 1.0 - 1e-9) {
      const EmPatternResult<double> c = fit_from(&mean_mu, &phi_zero, params_.pattern);
      if (c.ok() && (!e.ok() || c.log_likelihood > e.log_likelihood + 1e-9)) e = c;
    }
    if (!e.ok()) return;
    // The centres cannot tell φ from φ + π; the segments' directions can.
    Pose2d T(e.mu.x(), e.mu.y(), e.phi);
    std::uint32_t agree = 0, disagree = 0;
    wall_votes(T, agree, disagree);
    if (disagree > agree) {
      T = Pose2d(e.mu.x(), e.mu.y(), wrap_angle(e.phi + pi_v<double>));
      std::swap(agree, disagree);
    }
    wall_votes_for_ = agree;
    wall_votes_against_ = disagree;
    wall_est_.source = PatternSource::em;
    wall_est_.T_map_pattern = T;
    wall_est_.confidence = agree > disagree ? e.confidence : 0.0;  // no side: no estimate
    wall_est_.frame = r.frame;
  }

  void fit_pattern_ransac(const Rigid3d& T, BrickFrameResult& r) {
    if (bricks_.empty()) {
      r.ransac = PatternRansacStatus::empty_input;
      return;
    }
    const double* prior = nullptr;
    double phi = 0.0;
    if (em_est_.valid() && em_est_.confidence >= params_.min_em_confidence) {
      phi = em_est_.T_map_pattern.yaw;
      prior = &phi;
    }
    const Eigen::Vector2d sensor_xy = T.translation().template head<2>();
    const PatternRansacResult pr = ransac_.fit(Span<const DetectedBrick>(bricks_.data(), bricks_.size()), sensor_xy,
                                               model_, params_.ransac, prior);
    r.ransac = pr.status;
    if (!pr.found()) return;
    ransac_est_.source = PatternSource::ransac;
    ransac_est_.T_map_pattern = pr.T_map_pattern;
    ransac_est_.confidence = 1.0;
    ransac_est_.frame = r.frame;
  }

  BrickPipelineParams params_{};
  Status status_;
  GroundFilter<Scalar> ground_;
  RingSplitter<Scalar> rings_;
  SplitMerge<Scalar> lines_;
  SymbolicMap map_;
  EmPileDetector<double> pile_detector_;
  EmPatternFitter<double> em_;
  PatternRansac ransac_;
  BrickPatternModel model_;
  std::array<PatternComponent, kBrickColourCount> components_{};
  std::array<double, kBrickColourCount> pile_length_m_{};  ///< each pile's length along its axis (model_)
  BrickPatternEstimate em_est_, ransac_est_, current_;
  std::uint32_t frame_ = 0;
  std::vector<std::uint32_t> keep_, pile_src_, em_type_;
  BrickColourStage<Scalar> colour_;
  bool colour_frame_ = false;
  std::vector<std::uint64_t> tall_;
  std::vector<std::uint32_t> ring_pos_;
  std::vector<double> seg_h_;             ///< mean height of each line segment
  std::vector<std::uint8_t> seg_colour_;  ///< per line segment: colour_candidate() (segment_heights)
  std::vector<std::uint32_t> colour_idx_;  ///< points of the segments the colour can change
  /// A brick segment of a recent frame (the pile detector's evidence).
  struct HistorySegment {
    Eigen::Vector2d mid = Eigen::Vector2d::Zero();
    Eigen::Vector2d a = Eigen::Vector2d::Zero(), b = Eigen::Vector2d::Zero();  ///< xy endpoints
    double height_m = 0.0;
    BrickClass cls = BrickClass::none;
    int layer = 0;
    std::uint32_t frame = 0;
    std::uint32_t segment = 0;  ///< index into segments_ while frame is the current one
  };
  std::vector<HistorySegment> history_;
  /// A wall segment seen: xy midpoint and direction (map frame).
  struct WallDirection {
    Eigen::Vector2d mid = Eigen::Vector2d::Zero();
    double angle = 0.0;
  };
  std::vector<WallDirection> wall_dirs_;
  std::size_t wall_dir_next_ = 0;
  EmPatternFitter<double> wall_em_;
  std::array<PatternComponent, 4> wall_components_{};
  BrickPatternEstimate wall_est_;
  std::uint32_t wall_votes_for_ = 0, wall_votes_against_ = 0;  ///< of the latest wall fit
  std::vector<BrickSegment> segments_;
  std::vector<BrickPile> piles_;
  std::vector<std::uint32_t> pile_member_segments_, pile_member_begin_;  ///< pile_members()
  std::vector<std::uint32_t> extent_keep_;   ///< pile_extent_check: the window's members
  std::vector<std::uint8_t> drop_;           ///< pile_overlap_check: per pile of the frame
  std::vector<Eigen::Vector3d> extent_scratch_;
  std::vector<DetectedBrick> bricks_;
  std::vector<Eigen::Vector2d> pile_xy_, em_xy_;
  std::vector<double> pile_h_, em_w_;
};

}  // namespace lidarloc
