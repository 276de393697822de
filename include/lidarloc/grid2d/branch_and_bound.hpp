#pragma once
/// @file
/// BranchAndBoundMatcher — exhaustive correlative scan-to-map search over a window of robot
/// positions × a yaw range, made fast by branch and bound over the max-pooled pyramid (Hess,
/// Kohler, Rapp & Andor, "Real-Time Loop Closure in 2D LIDAR SLAM", ICRA 2016, §V; Cartographer's
/// fast correlative scan matcher). Learned from the paper; the code is lidarloc's own.
///
/// The search lattice: the robot base on cell centres of the pyramid's grid (translation step =
/// one cell) and yaws yaw_min + k·δθ, with δθ = acos(1 − r²/(2 d²)) (paper eq. (7); r = cell size,
/// d = the `step_range_quantile` quantile of the end point ranges) unless given. For each
/// rotation the end points are discretised once; a node at level h covers 2^h × 2^h positions and
/// its score on pyramid level h bounds every pose below it, so a node whose bound cannot beat the
/// best leaf found so far is never expanded. The result is the best-scoring lattice pose in the
/// region (exactly — test_branch_and_bound compares with brute force), or none scoring at least
/// `min_score`.
///
/// Score: Σ_k w_k·q_k / (255·Σ_k w_k), q_k = level-0 quantised hit value of end point k ∈ [0, 1].
/// Region: the translation window, optionally intersected with an ellipse (3σ prior) and minus an
/// ellipse or a box (the already searched part, for the spiral rings); an `allowed` mask pyramid
/// (valid robot positions: free, clear of obstacles) prunes whole blocks and filters leaves.
///
/// Frames: points in the robot base frame; poses T_map_base; cells are the pyramid grid's cells.
/// Heap: buffers grow with rotations × points and are reused by later calls of the same size.
/// Thread safety: one matcher per thread (it owns its scratch buffers).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/grid_index.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/grid2d/likelihood_pyramid.hpp"

namespace lidarloc {

/// Inclusive box of cell indices.
struct CellBox {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
  bool empty() const { return x1 < x0 || y1 < y0; }
  bool contains(int x, int y) const { return x >= x0 && x <= x1 && y >= y0 && y <= y1; }
  /// Whether [bx0, bx1] × [by0, by1] lies entirely inside this box.
  bool contains_box(int bx0, int by0, int bx1, int by1) const {
    return bx0 >= x0 && bx1 <= x1 && by0 >= y0 && by1 <= y1;
  }
  CellBox intersect(const CellBox& o) const {
    return {std::max(x0, o.x0), std::max(y0, o.y0), std::min(x1, o.x1), std::min(y1, o.y1)};
  }
};

/// {c : (c − μ)ᵀ A (c − μ) ≤ 1} over cell-centre coordinates (cell units; cell i's centre is i + ½).
struct CellEllipse {
  double cx = 0, cy = 0;
  double a11 = 1, a12 = 0, a22 = 1;  ///< A = Σ⁻¹ / k², cells⁻²
  double half_x = 0, half_y = 0;     ///< half extents of the bounding box, cells

  /// The k-sigma ellipse of a Gaussian with mean and covariance in cell units. A singular
  /// covariance is regularised by `min_var` (cells²).
  static CellEllipse from_covariance(const Eigen::Vector2d& mean, Eigen::Matrix2d cov, double k,
                                     double min_var = 0.25) {
    cov(0, 0) = std::max(cov(0, 0), min_var);
    cov(1, 1) = std::max(cov(1, 1), min_var);
    double det = cov.determinant();
    if (!(det > 1e-12 * cov(0, 0) * cov(1, 1))) {  // nearly degenerate: drop the correlation
      cov(0, 1) = cov(1, 0) = 0;
      det = cov(0, 0) * cov(1, 1);
    }
    CellEllipse e;
    e.cx = mean.x();
    e.cy = mean.y();
    const double s = 1.0 / (k * k * det);
    e.a11 = cov(1, 1) * s;
    e.a12 = -cov(0, 1) * s;
    e.a22 = cov(0, 0) * s;
    e.half_x = k * std::sqrt(cov(0, 0));
    e.half_y = k * std::sqrt(cov(1, 1));
    return e;
  }

