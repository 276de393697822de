#pragma once
/// @file
/// From candidate circles of any image detector to the pixel centres of the left and right
/// flange (paper 003 §3.3.1, §3.3.3, §3.4):
///  1. radius filter: each candidate (u, v, r) is kept as an *outer* edge or a *hole* circle when
///     its radius is within ±δ (20 %) of the expected pixel radius of that circle (eq. (15)–(17)),
///     or rejected. The expected radius is either the paper's fixed coefficient
///     (`RadiusFilter::fixed_scale`: r = D/2 · mm2pixel, 0.91 px/mm calibrated at 1.5 m) or — the
///     default — f·R/Z at the depth the LiDAR measures there (`RadiusFilter::lidar_depth`): a
///     candidate is an outer circle when at least `min_depth_support` projected LiDAR points inside
///     it have camera depth z ∈ [(1−δ), (1+δ)]·f·R_outer/r, and a hole when that holds for the
///     disc of radius r·R_outer/R_hole round it with f·R_hole/r. This follows the flange's size
///     across the whole 1–2.5 m working range (the fixed coefficient is only right near 1.5 m) and
///     rejects background circles, which have no LiDAR support at a matching depth;
///  2. K-means with k = 2 on the kept centres (eq. (19); 10 restarts, 200 iterations, seeded),
///     left/right by the u of the cluster centres;
///  3. per cluster, the largest group of mutually consistent centres (within
///     `consistency_outer_radii` × the outer pixel radius) is kept — a spurious circle that passed
///     the radius filter would otherwise drag the mean — and the weighted centre of eq. (20)
///     (outer 1.0, hole 0.6) is the flange's pixel centre;
///  4. two clusters closer than `min_separation_outer_radii` outer radii are one flange split in
///     two: they are merged and the result says `one_flange` (never a made-up second flange).
///
/// Before K-means the kept circles are grouped (single linkage at the consistency radius). With a
/// LiDAR face test (face_test.hpp; the locator passes one), every group is first judged by what
/// the LiDAR shows behind it, and groups the LiDAR contradicts (`not_flange`: no face at the depth
/// the pixel radius implies, a plane that goes on beyond the outer edge, a solid disc) are dropped.
/// Of the rest, more than two groups keep the two heaviest (Σ eq. (20) weights) — unless a third
/// is as heavy as the second, or the second is a lone circle: then which two are the flanges is a
/// guess, and the result is `ambiguous` (the LiDAR could not tell). Once groups were ruled out,
/// a lone circle stays only when the LiDAR confirmed it precisely (`lone_circle_max_interval`).
///
/// Heap: the selector owns its buffers (and a KMeans2); after the largest candidate set and
/// projected cloud seen, no allocation. Thread safety: one selector per thread.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/camera/pinhole_camera.hpp"
#include "lidarloc/camera/projection.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/estimation/kmeans.hpp"
#include "lidarloc/flange/face_test.hpp"
#include "lidarloc/flange/flange_geometry.hpp"

