#pragma once
/// @file
/// Holes in a planar patch seen by a spinning LiDAR (a calibration board with circular holes, a
/// flange face seen without a camera): the plane → rim points → circle stage of the flange locator
/// (paper 003 §3.5.3–3.5.4) with a *free* radius, for targets whose hole size is not known.
///
///  1. RANSAC plane over the caller's points (e.g. a region of interest round the board), oriented
///     toward the sensor; in-plane frame (s, t): t = the sensor's z axis projected on the plane
///     ("up"), s = t × n ("right" as seen from the sensor), origin at the inliers' centroid.
///  2. Rim points (flange/rim.hpp): where a scanline leaves or re-enters the face; only the
///     *inner* ones (a gap inside the ring's face span) can border a hole.
///  3. Gaps: an inner rim point on the run's right end followed, on the same ring, by one on the
///     next run's left end. A gap shorter than `min_chord_m` is a dropout (a missing return or
///     two), longer than `max_chord_m` is not a hole.
///  4. Holes: gaps of different rings whose s-intervals overlap and whose rows are at most
///     `max_row_gap_m` apart are one hole (connected components, like run-length labelling).
///     A hole must be closed: face points of other rings above and below it (within
///     closure_search_m, inside its s-interval); otherwise it is `open` — the gap between two objects,
///     or a ring cut in and out of the caller's region of interest at its border.
///  5. Circle per hole: geometric (orthogonal distance) fit of its rim points, free radius
///     (or the known radius when given); one pass drops rim points farther from the circle than
///     `outlier_sigma` times their own σ (σ_i = step width/√12, uniform over the step, rim.hpp)
///     and refits. Two scanlines are the minimum: the perpendicular bisectors of parallel chords
///     coincide, so one chord fixes s only — a one-ring hole is reported (`single_ring`) with its
///     chord, never with a made-up centre.
///
/// The predicted standard deviations of the centre and radius come from the fit's Jacobian with
/// the rim points' own σ_i (σ² (JᵀWJ)⁻¹): the precision the scan pattern allows, to compare with
/// the spread seen across frames.
///
/// Frames: the view's (sensor) frame, REP-103, rays from its origin; metres.
/// Heap: the finder owns its buffers and its result (hole list); after the largest frame seen, a
/// frame of the same size allocates nothing. Thread safety: one finder per thread.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lidarloc/core/assert.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/flange/rim.hpp"
#include "lidarloc/geometry/circle.hpp"
#include "lidarloc/geometry/plane.hpp"
#include "lidarloc/geometry/plane_ransac.hpp"
#include "lidarloc/geometry/small_linalg.hpp"

