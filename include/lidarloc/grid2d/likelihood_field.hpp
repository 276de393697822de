#pragma once
/// @file
/// LikelihoodField — the likelihood-field sensor model of an occupancy map (Thrun, Burgard & Fox,
/// "Probabilistic Robotics" §6.4; the model AMCL calls `likelihood_field`), computed once per map.
///
/// For each cell: d = the exact Euclidean distance (m) from the cell centre to the nearest
/// occupied (surface) cell centre (distance_transform.hpp), capped at `max_distance_m`, and the "hit"
/// value h = exp(−d² / 2σ_hit²) ∈ (0, 1]. A beam end point z_i at pose x has the mixture
/// likelihood p(z_i | x, m) = z_hit·h + z_rand / range_max, and a scan p(z | x, m) = Π_i p(z_i|x,m)
/// (paper 001 eq. (10)); `log_likelihood` sums its logarithm. The search uses the normalised
/// `mean_hit` score (1 = every end point on an occupied cell): it is monotone in each h, so the
/// max-pooled pyramid bounds it (likelihood_pyramid.hpp). End points outside the grid score h = 0.
///
/// Frames: points are given in the robot base frame, poses are T_map_base (map frame, REP-103).
/// Owns its arrays (two floats per cell); independent of the grid's lifetime once built.
/// Heap: at build only. Thread safety: const member functions are safe concurrently.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/grid_index.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/grid2d/distance_transform.hpp"
#include "lidarloc/core/occupancy_grid.hpp"

namespace lidarloc {

struct LikelihoodFieldParams {
  double sigma_hit_m = 0.10;     ///< m, Gaussian fall-off of the hit value (AMCL's laser_sigma_hit)
  double max_distance_m = 1.0;   ///< m, distances are capped here (AMCL's laser_likelihood_max_dist)
  double z_hit = 0.95;           ///< weight of the hit term of the mixture
  double z_rand = 0.05;          ///< weight of the uniform random-measurement term
  double range_max_m = 30.0;     ///< m, support of the uniform term (density z_rand / range_max)
  /// Distances to the obstacle *surfaces* only: occupied cells with a free 8-neighbour. Maps with
  /// thick walls or filled obstacles (e.g. CMU Wean Hall) otherwise score end points anywhere
  /// inside the black band as hits, a scan can slide into the wall; a laser only ever sees
  /// surfaces. Thin (1–2 cell) walls are all surface, so those maps are unaffected.
  bool surface_only = true;

  Status validate() const {
    if (!(sigma_hit_m > 0) || !std::isfinite(sigma_hit_m))
      return {ErrorCode::invalid_argument, "LikelihoodFieldParams.sigma_hit_m must be > 0"};
    if (!(max_distance_m > 0) || !std::isfinite(max_distance_m))
      return {ErrorCode::invalid_argument, "LikelihoodFieldParams.max_distance_m must be > 0"};
    if (!(z_hit >= 0) || !(z_rand >= 0) || !(z_hit + z_rand > 0))
      return {ErrorCode::invalid_argument, "LikelihoodFieldParams.z_hit/z_rand must be >= 0, not both 0"};
    if (!(range_max_m > 0) || !std::isfinite(range_max_m))
      return {ErrorCode::invalid_argument, "LikelihoodFieldParams.range_max_m must be > 0"};
    return {};
  }
};

class LikelihoodField {
 public:
  LikelihoodField() = default;

  /// Computes the distance and hit fields of `grid`. Fails on invalid parameters or an empty grid;
  /// a grid without any occupied cell is valid (every distance is the cap).
  Status build(const OccupancyGrid& grid, const LikelihoodFieldParams& params) {
    if (Status s = params.validate(); !s.ok()) return s;
    if (grid.empty()) return {ErrorCode::empty_input, "LikelihoodField: the occupancy grid is empty"};
    params_ = params;
    width_ = grid.width();
    height_ = grid.height();
    resolution_ = grid.resolution();
    T_map_grid_ = grid.T_map_grid();
    T_grid_map_ = grid.T_grid_map();
    const std::size_t n = grid.cell_count();
    std::vector<std::uint8_t> sites(n);
    for (int iy = 0; iy < height_; ++iy)
      for (int ix = 0; ix < width_; ++ix) {
        if (grid.state(ix, iy) != CellState::occupied) continue;
        bool site = !params.surface_only;
        for (int dy = -1; dy <= 1 && !site; ++dy)
          for (int dx = -1; dx <= 1 && !site; ++dx) site = grid.state_or_unknown(ix + dx, iy + dy) == CellState::free;
        sites[grid.index(ix, iy)] = site ? 1 : 0;
      }
    DistanceTransform dt;
    dt.squared(sites.data(), width_, height_, distance_);
    const double inv_two_sigma2 = 1.0 / (2.0 * params.sigma_hit_m * params.sigma_hit_m);
    hit_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double d = std::min(std::sqrt(double(distance_[i])) * resolution_, params.max_distance_m);
      distance_[i] = float(d);
      hit_[i] = float(std::exp(-d * d * inv_two_sigma2));
    }
    return {};
  }

