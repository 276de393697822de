#pragma once
/// @file
/// PatternRansac — "brick fitting" (paper 002, §3.4.1): the rigid 2D pose (x, y, φ) of the brick
/// pattern from the individual bricks the pile detector found, by RANSAC (estimation/ransac.hpp)
/// over tentative correspondences (§2.4.1):
///  - a sample is two detected bricks; each may correspond only to pattern bricks of the same
///    colour and layer (the thesis: "the brick types (colors) and brick z positions are used as the
///    correspondences"), and a pair only to a pattern pair at the same distance ("the distance
///    between corresponding pairs should match");
///  - each admissible correspondence of the pair gives a hypothesis (two points fix a 2D rigid
///    transform); a detected brick is an inlier when a pattern brick of its colour and layer lies
///    within d_inlier (0.05 m) of it; the best hypothesis is refitted (2D Procrustes on its
///    inliers);
///  - "the result is passed only if all detected bricks are inliers".
/// Detected positions are the centres of the faces the sensor saw, so the pattern is matched as
/// seen from the front or from behind (the front / rear models: face centres offset by ± half a
/// brick depth). Start conditions (§3.4.1, "Hypothesis ambiguity"): the front model needs (a) 5
/// red bricks, (b) 3 green bricks or (c) 4 bricks of at least two colours; the rear model (c).
/// Beyond the thesis: a fit is kept only when the sensor is on the side of the faces it used
/// (the front and rear models explain the same detections with poses 0.2 m apart; only one of
/// them faces the sensor), and it is rejected as ambiguous when a clearly different pose also
/// makes every brick an inlier and faces the sensor (Fig. 3.4's case; checked over every
/// admissible pair).
/// A limitation the start conditions hide: the red and the green piles are each symmetric under a
/// half turn, so bricks of one colour seen from behind are explained exactly as well by the front
/// model turned by π. The thesis starts the rear model only on two colours, i.e. it takes single-
/// colour views as front views. An optional prior direction (e.g. the EM cluster fit's φ) removes
/// the ambiguity: hypotheses more than prior_phi_tolerance_rad from it are rejected.
///
/// Frame: the map's. Heap: the fitter owns its buffers (allocation-free after the largest input).
/// Deterministic (seeded). Thread safety: one fitter per thread. No exceptions.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/bricks/brick_types.hpp"
#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/enum.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/estimation/ransac.hpp"

namespace lidarloc {

/// One brick detection for the fit: the centre of the face seen (map frame), colour and layer.
struct DetectedBrick {
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();
  BrickClass colour = BrickClass::red;
  int layer = 0;
};

struct PatternRansacParams {
  double inlier_distance_m = 0.05;        ///< d_inlier (Table 4.1)
  double pair_distance_tolerance_m = 0.1; ///< | |d_i − d_j| − |m_a − m_b| | bound for a tentative pair
  double merge_distance_m = 0.15;         ///< detections of one colour and layer closer than this are one brick
  std::uint32_t max_iterations = 400;
  std::uint32_t front_min_red = 5;        ///< start condition (a)
  std::uint32_t front_min_green = 3;      ///< start condition (b)
  std::uint32_t min_bricks_two_colours = 4;  ///< start condition (c), front and rear
  bool try_front = true, try_rear = true;
  bool require_all_inliers = true;        ///< the thesis's acceptance rule
  bool check_visibility = true;           ///< the sensor must face the faces used
  bool reject_ambiguous = true;           ///< another all-inlier pose ≥ ambiguity_* away → no result
  double ambiguity_distance_m = 0.15;
  double ambiguity_angle_rad = deg_to_rad(5.0);
  double prior_phi_tolerance_rad = deg_to_rad(60.0);  ///< with a prior φ: hypotheses farther are rejected
  std::uint64_t seed = 0x7061747465726eULL;

