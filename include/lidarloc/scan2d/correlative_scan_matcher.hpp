#pragma once
/// @file
/// CorrelativeScanMatcher — exhaustive search for a scan's pose relative to a reference scan within
/// a window around a guess, on a local likelihood grid drawn from the reference points (the scheme
/// of Cartographer's real-time correlative scan matcher: Hess, Kohler, Rapp & Andor, "Real-Time
/// Loop Closure in 2D LIDAR SLAM", ICRA 2016, §IV–V; E. Olson, "Real-Time Correlative Scan
/// Matching", ICRA 2009). Used where PLICP's local iteration cannot be trusted — no wheel odometry
/// for its start, or it failed or left its window: the search finds the basin, PLICP refines.
///
/// Grid (set_reference, once per reference): cells of `resolution_m` over the reference points'
/// extent (those within max_range_m of the reference origin); a cell holds
/// h = exp(−d²/2σ²) as a byte, d = the exact distance from its centre to the nearest reference
/// point (drawn point by point over the cells within 3σ; 0 beyond).
/// Search (match): grid2d/branch_and_bound.hpp over the max-pooled pyramid of that grid
/// (grid2d/likelihood_pyramid.hpp): the sensor origin on cell centres within ±linear_m of the guess
/// (each axis), yaws within ±angular_deg, step from eq. (7) of Hess et al. (an end point at the
/// 0.9 range quantile moves one cell). Score = mean hit value of the sensor points ∈ [0, 1], less
/// an optional prior penalty w·((d/linear_m)² + (Δyaw/angular)²) towards the guess (Cartographer
/// weights its candidates likewise: among near-equal fits the one nearest the prediction wins).
/// The best lattice pose is exact (the search is exhaustive); it is then refined below the lattice
/// by a pattern search on the bilinearly interpolated grid (steps ½, ¼, ⅛ cell and rotation step).
/// None scoring ≥ min_score: not found.
///
/// Frames: reference points in the reference frame, sensor points in the sensor frame; the answer
/// is T_ref_sens (p_ref = T_ref_sens · p_sens), as PlicpMatcher's.
/// Heap: the grid, pyramid and point buffers grow to the largest reference / window seen (with
/// 25 % headroom) and are reused: none in steady state. Not thread-safe: one matcher per thread.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/grid_index.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/grid2d/branch_and_bound.hpp"
#include "lidarloc/grid2d/likelihood_pyramid.hpp"

namespace lidarloc {

struct CorrelativeScanMatcherParams {
  double resolution_m = 0.025;       ///< grid cell = the translation step of the search, m
  double sigma_m = 0.05;             ///< fall-off of the hit value exp(−d²/2σ²), m
  /// Reference points farther than this from the reference origin are not drawn: bounds the grid
  /// (its side ≤ 2 × this). Points beyond score 0 in the search.
  double max_range_m = 30.0;
  double min_score = 0.1;            ///< [0, 1]: a best pose scoring less is "not found"

  Status validate() const {
    auto bad = [](const char* what) { return Status(ErrorCode::invalid_argument, what); };
    if (!(resolution_m >= 0.005 && resolution_m <= 1.0)) return bad("CorrelativeScanMatcherParams.resolution_m must be in [0.005, 1]");
    if (!(sigma_m > 0 && sigma_m <= 10.0)) return bad("CorrelativeScanMatcherParams.sigma_m must be in (0, 10]");
    if (!(max_range_m > 0 && max_range_m <= 1000.0)) return bad("CorrelativeScanMatcherParams.max_range_m must be in (0, 1000]");
    if (!(min_score >= 0 && min_score <= 1)) return bad("CorrelativeScanMatcherParams.min_score must be in [0, 1]");
    // The grid side is bounded by 2 × max_range_m / resolution_m cells (and the window's levels).
    if (max_range_m / resolution_m > 8192.0) return bad("CorrelativeScanMatcherParams: max_range_m / resolution_m must be <= 8192");
    return {};
  }
};

/// The searched window around the guess, and an optional prior towards the guess.
struct CorrelativeSearchWindow {
  double linear_m = 0.3;     ///< translations within ±this of the guess, each axis, m
  double angular_deg = 20.0; ///< yaws within ±this of the guess, deg
  /// Score penalty w·((d / linear_m)² + (Δyaw / angular_deg)²) of a pose d, Δyaw away from the guess
  /// (score units; 0: none): among near-equal fits the one nearest the guess wins, and a pose at the
  /// window's edge must fit a fraction w of the points better than the guess to be chosen.
  double prior_weight = 0.0;
  /// Pyramid levels of the branch and bound (0: enough to cover the window in one block). Speed
  /// only (the search is exact with any): fewer levels make the grid cheaper to prepare and the
  /// search dearer (docs/algorithms/scan2d.md, "Recovery": 5 for the ±0.3 m tracking window).
  int pyramid_levels = 0;
  /// Cap on the yaws searched: the step is the one of eq. (7) (an end point at the 0.9 quantile
  /// of the ranges moves one cell), widened when the window would need more. The answer is
  /// refined below the step anyway.
  int max_rotations = 1024;

