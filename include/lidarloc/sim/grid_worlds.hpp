#pragma once
/// @file
/// Generated occupancy maps for relocalization tests and benchmarks:
///  - `make_office_map`: an office floor — outer walls, corridors with rooms on both sides, doors
///    at random places, random desks, cabinets and round pillars, and an open-plan hall with a
///    pillar grid and desk islands (so the map is not symmetric, as real offices are not);
///  - `make_corridor_map`: a long corridor with strictly repetitive structure (identical door
///    recesses and pillars at a fixed pitch) and only a few distinguishing features near the
///    ends — the hard case for global relocalization;
/// plus the drawing helpers they use. Frames: map frame with the grid origin at (0, 0).
/// Deterministic for a given seed. Heap: the returned grid.

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <Eigen/Core>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/core/occupancy_grid.hpp"

namespace lidarloc::sim {

/// Sets the cells whose centres lie in the map-frame rectangle [x0, x1] × [y0, y1].
inline void fill_rect(OccupancyGrid& g, double x0, double y0, double x1, double y1, CellState s) {
  const double r = g.resolution();
  const int ix0 = std::max(0, int(std::ceil(std::min(x0, x1) / r - 0.5)));
  const int iy0 = std::max(0, int(std::ceil(std::min(y0, y1) / r - 0.5)));
  const int ix1 = std::min(g.width() - 1, int(std::floor(std::max(x0, x1) / r - 0.5)));
  const int iy1 = std::min(g.height() - 1, int(std::floor(std::max(y0, y1) / r - 0.5)));
  for (int iy = iy0; iy <= iy1; ++iy)
    for (int ix = ix0; ix <= ix1; ++ix) g.set(ix, iy, s);
}

/// An axis-aligned wall of `thickness_m` along the segment (x0, y0)–(x1, y1) (horizontal or vertical).
inline void wall(OccupancyGrid& g, double x0, double y0, double x1, double y1, double thickness_m = 0.1) {
  const double h = 0.5 * thickness_m;
  fill_rect(g, std::min(x0, x1) - h, std::min(y0, y1) - h, std::max(x0, x1) + h, std::max(y0, y1) + h,
            CellState::occupied);
}

/// A disc (e.g. a pillar) of radius_m around (cx, cy).
inline void disc(OccupancyGrid& g, double cx, double cy, double radius_m, CellState s = CellState::occupied) {
  const double r = g.resolution();
  const int n = int(std::ceil(radius_m / r)) + 1;
  const int ci = int(std::floor(cx / r)), cj = int(std::floor(cy / r));
  for (int j = cj - n; j <= cj + n; ++j)
    for (int i = ci - n; i <= ci + n; ++i) {
      if (!g.in_bounds(i, j)) continue;
      const double dx = (i + 0.5) * r - cx, dy = (j + 0.5) * r - cy;
      if (dx * dx + dy * dy <= radius_m * radius_m) g.set(i, j, s);
    }
}

struct OfficeMapParams {
  double width_m = 50.0;
  double height_m = 50.0;
  double resolution_m = 0.05;
  double room_depth_m = 8.0;      ///< rooms on each side of a corridor
  double corridor_width_m = 3.0;
  double room_width_min_m = 4.0;
  double room_width_max_m = 9.0;
  int furniture_per_room = 3;
  double pillar_probability = 0.3;
  std::uint64_t seed = 1;
};

/// An office floor: horizontal corridors separating bands of rooms; every room has a door to the
/// corridor and random furniture. Everything inside the outer wall is free except walls/furniture.
inline OccupancyGrid make_office_map(const OfficeMapParams& p = {}) {
  Rng rng(p.seed);
  const int w = int(std::lround(p.width_m / p.resolution_m)), h = int(std::lround(p.height_m / p.resolution_m));
  OccupancyGrid g(w, h, p.resolution_m, Pose2d(), CellState::unknown);
  const double W = p.width_m, H = p.height_m, m = 0.5;  // margin: unknown outside the building
  fill_rect(g, m, m, W - m, H - m, CellState::free);
  wall(g, m, m, W - m, m);
  wall(g, m, H - m, W - m, H - m);
  wall(g, m, m, m, H - m);
  wall(g, W - m, m, W - m, H - m);
  // Bands: rooms | corridor | rooms | wall | rooms | corridor | rooms ...
  double y = m;
  while (y + 2 * p.room_depth_m + p.corridor_width_m <= H - m + 1e-9) {
    const double y_lo = y, y_c0 = y + p.room_depth_m, y_c1 = y_c0 + p.corridor_width_m;
    const double y_hi = y_c1 + p.room_depth_m;
    for (int side = 0; side < 2; ++side) {
      const double ry0 = side == 0 ? y_lo : y_c1, ry1 = side == 0 ? y_c0 : y_hi;
      const double door_y = side == 0 ? y_c0 : y_c1;
      wall(g, m, door_y, W - m, door_y);  // corridor wall
      if (ry1 < H - m - 1e-9) wall(g, m, ry1, W - m, ry1);
      double x = m;
      while (x < W - m - 1.0) {
        const double rw = std::min(rng.uniform(p.room_width_min_m, p.room_width_max_m), W - m - x);
        const double x1 = x + rw;
        if (x1 < W - m - 0.5) wall(g, x1, ry0, x1, ry1);
        // Door in the corridor wall at a random place.
        const double door_w = 0.9;
        if (rw > door_w + 0.6) {
          const double dx = rng.uniform(x + 0.3, x1 - 0.3 - door_w);
          fill_rect(g, dx, door_y - 0.1, dx + door_w, door_y + 0.1, CellState::free);
        }
        // Furniture: desks / cabinets against or near walls, sometimes a pillar.
        for (int f = 0; f < p.furniture_per_room; ++f) {
          const double fw = rng.uniform(0.5, 1.8), fh = rng.uniform(0.4, 1.0);
          const double fx = rng.uniform(x + 0.2, std::max(x + 0.3, x1 - 0.2 - fw));
          const double fy = rng.uniform(ry0 + 0.2, std::max(ry0 + 0.3, ry1 - 0.2 - fh));
          // Keep the door region clear.
          if (std::abs((side == 0 ? ry1 : ry0) - (side == 0 ? fy + fh : fy)) < 1.2) continue;
          fill_rect(g, fx, fy, fx + fw, fy + fh, CellState::occupied);
        }
        if (rng.uniform01() < p.pillar_probability) {
          // Named draws in a fixed order (argument order is unspecified; this is g++'s).
          const double radius = rng.uniform(0.15, 0.35), cx = rng.uniform(x + 1.0, std::max(x + 1.1, x1 - 1.0));
          disc(g, cx, 0.5 * (ry0 + ry1), radius);
        }
        x = x1;
      }
    }
    y = y_hi;
  }
  // What is left at the top is an open-plan hall: a regular pillar grid (offset at random) and
  // random desk islands.
  if (H - m - y > 2.0) {
    const double ox = rng.uniform(2.0, 5.0), oy = y + rng.uniform(1.5, 2.5);
    for (double py = oy; py < H - m - 1.0; py += 6.0)
      for (double px = m + ox; px < W - m - 1.0; px += 7.0) disc(g, px, py, 0.25);
    const int islands = int((W - 2 * m) * (H - m - y) / 40.0);
    for (int k = 0; k < islands; ++k) {
      const double fw = rng.uniform(0.8, 2.4), fh = rng.uniform(0.6, 1.6);
      const double fx = rng.uniform(m + 0.5, W - m - 0.5 - fw), fy = rng.uniform(y + 0.8, H - m - 0.5 - fh);
      fill_rect(g, fx, fy, fx + fw, fy + fh, CellState::occupied);
    }
  }
  return g;
}

struct CorridorMapParams {
  double length_m = 60.0;
  double width_m = 3.0;          ///< corridor width
  double pitch_m = 4.0;          ///< repeat distance of the doors / pillars
  double recess_depth_m = 0.6;   ///< door recesses on both sides
  double recess_width_m = 1.2;
  double pillar_radius_m = 0.2;
  double resolution_m = 0.05;
  int landmarks = 2;             ///< distinguishing boxes near the ends
  std::uint64_t seed = 1;
};

/// A long corridor (along x) whose walls repeat every pitch_m: the same recesses on both sides and
/// a pillar in front of every second recess. Only `landmarks` boxes near the ends break the symmetry.
inline OccupancyGrid make_corridor_map(const CorridorMapParams& p = {}) {
  Rng rng(p.seed);
  const double m = 1.0;
  const double W = p.length_m + 2 * m, H = p.width_m + 2 * (p.recess_depth_m + m);
  OccupancyGrid g(int(std::lround(W / p.resolution_m)), int(std::lround(H / p.resolution_m)), p.resolution_m, Pose2d(),
                  CellState::unknown);
  const double y0 = m + p.recess_depth_m, y1 = y0 + p.width_m;
  fill_rect(g, m, y0, W - m, y1, CellState::free);
  wall(g, m, y0, W - m, y0);
  wall(g, m, y1, W - m, y1);
  wall(g, m, y0, m, y1);
  wall(g, W - m, y0, W - m, y1);
  int recess = 0;
  for (double x = m + 0.5 * p.pitch_m; x + p.recess_width_m < W - m; x += p.pitch_m, ++recess) {
    for (int side = 0; side < 2; ++side) {
      // Open the corridor wall and draw the recess's back and side walls.
      const double back = side == 0 ? y0 - p.recess_depth_m : y1 + p.recess_depth_m;
      const double lo = side == 0 ? back : y1 - 0.1, hi = side == 0 ? y0 + 0.1 : back;
      fill_rect(g, x, lo, x + p.recess_width_m, hi, CellState::free);
      wall(g, x, back, x + p.recess_width_m, back);
      wall(g, x, std::min(back, side == 0 ? y0 : y1), x, std::max(back, side == 0 ? y0 : y1));
      wall(g, x + p.recess_width_m, std::min(back, side == 0 ? y0 : y1), x + p.recess_width_m,
           std::max(back, side == 0 ? y0 : y1));
    }
    if (recess % 2 == 0) disc(g, x + 0.5 * p.recess_width_m, y0 + 0.8, p.pillar_radius_m);  // every second recess
  }
  for (int l = 0; l < p.landmarks; ++l) {
    const double x = l % 2 == 0 ? m + rng.uniform(1.0, 3.0) : W - m - rng.uniform(1.0, 3.0);
    const double yy = rng.uniform(y0 + 0.3, y1 - 0.8);
    fill_rect(g, x, yy, x + 0.5, yy + 0.5, CellState::occupied);
  }
  return g;
}

}  // namespace lidarloc::sim
