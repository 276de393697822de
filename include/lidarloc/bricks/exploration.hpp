#pragma once
/// @file
/// Exploration waypoints (paper 002, §3.5, Algorithm 5, Fig. 3.9): points whose sensing circles of
/// radius R cover a polygonal arena with no unexplored area, ordered into a short tour.
///
/// Covering: the centres of a hexagonal (triangular-lattice) covering — spacing √3·R along a row,
/// rows 1.5·R apart, alternate rows shifted by half a spacing; each centre's Voronoi cell is the
/// regular hexagon of circumradius R, so the discs cover the plane (Kershner's thinnest covering,
/// density 2π/(3√3) ≈ 1.21). Only centres whose hexagon meets the arena are kept. Several lattice
/// phases and rotations are tried (`phases` × `rotations`) and the one needing the fewest points
/// wins. Centres outside the arena are moved onto its boundary (a robot cannot go there); then,
/// on a grid of `check_step_m`, waypoints whose every covered cell another waypoint also covers
/// are pruned (outside-moved ones first), and any cell left uncovered gets a waypoint of its own
/// (greedy), so the result covers the arena up to the check grid.
/// Bound: no covering of an area A with discs of radius R has fewer than ⌈A / (3√3/2·R²)⌉ discs
/// asymptotically (Kershner 1939); `hex_bound` reports it for comparison (boundary effects make a
/// small arena need more).
/// Tour: nearest neighbour from `start` (or the first waypoint), then 2-opt on the open path.
/// Heap: the result owns vectors (a planning call, not per-frame). No exceptions.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>
#include <Eigen/Core>
#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/span.hpp"

namespace lidarloc {

struct ExplorationParams {
  double radius_m = 8.0;         ///< sensing radius R (thesis §3.5: 8 m, the camera's checker-pattern range)
  std::uint32_t phases = 4;      ///< lattice offsets tried per axis (≥ 1)
  std::uint32_t rotations = 6;   ///< lattice rotations tried over 60° (≥ 1)
  double check_step_m = 0.25;    ///< coverage check grid (> 0)
  std::uint32_t max_two_opt_passes = 100;
  const char* invalid_reason() const {
    if (!std::isfinite(radius_m) || !(radius_m > 0.0)) return "ExplorationParams::radius_m must be finite and > 0";
    if (phases < 1 || phases > 64) return "ExplorationParams::phases must be in [1, 64]";
    if (rotations < 1 || rotations > 360) return "ExplorationParams::rotations must be in [1, 360]";
    if (!std::isfinite(check_step_m) || !(check_step_m > 0.0)) return "ExplorationParams::check_step_m must be > 0";
    return nullptr;
  }
};

enum class ExplorationStatus { ok = 0, invalid_params, invalid_polygon };
inline const char* to_string(ExplorationStatus s) {
  switch (s) {
    case ExplorationStatus::ok: return "ok";
    case ExplorationStatus::invalid_params: return "invalid_params";
    case ExplorationStatus::invalid_polygon: return "invalid_polygon";
  }
  return "unknown";
}

struct ExplorationResult {
  ExplorationStatus status = ExplorationStatus::invalid_polygon;
  const char* reason = "no polygon";
  std::vector<Eigen::Vector2d> waypoints;  ///< in tour order
  double tour_length_m = 0.0;              ///< open path from the start through every waypoint
  double nearest_neighbour_length_m = 0.0; ///< the tour before 2-opt
  double area_m2 = 0.0;
  std::size_t hex_bound = 0;               ///< ⌈A / (3√3/2·R²)⌉
  std::size_t lattice_points = 0;          ///< from the best lattice
  std::size_t patch_points = 0;            ///< added by the coverage check
  bool ok() const { return status == ExplorationStatus::ok; }
};

namespace detail {
inline bool inside_polygon(Span<const Eigen::Vector2d> poly, const Eigen::Vector2d& p) {
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Eigen::Vector2d& a = poly[i];
    const Eigen::Vector2d& b = poly[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) in = !in;
  }
  return in;
}
/// Nearest point of the polygon's boundary to p.
inline Eigen::Vector2d nearest_on_boundary(Span<const Eigen::Vector2d> poly, const Eigen::Vector2d& p) {
  Eigen::Vector2d best = poly[0];
  double bd = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d& a = poly[i];
    const Eigen::Vector2d& b = poly[(i + 1) % poly.size()];
    const Eigen::Vector2d ab = b - a;
    const double l2 = ab.squaredNorm();
    const double t = l2 > 0.0 ? std::max(0.0, std::min(1.0, (p - a).dot(ab) / l2)) : 0.0;
    const Eigen::Vector2d q = a + t * ab;
    const double d = (q - p).squaredNorm();
    if (d < bd) {
      bd = d;
      best = q;
    }
  }
  return best;
}
inline double path_length(const std::vector<Eigen::Vector2d>& pts, const Eigen::Vector2d& start) {
  double len = 0.0;
  Eigen::Vector2d prev = start;
  for (const Eigen::Vector2d& p : pts) {
    len += (p - prev).norm();
    prev = p;
  }
  return len;
}
}  // namespace detail

