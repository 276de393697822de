#pragma once
/// @file
/// WallPatternFitter — the UAV wall's pattern (k_destination, paper 002 Table 4.1) from the map's
/// wall clusters and the wall segments seen.
///
/// The wall is four straight segments in a W; their centres lie on a line at offsets
/// k = ∓6/√2, ∓2/√2 m (kWallOffsetsM) along the pattern direction v = (cos φ, sin φ), and
/// segment k runs at φ ± 45° (even k: +45°). The EM pattern fitter (estimation/em_pattern.hpp)
/// fits μ, φ to the map's wall clusters (confidence ≥ min_cluster_confidence; long straight
/// structures elsewhere — a fence, a row of trunks — give single ones), from two starts, the
/// better likelihood winning: the previous estimate (refined without escapes), and the clusters'
/// weighted mean with the fitter's population of directions. Warm starts alone stay in the local
/// optimum of a W shifted by one segment and turned by π when the first fit saw only three
/// segments; a warm fit supporting all four components (confidence 1) cannot be that optimum, so
/// the cold start is skipped then.
///
/// The centres are symmetric under φ → φ + π (a W turned by π is an M); the directions are not:
/// each remembered wall segment (the last direction_memory) votes for the side whose predicted
/// direction of its nearest segment centre (within match_distance_m) is within agree_max_rad of
/// its own, against it beyond disagree_min_rad. The estimate takes the side with more votes;
/// without a majority its confidence is 0 (no side, no estimate).
///
/// Frames: the map frame (metres, radians). Heap: the fitter owns its buffers; the direction
/// memory is reserved at set_params(), the EM buffers grow with the map. Thread safety: one
/// fitter per thread.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/bricks/brick_types.hpp"
#include "lidarloc/bricks/frame_objects.hpp"
#include "lidarloc/bricks/symbolic_map.hpp"
#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/estimation/em_pattern.hpp"

namespace lidarloc {

struct WallPatternParams {
  EmPatternParams pattern{};                 ///< the EM fitter's (the cold start's escapes included)
  std::uint32_t direction_memory = 256;      ///< wall segments remembered for the side vote (1 … 100000)
  double min_cluster_confidence = 0.5;       ///< wall clusters used: at least this confidence (≥ 0)
  double match_distance_m = 1.5;             ///< a segment votes when a segment centre is this close (m, > 0)
  double agree_max_rad = deg_to_rad(20.0);   ///< direction difference below this: a vote for the side
  double disagree_min_rad = deg_to_rad(70.0);  ///< above this: a vote against (≥ agree_max_rad, ≤ π/2)

  const char* invalid_reason() const {
    if (const char* why = pattern.invalid_reason()) return why;
    if (direction_memory < 1 || direction_memory > 100000) return "WallPatternParams.direction_memory must be in [1, 100000]";
    if (!(min_cluster_confidence >= 0.0)) return "WallPatternParams.min_cluster_confidence must be >= 0";
    if (!(match_distance_m > 0.0) || !std::isfinite(match_distance_m)) return "WallPatternParams.match_distance_m must be > 0";
    if (!(agree_max_rad >= 0.0 && disagree_min_rad >= agree_max_rad && disagree_min_rad <= 0.5 * pi_v<double>))
      return "WallPatternParams: need 0 <= agree_max_rad <= disagree_min_rad <= pi/2";
    return nullptr;
  }
};

class WallPatternFitter {
 public:
  explicit WallPatternFitter(const WallPatternParams& params = {}) { set_params(params); }

  /// Replaces and re-validates the parameters and forgets the estimate (reset()). Invalid
  /// parameters: update() does nothing and the estimate stays invalid.
  void set_params(const WallPatternParams& params) {
    params_ = params;
    invalid_ = params_.invalid_reason();
    cold_.set_params(params_.pattern);
    EmPatternParams refine = params_.pattern;
    refine.flip_restart = false;
    refine.population = 1;
    warm_.set_params(refine);
    reset();
  }
  const WallPatternParams& params() const { return params_; }
  /// nullptr, or the text naming the bad parameter.
  const char* invalid_reason() const { return invalid_; }

  /// Forgets the estimate and the remembered directions.
  void reset() {
    for (std::size_t k = 0; k < components_.size(); ++k)
      components_[k] = PatternComponent{std::uint32_t(index_of(BrickClass::wall)), kWallOffsetsM[k]};
    estimate_ = BrickPatternEstimate{};
    dirs_.clear();
    dir_next_ = 0;
    votes_for_ = votes_against_ = 0;
    if (!invalid_) dirs_.reserve(params_.direction_memory);
  }

