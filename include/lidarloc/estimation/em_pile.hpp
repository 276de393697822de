#pragma once
/// @file
/// EmPileDetector — the thesis's pile detector (paper 002, §3.3, Algorithm 4): EM for the centre of
/// a pile (a 2D Gaussian of fixed variance, mean only, fixed iteration count; em_gaussian.hpp) over
/// line-segment detections, then the is_pile rules on the segments within pile_radius_m of it:
///   (a) at least two unique heights (heights within height_tolerance_m of a group's lowest are
///       one height; see unique_heights());
///   (b) at least two unique places (x, y) — waived (min_unique_places ≤ 1) for piles that are
///       single stacks (the thesis: orange and blue);
///   (c) max − min height smaller than the pile height;
///   (d) the centre inside the arena.
/// If the rules fail, the segments of that hypothesis are deleted and EM runs again on the rest,
/// until fewer than min_segments segments lie within the radius (no pile).
///
/// Deviation (refine_iterations > 0, default): with σ = 1 m the EM mean of a 1.5 m pile is pulled
/// by clutter up to ~2 m away (a person beside the pile moves it by half a metre). Once a
/// hypothesis is accepted, its centre is re-estimated by a few flat-kernel mean-shift steps (the
/// weighted mean of the items within pile_radius_m), which a neighbour beyond the radius no longer
/// pulls; the members are those within the radius of the refined centre. 0 gives the thesis's
/// EM centre.
///
/// Items: a 2D position (map frame), a height (above the local ground) and an optional prior
/// weight. Generic: nothing brick-specific but the defaults.
/// Heap: the detector owns its buffers; after a call with n items, calls with ≤ n allocate nothing.
/// Thread safety: one detector per thread. No exceptions.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/result.hpp"
#include "lidarloc/core/enum.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/estimation/em_gaussian.hpp"

namespace lidarloc {

struct EmPileParams {
  EmGaussianParams em{};            ///< σ = 1 m, 10 iterations (thesis §3.3)
  double pile_radius_m = 1.0;       ///< segments_in_pile: within this of the centre (thesis: 1 m)
  std::uint32_t min_segments = 2;   ///< fewer segments in the hypothesis → no pile (Algorithm 4, l. 4)
  std::uint32_t min_unique_heights = 2;  ///< rule (a)
  double height_tolerance_m = 0.05;      ///< heights differing by less are the same height
  std::uint32_t min_unique_places = 2;   ///< rule (b); ≤ 1 waives it
  double place_tolerance_m = 0.2;        ///< places closer than this are the same place
  double max_height_span_m = 0.4;        ///< rule (c): the pile's height
  /// Rule (d): the arena (map frame); ±inf: no bounds.
  double min_x_m = -std::numeric_limits<double>::infinity();
  double max_x_m = std::numeric_limits<double>::infinity();
  double min_y_m = -std::numeric_limits<double>::infinity();
  double max_y_m = std::numeric_limits<double>::infinity();
  std::uint32_t max_rounds = 64;    ///< guard on Algorithm 4's loop
  std::uint32_t refine_iterations = 5;  ///< flat-kernel recentring of an accepted pile (0: off)

  const char* invalid_reason() const {
    if (const char* why = em.invalid_reason()) return why;
    if (!std::isfinite(pile_radius_m) || !(pile_radius_m > 0.0)) return "EmPileParams.pile_radius_m must be > 0";
    if (min_segments < 1) return "EmPileParams.min_segments must be >= 1";
    if (!(height_tolerance_m >= 0.0)) return "EmPileParams.height_tolerance_m must be >= 0";
    if (!(place_tolerance_m >= 0.0)) return "EmPileParams.place_tolerance_m must be >= 0";
    if (!(max_height_span_m > 0.0)) return "EmPileParams.max_height_span_m must be > 0";
    if (std::isnan(min_x_m) || std::isnan(max_x_m) || std::isnan(min_y_m) || std::isnan(max_y_m) ||
        !(max_x_m > min_x_m) || !(max_y_m > min_y_m))
      return "EmPileParams: the arena bounds must satisfy min < max";
    if (max_rounds < 1) return "EmPileParams.max_rounds must be >= 1";
    return nullptr;
  }
};

/// Which is_pile rule rejected a hypothesis (indices of EmPileResult::rejected_by).
#define LIDARLOC_PILE_RULE(X) X(unique_heights) X(unique_places) X(height_span) X(inside_arena)
LIDARLOC_ENUM(PileRule, std::uint8_t, LIDARLOC_PILE_RULE)

#define LIDARLOC_PILE_STATUS(X)                                                    \
  X(ok)             /* a pile was found */                                         \
  X(invalid_params) /* the reason names the field */                               \
  X(empty_input)    /* no finite item */                                           \
  X(no_pile)        /* every hypothesis failed, or too few segments remain */
LIDARLOC_ENUM(PileStatus, std::uint8_t, LIDARLOC_PILE_STATUS)

template <typename Scalar>
struct EmPileResult {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  PileStatus status = PileStatus::empty_input;
  const char* reason = "no segments";
  Vec2 center = Vec2::Zero();       ///< the pile's centre (EM mean) when found
  std::uint32_t rounds = 0;         ///< EM runs (Algorithm 4 loop iterations)
  std::uint32_t em_iterations = 0;  ///< E+M rounds summed over the runs
  std::size_t members = 0;          ///< segments within pile_radius_m of the centre (found)
  std::size_t deleted = 0;          ///< segments deleted with rejected hypotheses
  std::uint32_t unique_heights = 0, unique_places = 0;  ///< of the accepted (or last) hypothesis
  double height_span_m = 0.0;
  std::array<std::uint32_t, 4> rejected_by{};  ///< rejections per PileRule

