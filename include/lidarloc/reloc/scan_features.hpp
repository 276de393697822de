#pragma once
/// @file
/// ScanFeatureExtractor — the feature step of paper 001 §2.1.4, which cuts the points a scan
/// contributes to matching while keeping corners, edges and arcs:
///  1. jump-point segmentation: consecutive end points farther apart than
///     max(jump_distance_m, jump_ratio·range), or separated by more than `max_beam_gap` missing
///     beams, start a new segment (object boundaries);
///  2. local covariance C = (1/k) Σ (p_i − p̄)(p_i − p̄)ᵀ over the k points of the segment within
///     curvature_radius_m of p_i (eq. (7)) and the curvature κ = λ_min / Σλ (eq. (8); in 2D
///     κ ∈ [0, ½]);
///  3. a least-squares circle fit min Σ (‖p_i − c‖ − r)² per segment (eq. (9); geometry/circle.hpp's
///     geometric fit seeded by Kåsa, in double) — arcs (pillars, round furniture) are kept whole;
///  4. corners/edges: local maxima of κ at or above `corner_curvature` (non-maximum suppression over
///     ±corner_nms_window points) are kept with their two neighbours — κ is high all around a
///     corner, within the whole neighbourhood radius, so thresholding alone keeps dozens of points;
///  5. long straight lines are down-weighted: points of a flat run (κ < corner_curvature) longer
///     than `line_min_length_m` are decimated to every `line_stride`-th point, each with weight
///     `line_weight`; the remaining surface points are decimated to every `surface_stride`-th
///     point with weight 1. Arcs and short segments (< 3 points) are kept whole.
/// The result reports the point reduction ratio 1 − kept / input (the paper reports 50–70 %).
///
/// Input: end points in angular order (sensor frame preferred: ranges are taken as ‖p‖) with the
/// beam index of each (scan_to_points gives both); metres, any planar frame. Output: apply()'s
/// small result plus the kept indices, weights, kinds, curvature, segments and arcs as accessors.
/// Heap: those vectors grow to the scan size once and are reused. Thread safety: one extractor
/// per thread.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/enum.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/geometry/circle.hpp"

namespace lidarloc {

struct ScanFeatureParams {
  double jump_distance_m = 0.20;    ///< m, minimum gap that starts a new segment
  double jump_ratio = 0.05;         ///< × range: the gap threshold grows with range (beam spread)
  int max_beam_gap = 2;             ///< more missing beams than this also split a segment
  double curvature_radius_m = 0.25; ///< m, eq. (7) uses the segment's points within this distance …
  int curvature_max_half_window = 15;  ///< … but at most this many on each side
  double corner_curvature = 0.04;   ///< κ at or above (and a local maximum): corner / edge point
  int corner_nms_window = 4;        ///< ± points of the non-maximum suppression
  int surface_stride = 2;           ///< keep every n-th of the other surface points
  double line_min_length_m = 1.0;   ///< m, flat runs at least this long are "long lines"
  int line_stride = 3;              ///< keep every n-th point of a long line
  float line_weight = 0.5f;         ///< weight of the kept long-line points (others: 1)
  int circle_min_points = 6;        ///< points needed to try eq. (9) on a segment
  double circle_max_radius_m = 1.0; ///< m, larger fits are treated as lines
  double circle_min_radius_m = 0.03;
  double circle_max_rms_m = 0.015;  ///< m, geometric fit residual to accept an arc
  double circle_min_arc_rad = 0.6;  ///< rad, angle the points must span around the centre