  bool contains(double x, double y) const {
    const double dx = x - cx, dy = y - cy;
    return a11 * dx * dx + 2 * a12 * dx * dy + a22 * dy * dy <= 1.0 + 1e-12;
  }
  /// The bounding box of the cells whose centres may lie inside.
  CellBox bounding_box() const {
    return {floor_index<int>(cx - half_x - 0.5), floor_index<int>(cy - half_y - 0.5), ceil_index<int>(cx + half_x - 0.5),
            ceil_index<int>(cy + half_y - 0.5)};
  }
};

/// The set of robot cells searched: window ∩ include_ellipse \ (exclude_ellipse ∪ exclude_box).
struct SearchRegion {
  CellBox window;
  bool use_include_ellipse = false;
  CellEllipse include_ellipse;
  bool use_exclude_ellipse = false;
  CellEllipse exclude_ellipse;
  bool use_exclude_box = false;
  CellBox exclude_box;

  /// Exact membership of the robot cell (ix, iy).
  bool accepts(int ix, int iy) const {
    if (!window.contains(ix, iy)) return false;
    const double x = ix + 0.5, y = iy + 0.5;
    if (use_include_ellipse && !include_ellipse.contains(x, y)) return false;
    if (use_exclude_ellipse && exclude_ellipse.contains(x, y)) return false;
    if (use_exclude_box && exclude_box.contains(ix, iy)) return false;
    return true;
  }

  /// False only when no cell of the block [x0, x0+size) × [y0, y0+size) can be accepted.
  bool may_contain(int x0, int y0, int size) const {
    const int x1 = x0 + size - 1, y1 = y0 + size - 1;
    if (x1 < window.x0 || y1 < window.y0 || x0 > window.x1 || y0 > window.y1) return false;
    if (use_include_ellipse) {
      const CellBox b = include_ellipse.bounding_box();
      if (x1 < b.x0 || y1 < b.y0 || x0 > b.x1 || y0 > b.y1) return false;
    }
    if (use_exclude_box && exclude_box.contains_box(x0, y0, x1, y1)) return false;
    if (use_exclude_ellipse) {  // convex: the block is inside when its four corner centres are
      const double ax = x0 + 0.5, ay = y0 + 0.5, bx = x1 + 0.5, by = y1 + 0.5;
      if (exclude_ellipse.contains(ax, ay) && exclude_ellipse.contains(bx, ay) && exclude_ellipse.contains(ax, by) &&
          exclude_ellipse.contains(bx, by))
        return false;
    }
    return true;
  }
};

struct BranchAndBoundParams {
  double min_score = 0.5;            ///< [0, 1]: poses scoring less are never returned (and prune)
  double angular_step_rad = 0.0;     ///< rad; 0 = automatic from the cell size and point ranges
  double step_range_quantile = 0.9;  ///< quantile of the point ranges used for the automatic step
  int max_rotations = 4096;          ///< upper bound on the rotations searched (the step grows)
  /// Return up to this many distinct local optima (best first); pruning then uses the worst of
  /// them, so results 2… are exact too. 1 = the single best pose.
  int max_results = 1;
  int min_separation_cells = 10;     ///< results closer than this (cells, Chebyshev) …
  int min_separation_rotations = 8;  ///< … and this many rotation steps are the same optimum
  /// Optional prior (off when both weights are 0, the default): a pose's score is reduced by
  /// prior_translation_weight·|t − t_prior|² + prior_rotation_weight·(yaw − yaw_prior)² (score
  /// units, i.e. fractions of a perfect score; m⁻², rad⁻²; t, yaw of the base in the map frame),
  /// so that among near-equal fits the one nearest the prior wins (Cartographer's real-time
  /// correlative matcher weights its candidates likewise). Bounds stay exact: a node is bounded
  /// with the smallest penalty over its block.
  double prior_translation_weight = 0.0;
  double prior_rotation_weight = 0.0;
  Pose2d prior_pose;                  ///< T_map_base of the prior