namespace lidarloc {

/// A circle found in the (distorted) image: centre (u, v) and radius r in pixels; `score` is the
/// detector's own confidence (unused by the selector, kept for the caller).
struct CircleCandidate {
  double u = 0, v = 0, r = 0;
  double score = 0;
};

enum class CircleRole : std::uint8_t { rejected, outer, hole };

inline const char* to_string(CircleRole r) {
  switch (r) {
    case CircleRole::rejected: return "rejected";
    case CircleRole::outer: return "outer";
    case CircleRole::hole: return "hole";
  }
  return "unknown";
}

enum class RadiusFilter : std::uint8_t {
  fixed_scale,  ///< paper eq. (15): r = D/2 · mm2pixel (one calibrated distance)
  lidar_depth,  ///< r = f·R/Z with Z measured by the projected LiDAR points (default)
};

struct FlangeCandidateParams {
  FlangeGeometry geometry;
  RadiusFilter radius_filter = RadiusFilter::lidar_depth;
  double mm2pixel = 0.91;               ///< fixed_scale: pixels per millimetre (paper eq. (14))
  double tolerance = 0.2;               ///< δ of eq. (16)–(17)
  std::size_t min_depth_support = 3;    ///< lidar_depth: LiDAR points needed at the matching depth
  double outer_weight = 1.0;            ///< eq. (20)
  double hole_weight = 0.6;             ///< eq. (20)
  KMeansParams kmeans{};                ///< k must be 2 (left / right flange)
  double consistency_outer_radii = 0.35;
  double min_separation_outer_radii = 2.0;
  FlangeFaceTestParams face_test{};     ///< the LiDAR's verdict on each group (when select() is given a test)
  /// Once the LiDAR ruled groups out, a lone circle is kept as a flange only when the face test
  /// confirmed it precisely: its allowed radius interval (radius_max_px − radius_min_px) narrower
  /// than this share of its radius. Otherwise a stray a little nearer or farther than its radius
  /// implies — which the LiDAR cannot tell from a flange — could take the place of a flange the
  /// detector missed or the test ruled out wrongly (`ambiguous` instead).
  double lone_circle_max_interval = 0.25;

  const char* first_invalid_field() const {
    if (const char* bad = geometry.first_invalid_field()) return bad;
    if (!(geometry.hole_diameter_m > 0.0)) return "FlangeCandidateParams::geometry.hole_diameter_m must be > 0";
    if (!(mm2pixel > 0.0) || !std::isfinite(mm2pixel)) return "FlangeCandidateParams::mm2pixel must be > 0";
    if (!(tolerance > 0.0 && tolerance < 1.0)) return "FlangeCandidateParams::tolerance must be in (0, 1)";
    if (min_depth_support < 1) return "FlangeCandidateParams::min_depth_support must be >= 1";
    if (!(outer_weight > 0.0) || !(hole_weight > 0.0)) return "FlangeCandidateParams: weights must be > 0";
    if (const char* bad = kmeans.first_invalid_field()) return bad;
    if (kmeans.k != 2) return "FlangeCandidateParams::kmeans.k must be 2 (left and right flange)";
    if (!(consistency_outer_radii > 0.0)) return "FlangeCandidateParams::consistency_outer_radii must be > 0";
    if (!(min_separation_outer_radii >= 0.0)) return "FlangeCandidateParams::min_separation_outer_radii must be >= 0";
    if (const char* bad = face_test.first_invalid_field()) return bad;
    if (!(lone_circle_max_interval >= 0.0)) return "FlangeCandidateParams::lone_circle_max_interval must be >= 0";
    return nullptr;
  }
  Status validate() const {
    const char* bad = first_invalid_field();
    return bad ? Status(ErrorCode::invalid_argument, bad) : Status::success();
  }
};

/// One flange in the image.
struct FlangeImageCenter {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  ///< weighted centre, eq. (20) (distorted image)
  double outer_radius_px = 0;     ///< expected outer-edge radius (median of the group)
  double hole_radius_px = 0;      ///< expected hole radius
  double measured_outer_px = std::numeric_limits<double>::quiet_NaN();  ///< median radius of its outer circles (NaN: none)
  double measured_hole_px = std::numeric_limits<double>::quiet_NaN();   ///< median radius of its hole circles (NaN: none)
  double depth_m = std::numeric_limits<double>::quiet_NaN();  ///< LiDAR depth (lidar_depth mode)
  double weight = 0;              ///< Σ w of the group
  double outer_weight_share = 0;  ///< Σ w of outer circles / Σ w (for the perspective model)
  std::size_t outer_count = 0, hole_count = 0;
  std::size_t dropped = 0;        ///< inconsistent candidates of the cluster
};

enum class CandidateStatus : std::uint8_t {
  ok,                  ///< two flanges
  invalid_params,
  no_candidates,       ///< the detector found nothing
  none_passed_filter,  ///< no candidate has a flange's size (or LiDAR support)
  one_flange,          ///< only one flange in view (flanges[0] holds it)
  ambiguous,           ///< more than two flange-like groups of circles, the extra ones as heavy
};

inline const char* to_string(CandidateStatus s) {
  switch (s) {
    case CandidateStatus::ok: return "ok";
    case CandidateStatus::invalid_params: return "invalid_params";
    case CandidateStatus::no_candidates: return "no_candidates";
    case CandidateStatus::none_passed_filter: return "none_passed_filter";
    case CandidateStatus::one_flange: return "one_flange";
    case CandidateStatus::ambiguous: return "ambiguous";
  }
  return "unknown";
}

struct FlangeCandidateResult {
  CandidateStatus status = CandidateStatus::no_candidates;
  const char* reason = "no candidate circles";
  FlangeImageCenter flanges[2];  ///< sorted by u: [0] left, [1] right (when count == 2)
  std::size_t count = 0;         ///< flanges found: 0, 1 or 2
  std::vector<CircleRole> role;  ///< per input candidate
  std::vector<std::int8_t> side;  ///< per input candidate: 0 left, 1 right, −1 none (rejected / dropped)
  std::vector<double> depth_m;   ///< per candidate: median supporting LiDAR depth (NaN if none)
  std::vector<FaceVerdict> face; ///< per candidate: the LiDAR face test's verdict on its group (undecided: not tested)
  std::size_t passed = 0;        ///< candidates kept by the radius filter
  std::size_t groups = 0;        ///< groups of mutually close kept circles (> 2: the extra ones dropped)
  std::size_t lidar_rejected = 0;  ///< groups the LiDAR face test ruled out (not_flange)
  const char* lidar_reason = "";   ///< why the last of them was ruled out