  const char* invalid_reason() const {
    if (!(inlier_distance_m > 0.0) || !std::isfinite(inlier_distance_m)) return "PatternRansacParams.inlier_distance_m must be > 0";
    if (!(pair_distance_tolerance_m > 0.0) || !std::isfinite(pair_distance_tolerance_m))
      return "PatternRansacParams.pair_distance_tolerance_m must be > 0";
    if (!(merge_distance_m >= 0.0) || !std::isfinite(merge_distance_m)) return "PatternRansacParams.merge_distance_m must be >= 0";
    if (max_iterations < 1) return "PatternRansacParams.max_iterations must be >= 1";
    if (!(ambiguity_distance_m > 0.0) || !(ambiguity_angle_rad > 0.0)) return "PatternRansacParams: ambiguity bounds must be > 0";
    if (!(prior_phi_tolerance_rad > 0.0) || !std::isfinite(prior_phi_tolerance_rad))
      return "PatternRansacParams.prior_phi_tolerance_rad must be > 0";
    return nullptr;
  }
};

#define LIDARLOC_PATTERN_RANSAC_STATUS(X)                                                      \
  X(ok)             /* the pattern's pose was found */                                        \
  X(invalid_params) /* the reason names the field */                                          \
  X(empty_input)    /* no bricks */                                                           \
  X(not_started)    /* no start condition holds for any side tried */                         \
  X(no_consensus)   /* no hypothesis made every brick an inlier (facing the sensor) */        \
  X(ambiguous)      /* several clearly different poses explain every brick */
LIDARLOC_ENUM(PatternRansacStatus, std::uint8_t, LIDARLOC_PATTERN_RANSAC_STATUS)

struct PatternRansacResult {
  PatternRansacStatus status = PatternRansacStatus::empty_input;
  const char* reason = "no bricks";
  Pose2d T_map_pattern;            ///< the pattern's pose (x, y, φ) when found
  PatternSide side = PatternSide::front;
  std::size_t bricks = 0;          ///< unique bricks after merging
  std::size_t inliers = 0;
  double rms_m = 0.0;              ///< RMS inlier distance
  std::uint32_t iterations = 0;    ///< RANSAC samples over the sides tried
  bool tried_front = false, tried_rear = false;

  bool ok() const { return status == PatternRansacStatus::ok; }
};

class PatternRansac {
 public:
  explicit PatternRansac(const PatternRansacParams& params = {}) { set_params(params); }

  /// Replaces and re-validates the parameters.
  void set_params(const PatternRansacParams& params) {
    params_ = params;
    invalid_ = params_.invalid_reason();
  }
  const PatternRansacParams& params() const { return params_; }

  /// Fits `model` to the detections; `sensor_xy` is the sensor's map position (visibility test);
  /// `prior_phi` (optional): the pattern direction expected (see the file comment).
  PatternRansacResult fit(Span<const DetectedBrick> detections, const Eigen::Vector2d& sensor_xy,
                          const BrickPatternModel& model, const double* prior_phi = nullptr) {
    const PatternRansacParams& params = params_;
    PatternRansacResult res;
    if (invalid_) {
      res.status = PatternRansacStatus::invalid_params;
      res.reason = invalid_;
      return res;
    }
    merge(detections, params.merge_distance_m);
    res.bricks = bricks_.size();
    if (bricks_.empty()) return res;
    std::array<std::uint32_t, kBrickColourCount> per_colour{};
    for (const DetectedBrick& b : bricks_)
      if (is_brick_colour(b.colour)) ++per_colour[index_of(b.colour)];
    std::uint32_t colours = 0;
    for (const std::uint32_t c : per_colour) colours += c > 0 ? 1u : 0u;
    const bool cond_c = bricks_.size() >= params.min_bricks_two_colours && colours >= 2;
    const bool front_ok = params.try_front && (per_colour[0] >= params.front_min_red ||
                                               per_colour[1] >= params.front_min_green || cond_c);
    const bool rear_ok = params.try_rear && cond_c;
    if (!front_ok && !rear_ok) {
      res.status = PatternRansacStatus::not_started;
      res.reason = "no start condition holds (5 red, 3 green, or 4 bricks of two colours)";
      return res;
    }
    Rng rng(params.seed);
    bool found = false, ambiguous = false;
    for (int s = 0; s < 2; ++s) {
      const PatternSide side = s == 0 ? PatternSide::front : PatternSide::rear;
      if ((side == PatternSide::front && !front_ok) || (side == PatternSide::rear && !rear_ok)) continue;
      (side == PatternSide::front ? res.tried_front : res.tried_rear) = true;
      faces_.clear();
      for (const PatternBrick& b : model.bricks) faces_.push_back({BrickPatternModel::face_point(b, side), b.colour, b.layer});
      Problem problem{this, &params, prior_phi, &sensor_xy, side};
      RansacParams rp;
      rp.threshold = params.inlier_distance_m;
      rp.max_iterations = params.max_iterations;
      rp.min_inliers = 2;
      const auto r = run_ransac(problem, rp, rng, inliers_);
      res.iterations += r.iterations;
      if (r.status != RansacStatus::ok && r.status != RansacStatus::too_few_inliers) continue;
      if (params.require_all_inliers && r.inlier_count != bricks_.size()) continue;
      const Pose2d T = r.model;
      if (!admissible(T, side, sensor_xy, params, prior_phi)) continue;  // the refit may have moved it
      if (params.reject_ambiguous && has_alternative(problem, T, params)) {
        ambiguous = true;
        continue;
      }
      if (!found || r.rms < res.rms_m) {
        found = true;
        res.T_map_pattern = T;
        res.side = side;
        res.inliers = r.inlier_count;
        res.rms_m = r.rms;
      }
    }
    if (found) {
      res.status = PatternRansacStatus::ok;
      res.reason = "";
    } else if (ambiguous) {
      res.status = PatternRansacStatus::ambiguous;
      res.reason = "several poses make every brick an inlier";
    } else {
      res.status = PatternRansacStatus::no_consensus;
      res.reason = "no pose makes every brick an inlier facing the sensor";
    }
    return res;
  }