/// Waypoints covering the polygon (vertices in order, either orientation, simple) with discs of
/// radius R, as a short open tour from `start` (nullptr: from the first waypoint).
inline ExplorationResult plan_exploration(Span<const Eigen::Vector2d> polygon, const ExplorationParams& params,
                                          const Eigen::Vector2d* start = nullptr) {
  ExplorationResult res;
  if (const char* why = params.invalid_reason()) {
    res.status = ExplorationStatus::invalid_params;
    res.reason = why;
    return res;
  }
  if (polygon.size() < 3) {
    res.reason = "the arena polygon needs at least 3 vertices";
    return res;
  }
  double area2 = 0.0;
  Eigen::Vector2d lo = polygon[0], hi = polygon[0];
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    if (!polygon[i].allFinite()) {
      res.reason = "the arena polygon has a non-finite vertex";
      return res;
    }
    const Eigen::Vector2d& a = polygon[i];
    const Eigen::Vector2d& b = polygon[(i + 1) % polygon.size()];
    area2 += a.x() * b.y() - b.x() * a.y();
    lo = lo.cwiseMin(a);
    hi = hi.cwiseMax(a);
  }
  res.area_m2 = 0.5 * std::abs(area2);
  if (!(res.area_m2 > 0.0)) {
    res.reason = "the arena polygon has zero area";
    return res;
  }
  const double R = params.radius_m;
  if ((hi - lo).maxCoeff() / R > 1e4 || (hi - lo).maxCoeff() / params.check_step_m > 2e4) {
    res.reason = "the arena is too large for this radius or check step";
    return res;
  }
  res.hex_bound = std::size_t(std::ceil(res.area_m2 / (1.5 * std::sqrt(3.0) * R * R) - 1e-9));
  // A lattice point is needed when its hexagon (inside its disc) meets the arena: the point is
  // inside, or within R of the boundary (a conservative test: the disc meets the boundary).
  auto needed = [&](const Eigen::Vector2d& c) {
    return detail::inside_polygon(polygon, c) || (detail::nearest_on_boundary(polygon, c) - c).norm() <= R;
  };
  // Coverage grid (cell centres inside the arena).
  const double s = params.check_step_m, r2 = R * R;
  const std::size_t nx = std::size_t(std::ceil((hi.x() - lo.x()) / s)), ny = std::size_t(std::ceil((hi.y() - lo.y()) / s));
  auto cell = [&](std::size_t ix, std::size_t iy) { return Eigen::Vector2d(lo.x() + (double(ix) + 0.5) * s, lo.y() + (double(iy) + 0.5) * s); };
  std::vector<std::uint8_t> inside(nx * ny, 0);
  std::vector<std::uint32_t> count(nx * ny, 0);
  for (std::size_t iy = 0; iy < ny; ++iy)
    for (std::size_t ix = 0; ix < nx; ++ix) inside[iy * nx + ix] = detail::inside_polygon(polygon, cell(ix, iy)) ? 1 : 0;
  // Visits the inside cells within R of p.
  auto for_cells = [&](const Eigen::Vector2d& p, auto&& fn) {
    const long x0 = std::max(0L, long(std::floor((p.x() - R - lo.x()) / s))), x1 = std::min(long(nx) - 1, long(std::ceil((p.x() + R - lo.x()) / s)));
    const long y0 = std::max(0L, long(std::floor((p.y() - R - lo.y()) / s))), y1 = std::min(long(ny) - 1, long(std::ceil((p.y() + R - lo.y()) / s)));
    for (long iy = y0; iy <= y1; ++iy)
      for (long ix = x0; ix <= x1; ++ix) {
        const std::size_t g = std::size_t(iy) * nx + std::size_t(ix);
        if (inside[g] && (cell(std::size_t(ix), std::size_t(iy)) - p).squaredNorm() <= r2) fn(g);
      }
  };
  // One lattice's waypoints: centres outside moved onto the boundary, redundant ones pruned
  // (outside-moved first), uncovered cells patched (greedy).
  std::vector<Eigen::Vector2d> kept;
  auto finish = [&](std::vector<Eigen::Vector2d>& pts, std::size_t& patches) {
    std::stable_partition(pts.begin(), pts.end(), [&](const Eigen::Vector2d& p) { return !detail::inside_polygon(polygon, p); });
    for (Eigen::Vector2d& p : pts)
      if (!detail::inside_polygon(polygon, p)) p = detail::nearest_on_boundary(polygon, p);
    std::fill(count.begin(), count.end(), 0u);
    for (const Eigen::Vector2d& p : pts) for_cells(p, [&](std::size_t g) { ++count[g]; });
    kept.clear();
    for (const Eigen::Vector2d& p : pts) {
      bool redundant = true;
      for_cells(p, [&](std::size_t g) { redundant = redundant && count[g] >= 2; });
      if (redundant) for_cells(p, [&](std::size_t g) { --count[g]; });
      else kept.push_back(p);
    }
    pts.swap(kept);
    patches = 0;
    for (std::size_t iy = 0; iy < ny; ++iy)
      for (std::size_t ix = 0; ix < nx; ++ix) {
        const std::size_t g = iy * nx + ix;
        if (!inside[g] || count[g] > 0) continue;
        pts.push_back(cell(ix, iy));
        for_cells(pts.back(), [&](std::size_t h) { ++count[h]; });
        ++patches;
      }
  };
  const double dx = std::sqrt(3.0) * R, dy = 1.5 * R;
  const Eigen::Vector2d centre = 0.5 * (lo + hi);
  const double reach = 0.5 * (hi - lo).norm() + 2.0 * R;
  std::vector<Eigen::Vector2d> best, cand;
  for (std::uint32_t rot = 0; rot < params.rotations; ++rot) {
    const double th = (pi_v<double> / 3.0) * double(rot) / double(params.rotations);
    const Eigen::Vector2d u(std::cos(th), std::sin(th)), v(-std::sin(th), std::cos(th));
    for (std::uint32_t px = 0; px < params.phases; ++px)
      for (std::uint32_t py = 0; py < params.phases; ++py) {
        cand.clear();
        const double ox = dx * double(px) / double(params.phases), oy = dy * double(py) / double(params.phases);
        const int nr = int(std::ceil(reach / dy)) + 1, nc = int(std::ceil(reach / dx)) + 1;
        for (int r = -nr; r <= nr; ++r)
          for (int c = -nc; c <= nc; ++c) {
            const double x = ox + dx * (double(c) + ((r & 1) ? 0.5 : 0.0)), y = oy + dy * double(r);
            const Eigen::Vector2d p = centre + x * u + y * v;
            if (needed(p)) cand.push_back(p);
          }
        const std::size_t lattice = cand.size();
        std::size_t patches = 0;
        finish(cand, patches);
        if (best.empty() || cand.size() < best.size()) {
          best = cand;
          res.lattice_points = lattice;
          res.patch_points = patches;
        }
      }
  }
  if (best.empty()) {
    res.status = ExplorationStatus::invalid_polygon;
    res.reason = "the arena is thinner than the check grid";
    return res;
  }
  // Tour: nearest neighbour, then 2-opt on the open path.
  const Eigen::Vector2d s0 = start != nullptr && start->allFinite() ? *start : best.front();
  std::vector<Eigen::Vector2d> tour;
  tour.reserve(best.size());
  std::vector<bool> used(best.size(), false);
  Eigen::Vector2d cur = s0;
  for (std::size_t k = 0; k < best.size(); ++k) {
    std::size_t bi = 0;
    double bd = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < best.size(); ++i)
      if (!used[i] && (best[i] - cur).squaredNorm() < bd) {
        bd = (best[i] - cur).squaredNorm();
        bi = i;
      }
    used[bi] = true;
    tour.push_back(best[bi]);
    cur = best[bi];
  }
  res.nearest_neighbour_length_m = detail::path_length(tour, s0);
  // 2-opt: reverse tour[i..j]; the path starts at s0 (fixed) and its end is free.
  for (std::uint32_t pass = 0; pass < params.max_two_opt_passes; ++pass) {
    bool improved = false;
    for (std::size_t i = 0; i + 1 < tour.size(); ++i)
      for (std::size_t j = i + 1; j < tour.size(); ++j) {
        const Eigen::Vector2d& a = i == 0 ? s0 : tour[i - 1];
        const double before = (tour[i] - a).norm() + (j + 1 < tour.size() ? (tour[j + 1] - tour[j]).norm() : 0.0);
        const double after = (tour[j] - a).norm() + (j + 1 < tour.size() ? (tour[j + 1] - tour[i]).norm() : 0.0);
        if (after < before - 1e-9) {
          std::reverse(tour.begin() + std::ptrdiff_t(i), tour.begin() + std::ptrdiff_t(j) + 1);
          improved = true;
        }
      }
    if (!improved) break;
  }
  res.tour_length_m = detail::path_length(tour, s0);
  res.waypoints = std::move(tour);
  res.status = ExplorationStatus::ok;
  res.reason = "";
  return res;
}

}  // namespace lidarloc