namespace lidarloc {

enum class PlanarHolesStatus : std::uint8_t {
  ok,              ///< a plane was found; `holes` lists what it has (possibly none fitted)
  invalid_params,  ///< the reason names the field
  too_few_points,  ///< fewer finite points than PlanarHolesParams::min_plane_points
  no_plane,        ///< RANSAC found no plane with min_plane_points inliers
  no_holes,        ///< a plane, but no gap in any ring of it
};

inline const char* to_string(PlanarHolesStatus s) {
  switch (s) {
    case PlanarHolesStatus::ok: return "ok";
    case PlanarHolesStatus::invalid_params: return "invalid_params";
    case PlanarHolesStatus::too_few_points: return "too_few_points";
    case PlanarHolesStatus::no_plane: return "no_plane";
    case PlanarHolesStatus::no_holes: return "no_holes";
  }
  return "unknown";
}

enum class HoleStatus : std::uint8_t {
  ok,              ///< centre and radius fitted
  open,            ///< no face above or below it: a patch's (or the ROI's) edge, a gap between objects
  single_ring,     ///< one scanline crosses it: its chord is known, its centre is not
  too_few_points,  ///< fewer than 4 rim points left (after outlier removal)
  fit_failed,      ///< the circle fit failed or did not converge
  implausible,     ///< fitted radius > max_radius_m, or larger than the chords allow
};

inline const char* to_string(HoleStatus s) {
  switch (s) {
    case HoleStatus::ok: return "ok";
    case HoleStatus::open: return "open";
    case HoleStatus::single_ring: return "single_ring";
    case HoleStatus::too_few_points: return "too_few_points";
    case HoleStatus::fit_failed: return "fit_failed";
    case HoleStatus::implausible: return "implausible";
  }
  return "unknown";
}

struct PlanarHolesParams {
  /// RANSAC plane; threshold in metres (2–3× the range noise; 0.02 m suits a 64-line sensor's
  /// ±2 cm). min_inliers 0 = min_plane_points.
  PlaneRansacParams plane = default_plane();
  RimParams rim{};                       ///< face threshold, azimuth step, ring gap (rim.hpp)
  std::size_t min_plane_points = 30;     ///< finite points and plane inliers needed
  double min_chord_m = 0.03;             ///< shorter gaps are dropouts, not holes
  double max_chord_m = 1.0;              ///< longer gaps are not holes
  double max_row_gap_m = 0.15;           ///< gaps farther apart across the rings: different holes
  double closure_search_m = 0.3;         ///< face must continue this near above and below a hole
  double hole_radius_m = 0.0;            ///< 0 = free radius; > 0 = known radius (centre only)
  double max_radius_m = 1.0;             ///< fitted radius above this → implausible
  double outlier_sigma = 4.0;            ///< rim residual > this × σ_i → dropped (0 = keep all)
  /// Least-squares refits of the RANSAC plane on all points within this distance (m): RANSAC's
  /// inlier set at 2σ flips between frames when the lasers have their own range offsets (a real
  /// 64-line sensor: ±2 cm per laser); the wider least-squares plane is the stable one.
  double refine_threshold_m = 0.05;
  std::uint32_t refine_iterations = 3;   ///< 0 = keep the RANSAC plane
  CircleFitParams circle{};

  static PlaneRansacParams default_plane() {
    PlaneRansacParams p;
    p.ransac.threshold = 0.02;
    p.ransac.max_iterations = 500;
    return p;
  }

  const char* invalid_reason() const {
    if (const char* bad = plane.invalid_reason()) return bad;
    if (const char* bad = rim.invalid_reason()) return bad;
    if (const char* bad = circle.invalid_reason()) return bad;
    if (min_plane_points < 3) return "PlanarHolesParams::min_plane_points must be >= 3";
    if (!(min_chord_m >= 0.0) || !std::isfinite(min_chord_m)) return "PlanarHolesParams::min_chord_m must be >= 0";
    if (!(max_chord_m > min_chord_m) || !std::isfinite(max_chord_m))
      return "PlanarHolesParams::max_chord_m must be > min_chord_m";
    if (!(max_row_gap_m > 0.0) || !std::isfinite(max_row_gap_m)) return "PlanarHolesParams::max_row_gap_m must be > 0";
    if (!(closure_search_m > 0.0) || !std::isfinite(closure_search_m))
      return "PlanarHolesParams::closure_search_m must be > 0";
    if (!(hole_radius_m >= 0.0) || !std::isfinite(hole_radius_m)) return "PlanarHolesParams::hole_radius_m must be >= 0";
    if (!(max_radius_m > 0.0)) return "PlanarHolesParams::max_radius_m must be > 0";
    if (!(outlier_sigma >= 0.0) || !std::isfinite(outlier_sigma)) return "PlanarHolesParams::outlier_sigma must be >= 0";
    if (!(refine_threshold_m > 0.0) || !std::isfinite(refine_threshold_m))
      return "PlanarHolesParams::refine_threshold_m must be > 0";
    return nullptr;
  }
};

template <typename Scalar>
struct PlanarHole {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  static constexpr Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();