  /// The unique bricks of the last fit (after merging).
  const std::vector<DetectedBrick>& bricks() const { return bricks_; }

 private:
  struct Face {
    Eigen::Vector2d xy;
    BrickClass colour;
    int layer;
  };

  /// The RANSAC problem: items = unique detected bricks, 2-brick samples, ≤ 8 hypotheses each.
  struct Problem {
    using Model = Pose2d;
    static constexpr std::size_t sample_size = 2;
    static constexpr std::size_t max_models = 8;
    const PatternRansac* self;
    const PatternRansacParams* params;
    const double* prior_phi;
    const Eigen::Vector2d* sensor_xy;
    PatternSide side;

    std::size_t size() const { return self->bricks_.size(); }
    /// Only admissible hypotheses are scored: facing the sensor, near the prior direction.
    std::size_t fit_sample(const std::uint32_t* ids, Model* out) const {
      std::array<Pose2d, 64> all;
      const std::size_t n = self->hypotheses(ids[0], ids[1], params->pair_distance_tolerance_m, all.data(), all.size());
      std::size_t k = 0;
      for (std::size_t h = 0; h < n && k < max_models; ++h)
        if (admissible(all[h], side, *sensor_xy, *params, prior_phi)) out[k++] = all[h];
      return k;
    }
    double residual(const Model& T, std::uint32_t i) const {
      const DetectedBrick& d = self->bricks_[i];
      double best = std::numeric_limits<double>::infinity();
      for (const Face& f : self->faces_)
        if (f.colour == d.colour && f.layer == d.layer) best = std::min(best, (T * f.xy - d.xy).norm());
      return best;
    }
    bool refit(Span<const std::uint32_t> inliers, Model& T) const {
      // 2D Procrustes on (pattern face → detection) pairs of the inliers' nearest faces.
      Eigen::Vector2d pm = Eigen::Vector2d::Zero(), dm = Eigen::Vector2d::Zero();
      std::size_t n = 0;
      auto nearest = [&](std::uint32_t i) -> const Face* {
        const DetectedBrick& d = self->bricks_[i];
        const Face* best = nullptr;
        double bd = std::numeric_limits<double>::infinity();
        for (const Face& f : self->faces_)
          if (f.colour == d.colour && f.layer == d.layer) {
            const double e = (T * f.xy - d.xy).norm();
            if (e < bd) {
              bd = e;
              best = &f;
            }
          }
        return best;
      };
      for (const std::uint32_t i : inliers)
        if (const Face* f = nearest(i)) {
          pm += f->xy;
          dm += self->bricks_[i].xy;
          ++n;
        }
      if (n < 2) return false;
      pm /= double(n);
      dm /= double(n);
      double sxx = 0, sxy = 0;
      for (const std::uint32_t i : inliers)
        if (const Face* f = nearest(i)) {
          const Eigen::Vector2d a = f->xy - pm, b = self->bricks_[i].xy - dm;
          sxx += a.dot(b);
          sxy += a.x() * b.y() - a.y() * b.x();
        }
      const double th = std::atan2(sxy, sxx);
      const Eigen::Vector2d t = dm - Pose2d(0, 0, th) * pm;
      T = Pose2d(t.x(), t.y(), th);
      return true;
    }
  };

