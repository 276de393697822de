#pragma once
/// @file
/// A pile's known footprint applied to its member segments (internal to the brick pipeline; free
/// functions so that they can be tested on constructed segments):
///  - pile_footprint_center(): the pile's centre along its axis from the members' extent
///    (BrickPipelineParams::footprint_center; the why and the measurements:
///    BrickPipeline::footprint_center, docs/algorithms/bricks.md);
///  - pile_footprint_window(): the members that fit into one pile's length along the axis
///    (BrickPipelineParams::pile_extent_check): a hypothesis whose members span more than a pile
///    combines segments of two piles (or of a pile and clutter).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

namespace lidarloc::detail {

/// The mean direction of n segments (endpoints(k, a, b) gives the xy endpoints of segment k):
/// doubled-angle vectors (dx² − dy², 2 dx dy) summed, weighted by the squared length (undirected;
/// short end faces weigh little). `resultant` = |Σ|, `weight` = Σ|d|²; their ratio, the
/// coherence, is in [0, 1] (1: all parallel).
template <typename Endpoints>
Eigen::Vector2d pile_axis(std::size_t n, const Endpoints& endpoints, double& resultant, double& weight) {
  double sx = 0.0, sy = 0.0, wsum = 0.0;
  Eigen::Vector2d a, b;
  for (std::size_t k = 0; k < n; ++k) {
    endpoints(k, a, b);
    const Eigen::Vector2d d = b - a;
    sx += d.x() * d.x() - d.y() * d.y();
    sy += 2.0 * d.x() * d.y();
    wsum += d.squaredNorm();
  }
  resultant = std::hypot(sx, sy);
  weight = wsum;
  const double axis = 0.5 * std::atan2(sy, sx);
  return {std::cos(axis), std::sin(axis)};
}

/// A row of length `length_m` along an unknown axis; `center` the detector's centre. When the
/// segments' coherence is at least min_coherence and their endpoints span no more than length_m
/// along the axis, the centre moves along the axis to the middle of that span (across the axis
/// it stays). Else `center`.
template <typename Endpoints>
Eigen::Vector2d pile_footprint_center(std::size_t n, const Endpoints& endpoints, const Eigen::Vector2d& center,
                                      double length_m, double min_coherence) {
  double resultant = 0.0, weight = 0.0;
  const Eigen::Vector2d u = pile_axis(n, endpoints, resultant, weight);
  if (!(weight > 0.0) || !(resultant >= min_coherence * weight)) return center;
  Eigen::Vector2d a, b;
  double s_min = std::numeric_limits<double>::infinity(), s_max = -s_min;
  for (std::size_t k = 0; k < n; ++k) {
    endpoints(k, a, b);
    const double sa = (a - center).dot(u), sb = (b - center).dot(u);
    s_min = std::min(s_min, std::min(sa, sb));
    s_max = std::max(s_max, std::max(sa, sb));
  }
  if (!(s_max - s_min <= length_m)) return center;
  return center + 0.5 * (s_min + s_max) * u;
}

/// The members that one pile of length `length_m` can hold. The axis: the principal direction of
/// the members' endpoints (a row of bricks is a row whichever of its faces are seen — long faces
/// along it, end faces across it at several places; the members' own directions would take a
/// pile seen end-on for one lying across). Each segment is the interval [lo, hi] of its endpoints
/// along the axis; when all of them lie within length_m + tolerance_m, every member fits (true,
/// `keep` = 0…n−1). Otherwise `keep` gets the segments of the window [lo_k, lo_k + length_m +
/// tolerance_m] (over the members' lo_k) that holds the most segment length (|b − a|) wholly
/// inside it — the pile with the most evidence — and the result is false. `lo_hi` (lo, hi,
/// length per member) is caller-owned scratch.
template <typename Endpoints>
bool pile_footprint_window(std::size_t n, const Endpoints& endpoints, double length_m, double tolerance_m,
                           std::vector<std::uint32_t>& keep, std::vector<Eigen::Vector3d>& lo_hi) {
  keep.clear();
  lo_hi.clear();
  if (n == 0) return true;
  Eigen::Vector2d a, b, mean = Eigen::Vector2d::Zero();
  for (std::size_t k = 0; k < n; ++k) {
    endpoints(k, a, b);
    mean += 0.5 * (a + b) / double(n);
  }
  double sxx = 0.0, sxy = 0.0, syy = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    endpoints(k, a, b);
    for (const Eigen::Vector2d& p : {a, b}) {
      const Eigen::Vector2d d = p - mean;
      sxx += d.x() * d.x();
      sxy += d.x() * d.y();
      syy += d.y() * d.y();
    }
  }
  const double axis = 0.5 * std::atan2(2.0 * sxy, sxx - syy);  // principal direction of the 2D scatter
  const Eigen::Vector2d u(std::cos(axis), std::sin(axis));
  double s_min = std::numeric_limits<double>::infinity(), s_max = -s_min;
  for (std::size_t k = 0; k < n; ++k) {
    endpoints(k, a, b);
    const double sa = a.dot(u), sb = b.dot(u);
    lo_hi.emplace_back(std::min(sa, sb), std::max(sa, sb), (b - a).norm());
    s_min = std::min(s_min, lo_hi.back().x());
    s_max = std::max(s_max, lo_hi.back().y());
  }
  const double window = length_m + tolerance_m;
  if (!(s_max - s_min > window)) {
    for (std::size_t k = 0; k < n; ++k) keep.push_back(std::uint32_t(k));
    return true;
  }
  double best = -1.0, best_start = s_min;
  for (std::size_t w = 0; w < n; ++w) {
    const double start = lo_hi[w].x(), end = start + window;
    double held = 0.0;
    for (const Eigen::Vector3d& iv : lo_hi)
      if (iv.x() >= start && iv.y() <= end) held += iv.z();
    if (held > best) {
      best = held;
      best_start = start;
    }
  }
  for (std::size_t k = 0; k < n; ++k)
    if (lo_hi[k].x() >= best_start && lo_hi[k].y() <= best_start + window) keep.push_back(std::uint32_t(k));
  return false;
}

}  // namespace lidarloc::detail