  bool ok() const { return status == CandidateStatus::ok; }
  const FlangeImageCenter& left() const { return flanges[0]; }
  const FlangeImageCenter& right() const { return flanges[count == 2 ? 1 : 0]; }
};

template <typename Scalar>
class FlangeCandidateSelector {
 public:
  /// Classifies and groups the candidates. `camera` and `lidar` (points projected into this
  /// camera, any depth window that covers the working range) are needed for lidar_depth.
  /// `face_test` (set_frame() called on this frame) judges the groups when params.face_test.enabled.
  const FlangeCandidateResult& select(Span<const CircleCandidate> candidates, const FlangeCandidateParams& params,
                                      const PinholeCamera<Scalar>* camera = nullptr,
                                      const ProjectedPoints<Scalar>* lidar = nullptr, FlangeFaceTest<Scalar>* face_test = nullptr) {
    FlangeCandidateResult& r = result_;
    const std::size_t n = candidates.size();
    r.count = 0;
    r.passed = 0;
    r.groups = 0;
    r.lidar_rejected = 0;
    r.lidar_reason = "";
    r.flanges[0] = r.flanges[1] = FlangeImageCenter{};
    r.role.assign(n, CircleRole::rejected);
    r.side.assign(n, std::int8_t(-1));
    r.depth_m.assign(n, std::numeric_limits<double>::quiet_NaN());
    r.face.assign(n, FaceVerdict::undecided);
    if (const char* bad = params.first_invalid_field()) return fail(CandidateStatus::invalid_params, bad);
    if (params.radius_filter == RadiusFilter::lidar_depth && (camera == nullptr || lidar == nullptr))
      return fail(CandidateStatus::invalid_params, "lidar_depth radius filter needs the camera and the projected LiDAR points");
    if (n == 0) return fail(CandidateStatus::no_candidates, "no candidate circles");

    classify(candidates, params, camera, lidar);
    centers_.clear();
    kept_.clear();
    for (std::size_t i = 0; i < n; ++i) {
      if (r.role[i] == CircleRole::rejected) continue;
      centers_.emplace_back(candidates[i].u, candidates[i].v);
      kept_.push_back(std::uint32_t(i));
    }
    r.passed = kept_.size();
    if (kept_.empty()) return fail(CandidateStatus::none_passed_filter, "no candidate circle has the size of a flange circle");
    switch (keep_two_heaviest_groups(candidates, params, params.face_test.enabled ? face_test : nullptr)) {
      case GroupChoice::kept: break;
      case GroupChoice::ambiguous:
        return fail(CandidateStatus::ambiguous, "more than two flange-like groups of circles: cannot tell which two are the flanges");
      case GroupChoice::none_left:
        return fail(CandidateStatus::none_passed_filter, "the LiDAR rules out a flange face behind every flange-sized circle");
    }

    std::size_t clusters = 1;
    labels_.assign(kept_.size(), 0u);
    if (kept_.size() >= 2) {
      const KMeansResult<double>& km = kmeans_.run(Span<const Eigen::Vector2d>(centers_.data(), centers_.size()), params.kmeans);
      if (km.status == KMeansStatus::ok || km.status == KMeansStatus::not_converged) {
        clusters = 2;
        for (std::size_t k = 0; k < kept_.size(); ++k) labels_[k] = km.labels[k];
      }
    }
    for (std::size_t c = 0; c < clusters; ++c) summarise(candidates, params, std::uint32_t(c), r.flanges[c]);
    r.count = clusters;
    if (clusters == 2) {
      const double sep = (r.flanges[0].pixel - r.flanges[1].pixel).norm();
      const double scale = std::max(r.flanges[0].outer_radius_px, r.flanges[1].outer_radius_px);
      if (sep < params.min_separation_outer_radii * scale) {
        // One flange split in two by K-means: merge the halves and summarise them as one (its
        // hole and outer circles may have been split apart; both belong to the centre).
        for (std::uint32_t& l : labels_) l = 0;
        for (std::int8_t& s : r.side) s = -1;
        r.flanges[0] = r.flanges[1] = FlangeImageCenter{};
        summarise(candidates, params, 0u, r.flanges[0]);
        r.count = 1;
      }
    }
    if (r.count == 1) {
      for (std::int8_t& s : r.side)
        if (s > 0) s = 0;
      r.status = CandidateStatus::one_flange;
      r.reason = "only one flange in view";
      return r;
    }
    r.status = CandidateStatus::ok;
    r.reason = "";
    return r;
  }