  /// nullptr when every field is valid, else static text naming the first bad one.
  const char* invalid_reason() const {
    if (!(jump_distance_m > 0)) return "ScanFeatureParams.jump_distance_m must be > 0";
    if (!(jump_ratio >= 0)) return "ScanFeatureParams.jump_ratio must be >= 0";
    if (max_beam_gap < 0) return "ScanFeatureParams.max_beam_gap must be >= 0";
    if (!(curvature_radius_m > 0)) return "ScanFeatureParams.curvature_radius_m must be > 0";
    if (curvature_max_half_window < 1) return "ScanFeatureParams.curvature_max_half_window must be >= 1";
    if (!(corner_curvature > 0 && corner_curvature <= 0.5)) return "ScanFeatureParams.corner_curvature must be in (0, 0.5]";
    if (line_stride < 1) return "ScanFeatureParams.line_stride must be >= 1";
    if (surface_stride < 1) return "ScanFeatureParams.surface_stride must be >= 1";
    if (corner_nms_window < 0) return "ScanFeatureParams.corner_nms_window must be >= 0";
    if (!(line_weight > 0 && line_weight <= 1)) return "ScanFeatureParams.line_weight must be in (0, 1]";
    if (circle_min_points < 3) return "ScanFeatureParams.circle_min_points must be >= 3";
    return nullptr;
  }
};

/// Kinds of kept points (a verdict per point, not a status).
#define LIDARLOC_FEATURE_KIND(X) X(corner) X(arc) X(line) X(flat) X(isolated)
LIDARLOC_ENUM(FeatureKind, std::uint8_t, LIDARLOC_FEATURE_KIND)

#define LIDARLOC_SCAN_FEATURES_STATUS(X)                                                          \
  X(ok)                                                                                           \
  X(invalid_params)  /* ScanFeatureParams::invalid_reason() names the field */                   \
  X(invalid_request) /* beam_index is neither empty nor parallel to the points */                 \
  X(empty_input)     /* no points */
LIDARLOC_ENUM(ScanFeaturesStatus, std::uint8_t, LIDARLOC_SCAN_FEATURES_STATUS)

/// A run of consecutive input points between two jumps: [begin, end).
struct ScanSegment {
  std::size_t begin = 0, end = 0;
};

/// A segment kept whole as an arc, with its circle (geometry/circle.hpp's geometric fit).
template <typename Scalar>
struct ScanArc {
  std::size_t begin = 0, end = 0;
  Circle2<Scalar> circle;  ///< m, in the points' frame
  Scalar rms = 0;          ///< m, RMS of ‖p − c‖ − r over the segment
};

struct ScanFeaturesResult {
  ScanFeaturesStatus status = ScanFeaturesStatus::empty_input;
  const char* reason = "";           ///< static text; "" when ok
  std::size_t input_count = 0;
  std::size_t kept_count = 0;        ///< size of ScanFeatureExtractor::kept()
  std::size_t corner_count = 0;
  std::size_t long_line_points = 0;  ///< input points on long lines (before decimation)
  double reduction_ratio = 0.0;      ///< 1 − kept / input (0 unless ok)
  bool ok() const { return status == ScanFeaturesStatus::ok; }
};

template <typename Scalar>
class ScanFeatureExtractor {
 public:
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;

  explicit ScanFeatureExtractor(const ScanFeatureParams& params = {}) { set_params(params); }
  void set_params(const ScanFeatureParams& params) {
    params_ = params;
    invalid_ = params.invalid_reason();
  }
  const ScanFeatureParams& params() const { return params_; }

  /// The last apply()'s answer, valid until the next call: the kept input indices in order, one
  /// weight ((0, 1]) and kind per kept point, κ per input point (eq. (8); NaN where a window has
  /// < 3 points), the segments and the arcs. Empty unless the call was ok (curvature: all NaN).
  const std::vector<std::uint32_t>& kept() const { return kept_; }
  const std::vector<float>& weights() const { return weights_; }
  const std::vector<FeatureKind>& kinds() const { return kinds_; }
  const std::vector<float>& curvature() const { return curvature_; }
  const std::vector<ScanSegment>& segments() const { return segments_; }
  const std::vector<ScanArc<Scalar>>& arcs() const { return arcs_; }