  Status validate() const {
    if (!(min_score >= 0 && min_score <= 1))
      return {ErrorCode::invalid_argument, "BranchAndBoundParams.min_score must be in [0, 1]"};
    if (!(angular_step_rad >= 0) || !std::isfinite(angular_step_rad))
      return {ErrorCode::invalid_argument, "BranchAndBoundParams.angular_step_rad must be >= 0"};
    if (!(step_range_quantile > 0 && step_range_quantile <= 1))
      return {ErrorCode::invalid_argument, "BranchAndBoundParams.step_range_quantile must be in (0, 1]"};
    if (max_rotations < 1) return {ErrorCode::invalid_argument, "BranchAndBoundParams.max_rotations must be >= 1"};
    if (max_results < 1 || max_results > 64)
      return {ErrorCode::invalid_argument, "BranchAndBoundParams.max_results must be in [1, 64]"};
    if (min_separation_cells < 0 || min_separation_rotations < 0)
      return {ErrorCode::invalid_argument, "BranchAndBoundParams.min_separation_* must be >= 0"};
    if (!(prior_translation_weight >= 0) || !std::isfinite(prior_translation_weight) || !(prior_rotation_weight >= 0) ||
        !std::isfinite(prior_rotation_weight) || !prior_pose.is_finite())
      return {ErrorCode::invalid_argument, "BranchAndBoundParams.prior_* must be finite, the weights >= 0"};
    return {};
  }
};

struct BranchAndBoundCandidate {
  Pose2d T_map_base;          ///< lattice pose
  double score = 0.0;         ///< [0, 1]
  int cell_x = 0, cell_y = 0; ///< robot cell
  int rotation = 0;           ///< rotation index
};

struct BranchAndBoundResult {
  bool found = false;
  Pose2d T_map_base;          ///< best lattice pose (when found)
  double score = 0.0;         ///< its score, [0, 1]
  int cell_x = 0, cell_y = 0; ///< its robot cell
  /// The distinct optima, best first (size ≤ max_results; [0] is the best pose above). Its
  /// capacity is kept when the result object is reused.
  std::vector<BranchAndBoundCandidate> candidates;
  double angular_step_rad = 0.0;
  std::size_t rotations = 0;       ///< yaws searched
  std::size_t top_candidates = 0;  ///< nodes scored on the coarsest level
  std::size_t nodes_scored = 0;    ///< all nodes scored (every level, leaves included)
  std::size_t leaves_scored = 0;   ///< level-0 poses scored
  int top_level = 0;
};

class BranchAndBoundMatcher {
 public:
  /// Searches `region` (robot cells of the pyramid grid) × yaws [yaw_min, yaw_max] (map frame,
  /// rad; a range ≥ 2π − step is the full circle) for the best pose of `points_base`.
  /// `weights` is empty (all 1) or one positive integer weight per point. `allowed`, when not null,
  /// is a 0/1 pyramid over the same grid with at least as many levels: robot cells with 0 are
  /// never returned. `T_map_grid` and `resolution` describe the pyramid's grid.
  /// The result goes to `res` (its candidate vector's capacity is reused); returns res.found.
  template <typename Scalar>
  bool match(const LikelihoodPyramid& scores, const LikelihoodPyramid* allowed, double resolution,
             const Pose2d& T_map_grid, const std::vector<Eigen::Matrix<Scalar, 2, 1>>& points_base,
             const std::vector<std::uint16_t>& weights, double yaw_min, double yaw_max, const SearchRegion& region,
             const BranchAndBoundParams& params, BranchAndBoundResult& res) {
    std::vector<BranchAndBoundCandidate> keep = std::move(res.candidates);
    res = BranchAndBoundResult{};
    res.candidates = std::move(keep);
    res.candidates.clear();
    LIDARLOC_ASSERT(weights.empty() || weights.size() == points_base.size(), "BranchAndBound: weights size");
    LIDARLOC_ASSERT(allowed == nullptr || allowed->levels() >= scores.levels(), "BranchAndBound: allowed levels");
    if (points_base.empty() || scores.levels() == 0 || region.window.empty() || !(yaw_max >= yaw_min)) return false;
    scores_ = &scores;
    allowed_ = allowed;
    region_ = &region;
    width_ = scores.width();
    height_ = scores.height();
    n_ = points_base.size();
    stats_ = &res;

    // Rotation step (eq. (7) of Hess et al.): the chosen range quantile moves ≤ one cell per step.
    ranges_.resize(n_);
    for (std::size_t k = 0; k < n_; ++k) ranges_[k] = double(points_base[k].norm());
    const std::size_t qi = std::min(n_ - 1, std::size_t(params.step_range_quantile * double(n_ - 1) + 0.5));
    std::nth_element(ranges_.begin(), ranges_.begin() + std::ptrdiff_t(qi), ranges_.end());
    const double d = std::max(ranges_[qi], resolution);
    double step = params.angular_step_rad > 0
                      ? params.angular_step_rad
                      : std::acos(std::max(-1.0, 1.0 - resolution * resolution / (2.0 * d * d)));
    const double span = yaw_max - yaw_min;
    const double two_pi = 2.0 * pi_v<double>;
    const bool full_circle = span >= two_pi - step;
    // Rotation count, capped at max_rotations before the conversion: absurd ranges (a scan with
    // range_max 1e30) make the step underflow to 0 and the quotient infinite.
    const double max_rot = double(params.max_rotations);
    std::size_t n_rot;
    if (full_circle) {
      n_rot = std::size_t(std::min(max_rot, std::ceil(two_pi / step)));
      step = two_pi / double(n_rot);
    } else {
      n_rot = std::size_t(std::min(max_rot, std::ceil(span / step) + 1));
      step = n_rot > 1 ? span / double(n_rot - 1) : 0.0;
    }
    res.angular_step_rad = step;
    res.rotations = n_rot;
    yaw0_ = yaw_min;
    step_ = step;

    // Weights and the integer score threshold.
    wts_.resize(n_);
    std::uint64_t wsum = 0;
    for (std::size_t k = 0; k < n_; ++k) {
      wts_[k] = weights.empty() ? 1u : std::max<std::uint32_t>(1u, weights[k]);
      wsum += wts_[k];
    }
    norm_ = 1.0 / (255.0 * double(wsum));
    // The prior in the integer score units, in cell coordinates of the grid.
    prior_ = params.prior_translation_weight > 0 || params.prior_rotation_weight > 0;
    if (prior_) {
      const double units = 255.0 * double(wsum);
      const Pose2d T_grid_prior = T_map_grid.inverse() * params.prior_pose;
      prior_cx_ = T_grid_prior.x / resolution - 0.5;  // robot cell i's centre is (i + ½)·resolution
      prior_cy_ = T_grid_prior.y / resolution - 0.5;
      prior_t_ = params.prior_translation_weight * resolution * resolution * units;  // per cell²
      prior_r_ = params.prior_rotation_weight * units;
      prior_yaw_ = params.prior_pose.yaw;
    }
    const std::uint64_t min_int = std::uint64_t(std::ceil(params.min_score * 255.0 * double(wsum) - 1e-9));

    // Levels: the coarsest whose blocks are not much larger than the window.
    const int wmax = std::max(region.window.x1 - region.window.x0 + 1, region.window.y1 - region.window.y0 + 1);
    int top = 0;
    while (top + 1 < scores.levels() && (1 << top) < wmax) ++top;
    res.top_level = top;
    discretise(points_base, T_map_grid, resolution, n_rot, top);

    // Coarsest candidates: blocks of 2^top cells tiling the window, every rotation.
    const int size = 1 << top;
    top_.clear();
    for (std::size_t r = 0; r < n_rot; ++r)
      for (int y = region.window.y0; y <= region.window.y1; y += size)
        for (int x = region.window.x0; x <= region.window.x1; x += size) {
          if (!node_possible(x, y, top)) continue;
          const std::uint64_t s = score(top, r, x, y);
          if (s >= min_int) top_.push_back({s, x, y, std::uint32_t(r)});
        }
    res.top_candidates = top_.size();
    std::sort(top_.begin(), top_.end(), better);

    min_int_ = std::max<std::uint64_t>(min_int, 1);
    need_ = min_int_;
    max_results_ = std::size_t(params.max_results);
    sep_cells_ = params.min_separation_cells;
    sep_rot_ = params.min_separation_rotations;
    full_circle_ = full_circle;
    best_.clear();
    best_.reserve(max_results_ + 1);
    for (const Node& c : top_) {
      if (c.score < need_) break;
      descend(c, top);
    }
    for (const Node& b : best_) {
      BranchAndBoundCandidate c;
      c.score = double(b.score) * norm_;
      c.cell_x = b.x;
      c.cell_y = b.y;
      c.rotation = int(b.rot);
      const double yaw_grid = yaw0_ + double(b.rot) * step_ - T_map_grid.yaw;
      const Pose2d T_grid_base((b.x + 0.5) * resolution, (b.y + 0.5) * resolution, yaw_grid);
      c.T_map_base = T_map_grid * T_grid_base;
      res.candidates.push_back(c);
    }
    if (!res.candidates.empty()) {
      res.found = true;
      res.score = res.candidates[0].score;
      res.cell_x = res.candidates[0].cell_x;
      res.cell_y = res.candidates[0].cell_y;
      res.T_map_base = res.candidates[0].T_map_base;
    }
    stats_ = nullptr;
    return res.found;
  }