  HoleStatus status = HoleStatus::fit_failed;
  const char* reason = "";
  Vec3 center = Vec3::Constant(nan);         ///< sensor frame, on the plane (ok only)
  Vec2 center_plane = Vec2::Constant(nan);   ///< (s, t) in PlanarHolesResult::frame (ok only)
  Scalar radius = nan;                       ///< m (ok only; the known radius when given)
  Vec3 sigma = Vec3::Constant(nan);          ///< predicted σ of (s, t, radius), m, from σ_i
  Scalar rms = nan;                          ///< RMS circle residual of the kept rim points, m
  Vec3 location = Vec3::Constant(nan);       ///< mean of its rim points, sensor frame (always)
  Scalar max_chord = 0;                      ///< longest chord, m
  std::size_t rim_points = 0;                ///< rim points used (after outlier removal)
  std::size_t outliers = 0;                  ///< rim points dropped
  std::size_t rings = 0;                     ///< distinct scanlines crossing it
  std::size_t gaps = 0;                      ///< chords

  bool ok() const { return status == HoleStatus::ok; }
};

template <typename Scalar>
struct PlanarHolesResult {
  PlanarHolesStatus status = PlanarHolesStatus::too_few_points;
  const char* reason = "no points";
  Plane<Scalar> plane;                  ///< sensor frame, normal toward the sensor
  PlaneFrame<Scalar> frame;             ///< s right, t up (seen from the sensor), origin: centroid
  std::size_t candidates = 0;           ///< finite points given
  std::size_t plane_inliers = 0;
  Scalar plane_rms = 0;                 ///< RMS inlier distance, m
  RimStats rim;                         ///< of the rim extraction on the whole subset
  std::size_t gaps = 0;                 ///< gaps kept (min_chord_m ≤ chord ≤ max_chord_m)
  std::size_t dropouts = 0;             ///< gaps shorter than min_chord_m
  std::vector<PlanarHole<Scalar>> holes;  ///< by the s of their location (left to right seen from the sensor)

  bool ok() const { return status == PlanarHolesStatus::ok; }
  std::size_t fitted() const {
    std::size_t n = 0;
    for (const auto& h : holes) n += h.ok();
    return n;
  }
};

/// The points of `subset` (empty = the whole view) whose ring r satisfies r % ring_step ==
/// ring_offset, appended to `out` after clearing it — e.g. step 4 turns a 64-line cloud into a
/// 16-line one. Points without a finite position are kept (the consumers skip them). Returns false
/// (and leaves `out` empty) when the view has no ring field or ring_step is 0.
inline bool select_rings(const PointView& view, IndexSpan subset, std::uint32_t ring_step, std::uint32_t ring_offset,
                         std::vector<std::uint32_t>& out) {
  out.clear();
  if (!view.has_ring() || ring_step == 0) return false;
  const std::size_t n = subset.empty() ? view.size() : subset.size();
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint32_t i = subset.empty() ? std::uint32_t(k) : subset[k];
    LIDARLOC_ASSERT(i < view.size(), "point index out of range");
    if (view.ring_at(i) % ring_step == ring_offset % ring_step) out.push_back(i);
  }
  return true;
}

template <typename Scalar>
class PlanarHoleFinder {
 public:
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;

