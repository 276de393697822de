#pragma once
/// @file
/// OccupancyGrid — a 2D occupancy map in the convention of nav_msgs/OccupancyGrid: cells are
/// free (0), occupied (100) or unknown (−1), stored row-major with row 0 at the bottom (smallest
/// y) and column 0 at the left (smallest x) of the grid frame.
///
/// Frames: `T_map_grid` is the pose of the grid's lower-left corner (the corner, not the centre,
/// of cell (0, 0)) in the map frame — ROS map_server's `origin` [x, y, yaw]. Cell (ix, iy) covers
/// [ix·res, (ix+1)·res) × [iy·res, (iy+1)·res) in the grid frame.
///
/// Owns its cells (one byte each). Heap: width × height bytes, at construction only.
/// Thread safety: const member functions are safe to call concurrently.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/assert.hpp"
#include "lidarloc/core/grid_index.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"

namespace lidarloc {

/// Cell values (nav_msgs/OccupancyGrid numbers).
enum class CellState : std::int8_t { unknown = -1, free = 0, occupied = 100 };

class OccupancyGrid {
 public:
  OccupancyGrid() = default;

  /// A width × height grid (cells) of `resolution_m` metres per cell, all cells `fill`.
  OccupancyGrid(int width, int height, double resolution_m, const Pose2d& T_map_grid = Pose2d(),
                CellState fill = CellState::unknown)
      : width_(width), height_(height), resolution_(resolution_m), T_map_grid_(T_map_grid),
        T_grid_map_(T_map_grid.inverse()),
        cells_(std::size_t(width > 0 ? width : 0) * std::size_t(height > 0 ? height : 0),
               static_cast<std::int8_t>(fill)) {
    LIDARLOC_ASSERT(width >= 0 && height >= 0, "OccupancyGrid: negative size");
    LIDARLOC_ASSERT(resolution_m > 0, "OccupancyGrid: resolution must be positive");
  }

  int width() const { return width_; }
  int height() const { return height_; }
  double resolution() const { return resolution_; }
  bool empty() const { return cells_.empty(); }
  std::size_t cell_count() const { return cells_.size(); }
  const Pose2d& T_map_grid() const { return T_map_grid_; }
  const Pose2d& T_grid_map() const { return T_grid_map_; }

  bool in_bounds(int ix, int iy) const { return ix >= 0 && iy >= 0 && ix < width_ && iy < height_; }

  /// Row-major index of a cell (row 0 = bottom).
  std::size_t index(int ix, int iy) const {
    LIDARLOC_ASSERT(in_bounds(ix, iy), "OccupancyGrid: cell out of bounds");
    return std::size_t(iy) * std::size_t(width_) + std::size_t(ix);
  }

  CellState state(int ix, int iy) const { return static_cast<CellState>(cells_[index(ix, iy)]); }
  /// Unknown outside the grid.
  CellState state_or_unknown(int ix, int iy) const {
    return in_bounds(ix, iy) ? state(ix, iy) : CellState::unknown;
  }
  void set(int ix, int iy, CellState s) { cells_[index(ix, iy)] = static_cast<std::int8_t>(s); }
  bool is_occupied(int ix, int iy) const { return in_bounds(ix, iy) && state(ix, iy) == CellState::occupied; }
  bool is_free(int ix, int iy) const { return in_bounds(ix, iy) && state(ix, iy) == CellState::free; }

  /// Raw cells (nav_msgs values −1 / 0 / 100), row-major, row 0 at the bottom.
  const std::vector<std::int8_t>& cells() const { return cells_; }
  std::vector<std::int8_t>& mutable_cells() { return cells_; }

  /// Grid-frame coordinates (m) of a map-frame point.
  template <typename Scalar>
  Eigen::Matrix<Scalar, 2, 1> map_to_grid(const Eigen::Matrix<Scalar, 2, 1>& p_map) const {
    return T_grid_map_.cast<Scalar>() * p_map;
  }

  /// The cell containing a map-frame point (may be out of bounds: check in_bounds).
  template <typename Scalar>
  Eigen::Vector2i cell_of(const Eigen::Matrix<Scalar, 2, 1>& p_map) const {
    const Eigen::Matrix<Scalar, 2, 1> g = map_to_grid(p_map);
    return {floor_index<int>(double(g.x()) / resolution_), floor_index<int>(double(g.y()) / resolution_)};
  }

  /// Map-frame coordinates of a cell's centre.
  Eigen::Vector2d cell_center(int ix, int iy) const {
    return T_map_grid_ * Eigen::Vector2d((ix + 0.5) * resolution_, (iy + 0.5) * resolution_);
  }

  /// Size of the grid in metres along its own x and y axes.
  double width_m() const { return width_ * resolution_; }
  double height_m() const { return height_ * resolution_; }

  /// Whether an occupied cell's centre lies within tolerance_m of the centre of the cell
  /// containing the map-frame point (the "end point on an obstacle" check used on real data).
  bool near_occupied(const Eigen::Vector2d& p_map, double tolerance_m) const {
    const Eigen::Vector2i c = cell_of(p_map);
    const int r = int(std::floor(tolerance_m / resolution_ + 1e-9));
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx)
        if ((dx * dx + dy * dy) * resolution_ * resolution_ <= tolerance_m * tolerance_m + 1e-12 &&
            is_occupied(c.x() + dx, c.y() + dy))
          return true;
    return false;
  }

  /// Fraction of map-frame points near an occupied cell (near_occupied); 0 for no points.
  template <typename Points>
  double fraction_near_occupied(const Points& points_map, double tolerance_m) const {
    std::size_t n = 0, hit = 0;
    for (const auto& p : points_map) {
      ++n;
      hit += near_occupied(p.template cast<double>(), tolerance_m) ? 1u : 0u;
    }
    return n ? double(hit) / double(n) : 0.0;
  }

  std::size_t count(CellState s) const {
    std::size_t n = 0;
    for (std::int8_t c : cells_) n += c == static_cast<std::int8_t>(s) ? 1u : 0u;
    return n;
  }

 private:
  int width_ = 0;
  int height_ = 0;
  double resolution_ = 0.05;
  Pose2d T_map_grid_;
  Pose2d T_grid_map_;
  std::vector<std::int8_t> cells_;
};

/// A grid `factor` times coarser (same origin): a coarse cell is occupied if any of its fine
/// cells is, else free if any is free, else unknown — so thin walls survive coarsening.
/// Heap: the new grid.
inline OccupancyGrid coarsen(const OccupancyGrid& fine, int factor) {
  LIDARLOC_ASSERT(factor >= 1, "coarsen: factor must be >= 1");
  const int w = (fine.width() + factor - 1) / factor;
  const int h = (fine.height() + factor - 1) / factor;
  OccupancyGrid coarse(w, h, fine.resolution() * factor, fine.T_map_grid(), CellState::unknown);
  for (int iy = 0; iy < fine.height(); ++iy) {
    for (int ix = 0; ix < fine.width(); ++ix) {
      const CellState s = fine.state(ix, iy);
      const int cx = ix / factor, cy = iy / factor;
      const CellState c = coarse.state(cx, cy);
      if (s == CellState::occupied) coarse.set(cx, cy, CellState::occupied);
      else if (s == CellState::free && c == CellState::unknown) coarse.set(cx, cy, CellState::free);
    }
  }
  return coarse;
}

}  // namespace lidarloc