  bool ok() const { return status == PileStatus::ok; }
};

template <typename Scalar = double>
class EmPileDetector {
 public:
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;

  explicit EmPileDetector(const EmPileParams& params = {}) { set_params(params); }

  /// Replaces and re-validates the parameters.
  void set_params(const EmPileParams& params) {
    params_ = params;
    invalid_ = params_.invalid_reason();
  }
  const EmPileParams& params() const { return params_; }

  /// Algorithm 4 over items (xy[i], height[i], weight[i]); `weight` may be empty (all 1).
  EmPileResult<Scalar> detect(Span<const Vec2> xy, Span<const Scalar> height, Span<const Scalar> weight = {}) {
    const EmPileParams& params = params_;
    EmPileResult<Scalar> r;
    members_.clear();
    if (invalid_) {
      r.status = PileStatus::invalid_params;
      r.reason = invalid_;
      return r;
    }
    LIDARLOC_ASSERT(height.size() == xy.size(), "one height per item");
    LIDARLOC_ASSERT(weight.empty() || weight.size() == xy.size(), "one weight per item");
    alive_.clear();
    for (std::uint32_t i = 0; i < xy.size(); ++i)
      if (xy[i].allFinite() && std::isfinite(double(height[i])) && (weight.empty() || weight[i] > Scalar(0)))
        alive_.push_back(i);
    if (alive_.empty()) {
      r.reason = xy.empty() ? "no segments" : "no finite segment";
      return r;
    }
    const double r2 = params.pile_radius_m * params.pile_radius_m;
    for (std::uint32_t round = 0; round < params.max_rounds; ++round) {
      // fit_em on the remaining segments.
      pts_.clear();
      w_.clear();
      for (const std::uint32_t i : alive_) {
        pts_.push_back(xy[i]);
        w_.push_back(weight.empty() ? Scalar(1) : weight[i]);
      }
      const EmGaussianResult<Scalar> em = fit_gaussian_mean_em<Scalar>(
          Span<const Vec2>(pts_.data(), pts_.size()), Span<const Scalar>(w_.data(), w_.size()), params.em);
      ++r.rounds;
      r.em_iterations += em.iterations;
      // segments_in_pile.
      members_.clear();
      for (const std::uint32_t i : alive_)
        if (double((xy[i] - em.mean).squaredNorm()) <= r2) members_.push_back(i);
      if (members_.size() < params.min_segments) {
        members_.clear();
        r.status = PileStatus::no_pile;
        r.reason = "too few segments near the best hypothesis";
        return r;
      }
      // is_pile.
      r.unique_heights = unique_heights(height, params.height_tolerance_m);
      r.unique_places = unique_places(xy, params.place_tolerance_m);
      double hmin = std::numeric_limits<double>::infinity(), hmax = -hmin;
      for (const std::uint32_t i : members_) {
        hmin = std::min(hmin, double(height[i]));
        hmax = std::max(hmax, double(height[i]));
      }
      r.height_span_m = hmax - hmin;
      const double cx = double(em.mean.x()), cy = double(em.mean.y());
      int failed = -1;
      if (r.unique_heights < params.min_unique_heights) failed = int(PileRule::unique_heights);
      else if (params.min_unique_places > 1 && r.unique_places < params.min_unique_places) failed = int(PileRule::unique_places);
      else if (!(r.height_span_m < params.max_height_span_m)) failed = int(PileRule::height_span);
      else if (!(cx >= params.min_x_m && cx <= params.max_x_m && cy >= params.min_y_m && cy <= params.max_y_m))
        failed = int(PileRule::inside_arena);
      if (failed < 0) {
        r.status = PileStatus::ok;
        r.reason = "";
        r.center = refine(xy, weight, em.mean, params);
        r.members = members_.size();
        r.unique_heights = unique_heights(height, params.height_tolerance_m);
        r.unique_places = unique_places(xy, params.place_tolerance_m);
        return r;
      }
      ++r.rejected_by[std::size_t(failed)];
      // segments.delete(pile_segments).
      r.deleted += members_.size();
      std::size_t w = 0;
      for (std::size_t k = 0, m = 0; k < alive_.size(); ++k) {
        while (m < members_.size() && members_[m] < alive_[k]) ++m;
        if (m < members_.size() && members_[m] == alive_[k]) continue;
        alive_[w++] = alive_[k];
      }
      alive_.resize(w);
      members_.clear();
      if (alive_.empty()) break;
    }
    r.status = PileStatus::no_pile;
    r.reason = "every hypothesis failed the is_pile rules";
    return r;
  }

