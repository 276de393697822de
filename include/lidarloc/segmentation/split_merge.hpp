#pragma once
/// @file
/// SplitMerge — line segments of one LiDAR ring by split-and-merge / IEPF (paper 002, §2.2,
/// Algorithm 1; Horowitz & Pavlidis; IEPF = iterative end-point fit).
///
/// A ring is a sequence of points ordered by azimuth (RingSplitter). Algorithm 1:
///  1. clusters: consecutive points farther apart than the clustering distance C (3D) start a new
///     cluster (`find_clusters(pointcloud, C)`); with `closed_ring` the ring is cyclic, so a
///     cluster may run across the ring's first/last point;
///  2. each cluster is split recursively at its point farthest from the cluster's line (xy) while
///     that distance exceeds the splitting distance S. The line is the chord through the first
///     and last points (IEPF, the thesis's choice: LineFitMethod::end_points) or the total-least-
///     squares line (LineFitMethod::least_squares). The split point ends one part and starts the
///     next (it belongs to both);
///  3. optionally, `merge_parallel`: neighbouring segments that are nearly collinear and close are
///     merged. The thesis omits it for bricks ("it can connect two bricks into one"), so it is off
///     by default.
/// Pieces with fewer than min_points points are dropped (counted).
///
/// Geometry: distances for splitting and the segment line are in the view's xy plane — a ring
/// crossing a vertical face (a brick, a wall) traces a straight line in xy, while its z follows
/// the cone of the beam. Segment endpoints are 3D (the end points' own z), `length_m` is the xy
/// length: a brick's horizontal size.
///
/// Output: segments (scan order within a ring, rings in call order) with endpoints, length, fit
/// error and their points, as ranges of one flat index array (view indices).
///
/// Heap: the object owns its buffers; after a frame, frames with no more points and segments
/// allocate nothing. Thread safety: one object per thread. No exceptions.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/enum.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/segmentation/rings.hpp"

namespace lidarloc {

#define LIDARLOC_LINE_FIT_METHOD(X)                                              \
  X(end_points)    /* the chord through the first and last points (IEPF) */      \
  X(least_squares) /* the total-least-squares line of the points (xy) */
LIDARLOC_ENUM(LineFitMethod, std::uint8_t, LIDARLOC_LINE_FIT_METHOD)

struct SplitMergeParams {
  double cluster_distance_m = 0.07;  ///< C (3D, > 0). Thesis Table 4.1: 0.07 (< the 0.1 m brick gap)
  double split_distance_m = 0.07;    ///< S (xy, > 0). Thesis Table 4.1: 0.07
  LineFitMethod split_line = LineFitMethod::end_points;       ///< line used to find the split point
  /// Line of an output segment: least_squares projects the first and last points onto the TLS
  /// line of the segment's points (less noisy endpoints); end_points keeps the raw points.
  LineFitMethod output_line = LineFitMethod::least_squares;
  std::uint32_t min_points = 3;      ///< pieces with fewer points are dropped (≥ 2)
  bool closed_ring = true;           ///< the ring is a full turn: its last point neighbours its first
  bool merge_collinear = false;      ///< Algorithm 1 line 12 (merge_parallel); off as in thesis §3.2
  double merge_max_angle_rad = deg_to_rad(5.0);  ///< merge: directions differ by at most this
  double merge_max_gap_m = 0.07;     ///< merge: end of one to start of the next (xy), at most this
  double merge_max_offset_m = 0.05;  ///< merge: the next's endpoints lie this close to the first's line

  const char* invalid_reason() const {
    if (!std::isfinite(cluster_distance_m) || !(cluster_distance_m > 0.0))
      return "SplitMergeParams.cluster_distance_m must be finite and > 0";
    if (!std::isfinite(split_distance_m) || !(split_distance_m > 0.0))
      return "SplitMergeParams.split_distance_m must be finite and > 0";
    if (min_points < 2) return "SplitMergeParams.min_points must be >= 2";
    if (!std::isfinite(merge_max_angle_rad) || merge_max_angle_rad < 0.0 || merge_max_angle_rad > pi_v<double> / 2)
      return "SplitMergeParams.merge_max_angle_rad must be in [0, pi/2]";
    if (!std::isfinite(merge_max_gap_m) || merge_max_gap_m < 0.0) return "SplitMergeParams.merge_max_gap_m must be >= 0";
    if (!std::isfinite(merge_max_offset_m) || merge_max_offset_m < 0.0)
      return "SplitMergeParams.merge_max_offset_m must be >= 0";
    return nullptr;
  }
};

/// One line segment of a ring. Frame: the view's.
template <typename Scalar>
struct RingSegment {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  Vec3 a = Vec3::Zero();       ///< first endpoint (scan order)
  Vec3 b = Vec3::Zero();       ///< last endpoint
  Scalar length_m = 0;         ///< xy length |b − a|
  Scalar rms_m = 0;            ///< RMS xy distance of the points to the segment's line
  Scalar max_distance_m = 0;   ///< largest xy distance of a point to the segment's line
  Scalar mean_z = 0;           ///< mean z of the points
  std::uint32_t first = 0;     ///< offset of its points in SplitMerge::point_indices()
  std::uint32_t count = 0;     ///< number of points
  std::uint32_t ring = 0;      ///< the ring id passed by the caller