  /// Holes of the dominant plane among the points `subset` of `view` (sensor frame, rays from its
  /// origin). The result lives in the finder until the next call.
  const PlanarHolesResult<Scalar>& find(const PointView& view, IndexSpan subset, const PlanarHolesParams& params,
                                        Rng& rng) {
    PlanarHolesResult<Scalar>& res = result_;
    reset(res);
    if (const char* bad = params.invalid_reason()) {
      res.status = PlanarHolesStatus::invalid_params;
      res.reason = bad;
      return res;
    }
    // 1. The plane.
    PlaneRansacParams pp = params.plane;
    if (pp.ransac.min_inliers == 0) pp.ransac.min_inliers = params.min_plane_points;
    plane_ransac_.set_params(pp);
    const PlaneRansacResult<Scalar> pr = plane_ransac_.fit(view, subset, rng);
    inliers_ = plane_ransac_.inliers();
    res.candidates = pr.candidates;
    if (pr.candidates < params.min_plane_points) {
      res.status = PlanarHolesStatus::too_few_points;
      res.reason = "fewer finite points than min_plane_points";
      return res;
    }
    if (!pr.ok() || pr.inlier_count < params.min_plane_points) {
      res.status = PlanarHolesStatus::no_plane;
      res.reason = "no plane with min_plane_points inliers";
      return res;
    }
    res.plane = pr.plane.oriented_toward(Vec3::Zero());
    res.plane_inliers = pr.inlier_count;
    res.plane_rms = pr.rms;
    refine_plane(view, subset, params, res);
    res.frame = upright_frame(view, res.plane);

    // 2. Rim points of the face (the whole subset: rim.hpp classifies the off-face neighbours).
    res.rim = rim_.extract(view, subset, res.plane, params.rim, Span<const std::uint8_t>(), rims_, &face_);
    face_pts_.resize(face_.size());
    for (std::size_t k = 0; k < face_.size(); ++k) face_pts_[k] = res.frame.to_plane(view.point<Scalar>(face_[k]));
    // 3. Gaps.
    collect_gaps(view, res, params);
    if (gaps_.empty()) {
      res.status = PlanarHolesStatus::no_holes;
      res.reason = "no gap inside the plane's scanlines";
      return res;
    }
    // 4. Holes = connected gaps; 5. one circle each.
    label_gaps(params);
    for (std::size_t h = 0; h < n_holes_; ++h) res.holes.push_back(fit_hole(view, res, h, params));
    const PlaneFrame<Scalar>& fr = res.frame;
    std::sort(res.holes.begin(), res.holes.end(), [&fr](const PlanarHole<Scalar>& a, const PlanarHole<Scalar>& b) {
      return fr.to_plane(a.location).x() < fr.to_plane(b.location).x();
    });
    res.status = PlanarHolesStatus::ok;
    res.reason = "";
    return res;
  }

  const PlanarHolesResult<Scalar>& result() const { return result_; }

 private:
  struct Gap {
    std::uint32_t ring;
    std::uint32_t rim_a, rim_b;  // indices into rims_
    Scalar s0, s1, t;            // s-interval, mean t
    std::uint32_t label;
  };

  static void reset(PlanarHolesResult<Scalar>& r) {
    std::vector<PlanarHole<Scalar>> keep;
    keep.swap(r.holes);
    keep.clear();
    r = PlanarHolesResult<Scalar>();
    r.holes.swap(keep);  // keeps the capacity: no allocation next frame
  }

  /// Truncated least squares: PCA plane of the points within refine_threshold_m, repeated; the
  /// inlier list becomes those points (for the frame's centroid).
  void refine_plane(const PointView& view, IndexSpan subset, const PlanarHolesParams& params,
                    PlanarHolesResult<Scalar>& res) {
    const Scalar thr = Scalar(params.refine_threshold_m);
    for (std::uint32_t it = 0; it < params.refine_iterations; ++it) {
      MomentAccumulator3<Scalar> acc;
      refined_.clear();
      for (const std::uint32_t i : subset) {
        const Vec3 p = view.point<Scalar>(i);
        if (!p.allFinite() || !(res.plane.distance(p) <= thr)) continue;
        acc.add(p);
        refined_.push_back(i);
      }
      if (refined_.size() < params.min_plane_points) return;
      const SymmetricEigen3<Scalar> e = symmetric_eigen3(acc.covariance(), params.plane.eigen_method);
      if (!(e.values[1] > Scalar(0))) return;
      res.plane = Plane<Scalar>::from_point_normal(acc.mean(), e.vectors.col(2)).oriented_toward(Vec3::Zero());
      inliers_.swap(refined_);
    }
    Scalar ss = 0;
    for (const std::uint32_t i : inliers_) {
      const Scalar d = res.plane.signed_distance(view.point<Scalar>(i));
      ss += d * d;
    }
    res.plane_inliers = inliers_.size();
    res.plane_rms = inliers_.empty() ? Scalar(0) : std::sqrt(ss / Scalar(inliers_.size()));
  }