 private:
  struct Node {
    std::uint64_t score;
    int x, y;
    std::uint32_t rot;
  };

  /// Higher score first; ties broken by position so that every platform visits the same order.
  static bool better(const Node& a, const Node& b) {
    if (a.score != b.score) return a.score > b.score;
    if (a.rot != b.rot) return a.rot < b.rot;
    if (a.y != b.y) return a.y < b.y;
    return a.x < b.x;
  }

  template <typename Scalar>
  void discretise(const std::vector<Eigen::Matrix<Scalar, 2, 1>>& pts, const Pose2d& T_map_grid, double res,
                  std::size_t n_rot, int top) {
    const std::size_t L = std::size_t(top) + 1;
    ox_.resize(n_rot * n_);
    oy_.resize(n_rot * n_);
    flat_.resize(L * n_rot * n_);
    bbox_.resize(n_rot);
    const double inv_res = 1.0 / res;
    for (std::size_t r = 0; r < n_rot; ++r) {
      // Grid-frame yaw of the base; the base sits on a cell centre, so an end point's cell is the
      // robot cell plus floor(½ + R·p / res).
      const double yaw_grid = yaw0_ + double(r) * step_ - T_map_grid.yaw;
      const double c = std::cos(yaw_grid), s = std::sin(yaw_grid);
      CellBox b{1 << 30, 1 << 30, -(1 << 30), -(1 << 30)};
      for (std::size_t k = 0; k < n_; ++k) {
        const double px = double(pts[k].x()), py = double(pts[k].y());
        const int ix = floor_index<int>(0.5 + (c * px - s * py) * inv_res);
        const int iy = floor_index<int>(0.5 + (s * px + c * py) * inv_res);
        ox_[r * n_ + k] = ix;
        oy_[r * n_ + k] = iy;
        b.x0 = std::min(b.x0, ix);
        b.y0 = std::min(b.y0, iy);
        b.x1 = std::max(b.x1, ix);
        b.y1 = std::max(b.y1, iy);
      }
      bbox_[r] = b;
      for (std::size_t h = 0; h < L; ++h) {
        const int stride = scores_->level(int(h)).stride;
        std::ptrdiff_t* f = flat_.data() + (h * n_rot + r) * n_;
        for (std::size_t k = 0; k < n_; ++k)
          f[k] = std::ptrdiff_t(oy_[r * n_ + k]) * stride + ox_[r * n_ + k];
      }
    }
    n_rot_ = n_rot;
  }