  Vec3 midpoint() const { return Scalar(0.5) * (a + b); }
  /// Unit xy direction a → b (x axis for a zero-length segment).
  Vec2 direction() const {
    const Vec2 d(b.x() - a.x(), b.y() - a.y());
    const Scalar n = d.norm();
    return n > Scalar(0) ? Vec2(d / n) : Vec2::UnitX();
  }
  /// Mean xy spacing between consecutive points: length / (count − 1).
  Scalar mean_spacing_m() const { return count > 1 ? length_m / Scalar(count - 1) : Scalar(0); }
};

#define LIDARLOC_SPLIT_MERGE_STATUS(X)                       \
  X(ok)                                                      \
  X(invalid_params) /* the reason names the field */         \
  X(empty_input)    /* no finite point */
LIDARLOC_ENUM(SplitMergeStatus, std::uint8_t, LIDARLOC_SPLIT_MERGE_STATUS)

struct SplitMergeResult {
  SplitMergeStatus status = SplitMergeStatus::empty_input;
  const char* reason = "no points";
  std::size_t points = 0;         ///< finite points considered
  std::size_t n_non_finite = 0;   ///< skipped
  std::size_t clusters = 0;       ///< runs of points linked by ≤ C (before the size filter)
  std::size_t splits = 0;         ///< IEPF splits performed
  std::size_t merges = 0;         ///< collinear merges performed
  std::size_t segments = 0;       ///< segments emitted by this call
  std::size_t dropped_short = 0;  ///< clusters or pieces with fewer than min_points points

  bool ok() const { return status == SplitMergeStatus::ok; }
  void accumulate(const SplitMergeResult& o) {
    points += o.points;
    n_non_finite += o.n_non_finite;
    clusters += o.clusters;
    splits += o.splits;
    merges += o.merges;
    segments += o.segments;
    dropped_short += o.dropped_short;
  }
};

template <typename Scalar = float>
class SplitMerge {
 public:
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Segment = RingSegment<Scalar>;

  explicit SplitMerge(const SplitMergeParams& params = {}) { set_params(params); }

  /// Replaces and re-validates the parameters.
  void set_params(const SplitMergeParams& params) {
    params_ = params;
    invalid_ = params_.invalid_reason();
  }
  const SplitMergeParams& params() const { return params_; }

  /// Removes all segments (keeps the capacity).
  void clear() {
    segments_.clear();
    point_indices_.clear();
  }

  /// Segments one ring: `ring` lists view indices in azimuth order. The segments are appended
  /// (call clear() between frames); `ring_id` is stored in them.
  SplitMergeResult segment_ring(const PointView& view, IndexSpan ring, std::uint32_t ring_id = 0) {
    SplitMergeResult res;
    if (invalid_) {
      res.status = SplitMergeStatus::invalid_params;
      res.reason = invalid_;
      return res;
    }
    gather(view, ring, res);
    if (pts_.empty()) {
      res.status = SplitMergeStatus::empty_input;
      res.reason = ring.empty() ? "no points" : "every point is non-finite";
      return res;
    }
    res.status = SplitMergeStatus::ok;
    res.reason = "";
    run(params_, ring_id, res);
    return res;
  }

  /// Segments every ring of a split (rings in order; ring_id = the ring's index). Clears first.
  template <typename S>
  SplitMergeResult segment_rings(const PointView& view, const RingSplitter<S>& rings) {
    clear();
    SplitMergeResult total;
    if (invalid_) {
      total.status = SplitMergeStatus::invalid_params;
      total.reason = invalid_;
      return total;
    }
    for (std::size_t r = 0; r < rings.ring_count(); ++r) {
      const SplitMergeResult one = segment_ring(view, rings.ring(r), std::uint32_t(r));
      total.accumulate(one);
    }
    total.status = total.points > 0 ? SplitMergeStatus::ok : SplitMergeStatus::empty_input;
    total.reason = total.points > 0 ? "" : "no finite point";
    return total;
  }

  const std::vector<Segment>& segments() const { return segments_; }
  /// The view indices of a segment's points (scan order).
  IndexSpan points(const Segment& s) const { return IndexSpan(point_indices_.data() + s.first, s.count); }
  const std::vector<std::uint32_t>& point_indices() const { return point_indices_; }

