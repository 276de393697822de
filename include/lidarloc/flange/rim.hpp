#pragma once
/// @file
/// Rim points of a planar face seen by a spinning LiDAR: where a scanline enters or leaves the
/// face. Points on a flange face fill an annulus, not a circle (paper 003 §3.5.4 fits a circle of
/// the outer radius to all of them); the circle is only where the face *ends*. Along each ring
/// (scanline) the face points form runs; each run end lies between the last ray on the face and
/// the next ray off it, so the rim crossing is estimated by the mid ray of the two, intersected
/// with the face plane — uniform error over the in-plane width of the step (σ = width/√12).
///
/// Classification of the neighbour ray beyond a run end:
///  - a point behind the plane (background, the bore, the pipe) or no return at all → a rim;
///  - a point in front of the plane → an occluder ends the run: not a rim (counted);
///  - the run end is the last point of the ring inside the given subset and the caller did not
///    mark it `interior` → the subset may have cut the face: not a rim (counted as truncated).
/// A run end at the outside of the ring's face span is an *outer* rim point, one bordering a gap
/// inside the span (the hole of a flange, the holes of a calibration board) an *inner* one.
///
/// Optional in-plane gate (`RimGate`): face points whose ray meets the plane farther than
/// r_max or nearer than r_min from a centre count as off the face — this removes the flange's
/// own side wall and bore, which lie within the range noise of the plane at oblique views.
///
/// Frames: the view's (sensor) frame with the rays from its origin, e.g. the LiDAR frame; the
/// plane is in that frame. Rings come from the view's ring field, or — when absent — from
/// clustering the elevation angles (gap > ring_gap_rad). Azimuths are measured about the sensor z
/// axis relative to the subset's mean direction (no wrap problem at ±π).
///
/// Heap: the extractor owns its buffers; after the largest subset seen, no allocation.
/// Thread safety: one extractor per thread.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/geometry/plane.hpp"

namespace lidarloc {

enum class RimKind : std::uint8_t {
  outer,  ///< the end of a ring's face span (the flange's outer edge)
  inner,  ///< borders a gap inside the span (the flange's hole)
};

template <typename Scalar>
struct RimPoint {
  Eigen::Matrix<Scalar, 3, 1> point = Eigen::Matrix<Scalar, 3, 1>::Zero();      ///< edge ray ∩ plane
  Eigen::Matrix<Scalar, 3, 1> direction = Eigen::Matrix<Scalar, 3, 1>::UnitX();  ///< unit edge ray
  Scalar width_m = 0;            ///< in-plane length of the step the crossing lies in
  std::uint32_t face_index = 0;  ///< view index of the face point at the run end
  std::uint32_t ring = 0;
  RimKind kind = RimKind::outer;
  bool neighbour_seen = false;   ///< the off-face neighbour was a point (else: no return)
};

struct RimParams {
  double face_threshold_m = 0.05;  ///< |distance to the plane| ≤ this → face point
  double azimuth_step_rad = 0.0;   ///< the sensor's azimuth step; 0 = estimated per ring
  double gap_steps = 1.5;          ///< points farther apart than this × step are not neighbours
  double ring_gap_rad = 0.0035;    ///< without a ring field: elevation gap that starts a new ring
  double min_incidence_cos = 0.1;  ///< skip edge rays more grazing to the plane than this