  /// Selects the feature points of `points` (angular order) with their `beam_index` (same size,
  /// or empty for consecutive beams): a filter in the protocol's sense, points in, an index subset
  /// with weights out.
  ScanFeaturesResult apply(const std::vector<Vec2>& points, const std::vector<int>& beam_index) {
    ScanFeaturesResult out;
    clear();
    const std::size_t n = points.size();
    out.input_count = n;
    curvature_.assign(n, std::numeric_limits<float>::quiet_NaN());
    if (invalid_ != nullptr) return fail(out, ScanFeaturesStatus::invalid_params, invalid_);
    if (!beam_index.empty() && beam_index.size() != n)
      return fail(out, ScanFeaturesStatus::invalid_request, "beam_index must be empty or one per point");
    if (n == 0) return fail(out, ScanFeaturesStatus::empty_input, "no points");
    segment(points, beam_index);
    compute_curvature(points);
    role_.assign(n, Role::surface);
    for (const ScanSegment& seg : segments_) {
      if (seg.end - seg.begin < 3) {
        for (std::size_t i = seg.begin; i < seg.end; ++i) role_[i] = Role::isolated;
        continue;
      }
      if (try_arc(points, seg)) continue;
      out.long_line_points += mark_long_lines(points, seg);
      mark_corners(seg);
    }
    std::size_t surface_seen = 0;
    for (std::size_t i = 0; i < n; ++i) {
      switch (role_[i]) {
        case Role::drop: break;
        case Role::arc: push(i, 1.f, FeatureKind::arc); break;
        case Role::line: push(i, params_.line_weight, FeatureKind::line); break;
        case Role::isolated: push(i, 1.f, FeatureKind::isolated); break;
        case Role::corner:
          ++out.corner_count;
          push(i, 1.f, FeatureKind::corner);
          break;
        case Role::surface:
          if (surface_seen++ % std::size_t(params_.surface_stride) == 0) push(i, 1.f, FeatureKind::flat);
          break;
      }
    }
    out.kept_count = kept_.size();
    out.reduction_ratio = 1.0 - double(kept_.size()) / double(n);
    out.status = ScanFeaturesStatus::ok;
    return out;
  }

 private:
  enum class Role : std::uint8_t { surface, corner, arc, line, drop, isolated };

  static ScanFeaturesResult& fail(ScanFeaturesResult& r, ScanFeaturesStatus s, const char* why) {
    r.status = s;
    r.reason = why;
    return r;
  }

  void clear() {
    kept_.clear();
    weights_.clear();
    kinds_.clear();
    segments_.clear();
    arcs_.clear();
  }

  void push(std::size_t i, float w, FeatureKind k) {
    kept_.push_back(std::uint32_t(i));
    weights_.push_back(w);
    kinds_.push_back(k);
  }

  void segment(const std::vector<Vec2>& pts, const std::vector<int>& beams) {
    std::size_t start = 0;
    for (std::size_t i = 1; i < pts.size(); ++i) {
      const double gap = double((pts[i] - pts[i - 1]).norm());
      const double range = double(std::min(pts[i].norm(), pts[i - 1].norm()));
      const bool jump = gap > std::max(params_.jump_distance_m, params_.jump_ratio * range);
      const bool missing = !beams.empty() && beams[i] - beams[i - 1] > params_.max_beam_gap + 1;
      if (jump || missing) {
        segments_.push_back({start, i});
        start = i;
      }
    }
    segments_.push_back({start, pts.size()});
  }

  void compute_curvature(const std::vector<Vec2>& pts) {
    // A metric neighbourhood: with a fixed point count the window shrinks at close range until the
    // range noise dominates eq. (8); a fixed radius keeps flat walls flat at every range.
    const std::size_t w = std::size_t(params_.curvature_max_half_window);
    const Scalar r2 = Scalar(params_.curvature_radius_m * params_.curvature_radius_m);
    for (const ScanSegment& seg : segments_) {
      for (std::size_t i = seg.begin; i < seg.end; ++i) {
        std::size_t lo = i, hi = i + 1;
        while (lo > seg.begin && i - (lo - 1) <= w && (pts[lo - 1] - pts[i]).squaredNorm() <= r2) --lo;
        while (hi < seg.end && hi - i <= w && (pts[hi] - pts[i]).squaredNorm() <= r2) ++hi;
        if (hi - lo < 3) continue;
        Eigen::Vector2d mean = Eigen::Vector2d::Zero();
        for (std::size_t j = lo; j < hi; ++j) mean += pts[j].template cast<double>();
        mean /= double(hi - lo);
        Eigen::Matrix2d C = Eigen::Matrix2d::Zero();  // eq. (7)
        for (std::size_t j = lo; j < hi; ++j) {
          const Eigen::Vector2d d = pts[j].template cast<double>() - mean;
          C += d * d.transpose();
        }
        C /= double(hi - lo);
        // Closed-form eigenvalues of the symmetric 2×2 matrix.
        const double tr = C(0, 0) + C(1, 1);
        const double det = C(0, 0) * C(1, 1) - C(0, 1) * C(0, 1);
        const double disc = std::sqrt(std::max(0.0, tr * tr / 4 - det));
        const double lmin = std::max(0.0, tr / 2 - disc);
        curvature_[i] = tr > 0 ? float(lmin / tr) : 0.f;  // eq. (8)
      }
    }
  }