  Status validate() const {
    if (!(linear_m > 0 && linear_m <= 50.0)) return {ErrorCode::invalid_argument, "CorrelativeSearchWindow.linear_m must be in (0, 50]"};
    if (!(angular_deg > 0 && angular_deg <= 180))
      return {ErrorCode::invalid_argument, "CorrelativeSearchWindow.angular_deg must be in (0, 180]"};
    if (!(prior_weight >= 0 && prior_weight <= 1))
      return {ErrorCode::invalid_argument, "CorrelativeSearchWindow.prior_weight must be in [0, 1]"};
    if (pyramid_levels < 0 || pyramid_levels > LikelihoodPyramid::kMaxLevels)
      return {ErrorCode::invalid_argument, "CorrelativeSearchWindow.pyramid_levels must be in [0, 16]"};
    if (max_rotations < 1 || max_rotations > 65536)
      return {ErrorCode::invalid_argument, "CorrelativeSearchWindow.max_rotations must be in [1, 65536]"};
    return {};
  }
};

struct CorrelativeScanMatchResult {
  bool found = false;
  const char* reason = "not run";  ///< static text
  Pose2d T_ref_sens;               ///< the best lattice pose (when found)
  double score = 0.0;              ///< its mean hit value, [0, 1] (less the prior's penalty)
  std::size_t rotations = 0;       ///< yaws searched
  double angular_step_rad = 0.0;
  std::size_t nodes_scored = 0;    ///< search effort (all pyramid levels)
  int grid_width = 0, grid_height = 0;
};

class CorrelativeScanMatcher {
 public:
  explicit CorrelativeScanMatcher(const CorrelativeScanMatcherParams& params = {}) : params_(params) {}

  const CorrelativeScanMatcherParams& params() const { return params_; }
  void set_params(const CorrelativeScanMatcherParams& p) { params_ = p; }

  /// Draws the local likelihood grid of the reference points (reference frame; those within
  /// max_range_m of its origin) and its pyramid, for any number of searches. false when fewer
  /// than 3 points are usable (then every search fails).
  bool set_reference(const Eigen::Vector2d* ref, std::size_t count) {
    ready_ = false;
    if (!params_.validate().ok()) return false;
    const double r = params_.resolution_m;
    ref_.clear();
    double rx0 = 1e300, ry0 = 1e300, rx1 = -1e300, ry1 = -1e300;
    const double r2max = params_.max_range_m * params_.max_range_m;
    for (std::size_t i = 0; i < count; ++i) {
      const Eigen::Vector2d& p = ref[i];
      if (!p.allFinite() || p.squaredNorm() > r2max) continue;
      ref_.push_back(p);
      rx0 = std::min(rx0, p.x()), ry0 = std::min(ry0, p.y()), rx1 = std::max(rx1, p.x()), ry1 = std::max(ry1, p.y());
    }
    if (ref_.size() < 3) return false;
    // A 3σ margin: end points next to the outermost sites still score.
    const double margin = 3.0 * params_.sigma_m + r;
    T_ref_grid_ = Pose2d(rx0 - margin, ry0 - margin, 0.0);
    width_ = int(std::ceil((rx1 - rx0 + 2 * margin) / r)) + 1;
    height_ = int(std::ceil((ry1 - ry0 + 2 * margin) / r)) + 1;
    draw_grid_();
    pyramid_levels_ = 0;  // built by the first search (with the levels its window needs)
    ready_ = true;
    return true;
  }

  bool has_reference() const { return ready_; }
  int grid_width() const { return width_; }
  int grid_height() const { return height_; }