  const char* invalid_reason() const {
    if (!(face_threshold_m > 0.0) || !std::isfinite(face_threshold_m)) return "RimParams::face_threshold_m must be > 0";
    if (!(azimuth_step_rad >= 0.0) || !std::isfinite(azimuth_step_rad)) return "RimParams::azimuth_step_rad must be >= 0";
    if (!(gap_steps >= 1.0) || !std::isfinite(gap_steps)) return "RimParams::gap_steps must be >= 1";
    if (!(ring_gap_rad > 0.0)) return "RimParams::ring_gap_rad must be > 0";
    if (!(min_incidence_cos > 0.0 && min_incidence_cos < 1.0)) return "RimParams::min_incidence_cos must be in (0, 1)";
    return nullptr;
  }
};

/// In-plane annulus outside of which a point on the plane is not on the face.
template <typename Scalar>
struct RimGate {
  Eigen::Matrix<Scalar, 3, 1> center = Eigen::Matrix<Scalar, 3, 1>::Zero();
  Scalar r_min = 0;
  Scalar r_max = std::numeric_limits<Scalar>::infinity();
};

struct RimStats {
  std::size_t candidates = 0;      ///< finite points of the subset
  std::size_t face_points = 0;
  std::size_t rings = 0;           ///< rings in the subset
  std::size_t rings_with_face = 0;
  std::size_t rim_points = 0;
  std::size_t outer_points = 0, inner_points = 0;
  std::size_t occluded_ends = 0;   ///< run ends next to a point in front of the plane
  std::size_t truncated_ends = 0;  ///< run ends at the subset's border (not interior)
  std::size_t grazing_ends = 0;    ///< edge ray nearly parallel to the plane
  double azimuth_step_rad = 0;     ///< median step used
  bool ok = true;                  ///< false: invalid params or plane (nothing extracted)
};

/// Number of distinct scanlines among the points `subset` of `view`: distinct ring values, or —
/// without a ring field — clusters of elevation angles separated by more than ring_gap_rad.
/// `scratch` is caller-owned (reused).
inline std::size_t count_rings(const PointView& view, IndexSpan subset, double ring_gap_rad, std::vector<double>& scratch) {
  scratch.clear();
  for (const std::uint32_t i : subset) {
    LIDARLOC_ASSERT(i < view.size(), "point index out of range");
    if (!view.is_finite(i)) continue;
    if (view.has_ring()) {
      scratch.push_back(double(view.ring_at(i)));
    } else {
      const Eigen::Vector3d p = view.point<double>(i);
      scratch.push_back(std::atan2(p.z(), std::hypot(p.x(), p.y())));
    }
  }
  if (scratch.empty()) return 0;
  std::sort(scratch.begin(), scratch.end());
  const double gap = view.has_ring() ? 0.5 : ring_gap_rad;
  std::size_t n = 1;
  for (std::size_t k = 1; k < scratch.size(); ++k) n += scratch[k] - scratch[k - 1] > gap;
  return n;
}

template <typename Scalar>
class RimExtractor {
 public:
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;

  /// Rim points of the face `plane` among the points `subset` of `view`. `interior[k]` (parallel
  /// to subset, may be empty = all interior) says whether the neighbours of subset point k would
  /// be in the subset if they had a return. `face_out` (optional) gets the view indices of the
  /// face points. `gate` (optional) restricts the face to an in-plane annulus.
  RimStats extract(const PointView& view, IndexSpan subset, const Plane<Scalar>& plane, const RimParams& params,
                   Span<const std::uint8_t> interior, std::vector<RimPoint<Scalar>>& rims,
                   std::vector<std::uint32_t>* face_out = nullptr, const RimGate<Scalar>* gate = nullptr) {
    RimStats st;
    rims.clear();
    if (face_out) face_out->clear();
    if (params.invalid_reason() || !plane.normal.allFinite() || !std::isfinite(plane.offset) ||
        (!interior.empty() && interior.size() != subset.size())) {
      st.ok = false;
      return st;
    }
    // The plane with its normal toward the sensor: front = positive distance.
    const Plane<Scalar> pl = plane.oriented_toward(Vec3::Zero());
    gather(view, subset, pl, params, interior, gate);
    st.candidates = items_.size();
    if (items_.empty()) return st;
    std::sort(items_.begin(), items_.end(), [](const Item& a, const Item& b) {
      return a.ring < b.ring || (a.ring == b.ring && a.az < b.az);
    });
    // Per-ring azimuth steps (median neighbour spacing), and their median as the fallback.
    ring_begin_.clear();
    for (std::size_t k = 0; k < items_.size(); ++k)
      if (k == 0 || items_[k].ring != items_[k - 1].ring) ring_begin_.push_back(std::uint32_t(k));
    ring_begin_.push_back(std::uint32_t(items_.size()));
    st.rings = ring_begin_.size() - 1;
    steps_.clear();
    for (std::size_t r = 0; r + 1 < ring_begin_.size(); ++r) steps_.push_back(ring_step(ring_begin_[r], ring_begin_[r + 1]));
    double fallback = params.azimuth_step_rad;
    if (!(fallback > 0.0)) {
      scratch_.clear();
      for (const double s : steps_)
        if (s > 0.0) scratch_.push_back(s);
      fallback = median(scratch_);
    }
    st.azimuth_step_rad = fallback;
    if (!(fallback > 0.0)) fallback = 0.0035;  // every ring has a single point: assume 0.2°

    for (std::size_t r = 0; r + 1 < ring_begin_.size(); ++r) {
      const std::size_t b = ring_begin_[r], e = ring_begin_[r + 1];
      double step = params.azimuth_step_rad > 0.0 ? params.azimuth_step_rad : steps_[r];
      if (!(step > 0.0)) step = fallback;
      ring_rims(b, e, step, pl, params, rims, st);
    }
    for (const Item& it : items_) {
      if (it.cls != kFace) continue;
      ++st.face_points;
      if (face_out) face_out->push_back(it.index);
    }
    for (const RimPoint<Scalar>& rp : rims) (rp.kind == RimKind::outer ? st.outer_points : st.inner_points)++;
    st.rim_points = rims.size();
    return st;
  }