  const FlangeCandidateResult& result() const { return result_; }

 private:
  const FlangeCandidateResult& fail(CandidateStatus s, const char* why) {
    result_.status = s;
    result_.reason = why;
    result_.count = 0;
    return result_;
  }

  enum class GroupChoice : std::uint8_t { kept, ambiguous, none_left };

  /// More than two groups of mutually close circles (single linkage at the consistency radius)
  /// would make K-means with k = 2 merge a spurious circle into a flange's cluster. Groups the
  /// LiDAR face test rules out are dropped first; of the rest, the two heaviest groups (Σ eq. (20)
  /// weights) are kept — unless the third is as heavy as the second, or the second is a lone
  /// circle: then which two are the flanges is a guess (ambiguous).
  GroupChoice keep_two_heaviest_groups(Span<const CircleCandidate> cands, const FlangeCandidateParams& p, FlangeFaceTest<Scalar>* face) {
    const double ratio = p.geometry.outer_radius_m() / p.geometry.hole_radius_m();
    const std::size_t n = kept_.size();
    group_.resize(n);
    for (std::size_t a = 0; a < n; ++a) group_[a] = std::uint32_t(a);
    auto find = [&](std::uint32_t a) {
      while (group_[a] != a) a = group_[a] = group_[group_[a]];
      return a;
    };
    auto outer_r = [&](std::uint32_t i) { return result_.role[i] == CircleRole::outer ? cands[i].r : cands[i].r * ratio; };
    for (std::size_t a = 0; a < n; ++a) {
      for (std::size_t b = a + 1; b < n; ++b) {
        const CircleCandidate &ca = cands[kept_[a]], &cb = cands[kept_[b]];
        const double reach = p.consistency_outer_radii * std::max(outer_r(kept_[a]), outer_r(kept_[b]));
        if ((ca.u - cb.u) * (ca.u - cb.u) + (ca.v - cb.v) * (ca.v - cb.v) <= reach * reach) group_[find(std::uint32_t(a))] = find(std::uint32_t(b));
      }
    }
    gweight_.assign(n, 0.0);
    gcount_.assign(n, 0u);
    std::size_t groups = 0;
    for (std::size_t a = 0; a < n; ++a) {
      const std::uint32_t g = find(std::uint32_t(a));
      groups += gcount_[g] == 0;
      gweight_[g] += result_.role[kept_[a]] == CircleRole::outer ? p.outer_weight : p.hole_weight;
      ++gcount_[g];
    }
    result_.groups = groups;
    std::size_t survivors = groups;
    gprecise_.assign(n, 0u);
    if (face) survivors -= judge_groups(cands, p, *face, find);
    if (survivors == 0) return GroupChoice::none_left;
    // gcount_ of a dropped group is 0 from here on.
    std::uint32_t best[2] = {std::uint32_t(n), std::uint32_t(n)};
    if (survivors > 2) {
      auto heavier = [&](std::uint32_t a, std::uint32_t b) { return gweight_[a] > gweight_[b]; };
      for (std::uint32_t g = 0; g < n; ++g) {
        if (gcount_[g] == 0) continue;
        if (best[0] == n || heavier(g, best[0])) {
          best[1] = best[0];
          best[0] = g;
        } else if (best[1] == n || heavier(g, best[1])) {
          best[1] = g;
        }
      }
      for (std::uint32_t g = 0; g < n; ++g)
        if (gcount_[g] != 0 && g != best[0] && g != best[1] && !(gweight_[g] < gweight_[best[1]] - 1e-9)) return GroupChoice::ambiguous;
      // A lone circle as the second flange, with other groups left over: a flange seen only by its
      // hole (0.6) loses to a lone spurious outer-sized circle (1.0) by weight alone, and the left
      // flange would then be taken for the right one (a 0.45 m error in the study). Say ambiguous.
      if (gcount_[best[1]] == 1) return GroupChoice::ambiguous;
    }
    if (survivors < groups && survivors >= 2) {
      for (std::uint32_t g = 0; g < n; ++g) {
        if (gcount_[g] != 1 || (survivors > 2 && g != best[0] && g != best[1])) continue;
        if (!(gprecise_[g] != 0)) return GroupChoice::ambiguous;
      }
    }
    if (survivors == groups && groups <= 2) return GroupChoice::kept;
    std::size_t out = 0;
    for (std::size_t a = 0; a < n; ++a) {
      const std::uint32_t g = find(std::uint32_t(a));
      if (gcount_[g] == 0 || (survivors > 2 && g != best[0] && g != best[1])) continue;
      kept_[out] = kept_[a];
      centers_[out] = centers_[a];
      ++out;
    }
    kept_.resize(out);
    centers_.resize(out);
    return GroupChoice::kept;
  }