  /// Σ_k w_k · level_h(cell_k + (x, y)) for rotation r: the score of (x, y, r) at level 0, an
  /// upper bound for the block of poses [x, x+2^h) × [y, y+2^h) at level h.
  std::uint64_t score(int h, std::size_t r, int x, int y) {
    ++stats_->nodes_scored;
    if (h == 0) ++stats_->leaves_scored;
    const LikelihoodPyramid::Level& lv = scores_->level(h);
    const CellBox& b = bbox_[r];
    std::uint64_t sum = 0;
    if (x + b.x0 >= -lv.pad && y + b.y0 >= -lv.pad && x + b.x1 < width_ && y + b.y1 < height_) {
      const std::uint8_t* base = lv.cells.data() + std::ptrdiff_t(y + lv.pad) * lv.stride + (x + lv.pad);
      const std::ptrdiff_t* f = flat_.data() + (std::size_t(h) * n_rot_ + r) * n_;
      for (std::size_t k = 0; k < n_; ++k) sum += std::uint64_t(wts_[k]) * base[f[k]];
    } else {  // some end points fall off the grid: they score 0
      const int* ox = ox_.data() + r * n_;
      const int* oy = oy_.data() + r * n_;
      for (std::size_t k = 0; k < n_; ++k) sum += std::uint64_t(wts_[k]) * lv.value(x + ox[k], y + oy[k]);
    }
    if (prior_) {
      const std::uint64_t pen = prior_penalty_(h, r, x, y);
      sum = sum > pen ? sum - pen : 0;
    }
    return sum;
  }