 private:
  static constexpr std::uint8_t kFace = 0, kFront = 1, kBehind = 2;

  struct Item {
    std::uint32_t index;   // view index
    std::uint32_t ring;
    double az;             // azimuth relative to the subset's mean direction
    double az_abs;         // absolute azimuth (for synthesised rays)
    double el;             // elevation
    Vec3 dir;              // unit ray
    std::uint8_t cls;
    bool interior;
  };

  void gather(const PointView& view, IndexSpan subset, const Plane<Scalar>& pl, const RimParams& params,
              Span<const std::uint8_t> interior, const RimGate<Scalar>* gate) {
    items_.clear();
    items_.reserve(subset.size());
    Eigen::Vector3d mean_dir = Eigen::Vector3d::Zero();
    const bool has_ring = view.has_ring();
    const Scalar thr = Scalar(params.face_threshold_m);
    visit_xyz(view, [&](const auto& acc) {
      for (std::size_t k = 0; k < subset.size(); ++k) {
        const std::uint32_t i = subset[k];
        LIDARLOC_ASSERT(i < view.size(), "point index out of range");
        const Vec3 p = acc.template operator[]<Scalar>(i);
        const Scalar range = p.norm();
        if (!p.allFinite() || !(range > Scalar(0))) continue;
        Item it;
        it.index = i;
        it.ring = has_ring ? view.ring_at(i) : 0u;
        it.dir = p / range;
        it.az_abs = std::atan2(double(p.y()), double(p.x()));
        it.el = std::atan2(double(p.z()), std::hypot(double(p.x()), double(p.y())));
        it.az = 0;
        const Scalar d = pl.signed_distance(p);
        it.cls = std::abs(d) <= thr ? kFace : (d > Scalar(0) ? kFront : kBehind);
        if (it.cls == kFace && gate) {
          const Scalar ng = pl.normal.dot(it.dir);
          const Scalar t = std::abs(ng) > Scalar(1e-6) ? -pl.offset / ng : Scalar(-1);
          const Scalar rho = t > Scalar(0) ? (t * it.dir - gate->center).norm() : std::numeric_limits<Scalar>::infinity();
          if (!(rho >= gate->r_min && rho <= gate->r_max)) it.cls = kBehind;
        }
        it.interior = interior.empty() || interior[k] != 0;
        mean_dir += it.dir.template cast<double>();
        items_.push_back(it);
      }
    });
    if (items_.empty()) return;
    const double ref = std::atan2(mean_dir.y(), mean_dir.x());
    for (Item& it : items_) it.az = wrap_angle(it.az_abs - ref);
    if (!has_ring) assign_rings_by_elevation(params.ring_gap_rad);
  }