  /// The LiDAR's verdict on every group (face_test.hpp), from its eq. (20) centre and the median
  /// radius of its outer circles (of its holes when it has none). A ruled-out group gets
  /// gcount_ = 0. Returns the number ruled out.
  template <typename Find>
  std::size_t judge_groups(Span<const CircleCandidate> cands, const FlangeCandidateParams& p, FlangeFaceTest<Scalar>& face, Find& find) {
    const std::size_t n = kept_.size();
    std::size_t dropped = 0;
    for (std::uint32_t g = 0; g < n; ++g) {
      if (gcount_[g] == 0) continue;
      Eigen::Vector2d c = Eigen::Vector2d::Zero();
      double w = 0;
      std::size_t outers = 0;
      radii_.clear();
      for (std::size_t a = 0; a < n; ++a) {
        if (find(std::uint32_t(a)) != g) continue;
        const std::uint32_t i = kept_[a];
        const bool outer = result_.role[i] == CircleRole::outer;
        const double wi = outer ? p.outer_weight : p.hole_weight;
        c += wi * Eigen::Vector2d(cands[i].u, cands[i].v);
        w += wi;
        if (outer && outers == 0) radii_.clear();
        if (outer || outers == 0) radii_.push_back(cands[i].r);
        outers += outer;
      }
      const auto mid = radii_.begin() + std::ptrdiff_t(radii_.size() / 2);
      std::nth_element(radii_.begin(), mid, radii_.end());
      const FlangeFaceEvidence& e = face.judge(c / w, *mid, outers > 0, p.geometry, p.face_test);
      gprecise_[g] = e.verdict == FaceVerdict::flange && e.radius_max_px - e.radius_min_px <= p.lone_circle_max_interval * *mid;
      for (std::size_t a = 0; a < n; ++a)
        if (find(std::uint32_t(a)) == g) result_.face[kept_[a]] = e.verdict;
      if (e.verdict != FaceVerdict::not_flange) continue;
      gcount_[g] = 0;
      ++dropped;
      result_.lidar_reason = e.reason;
    }
    result_.lidar_rejected = dropped;
    return dropped;
  }