 private:
  struct Range {
    std::uint32_t s, e;  // inclusive, local (rotated) indices
  };

  void gather(const PointView& view, IndexSpan ring, SplitMergeResult& res) {
    pts_.clear();
    ids_.clear();
    visit_xyz(view, [&](const auto& xyz) {
      for (const std::uint32_t i : ring) {
        LIDARLOC_ASSERT(i < view.size(), "point index out of range");
        const Vec3 p = xyz.template operator[]<Scalar>(i);
        if (!p.allFinite()) {
          ++res.n_non_finite;
          continue;
        }
        pts_.push_back(p);
        ids_.push_back(i);
      }
    });
    res.points = pts_.size();
  }

  static Scalar dist3_sq(const Vec3& a, const Vec3& b) { return (a - b).squaredNorm(); }

  void run(const SplitMergeParams& params, std::uint32_t ring_id, SplitMergeResult& res) {
    const std::size_t n = pts_.size();
    const Scalar c2 = Scalar(params.cluster_distance_m * params.cluster_distance_m);
    // Rotate a closed ring so that it starts just after a break (a cluster may then run across
    // the ring's seam). Without any break the ring is one closed loop: cut it at 0.
    std::size_t start = 0;
    if (params.closed_ring && n > 2 && !(dist3_sq(pts_[n - 1], pts_[0]) > c2)) {
      for (std::size_t k = 1; k < n; ++k)
        if (dist3_sq(pts_[k - 1], pts_[k]) > c2) {
          start = k;
          break;
        }
    }
    loc_.resize(n);
    for (std::size_t j = 0; j < n; ++j) loc_[j] = pts_[(start + j) % n];
    lid_.resize(n);
    for (std::size_t j = 0; j < n; ++j) lid_[j] = ids_[(start + j) % n];

    pending_.clear();
    std::size_t cs = 0;
    for (std::size_t k = 1; k <= n; ++k) {
      if (k < n && !(dist3_sq(loc_[k - 1], loc_[k]) > c2)) continue;
      ++res.clusters;
      split_cluster(std::uint32_t(cs), std::uint32_t(k - 1), params, res);
      cs = k;
    }
    if (params.merge_collinear) merge_pending(params, res);
    for (const Range& r : pending_) emit(r, params, ring_id);
    res.segments += pending_.size();
  }

  /// Line (unit normal, offset) of the range for finding the split point; false if degenerate.
  bool range_line(const Range& r, LineFitMethod method, Vec2& normal, Scalar& offset) const {
    if (method == LineFitMethod::end_points) {
      const Vec2 a = loc_[r.s].template head<2>(), b = loc_[r.e].template head<2>();
      const Vec2 d = b - a;
      const Scalar len = d.norm();
      if (!(len > Scalar(0))) return false;
      normal = Vec2(-d.y(), d.x()) / len;
      offset = -normal.dot(a);
      return true;
    }
    return tls_line(r, normal, offset);
  }

  /// Total-least-squares line of the range's xy points (moments about the first point).
  bool tls_line(const Range& r, Vec2& normal, Scalar& offset) const {
    const Vec2 ref = loc_[r.s].template head<2>();
    Scalar sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
    for (std::uint32_t k = r.s; k <= r.e; ++k) {
      const Vec2 d = loc_[k].template head<2>() - ref;
      sx += d.x(); sy += d.y();
      sxx += d.x() * d.x(); sxy += d.x() * d.y(); syy += d.y() * d.y();
    }
    const Scalar m = Scalar(r.e - r.s + 1), inv = Scalar(1) / m;
    const Scalar mx = sx * inv, my = sy * inv;
    const Scalar cxx = sxx * inv - mx * mx, cyy = syy * inv - my * my, cxy = sxy * inv - mx * my;
    if (!(cxx + cyy > Scalar(0))) return false;
    const Scalar theta = Scalar(0.5) * std::atan2(Scalar(2) * cxy, cxx - cyy);
    const Vec2 dir(std::cos(theta), std::sin(theta));
    normal = Vec2(-dir.y(), dir.x());
    offset = -normal.dot(ref + Vec2(mx, my));
    return true;
  }