  void assign_rings_by_elevation(double gap) {
    order_.resize(items_.size());
    for (std::size_t k = 0; k < items_.size(); ++k) order_[k] = std::uint32_t(k);
    std::sort(order_.begin(), order_.end(), [&](std::uint32_t a, std::uint32_t b) { return items_[a].el < items_[b].el; });
    std::uint32_t ring = 0;
    for (std::size_t k = 0; k < order_.size(); ++k) {
      if (k > 0 && items_[order_[k]].el - items_[order_[k - 1]].el > gap) ++ring;
      items_[order_[k]].ring = ring;
    }
  }

  double ring_step(std::size_t b, std::size_t e) {
    scratch_.clear();
    for (std::size_t k = b + 1; k < e; ++k) {
      const double d = items_[k].az - items_[k - 1].az;
      if (d > 1e-9) scratch_.push_back(d);
    }
    return median(scratch_);
  }

  static double median(std::vector<double>& v) {
    if (v.empty()) return 0.0;
    const auto mid = v.begin() + std::ptrdiff_t(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    return *mid;
  }

  /// Edge between face item f and its neighbour on side `dir` (−1: smaller azimuth, +1: larger).
  void edge(std::size_t b, std::size_t e, std::size_t f, int dir, double step, RimKind kind, const Plane<Scalar>& pl,
            const RimParams& params, std::vector<RimPoint<Scalar>>& rims, RimStats& st) {
    const Item& it = items_[f];
    const bool has_next = dir < 0 ? f > b : f + 1 < e;
    const Item* nb = nullptr;
    if (has_next) {
      const Item& cand = items_[dir < 0 ? f - 1 : f + 1];
      if (std::abs(cand.az - it.az) <= params.gap_steps * step) nb = &cand;
    }
    Vec3 g_next;
    if (nb) {
      if (nb->cls == kFace) return;  // inside a run
      if (nb->cls == kFront) {
        ++st.occluded_ends;
        return;
      }
      g_next = nb->dir;
    } else {
      if (!has_next && !it.interior) {
        ++st.truncated_ends;
        return;
      }
      // No return there: the next ray of the ring, one step further on.
      const double a = it.az_abs + dir * step, ce = std::cos(it.el);
      g_next = Vec3(Scalar(ce * std::cos(a)), Scalar(ce * std::sin(a)), Scalar(std::sin(it.el)));
    }
    const Vec3 g = (it.dir + g_next).normalized();
    const Scalar ng = pl.normal.dot(g), nf = pl.normal.dot(it.dir), nn = pl.normal.dot(g_next);
    const Scalar lim = Scalar(params.min_incidence_cos);
    if (!(std::abs(ng) >= lim && std::abs(nf) >= lim && std::abs(nn) >= lim)) {
      ++st.grazing_ends;
      return;
    }
    const Scalar t = -pl.offset / ng, tf = -pl.offset / nf, tn = -pl.offset / nn;
    if (!(t > Scalar(0) && tf > Scalar(0) && tn > Scalar(0))) {
      ++st.grazing_ends;
      return;
    }
    RimPoint<Scalar> rp;
    rp.point = t * g;
    rp.direction = g;
    rp.width_m = (tf * it.dir - tn * g_next).norm();
    rp.face_index = it.index;
    rp.ring = it.ring;
    rp.kind = kind;
    rp.neighbour_seen = nb != nullptr;
    rims.push_back(rp);
  }

  void ring_rims(std::size_t b, std::size_t e, double step, const Plane<Scalar>& pl, const RimParams& params,
                 std::vector<RimPoint<Scalar>>& rims, RimStats& st) {
    std::size_t first = e, last = e;
    for (std::size_t k = b; k < e; ++k) {
      if (items_[k].cls != kFace) continue;
      if (first == e) first = k;
      last = k;
    }
    if (first == e) return;
    ++st.rings_with_face;
    for (std::size_t k = first; k <= last; ++k) {
      if (items_[k].cls != kFace) continue;
      edge(b, e, k, -1, step, k == first ? RimKind::outer : RimKind::inner, pl, params, rims, st);
      edge(b, e, k, +1, step, k == last ? RimKind::outer : RimKind::inner, pl, params, rims, st);
    }
  }

  std::vector<Item> items_;
  std::vector<std::uint32_t> ring_begin_, order_;
  std::vector<double> steps_, scratch_;
};

}  // namespace lidarloc