  /// Radius filter (step 1).
  void classify(Span<const CircleCandidate> cands, const FlangeCandidateParams& p, const PinholeCamera<Scalar>* camera,
                const ProjectedPoints<Scalar>* lidar) {
    const double ro = p.geometry.outer_radius_m(), rh = p.geometry.hole_radius_m();
    const double d = p.tolerance;
    for (std::size_t i = 0; i < cands.size(); ++i) {
      const CircleCandidate& c = cands[i];
      if (!(c.r > 0.0) || !std::isfinite(c.r) || !std::isfinite(c.u) || !std::isfinite(c.v)) continue;
      if (p.radius_filter == RadiusFilter::fixed_scale) {
        const double t_outer = ro * 1000.0 * p.mm2pixel, t_hole = rh * 1000.0 * p.mm2pixel;  // eq. (15)
        if (c.r >= t_outer * (1 - d) && c.r <= t_outer * (1 + d)) result_.role[i] = CircleRole::outer;
        else if (c.r >= t_hole * (1 - d) && c.r <= t_hole * (1 + d)) result_.role[i] = CircleRole::hole;
        continue;
      }
      const double f = double(camera->mean_focal());
      double depth_outer = 0, depth_hole = 0;
      const std::size_t n_outer = support(c, c.r, f * ro / c.r, d, *lidar, depth_outer);
      const std::size_t n_hole = support(c, c.r * ro / rh, f * rh / c.r, d, *lidar, depth_hole);
      const bool outer_ok = n_outer >= p.min_depth_support, hole_ok = n_hole >= p.min_depth_support;
      if (outer_ok && (!hole_ok || n_outer >= n_hole)) {
        result_.role[i] = CircleRole::outer;
        result_.depth_m[i] = depth_outer;
      } else if (hole_ok) {
        result_.role[i] = CircleRole::hole;
        result_.depth_m[i] = depth_hole;
      }
    }
  }

  /// Projected points within probe_px of the candidate centre whose depth lies in
  /// [(1−δ), (1+δ)]·z_expected; `median_depth` gets their median depth.
  std::size_t support(const CircleCandidate& c, double probe_px, double z_expected, double delta,
                      const ProjectedPoints<Scalar>& lidar, double& median_depth) {
    const double z0 = (1 - delta) * z_expected, z1 = (1 + delta) * z_expected;
    const double r2 = probe_px * probe_px;
    depths_.clear();
    for (std::size_t k = 0; k < lidar.size(); ++k) {
      const double du = double(lidar.pixel[k].x()) - c.u, dv = double(lidar.pixel[k].y()) - c.v;
      if (du * du + dv * dv > r2) continue;
      const double z = double(lidar.p_cam[k].z());
      if (z >= z0 && z <= z1) depths_.push_back(z);
    }
    if (depths_.empty()) return 0;
    const auto mid = depths_.begin() + std::ptrdiff_t(depths_.size() / 2);
    std::nth_element(depths_.begin(), mid, depths_.end());
    median_depth = *mid;
    return depths_.size();
  }