  /// Searches `window` around `T_ref_sens_guess` for the pose of the sensor points (`sens`,
  /// sensor frame). Returns res.found.
  bool match(const Eigen::Vector2d* sens, std::size_t count, const Pose2d& T_ref_sens_guess, const CorrelativeSearchWindow& window,
             CorrelativeScanMatchResult& res) {
    res = CorrelativeScanMatchResult{};
    sens_.clear();
    if (!ready_) return fail_(res, "no reference grid (set_reference)");
    if (!T_ref_sens_guess.is_finite()) return fail_(res, "initial guess not finite");
    if (!window.validate().ok()) return fail_(res, "window invalid (CorrelativeSearchWindow::validate)");
    for (std::size_t i = 0; i < count; ++i)
      if (sens[i].allFinite()) sens_.push_back(sens[i]);
    if (sens_.size() < 3) return fail_(res, "fewer than 3 valid sensor points");
    res.grid_width = width_;
    res.grid_height = height_;
    const double r = params_.resolution_m;
    const int half = int(std::ceil(window.linear_m / r));
    // Pyramid levels: the window's cells in one block at the top (rebuilt for a wider window).
    int levels = 1;
    while (levels < LikelihoodPyramid::kMaxLevels && (1 << (levels - 1)) < 2 * half + 1) ++levels;
    if (window.pyramid_levels > 0) levels = std::min(levels, window.pyramid_levels);
    if (levels > pyramid_levels_) {
      pyramid_.rebuild_from_bytes(bytes_.data(), width_, height_, levels);
      pyramid_levels_ = levels;
    }
    const int cx = floor_index<int>((T_ref_sens_guess.x - T_ref_grid_.x) / r), cy = floor_index<int>((T_ref_sens_guess.y - T_ref_grid_.y) / r);
    SearchRegion region;
    region.window = {cx - half, cy - half, cx + half, cy + half};
    BranchAndBoundParams bp;
    bp.min_score = params_.min_score;
    bp.max_rotations = window.max_rotations;
    const double aw = deg_to_rad(window.angular_deg);
    if (window.prior_weight > 0) {
      bp.prior_translation_weight = window.prior_weight / (window.linear_m * window.linear_m);
      bp.prior_rotation_weight = window.prior_weight / (aw * aw);
      bp.prior_pose = T_ref_sens_guess;
    }
    bnb_.match(pyramid_, nullptr, r, T_ref_grid_, sens_, no_weights_, T_ref_sens_guess.yaw - aw, T_ref_sens_guess.yaw + aw, region,
               bp, bb_);
    res.rotations = bb_.rotations;
    res.angular_step_rad = bb_.angular_step_rad;
    res.nodes_scored = bb_.nodes_scored;
    if (!bb_.found) return fail_(res, "no pose in the window scores min_score");
    res.found = true;
    res.reason = "found";
    res.T_ref_sens = refine_(bb_.T_map_base, bb_.angular_step_rad, T_ref_sens_guess, bp.prior_translation_weight, bp.prior_rotation_weight);
    res.score = bb_.score;
    return true;
  }

  /// The score of sensor points (sensor frame) at any pose on the grid: their mean hit value (of
  /// the cell each falls in; 0 off the grid) — the search's own measure, so answers of different
  /// matchers can be compared on one scale. 0 without a grid or points.
  double score(const Eigen::Vector2d* sens, std::size_t count, const Pose2d& T_ref_sens) const {
    if (!ready_ || count == 0) return 0.0;
    const double inv = 1.0 / params_.resolution_m;
    std::uint64_t sum = 0;
    for (std::size_t i = 0; i < count; ++i) {
      const Eigen::Vector2d q = T_ref_sens * sens[i];
      const int ix = floor_index<int>((q.x() - T_ref_grid_.x) * inv), iy = floor_index<int>((q.y() - T_ref_grid_.y) * inv);
      if (ix >= 0 && iy >= 0 && ix < width_ && iy < height_) sum += bytes_[std::size_t(iy) * std::size_t(width_) + std::size_t(ix)];
    }
    return double(sum) / (255.0 * double(count));
  }

 private:
  static bool fail_(CorrelativeScanMatchResult& res, const char* why) {
    res.found = false;
    res.reason = why;
    return false;
  }

