#pragma once
/// @file
/// Line of the face points of a single scanline, robust to the other surfaces seen along the
/// same ring (a flange's bore and side wall lie deeper along the rays: a plain PCA line would turn
/// toward the rays). Exhaustive 2-point consensus over the first 64 points (≤ 2016 pairs), pairs
/// closer than `min_baseline` skipped (short baselines give random directions), then least squares
/// (PCA) on the consensus set. Used by the flange locator and the LiDAR face test.
///
/// Frames: the view's. Heap: `inliers` (caller-owned, reused). Thread safety: pure.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/geometry/line.hpp"

namespace lidarloc::detail {

/// False when fewer than 2 points agree on a line (or the fit fails); `inliers` gets the
/// consensus set (view indices).
inline bool robust_scanline_line(const PointView& cloud, Span<const std::uint32_t> points, double threshold, double min_baseline,
                                 std::vector<std::uint32_t>& inliers, Line3<double>& out) {
  const std::size_t n = std::min<std::size_t>(points.size(), 64);
  if (n < 2) return false;
  std::size_t best = 0;
  std::size_t bi = 0, bj = 1;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d a = cloud.point<double>(points[i]);
    for (std::size_t j = i + 1; j < n; ++j) {
      const Eigen::Vector3d d = cloud.point<double>(points[j]) - a;
      if (!(d.norm() > min_baseline)) continue;
      const Eigen::Vector3d u = d.normalized();
      std::size_t count = 0;
      for (std::size_t k = 0; k < n; ++k) {
        const Eigen::Vector3d w = cloud.point<double>(points[k]) - a;
        count += (w - w.dot(u) * u).norm() <= threshold;
      }
      if (count > best) {
        best = count;
        bi = i;
        bj = j;
      }
    }
  }
  if (best < 2) return false;
  const Eigen::Vector3d a = cloud.point<double>(points[bi]);
  const Eigen::Vector3d u = (cloud.point<double>(points[bj]) - a).normalized();
  inliers.clear();
  for (const std::uint32_t i : points) {
    const Eigen::Vector3d w = cloud.point<double>(i) - a;
    if ((w - w.dot(u) * u).norm() <= threshold) inliers.push_back(i);
  }
  const LineFit3Result<double> lf = fit_line_3d<double>(cloud, IndexSpan(inliers.data(), inliers.size()));
  if (!lf.ok()) return false;
  out = lf.line;
  return true;
}

}  // namespace lidarloc::detail
