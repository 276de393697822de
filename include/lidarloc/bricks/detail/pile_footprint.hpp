#pragma once
/// @file
/// The centre of a pile from its known footprint (BrickPipelineParams::footprint_center; the why
/// and the measurements: BrickPipeline::footprint_center, docs/algorithms/bricks.md). Internal to
/// the brick pipeline; a free function so that it can be tested on constructed segments.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include <Eigen/Core>

namespace lidarloc::detail {

/// A row of length `length_m` along an unknown axis; `n` segments, endpoints(k, a, b) giving the
/// xy endpoints of segment k; `center` the detector's centre. The axis: the segments' mean
/// direction (doubled-angle vectors (dx² − dy², 2 dx dy) summed, weighted by the squared length);
/// when their coherence |Σ| / Σ|d|² is at least min_coherence and their endpoints span no more
/// than length_m along it, the centre moves along the axis to the middle of that span (across
/// the axis it stays). Else `center`.
template <typename Endpoints>
Eigen::Vector2d pile_footprint_center(std::size_t n, const Endpoints& endpoints, const Eigen::Vector2d& center,
                                      double length_m, double min_coherence) {
  double sx = 0.0, sy = 0.0, wsum = 0.0;
  Eigen::Vector2d a, b;
  for (std::size_t k = 0; k < n; ++k) {
    endpoints(k, a, b);
    const Eigen::Vector2d d = b - a;
    sx += d.x() * d.x() - d.y() * d.y();
    sy += 2.0 * d.x() * d.y();
    wsum += d.squaredNorm();
  }
  if (!(wsum > 0.0) || !(std::hypot(sx, sy) >= min_coherence * wsum)) return center;
  const double axis = 0.5 * std::atan2(sy, sx);
  const Eigen::Vector2d u(std::cos(axis), std::sin(axis));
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

}  // namespace lidarloc::detail