  /// IEPF on the cluster [s, e] with an explicit stack; the parts come out in scan order.
  void split_cluster(std::uint32_t s, std::uint32_t e, const SplitMergeParams& params, SplitMergeResult& res) {
    if (e - s + 1 < params.min_points) {
      ++res.dropped_short;
      return;
    }
    const Scalar split = Scalar(params.split_distance_m);
    stack_.clear();
    stack_.push_back({s, e});
    while (!stack_.empty()) {
      const Range r = stack_.back();
      stack_.pop_back();
      Vec2 normal;
      Scalar offset = 0;
      std::uint32_t far_k = r.s;
      Scalar far_d = -1;
      if (r.e - r.s >= 2 && range_line(r, params.split_line, normal, offset)) {
        for (std::uint32_t k = r.s + 1; k < r.e; ++k) {
          const Scalar d = std::abs(normal.dot(loc_[k].template head<2>()) + offset);
          if (d > far_d) {
            far_d = d;
            far_k = k;
          }
        }
      }
      if (far_d > split) {
        ++res.splits;
        // Right part pushed first so that the left part is processed (and emitted) first.
        const Range left{r.s, far_k}, right{far_k, r.e};
        if (right.e - right.s + 1 >= params.min_points) stack_.push_back(right);
        else ++res.dropped_short;
        if (left.e - left.s + 1 >= params.min_points) stack_.push_back(left);
        else ++res.dropped_short;
      } else {
        pending_.push_back(r);
      }
    }
  }

  /// merge_parallel: neighbouring pieces (contiguous in the ring) that are nearly collinear.
  void merge_pending(const SplitMergeParams& params, SplitMergeResult& res) {
    if (pending_.size() < 2) return;
    const Scalar cos_max = Scalar(std::cos(params.merge_max_angle_rad));
    const Scalar gap2 = Scalar(params.merge_max_gap_m * params.merge_max_gap_m);
    const Scalar max_off = Scalar(params.merge_max_offset_m);
    std::size_t w = 0;
    for (std::size_t k = 1; k < pending_.size(); ++k) {
      Range& cur = pending_[w];
      const Range& nxt = pending_[k];
      bool merge = nxt.s <= cur.e + 1;
      if (merge) {
        const Vec2 a0 = loc_[cur.s].template head<2>(), a1 = loc_[cur.e].template head<2>();
        const Vec2 b0 = loc_[nxt.s].template head<2>(), b1 = loc_[nxt.e].template head<2>();
        const Vec2 da = a1 - a0, db = b1 - b0;
        const Scalar la = da.norm(), lb = db.norm();
        merge = la > Scalar(0) && lb > Scalar(0) && da.dot(db) >= cos_max * la * lb &&
                (b0 - a1).squaredNorm() <= gap2;
        if (merge) {
          const Vec2 nrm = Vec2(-da.y(), da.x()) / la;
          merge = std::abs(nrm.dot(b0 - a0)) <= max_off && std::abs(nrm.dot(b1 - a0)) <= max_off;
        }
      }
      if (merge) {
        cur.e = nxt.e;
        ++res.merges;
      } else {
        pending_[++w] = nxt;
      }
    }
    pending_.resize(w + 1);
  }

  void emit(const Range& r, const SplitMergeParams& params, std::uint32_t ring_id) {
    Segment seg;
    seg.ring = ring_id;
    seg.first = std::uint32_t(point_indices_.size());
    seg.count = r.e - r.s + 1;
    Scalar zsum = 0;
    for (std::uint32_t k = r.s; k <= r.e; ++k) {
      point_indices_.push_back(lid_[k]);
      zsum += loc_[k].z();
    }
    seg.mean_z = zsum / Scalar(seg.count);
    Vec2 normal;
    Scalar offset = 0;
    const Vec3 p0 = loc_[r.s], p1 = loc_[r.e];
    seg.a = p0;
    seg.b = p1;
    const bool have_line = range_line(r, params.output_line, normal, offset);
    if (have_line && params.output_line == LineFitMethod::least_squares) {
      // Endpoints: the first and last points projected onto the TLS line (their own z).
      const Vec2 q0 = p0.template head<2>() - (normal.dot(p0.template head<2>()) + offset) * normal;
      const Vec2 q1 = p1.template head<2>() - (normal.dot(p1.template head<2>()) + offset) * normal;
      seg.a.x() = q0.x(); seg.a.y() = q0.y();
      seg.b.x() = q1.x(); seg.b.y() = q1.y();
    }
    seg.length_m = Vec2(seg.b.x() - seg.a.x(), seg.b.y() - seg.a.y()).norm();
    if (have_line) {
      Scalar sse = 0, mx = 0;
      for (std::uint32_t k = r.s; k <= r.e; ++k) {
        const Scalar d = std::abs(normal.dot(loc_[k].template head<2>()) + offset);
        sse += d * d;
        mx = std::max(mx, d);
      }
      seg.rms_m = std::sqrt(sse / Scalar(seg.count));
      seg.max_distance_m = mx;
    }
    segments_.push_back(seg);
  }

  SplitMergeParams params_{};
  const char* invalid_ = nullptr;  ///< params_.invalid_reason(), or nullptr
  std::vector<Segment> segments_;
  std::vector<std::uint32_t> point_indices_;
  // Workspace.
  std::vector<Vec3> pts_, loc_;
  std::vector<std::uint32_t> ids_, lid_;
  std::vector<Range> stack_, pending_;
};

}  // namespace lidarloc