  /// Steps 3: consistent group and weighted centre of cluster `label`.
  void summarise(Span<const CircleCandidate> cands, const FlangeCandidateParams& p, std::uint32_t label,
                 FlangeImageCenter& out) {
    const double ratio = p.geometry.outer_radius_m() / p.geometry.hole_radius_m();
    members_.clear();
    radii_.clear();
    for (std::size_t k = 0; k < kept_.size(); ++k) {
      if (labels_[k] != label) continue;
      const std::uint32_t i = kept_[k];
      members_.push_back(i);
      // Every member's estimate of the outer pixel radius.
      radii_.push_back(result_.role[i] == CircleRole::outer ? cands[i].r : cands[i].r * ratio);
    }
    if (members_.empty()) return;
    const auto mid = radii_.begin() + std::ptrdiff_t(radii_.size() / 2);
    std::nth_element(radii_.begin(), mid, radii_.end());
    const double r_outer = *mid;
    const double reach2 = std::pow(p.consistency_outer_radii * r_outer, 2);
    auto weight_of = [&](std::uint32_t i) { return result_.role[i] == CircleRole::outer ? p.outer_weight : p.hole_weight; };
    // Largest consistent group: the member with the most (weighted) neighbours within reach.
    std::size_t best = 0;
    double best_w = -1;
    for (std::size_t a = 0; a < members_.size(); ++a) {
      double w = 0;
      for (std::size_t b = 0; b < members_.size(); ++b) {
        const double du = cands[members_[a]].u - cands[members_[b]].u, dv = cands[members_[a]].v - cands[members_[b]].v;
        if (du * du + dv * dv <= reach2) w += weight_of(members_[b]);
      }
      if (w > best_w) {
        best_w = w;
        best = a;
      }
    }
    const CircleCandidate& seed = cands[members_[best]];
    double sw = 0, so = 0, su = 0, sv = 0, depth_sum = 0;
    std::size_t depth_n = 0;
    radii_.clear();
    outer_r_.clear();
    hole_r_.clear();
    for (const std::uint32_t i : members_) {
      const double du = cands[i].u - seed.u, dv = cands[i].v - seed.v;
      if (du * du + dv * dv > reach2) {
        ++out.dropped;
        continue;
      }
      const double w = weight_of(i);
      result_.side[i] = std::int8_t(label);
      sw += w;
      su += w * cands[i].u;  // eq. (20)
      sv += w * cands[i].v;
      if (result_.role[i] == CircleRole::outer) {
        so += w;
        ++out.outer_count;
        outer_r_.push_back(cands[i].r);
      } else {
        ++out.hole_count;
        hole_r_.push_back(cands[i].r);
      }
      radii_.push_back(result_.role[i] == CircleRole::outer ? cands[i].r : cands[i].r * ratio);
      if (std::isfinite(result_.depth_m[i])) {
        depth_sum += result_.depth_m[i];
        ++depth_n;
      }
    }
    const auto m2 = radii_.begin() + std::ptrdiff_t(radii_.size() / 2);
    std::nth_element(radii_.begin(), m2, radii_.end());
    out.pixel = Eigen::Vector2d(su / sw, sv / sw);
    out.measured_outer_px = median(outer_r_);
    out.measured_hole_px = median(hole_r_);
    out.outer_radius_px = *m2;
    out.hole_radius_px = *m2 / ratio;
    out.weight = sw;
    out.outer_weight_share = so / sw;
    if (depth_n) out.depth_m = depth_sum / double(depth_n);
  }

  FlangeCandidateResult result_;
  KMeans2<double> kmeans_;
  std::vector<Eigen::Vector2d> centers_;
  std::vector<std::uint32_t> kept_, labels_, members_, group_, gcount_;
  std::vector<double> gweight_;
  std::vector<std::uint8_t> gprecise_;  ///< per group: confirmed by a precise face test
  static double median(std::vector<double>& v) {
    if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
    const auto mid = v.begin() + std::ptrdiff_t(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    return *mid;
  }

  std::vector<double> depths_, radii_, outer_r_, hole_r_;
};

}  // namespace lidarloc