  // The smallest prior penalty over the block [x, x+2^h) × [y, y+2^h) at rotation r, floored
  // to an integer (a leaf's own penalty floored is never below it: the bound stays exact).
  std::uint64_t prior_penalty_(int h, std::size_t r, int x, int y) const {
    const double size = double((1 << h) - 1);
    const double dx = prior_cx_ < x ? x - prior_cx_ : prior_cx_ > x + size ? prior_cx_ - (x + size) : 0.0;
    const double dy = prior_cy_ < y ? y - prior_cy_ : prior_cy_ > y + size ? prior_cy_ - (y + size) : 0.0;
    const double dyaw = angle_diff(yaw0_ + double(r) * step_, prior_yaw_);
    const double pen = prior_t_ * (dx * dx + dy * dy) + prior_r_ * dyaw * dyaw;
    return pen < 1.8e19 ? std::uint64_t(pen) : std::uint64_t(1.8e19);
  }

  bool node_possible(int x, int y, int h) const {
    const int size = 1 << h;
    if (h == 0) {
      if (!region_->accepts(x, y)) return false;
    } else if (!region_->may_contain(x, y, size)) {
      return false;
    }
    return allowed_ == nullptr || allowed_->level(h).value(x, y) != 0;
  }

  bool same_optimum(const Node& a, const Node& b) const {
    if (std::abs(a.x - b.x) > sep_cells_ || std::abs(a.y - b.y) > sep_cells_) return false;
    long dr = std::labs(long(a.rot) - long(b.rot));
    if (full_circle_) dr = std::min<long>(dr, long(n_rot_) - dr);
    return dr <= sep_rot_;
  }

  /// A leaf that reached here scores ≥ need_: insert it among the best distinct optima.
  void offer(const Node& c) {
    for (std::size_t i = 0; i < best_.size(); ++i) {
      if (!same_optimum(best_[i], c)) continue;
      if (!better(c, best_[i])) return;  // a better pose of the same optimum is already kept
      best_.erase(best_.begin() + std::ptrdiff_t(i));
      break;
    }
    auto it = std::lower_bound(best_.begin(), best_.end(), c, better);
    best_.insert(it, c);
    if (best_.size() > max_results_) best_.pop_back();
    // Prune with the worst kept optimum once the list is full (strictly better needed).
    need_ = best_.size() == max_results_ ? best_.back().score + 1 : min_int_;
  }

  void descend(const Node& c, int h) {
    if (h == 0) {
      offer(c);
      return;
    }
    Node kids[4];
    int nk = 0;
    const int half = 1 << (h - 1);
    for (int dy : {0, half})
      for (int dx : {0, half}) {
        const int x = c.x + dx, y = c.y + dy;
        if (x > region_->window.x1 || y > region_->window.y1) continue;
        if (!node_possible(x, y, h - 1)) continue;
        const std::uint64_t s = score(h - 1, c.rot, x, y);
        if (s >= need_) kids[nk++] = {s, x, y, c.rot};
      }
    for (int i = 1; i < nk; ++i)  // insertion sort of ≤ 4 children (std::sort trips g++'s -Warray-bounds)
      for (int j = i; j > 0 && better(kids[j], kids[j - 1]); --j) std::swap(kids[j], kids[j - 1]);
    for (int i = 0; i < nk; ++i) {
      if (kids[i].score < need_) break;
      descend(kids[i], h - 1);
    }
  }

  const LikelihoodPyramid* scores_ = nullptr;
  const LikelihoodPyramid* allowed_ = nullptr;
  const SearchRegion* region_ = nullptr;
  BranchAndBoundResult* stats_ = nullptr;
  int width_ = 0, height_ = 0;
  std::size_t n_ = 0, n_rot_ = 0;
  double yaw0_ = 0, step_ = 0, norm_ = 0;
  std::vector<double> ranges_;
  std::vector<std::uint32_t> wts_;
  std::vector<int> ox_, oy_;
  std::vector<std::ptrdiff_t> flat_;
  std::vector<CellBox> bbox_;
  std::vector<Node> top_;
  std::vector<Node> best_;  // distinct optima, best first
  std::uint64_t need_ = 1, min_int_ = 1;
  std::size_t max_results_ = 1;
  int sep_cells_ = 0, sep_rot_ = 0;
  bool full_circle_ = false;
  bool prior_ = false;
  double prior_cx_ = 0, prior_cy_ = 0, prior_yaw_ = 0, prior_t_ = 0, prior_r_ = 0;
};

}  // namespace lidarloc