  /// The item indices of the accepted pile (valid after an ok() detect(), until the next call).
  Span<const std::uint32_t> members() const { return Span<const std::uint32_t>(members_.data(), members_.size()); }

 private:
  /// Flat-kernel mean shift over the live items; members_ follow the final centre.
  Vec2 refine(Span<const Vec2> xy, Span<const Scalar> weight, Vec2 c, const EmPileParams& params) {
    const double r2 = params.pile_radius_m * params.pile_radius_m;
    for (std::uint32_t it = 0; it < params.refine_iterations; ++it) {
      Eigen::Vector2d acc = Eigen::Vector2d::Zero();
      double ws = 0.0;
      for (const std::uint32_t i : alive_)
        if (double((xy[i] - c).squaredNorm()) <= r2) {
          const double w = weight.empty() ? 1.0 : double(weight[i]);
          acc += w * xy[i].template cast<double>();
          ws += w;
        }
      if (!(ws > 0.0)) break;
      const Vec2 next = (acc / ws).template cast<Scalar>();
      const bool done = double((next - c).squaredNorm()) < 1e-12;
      c = next;
      if (done) break;
    }
    if (params.refine_iterations > 0) {
      scratch_.clear();
      for (const std::uint32_t i : alive_)
        if (double((xy[i] - c).squaredNorm()) <= r2) scratch_.push_back(i);
      if (scratch_.size() >= params.min_segments) members_.swap(scratch_);
    }
    return c;
  }

  /// Rule (a)'s count: groups of heights within tol of the group's lowest (sorted, greedy). Not
  /// a chain over consecutive heights: with many segments (a pile seen from close by, rings at
  /// every height of its faces) consecutive heights are all < tol apart, and the chained count
  /// merged 0.03–0.4 m into "one height" — it rejected a hypothesis in 33 of the 49 missed red
  /// frames of seeds 1–10 (31 of 49 green; docs/algorithms/bricks.md, "Why piles were missed").
  std::uint32_t unique_heights(Span<const Scalar> height, double tol) {
    hs_.clear();
    for (const std::uint32_t i : members_) hs_.push_back(double(height[i]));
    std::sort(hs_.begin(), hs_.end());
    std::uint32_t n = 0;
    double group_low = 0.0;
    for (const double h : hs_)
      if (n == 0 || h - group_low > tol) {
        ++n;
        group_low = h;
      }
    return n;
  }
  std::uint32_t unique_places(Span<const Vec2> xy, double tol) {
    reps_.clear();
    const double t2 = tol * tol;
    for (const std::uint32_t i : members_) {
      bool known = false;
      for (const std::uint32_t j : reps_) known = known || double((xy[i] - xy[j]).squaredNorm()) <= t2;
      if (!known) reps_.push_back(i);
    }
    return std::uint32_t(reps_.size());
  }

  EmPileParams params_{};
  const char* invalid_ = nullptr;  ///< params_.invalid_reason(), or nullptr
  std::vector<std::uint32_t> alive_, members_, reps_, scratch_;
  std::vector<Vec2> pts_;
  std::vector<Scalar> w_;
  std::vector<double> hs_;
};

}  // namespace lidarloc