  // Mean hit value of the kept sensor points at T, bilinear between cell centres (smooth in the
  // pose, so the lattice answer can be refined below a cell), less the window's prior penalty.
  double smooth_score_(const Pose2d& T, const Pose2d& guess, double wt, double wr) const {
    const double inv = 1.0 / params_.resolution_m;
    const double c = std::cos(T.yaw), s = std::sin(T.yaw);
    double sum = 0;
    for (const Eigen::Vector2d& p : sens_) {
      const double u = (c * p.x() - s * p.y() + T.x - T_ref_grid_.x) * inv - 0.5;
      const double v = (s * p.x() + c * p.y() + T.y - T_ref_grid_.y) * inv - 0.5;
      const int x0 = floor_index<int>(u), y0 = floor_index<int>(v);
      if (x0 < 0 || y0 < 0 || x0 + 1 >= width_ || y0 + 1 >= height_) continue;
      const double a = u - x0, b = v - y0;
      const std::uint8_t* row = bytes_.data() + std::size_t(y0) * std::size_t(width_) + std::size_t(x0);
      sum += (1 - b) * ((1 - a) * row[0] + a * row[1]) + b * ((1 - a) * row[width_] + a * row[width_ + 1]);
    }
    const double dyaw = angle_diff(T.yaw, guess.yaw);
    return sum / (255.0 * double(sens_.size())) - wt * ((T.x - guess.x) * (T.x - guess.x) + (T.y - guess.y) * (T.y - guess.y)) -
           wr * dyaw * dyaw;
  }

  // Below the lattice: a pattern search on smooth_score_ from the lattice answer, steps from half
  // a cell and half a rotation step, halved twice (to 1/8 cell).
  Pose2d refine_(const Pose2d& start, double yaw_step, const Pose2d& guess, double wt, double wr) const {
    Pose2d best = start;
    double best_s = smooth_score_(best, guess, wt, wr);
    double dt = 0.5 * params_.resolution_m, dr = 0.5 * yaw_step;
    for (int level = 0; level < 3; ++level, dt *= 0.5, dr *= 0.5) {
      for (int it = 0; it < 3; ++it) {  // move while a neighbour is better
        const Pose2d centre = best;
        for (int k = -1; k <= 1; ++k)
          for (int j = -1; j <= 1; ++j)
            for (int i = -1; i <= 1; ++i) {
              if (i == 0 && j == 0 && k == 0) continue;
              const Pose2d cand(centre.x + i * dt, centre.y + j * dt, centre.yaw + k * dr);
              const double sc = smooth_score_(cand, guess, wt, wr);
              if (sc > best_s) best_s = sc, best = cand;
            }
        if (best.x == centre.x && best.y == centre.y && best.yaw == centre.yaw) break;
      }
    }
    return best;
  }

  // bytes_ ← round(255 · exp(−d²/2σ²)), d = the exact distance from each cell centre to the
  // nearest reference point; drawn point by point over the cells within 3σ (0 beyond).
  void draw_grid_() {
    const double r = params_.resolution_m, sig = params_.sigma_m;
    const int w = width_, h = height_;
    const std::size_t n = std::size_t(w) * std::size_t(h);
    if (bytes_.capacity() < n) bytes_.reserve(n + n / 4);  // headroom: the next references are alike
    bytes_.assign(n, 0);
    const int reach = int(std::ceil(3.0 * sig / r));
    const double cut2 = 9.0 * sig * sig, k = 1.0 / (2.0 * sig * sig);
    for (const Eigen::Vector2d& p : ref_) {
      const double gx = (p.x() - T_ref_grid_.x) / r - 0.5, gy = (p.y() - T_ref_grid_.y) / r - 0.5;  // in cell-centre units
      const int cx = int(std::lround(gx)), cy = int(std::lround(gy));
      for (int iy = std::max(0, cy - reach); iy <= std::min(h - 1, cy + reach); ++iy) {
        const double dy = (iy - gy) * r;
        std::uint8_t* row = bytes_.data() + std::size_t(iy) * std::size_t(w);
        for (int ix = std::max(0, cx - reach); ix <= std::min(w - 1, cx + reach); ++ix) {
          const double dx = (ix - gx) * r, d2 = dx * dx + dy * dy;
          if (d2 > cut2) continue;
          const std::uint8_t v = std::uint8_t(std::lround(255.0 * std::exp(-d2 * k)));
          if (v > row[ix]) row[ix] = v;
        }
      }
    }
  }

  CorrelativeScanMatcherParams params_;
  bool ready_ = false;
  Pose2d T_ref_grid_;
  int width_ = 0, height_ = 0, pyramid_levels_ = 0;
  std::vector<Eigen::Vector2d> ref_, sens_;
  std::vector<std::uint8_t> bytes_;
  std::vector<std::uint16_t> no_weights_;
  LikelihoodPyramid pyramid_;
  BranchAndBoundMatcher bnb_;
  BranchAndBoundResult bb_;
};

}  // namespace lidarloc