  bool try_arc(const std::vector<Vec2>& pts, const ScanSegment& seg) {
    const std::size_t n = seg.end - seg.begin;
    if (n < std::size_t(params_.circle_min_points)) return false;
    // Eq. (9) in double whatever the storage (the radius and residual tests are millimetre-fine).
    arc_pts_.resize(n);
    for (std::size_t i = 0; i < n; ++i) arc_pts_[i] = pts[seg.begin + i].template cast<double>();
    CircleFitParams fit;
    fit.max_iterations = 20;  // as many steps as eq. (9) is given: a slow, ill-conditioned fit (a short noisy arc) is judged by its residual there
    fit.tolerance = 1e-10;
    const CircleFitResult<double> f = fit_circle_geometric<double>(Span<const Eigen::Vector2d>(arc_pts_), fit);
    // not_converged still holds the last (finite, positive-radius) circle: the residual test decides.
    if (!(f.ok() || f.status == FitStatus::not_converged)) return false;
    const Circle2<Scalar> c{f.circle.center.template cast<Scalar>(), Scalar(f.circle.radius)};
    if (double(c.radius) > params_.circle_max_radius_m || double(c.radius) < params_.circle_min_radius_m ||
        f.rms > params_.circle_max_rms_m)
      return false;
    const Vec2 a = pts[seg.begin] - c.center, b = pts[seg.end - 1] - c.center;
    const double arc = std::abs(std::atan2(double(a.x() * b.y() - a.y() * b.x()), double(a.dot(b))));
    if (arc < params_.circle_min_arc_rad) return false;
    arcs_.push_back({seg.begin, seg.end, c, Scalar(f.rms)});
    for (std::size_t i = seg.begin; i < seg.end; ++i) role_[i] = Role::arc;
    return true;
  }

  /// Marks the long flat runs of a segment (decimated); returns how many input points they hold.
  std::size_t mark_long_lines(const std::vector<Vec2>& pts, const ScanSegment& seg) {
    std::size_t on_lines = 0;
    const float kc = float(params_.corner_curvature);
    std::size_t i = seg.begin;
    while (i < seg.end) {
      if (!(std::isfinite(curvature_[i]) && curvature_[i] < kc)) {
        ++i;
        continue;
      }
      std::size_t j = i;
      while (j < seg.end && std::isfinite(curvature_[j]) && curvature_[j] < kc) ++j;
      if (double((pts[j - 1] - pts[i]).norm()) >= params_.line_min_length_m) {
        on_lines += j - i;
        for (std::size_t k = i; k < j; ++k) {
          // Keep both run ends (they bound the wall) and every stride-th point between.
          const bool keep = k == i || k + 1 == j || (k - i) % std::size_t(params_.line_stride) == 0;
          role_[k] = keep ? Role::line : Role::drop;
        }
      }
      i = j;
    }
    return on_lines;
  }

  /// Local maxima of κ ≥ corner_curvature (±corner_nms_window), with their two neighbours.
  void mark_corners(const ScanSegment& seg) {
    const float kc = float(params_.corner_curvature);
    const std::size_t w = std::size_t(params_.corner_nms_window);
    for (std::size_t i = seg.begin; i < seg.end; ++i) {
      const float k = curvature_[i];
      if (!(std::isfinite(k) && k >= kc)) continue;
      bool peak = true;
      const std::size_t lo = i >= seg.begin + w ? i - w : seg.begin, hi = std::min(seg.end, i + w + 1);
      for (std::size_t j = lo; j < hi && peak; ++j)
        if (j != i && std::isfinite(curvature_[j]) && (curvature_[j] > k || (curvature_[j] == k && j < i)))
          peak = false;
      if (!peak) continue;
      for (std::size_t j = (i > seg.begin ? i - 1 : i); j < std::min(seg.end, i + 2); ++j) role_[j] = Role::corner;
    }
  }

  ScanFeatureParams params_;
  const char* invalid_ = nullptr;  // params_.invalid_reason()
  std::vector<std::uint32_t> kept_;
  std::vector<float> weights_;
  std::vector<FeatureKind> kinds_;
  std::vector<float> curvature_;
  std::vector<ScanSegment> segments_;
  std::vector<ScanArc<Scalar>> arcs_;
  std::vector<Role> role_;
  std::vector<Eigen::Vector2d> arc_pts_;  // one segment in double, for the circle fit
};

}  // namespace lidarloc