  bool empty() const { return hit_.empty(); }
  int width() const { return width_; }
  int height() const { return height_; }
  double resolution() const { return resolution_; }
  const Pose2d& T_map_grid() const { return T_map_grid_; }
  const Pose2d& T_grid_map() const { return T_grid_map_; }
  const LikelihoodFieldParams& params() const { return params_; }
  bool in_bounds(int ix, int iy) const { return ix >= 0 && iy >= 0 && ix < width_ && iy < height_; }

  /// Capped distance (m) from a cell to the nearest occupied cell; the cap outside the grid.
  float distance_m(int ix, int iy) const {
    return in_bounds(ix, iy) ? distance_[std::size_t(iy) * width_ + ix] : float(params_.max_distance_m);
  }
  /// Hit value exp(−d²/2σ²) of a cell; 0 outside the grid.
  float hit(int ix, int iy) const { return in_bounds(ix, iy) ? hit_[std::size_t(iy) * width_ + ix] : 0.f; }
  /// Row-major hit values (row 0 = bottom).
  const std::vector<float>& hits() const { return hit_; }
  const std::vector<float>& distances() const { return distance_; }

  /// Mixture likelihood p(z_i | x, m) of an end point with hit value h.
  double point_likelihood(double h) const { return params_.z_hit * h + params_.z_rand / params_.range_max_m; }

  /// Cell of a map-frame point (floor; may be out of bounds).
  template <typename Scalar>
  Eigen::Vector2i cell_of(const Eigen::Matrix<Scalar, 2, 1>& p_map) const {
    const Eigen::Vector2d g = T_grid_map_ * p_map.template cast<double>();
    return {floor_index<int>(g.x() / resolution_), floor_index<int>(g.y() / resolution_)};
  }

  /// Hit value of the cell containing a map-frame point.
  template <typename Scalar>
  float hit_at(const Eigen::Matrix<Scalar, 2, 1>& p_map) const {
    const Eigen::Vector2i c = cell_of(p_map);
    return hit(c.x(), c.y());
  }

  /// Bilinear interpolation of the hit values between cell centres at a map-frame point, and its
  /// gradient with respect to the map-frame point (1/m) — the smoothed field that Gauss–Newton
  /// refinement descends. Outside the grid the field is 0 with zero gradient.
  template <typename Scalar>
  Scalar interpolate(const Eigen::Matrix<Scalar, 2, 1>& p_map, Eigen::Matrix<Scalar, 2, 1>* grad_map) const {
    const Eigen::Vector2d g = T_grid_map_ * p_map.template cast<double>();
    const double u = g.x() / resolution_ - 0.5, v = g.y() / resolution_ - 0.5;
    const double fu = std::floor(u), fv = std::floor(v);
    const int x0 = floor_index<int>(u), y0 = floor_index<int>(v);  // (saturated: far points are off the grid)
    const double a = u - fu, b = v - fv;
    const double h00 = hit(x0, y0), h10 = hit(x0 + 1, y0), h01 = hit(x0, y0 + 1), h11 = hit(x0 + 1, y0 + 1);
    const double val = (1 - a) * (1 - b) * h00 + a * (1 - b) * h10 + (1 - a) * b * h01 + a * b * h11;
    if (grad_map) {
      const double du = ((1 - b) * (h10 - h00) + b * (h11 - h01)) / resolution_;
      const double dv = ((1 - a) * (h01 - h00) + a * (h11 - h10)) / resolution_;
      // Gradient in the grid frame, rotated into the map frame.
      const Eigen::Vector2d gm = T_map_grid_.rotation() * Eigen::Vector2d(du, dv);
      *grad_map = gm.cast<Scalar>();
    }
    return Scalar(val);
  }