  /// One frame: its classified segments (the wall ones are remembered) and the map's wall
  /// clusters. Fewer than two clusters: the estimate stays as it was.
  void update(Span<const BrickSegment> segments, const SymbolicMap& map, std::uint32_t frame) {
    if (invalid_) return;
    // Directions of this frame's wall segments into a ring buffer (no allocation: reserved).
    for (const BrickSegment& s : segments) {
      if (s.cls != BrickClass::wall) continue;
      WallDirection w;
      w.mid = s.mid;
      w.angle = std::atan2(s.b.y() - s.a.y(), s.b.x() - s.a.x());
      if (dirs_.size() < params_.direction_memory) {
        dirs_.push_back(w);
      } else {
        dirs_[dir_next_] = w;
        dir_next_ = (dir_next_ + 1) % params_.direction_memory;
      }
    }
    xy_.clear();
    type_.clear();
    w_.clear();
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    double wsum = 0.0;
    for (const MapObject& o : map.objects()) {
      if (BrickClass(o.type) != BrickClass::wall || o.confidence < params_.min_cluster_confidence) continue;
      xy_.push_back(o.position);
      type_.push_back(o.type);
      w_.push_back(o.confidence);
      mean += o.confidence * o.position;
      wsum += o.confidence;
    }
    if (xy_.size() < 2) return;
    // Two starts (see the file comment).
    const Eigen::Vector2d mean_mu = mean / wsum;
    const double phi_zero = 0.0;
    const auto fit_from = [&](EmPatternFitter<double>& fitter, const Eigen::Vector2d* mu0, const double* phi0) {
      return fitter.fit(Span<const Eigen::Vector2d>(xy_.data(), xy_.size()), Span<const std::uint32_t>(type_.data(), type_.size()),
                        Span<const double>(w_.data(), w_.size()),
                        Span<const PatternComponent>(components_.data(), components_.size()), mu0, phi0);
    };
    EmPatternResult<double> e;
    if (estimate_.valid()) {
      const Eigen::Vector2d prev_mu = estimate_.T_map_pattern.translation();
      const double prev_phi = estimate_.T_map_pattern.yaw;
      e = fit_from(warm_, &prev_mu, &prev_phi);
    }
    if (!e.ok() || e.confidence < 1.0 - 1e-9) {
      const EmPatternResult<double> c = fit_from(cold_, &mean_mu, &phi_zero);
      if (c.ok() && (!e.ok() || c.log_likelihood > e.log_likelihood + 1e-9)) e = c;
    }
    if (!e.ok()) return;
    // The centres cannot tell φ from φ + π; the segments' directions can.
    Pose2d T(e.mu.x(), e.mu.y(), e.phi);
    std::uint32_t agree = 0, disagree = 0;
    votes(T, agree, disagree);
    if (disagree > agree) {
      T = Pose2d(e.mu.x(), e.mu.y(), wrap_angle(e.phi + pi_v<double>));
      std::swap(agree, disagree);
    }
    votes_for_ = agree;
    votes_against_ = disagree;
    estimate_.source = PatternSource::em;
    estimate_.T_map_pattern = T;
    estimate_.confidence = agree > disagree ? e.confidence : 0.0;  // no side: no estimate
    estimate_.frame = frame;
  }

  /// The latest fit (invalid before the first; confidence 0 without a side majority).
  const BrickPatternEstimate& estimate() const { return estimate_; }
  /// Remembered wall segments agreeing with / against the estimate's side at the latest fit.
  std::uint32_t votes_for() const { return votes_for_; }
  std::uint32_t votes_against() const { return votes_against_; }

  /// Direction (mod π) of segment k of the wall pattern posed at φ: φ ± 45° (even k: +45°).
  static double segment_direction(double phi, std::size_t k) { return phi + (k % 2 == 0 ? 1.0 : -1.0) * 0.25 * pi_v<double>; }
  /// |a − b| of two undirected line directions, in [0, π/2].
  static double line_angle_diff(double a, double b) { return std::abs(wrap_angle(2.0 * (a - b))) * 0.5; }

 private:
  /// A wall segment seen: xy midpoint and direction (map frame).
  struct WallDirection {
    Eigen::Vector2d mid = Eigen::Vector2d::Zero();
    double angle = 0.0;
  };

  void votes(const Pose2d& T, std::uint32_t& agree, std::uint32_t& disagree) const {
    agree = disagree = 0;
    for (const WallDirection& w : dirs_) {
      std::size_t best = 0;
      double best_d = 1e300;
      for (std::size_t k = 0; k < kWallOffsetsM.size(); ++k) {
        const double d = (T * Eigen::Vector2d(kWallOffsetsM[k], 0.0) - w.mid).norm();
        if (d < best_d) {
          best_d = d;
          best = k;
        }
      }
      if (best_d > params_.match_distance_m) continue;
      const double diff = line_angle_diff(w.angle, segment_direction(T.yaw, best));
      if (diff < params_.agree_max_rad) ++agree;
      else if (diff > params_.disagree_min_rad) ++disagree;
    }
  }

  WallPatternParams params_{};
  const char* invalid_ = nullptr;  ///< params_.invalid_reason(), or nullptr
  EmPatternFitter<double> cold_, warm_;  ///< the mean start with escapes; the refinement without
  std::array<PatternComponent, 4> components_{};
  BrickPatternEstimate estimate_;
  std::vector<WallDirection> dirs_;
  std::size_t dir_next_ = 0;
  std::uint32_t votes_for_ = 0, votes_against_ = 0;
  std::vector<Eigen::Vector2d> xy_;
  std::vector<std::uint32_t> type_;
  std::vector<double> w_;
};

}  // namespace lidarloc