  /// s right, t up as seen from the sensor: t = z projected on the plane, s = t × n (n toward the
  /// sensor); a plane facing up or down (z ∥ n) falls back to make_plane_frame's axes.
  PlaneFrame<Scalar> upright_frame(const PointView& view, const Plane<Scalar>& pl) const {
    MomentAccumulator3<Scalar> acc;
    for (const std::uint32_t i : inliers_) acc.add(view.point<Scalar>(i));
    const Vec3 centroid = acc.mean();
    PlaneFrame<Scalar> f = make_plane_frame(pl, centroid);
    const Vec3 up = Vec3::UnitZ() - pl.normal.z() * pl.normal;
    if (up.norm() > Scalar(0.1)) {
      f.v = up.normalized();
      f.u = f.v.cross(pl.normal).normalized();  // u × v = n
      f.normal = pl.normal;
    }
    return f;
  }

  /// +1 when the rim ray is at a larger azimuth (counter-clockwise about z) than its face point.
  static int side_of(const PointView& view, const RimPoint<Scalar>& rp) {
    const Vec3 f = view.point<Scalar>(rp.face_index);
    const Scalar cz = f.x() * rp.direction.y() - f.y() * rp.direction.x();
    return cz > Scalar(0) ? 1 : -1;
  }

  void collect_gaps(const PointView& view, PlanarHolesResult<Scalar>& res, const PlanarHolesParams& params) {
    gaps_.clear();
    plane_pts_.resize(rims_.size());
    for (std::size_t k = 0; k < rims_.size(); ++k) plane_pts_[k] = res.frame.to_plane(rims_[k].point);
    // rim.hpp emits each ring's rim points in azimuth order (left end, right end per run), so a
    // gap is a run's counter-clockwise end followed by the next run's clockwise end.
    for (std::size_t k = 0; k + 1 < rims_.size(); ++k) {
      const RimPoint<Scalar>& a = rims_[k];
      const RimPoint<Scalar>& b = rims_[k + 1];
      if (a.kind != RimKind::inner || b.kind != RimKind::inner || a.ring != b.ring) continue;
      if (side_of(view, a) != 1 || side_of(view, b) != -1) continue;
      const Scalar chord = (plane_pts_[k + 1] - plane_pts_[k]).norm();
      if (chord < Scalar(params.min_chord_m)) {
        ++res.dropouts;
        continue;
      }
      if (chord > Scalar(params.max_chord_m)) continue;
      Gap g;
      g.ring = a.ring;
      g.rim_a = std::uint32_t(k);
      g.rim_b = std::uint32_t(k + 1);
      g.s0 = std::min(plane_pts_[k].x(), plane_pts_[k + 1].x());
      g.s1 = std::max(plane_pts_[k].x(), plane_pts_[k + 1].x());
      g.t = Scalar(0.5) * (plane_pts_[k].y() + plane_pts_[k + 1].y());
      g.label = std::uint32_t(gaps_.size());
      gaps_.push_back(g);
    }
    res.gaps = gaps_.size();
  }

  std::uint32_t root(std::uint32_t i) {
    while (gaps_[i].label != i) i = gaps_[i].label = gaps_[gaps_[i].label].label;
    return i;
  }

  /// Union–find over gaps: overlapping s-intervals on different rings within max_row_gap_m.
  void label_gaps(const PlanarHolesParams& params) {
    const Scalar row = Scalar(params.max_row_gap_m);
    for (std::size_t i = 0; i < gaps_.size(); ++i)
      for (std::size_t j = i + 1; j < gaps_.size(); ++j) {
        const Gap& a = gaps_[i];
        const Gap& b = gaps_[j];
        if (a.ring == b.ring || std::abs(a.t - b.t) > row) continue;
        if (std::max(a.s0, b.s0) >= std::min(a.s1, b.s1)) continue;
        const std::uint32_t ra = root(std::uint32_t(i)), rb = root(std::uint32_t(j));
        if (ra != rb) gaps_[std::max(ra, rb)].label = std::min(ra, rb);
      }
    // Dense labels 0..n_holes_-1 in the order of first appearance.
    hole_of_root_.assign(gaps_.size(), std::numeric_limits<std::uint32_t>::max());
    n_holes_ = 0;
    hole_id_.resize(gaps_.size());
    for (std::size_t i = 0; i < gaps_.size(); ++i) {
      const std::uint32_t r = root(std::uint32_t(i));
      if (hole_of_root_[r] == std::numeric_limits<std::uint32_t>::max()) hole_of_root_[r] = std::uint32_t(n_holes_++);
      hole_id_[i] = hole_of_root_[r];
    }
  }