  /// Hypotheses of detections (i, j): every admissible pair of pattern faces, best first.
  std::size_t hypotheses(std::uint32_t i, std::uint32_t j, double tol, Pose2d* out, std::size_t cap) const {
    const DetectedBrick& di = bricks_[i];
    const DetectedBrick& dj = bricks_[j];
    const Eigen::Vector2d dd = dj.xy - di.xy;
    const double dist = dd.norm();
    if (!(dist > 1e-6)) return 0;
    std::array<std::pair<double, Pose2d>, 64> cand;
    std::size_t n = 0;
    for (std::size_t a = 0; a < faces_.size(); ++a) {
      if (faces_[a].colour != di.colour || faces_[a].layer != di.layer) continue;
      for (std::size_t b = 0; b < faces_.size(); ++b) {
        if (b == a || faces_[b].colour != dj.colour || faces_[b].layer != dj.layer) continue;
        const Eigen::Vector2d md = faces_[b].xy - faces_[a].xy;
        const double mismatch = std::abs(md.norm() - dist);
        if (mismatch > tol || n == cand.size()) continue;
        const double th = std::atan2(dd.y(), dd.x()) - std::atan2(md.y(), md.x());
        const Pose2d R(0, 0, th);
        const Eigen::Vector2d t = 0.5 * (di.xy + dj.xy) - R * (0.5 * (faces_[a].xy + faces_[b].xy));
        cand[n++] = {mismatch, Pose2d(t.x(), t.y(), th)};
      }
    }
    std::sort(cand.begin(), cand.begin() + long(n), [](const auto& x, const auto& y) { return x.first < y.first; });
    const std::size_t k = std::min(n, cap);
    for (std::size_t q = 0; q < k; ++q) out[q] = cand[q].second;
    return k;
  }

  /// The sensor faces the faces of `side`, and the pose agrees with the prior direction if any.
  static bool admissible(const Pose2d& T, PatternSide side, const Eigen::Vector2d& sensor_xy,
                         const PatternRansacParams& params, const double* prior_phi) {
    if (params.check_visibility) {
      const Eigen::Vector2d s_pat = T.inverse() * sensor_xy;
      if ((side == PatternSide::front) != (s_pat.y() > 0.0)) return false;
    }
    return prior_phi == nullptr || std::abs(angle_diff(T.yaw, *prior_phi)) <= params.prior_phi_tolerance_rad;
  }

  /// Another admissible hypothesis, clearly different from T, under which every brick is an inlier.
  bool has_alternative(const Problem& problem, const Pose2d& T, const PatternRansacParams& params) const {
    std::array<Pose2d, Problem::max_models> hyp;
    for (std::uint32_t i = 0; i < bricks_.size(); ++i)
      for (std::uint32_t j = i + 1; j < bricks_.size(); ++j) {
        const std::size_t k = problem.fit_sample(std::array<std::uint32_t, 2>{i, j}.data(), hyp.data());
        for (std::size_t h = 0; h < k; ++h) {
          const Pose2d& A = hyp[h];
          if (std::hypot(A.x - T.x, A.y - T.y) < params.ambiguity_distance_m &&
              std::abs(angle_diff(A.yaw, T.yaw)) < params.ambiguity_angle_rad)
            continue;
          bool all = true;
          for (std::uint32_t q = 0; q < bricks_.size() && all; ++q)
            all = problem.residual(A, q) <= params.inlier_distance_m * 1.5;
          if (all) return true;
        }
      }
    return false;
  }

  void merge(Span<const DetectedBrick> in, double dist) {
    bricks_.clear();
    counts_.clear();
    for (const DetectedBrick& d : in) {
      if (!d.xy.allFinite() || !is_brick_colour(d.colour)) continue;
      bool merged = false;
      for (std::size_t k = 0; k < bricks_.size() && !merged; ++k) {
        DetectedBrick& b = bricks_[k];
        if (b.colour != d.colour || b.layer != d.layer || (b.xy - d.xy).norm() > dist) continue;
        b.xy = (b.xy * counts_[k] + d.xy) / (counts_[k] + 1.0);
        counts_[k] += 1.0;
        merged = true;
      }
      if (!merged) {
        bricks_.push_back(d);
        counts_.push_back(1.0);
      }
    }
  }

  PatternRansacParams params_{};
  const char* invalid_ = nullptr;  ///< params_.invalid_reason(), or nullptr
  std::vector<DetectedBrick> bricks_;
  std::vector<double> counts_;
  std::vector<Face> faces_;
  std::vector<std::uint32_t> inliers_;
};

}  // namespace lidarloc