  /// Bilinear interpolation of the (capped) distance to the nearest surface between cell centres
  /// at a map-frame point (m), and its gradient (dimensionless, map frame) — the point-to-surface
  /// residual of the final polish (field_refinement.hpp). Outside the grid: the cap, zero gradient.
  template <typename Scalar>
  Scalar interpolate_distance(const Eigen::Matrix<Scalar, 2, 1>& p_map, Eigen::Matrix<Scalar, 2, 1>* grad_map) const {
    const Eigen::Vector2d g = T_grid_map_ * p_map.template cast<double>();
    const double u = g.x() / resolution_ - 0.5, v = g.y() / resolution_ - 0.5;
    const double fu = std::floor(u), fv = std::floor(v);
    const int x0 = floor_index<int>(u), y0 = floor_index<int>(v);
    const double a = u - fu, b = v - fv;
    const double d00 = distance_m(x0, y0), d10 = distance_m(x0 + 1, y0), d01 = distance_m(x0, y0 + 1),
                 d11 = distance_m(x0 + 1, y0 + 1);
    const double val = (1 - a) * (1 - b) * d00 + a * (1 - b) * d10 + (1 - a) * b * d01 + a * b * d11;
    if (grad_map) {
      const double du = ((1 - b) * (d10 - d00) + b * (d11 - d01)) / resolution_;
      const double dv = ((1 - a) * (d01 - d00) + a * (d11 - d10)) / resolution_;
      const Eigen::Vector2d gm = T_map_grid_.rotation() * Eigen::Vector2d(du, dv);
      *grad_map = gm.cast<Scalar>();
    }
    return Scalar(val);
  }

  /// Weighted mean hit value of base-frame points at pose T_map_base (0 for no points).
  /// `weights` is empty (all 1) or one per point.
  template <typename Scalar>
  double mean_hit(const std::vector<Eigen::Matrix<Scalar, 2, 1>>& points_base, const Pose2<Scalar>& T_map_base,
                  const std::vector<float>& weights = {}) const {
    double sum = 0, wsum = 0;
    for (std::size_t i = 0; i < points_base.size(); ++i) {
      const double w = weights.empty() ? 1.0 : double(weights[i]);
      sum += w * hit_at<Scalar>(T_map_base * points_base[i]);
      wsum += w;
    }
    return wsum > 0 ? sum / wsum : 0.0;
  }

  /// log p(z | x, m) = Σ_i log(z_hit·h_i + z_rand/range_max) (eq. (10) in log form).
  template <typename Scalar>
  double log_likelihood(const std::vector<Eigen::Matrix<Scalar, 2, 1>>& points_base,
                        const Pose2<Scalar>& T_map_base) const {
    double sum = 0;
    for (const auto& p : points_base) sum += std::log(point_likelihood(hit_at<Scalar>(T_map_base * p)));
    return sum;
  }

  /// Fraction of base-frame points whose end point lies within `tolerance_m` of an occupied cell
  /// centre (the alignment check used on real data). Needs tolerance_m < max_distance_m.
  template <typename Scalar>
  double fraction_within(const std::vector<Eigen::Matrix<Scalar, 2, 1>>& points_base,
                         const Pose2<Scalar>& T_map_base, double tolerance_m) const {
    if (points_base.empty()) return 0.0;
    std::size_t n = 0;
    for (const auto& p : points_base) {
      const Eigen::Vector2i c = cell_of<Scalar>(T_map_base * p);
      n += in_bounds(c.x(), c.y()) && distance_m(c.x(), c.y()) <= tolerance_m + 1e-9 ? 1u : 0u;
    }
    return double(n) / double(points_base.size());
  }

 private:
  LikelihoodFieldParams params_;
  int width_ = 0;
  int height_ = 0;
  double resolution_ = 0.05;
  Pose2d T_map_grid_;
  Pose2d T_grid_map_;
  std::vector<float> distance_;  // m, capped
  std::vector<float> hit_;
};

}  // namespace lidarloc