  /// Face points of other rings above and below the hole's rows, within its s-interval.
  bool closed(const PointView& view, Scalar s0, Scalar s1, Scalar t0, Scalar t1, const PlanarHolesParams& params) const {
    const Scalar row = Scalar(params.closure_search_m), eps = Scalar(0.002);
    bool above = false, below = false;
    for (std::size_t k = 0; k < face_.size() && !(above && below); ++k) {
      const Vec2& q = face_pts_[k];
      if (q.x() < s0 || q.x() > s1) continue;
      if (view.has_ring() && std::binary_search(rings_.begin(), rings_.end(), view.ring_at(face_[k]))) continue;
      above = above || (q.y() > t1 + eps && q.y() <= t1 + row);
      below = below || (q.y() < t0 - eps && q.y() >= t0 - row);
    }
    return above && below;
  }

  PlanarHole<Scalar> fit_hole(const PointView& view, const PlanarHolesResult<Scalar>& res, std::size_t h,
                              const PlanarHolesParams& params) {
    PlanarHole<Scalar> hole;
    pts_.clear();
    sig_.clear();
    rings_.clear();
    Vec3 loc = Vec3::Zero();
    Scalar s0 = std::numeric_limits<Scalar>::infinity(), s1 = -s0, t0 = s0, t1 = -s0;
    for (std::size_t i = 0; i < gaps_.size(); ++i) {
      if (hole_id_[i] != h) continue;
      const Gap& g = gaps_[i];
      ++hole.gaps;
      s0 = std::min(s0, g.s0);
      s1 = std::max(s1, g.s1);
      t0 = std::min(t0, g.t);
      t1 = std::max(t1, g.t);
      rings_.push_back(g.ring);
      hole.max_chord = std::max(hole.max_chord, (plane_pts_[g.rim_b] - plane_pts_[g.rim_a]).norm());
      for (const std::uint32_t k : {g.rim_a, g.rim_b}) {
        pts_.push_back(plane_pts_[k]);
        sig_.push_back(rims_[k].width_m / std::sqrt(Scalar(12)));
        loc += rims_[k].point;
      }
    }
    hole.location = loc / Scalar(pts_.size());
    std::sort(rings_.begin(), rings_.end());
    rings_.erase(std::unique(rings_.begin(), rings_.end()), rings_.end());
    hole.rings = rings_.size();
    hole.rim_points = pts_.size();
    if (!closed(view, s0, s1, t0, t1, params)) {
      hole.status = HoleStatus::open;
      hole.reason = "no face above or below the gap: not a hole in the patch";
      return hole;
    }
    if (hole.rings < 2) {
      hole.status = HoleStatus::single_ring;
      hole.reason = "one scanline crosses the hole: its chord fixes s only";
      return hole;
    }
    Circle2<Scalar> c;
    if (!fit(params, c, hole)) return hole;
    // One outlier pass on the rim points' own σ (mixed returns at the edge, a wrong pairing).
    if (params.outlier_sigma > 0.0) {
      std::size_t kept = 0;
      for (std::size_t k = 0; k < pts_.size(); ++k) {
        const Scalar e = c.distance(pts_[k]);
        if (e <= Scalar(params.outlier_sigma) * std::max(sig_[k], Scalar(1e-4))) {
          pts_[kept] = pts_[k];
          sig_[kept] = sig_[k];
          ++kept;
        }
      }
      hole.outliers = pts_.size() - kept;
      if (hole.outliers > 0) {
        pts_.resize(kept);
        sig_.resize(kept);
        hole.rim_points = kept;
        if (!fit(params, c, hole)) return hole;
      }
    }
    if (!(c.radius <= Scalar(params.max_radius_m)) || !(Scalar(2) * c.radius >= Scalar(0.9) * hole.max_chord)) {
      hole.status = HoleStatus::implausible;
      hole.reason = "fitted radius above max_radius_m or below half the longest chord";
      return hole;
    }
    hole.center_plane = c.center;
    hole.center = res.frame.from_plane(c.center);
    hole.radius = c.radius;
    hole.sigma = predicted_sigma(c, params.hole_radius_m > 0.0);
    hole.status = HoleStatus::ok;
    hole.reason = "";
    return hole;
  }

  bool fit(const PlanarHolesParams& params, Circle2<Scalar>& c, PlanarHole<Scalar>& hole) {
    const std::size_t need = params.hole_radius_m > 0.0 ? 3 : 4;  // one more than the unknowns
    if (pts_.size() < need) {
      hole.status = HoleStatus::too_few_points;
      hole.reason = "fewer than 4 rim points (3 with a known radius)";
      return false;
    }
    const Span<const Vec2> sp(pts_.data(), pts_.size());
    CircleFitResult<Scalar> fr;
    if (params.hole_radius_m > 0.0) {
      Vec2 seed = Vec2::Zero();
      for (const Vec2& p : pts_) seed += p;
      seed /= Scalar(pts_.size());
      fr = fit_circle_fixed_radius<Scalar>(sp, Scalar(params.hole_radius_m), params.circle, &seed);
    } else {
      fr = fit_circle_geometric<Scalar>(sp, params.circle);
    }
    if (!fr.ok()) {
      hole.status = HoleStatus::fit_failed;
      hole.reason = fr.reason;
      return false;
    }
    c = fr.circle;
    hole.rms = fr.rms;
    return true;
  }

  /// σ of (s, t, r) from the weighted normal equations at the solution, with σ_i per rim point.
  Vec3 predicted_sigma(const Circle2<Scalar>& c, bool fixed_radius) const {
    Eigen::Matrix3d jtj = Eigen::Matrix3d::Zero();
    for (std::size_t k = 0; k < pts_.size(); ++k) {
      const Eigen::Vector2d d = (pts_[k] - c.center).template cast<double>();
      const double n = d.norm();
      if (!(n > 0.0)) continue;
      const Eigen::Vector3d j(-d.x() / n, -d.y() / n, -1.0);
      const double w = 1.0 / std::max(double(sig_[k]) * double(sig_[k]), 1e-12);
      jtj += w * j * j.transpose();
    }
    const Scalar nan = PlanarHole<Scalar>::nan;
    if (fixed_radius) {  // centre only: the 2×2 block
      const Eigen::Matrix2d a = jtj.topLeftCorner<2, 2>();
      Eigen::Matrix2d cov;
      if (!cholesky_inverse<double, 2>(a, cov)) return Vec3::Constant(nan);
      return Vec3(Scalar(std::sqrt(cov(0, 0))), Scalar(std::sqrt(cov(1, 1))), Scalar(0));
    }
    Eigen::Matrix3d cov;
    if (!cholesky_inverse<double, 3>(jtj, cov)) return Vec3::Constant(nan);
    return Vec3(Scalar(std::sqrt(cov(0, 0))), Scalar(std::sqrt(cov(1, 1))), Scalar(std::sqrt(cov(2, 2))));
  }

  PlanarHolesResult<Scalar> result_;
  PlaneRansac<Scalar> plane_ransac_;
  std::vector<std::uint32_t> inliers_, refined_, face_;
  std::vector<Vec2> face_pts_;
  RimExtractor<Scalar> rim_;
  std::vector<RimPoint<Scalar>> rims_;
  std::vector<Vec2> plane_pts_, pts_;
  std::vector<Scalar> sig_;
  std::vector<std::uint32_t> rings_, hole_of_root_, hole_id_;
  std::vector<Gap> gaps_;
  std::size_t n_holes_ = 0;
};

}  // namespace lidarloc
