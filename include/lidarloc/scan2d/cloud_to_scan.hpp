#pragma once
/// @file
/// cloud_to_scan — a 3D point cloud → a planar LaserScan, the way ROS's pointcloud_to_laserscan
/// does it (the paper in ../papers (004), §3.4, feeds its PLICP this way): every point inside a
/// height band (and, optionally, on a chosen set of rings) is binned by its bearing atan2(y, x), and
/// each bin keeps the nearest planar range √(x² + y²).
///
/// Frame: the points are taken in the scan frame (REP-103, z up) after T_scan_cloud, so a tilted or
/// offset LiDAR is levelled by passing its mount. Bins with no point get +inf ("no return", the
/// sensor_msgs convention with use_inf) or range_max + inf_epsilon when `use_inf` is false.
/// NaN points (organised clouds) are skipped.
///
/// Heap: only the output scan's vector, reused (a same-size call allocates nothing).

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/rigid3.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/core/laser_scan.hpp"

namespace lidarloc {

struct CloudToScanParams {
  double angle_min_rad = -pi_v<double>;              ///< pointcloud_to_laserscan default −π
  double angle_max_rad = pi_v<double>;               ///< default π
  double angle_increment_rad = pi_v<double> / 180.0;  ///< default 1°
  double range_min_m = 0.0;
  double range_max_m = 100.0;
  double min_height_m = -std::numeric_limits<double>::infinity();  ///< z band in the scan frame
  double max_height_m = std::numeric_limits<double>::infinity();
  /// Rings to use (laser indices); empty: every ring (and clouds without a ring field pass).
  std::vector<std::uint32_t> rings;
  bool use_inf = true;        ///< empty bins: +inf; else range_max + inf_epsilon
  double inf_epsilon_m = 1.0;
  Rigid3d T_scan_cloud = Rigid3d::Identity();  ///< maps cloud points into the scan frame

  Status validate() const {
    auto bad = [](const char* w) { return Status(ErrorCode::invalid_argument, w); };
    if (!(angle_increment_rad > 0) || !std::isfinite(angle_increment_rad)) return bad("CloudToScanParams.angle_increment_rad must be > 0");
    if (!(angle_max_rad > angle_min_rad) || !std::isfinite(angle_min_rad) || !std::isfinite(angle_max_rad))
      return bad("CloudToScanParams.angle_max_rad must be > angle_min_rad (finite)");
    if (angle_max_rad - angle_min_rad > 2.0 * pi_v<double> + 1e-9) return bad("CloudToScanParams: angular span exceeds 2π");
    if (!((angle_max_rad - angle_min_rad) / angle_increment_rad < 1e6)) return bad("CloudToScanParams: more than 10⁶ bins");
    if (!(range_min_m >= 0) || !(range_max_m > range_min_m) || !std::isfinite(range_max_m))
      return bad("CloudToScanParams: need 0 <= range_min_m < range_max_m (finite)");
    if (!(max_height_m >= min_height_m)) return bad("CloudToScanParams.max_height_m must be >= min_height_m");
    if (!(inf_epsilon_m >= 0)) return bad("CloudToScanParams.inf_epsilon_m must be >= 0");
    return {};
  }
};

/// Fills `scan` from `cloud` (all points, or those listed in `subset`; an empty subset = all). Fails (scan unchanged) only
/// on invalid parameters or a subset index outside the cloud; an empty or all-NaN cloud gives a
/// scan with every bin empty.
inline Status cloud_to_scan(const PointView& cloud, const CloudToScanParams& params, LaserScan& scan,
                            IndexSpan subset = {}) {
  Status st = params.validate();
  if (!st.ok()) return st;
  for (std::uint32_t i : subset)
    if (i >= cloud.size()) return {ErrorCode::out_of_range, "cloud_to_scan: subset index " + std::to_string(i) + " >= cloud size"};
  // Bin count as pointcloud_to_laserscan: ceil((max − min) / increment).
  const auto bins = std::size_t(std::ceil((params.angle_max_rad - params.angle_min_rad) / params.angle_increment_rad - 1e-9));
  scan.angle_min = float(params.angle_min_rad);
  scan.angle_max = float(params.angle_max_rad);
  scan.angle_increment = float(params.angle_increment_rad);
  scan.range_min = float(params.range_min_m);
  scan.range_max = float(params.range_max_m);
  scan.time_increment = 0.f;
  scan.intensities.clear();
  const float empty = params.use_inf ? std::numeric_limits<float>::infinity()
                                     : float(params.range_max_m + params.inf_epsilon_m);
  scan.ranges.assign(bins, empty);
  if (cloud.empty()) return {};

  const bool ring_filter = !params.rings.empty();
  if (ring_filter && !cloud.has_ring()) return {};  // no point can be on a chosen ring
  const Eigen::Matrix3d R = params.T_scan_cloud.linear();
  const Eigen::Vector3d t = params.T_scan_cloud.translation();
  const double r2_min = params.range_min_m * params.range_min_m, r2_max = params.range_max_m * params.range_max_m;
  auto ring_ok = [&](std::size_t i) {
    if (!ring_filter) return true;
    const std::uint32_t ring = cloud.ring_at(i);
    for (std::uint32_t r : params.rings)
      if (r == ring) return true;
    return false;
  };
  visit_xyz(cloud, [&](const auto& xyz) {
    auto consider = [&](std::size_t i) {
      const Eigen::Vector3d p = R * xyz.template operator[]<double>(i) + t;
      if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z())) return;
      if (p.z() < params.min_height_m || p.z() > params.max_height_m) return;
      const double r2 = p.x() * p.x() + p.y() * p.y();
      if (r2 < r2_min || r2 > r2_max) return;
      const double a = std::atan2(p.y(), p.x());
      if (a < params.angle_min_rad || a > params.angle_max_rad) return;
      if (!ring_ok(i)) return;
      auto k = std::size_t((a - params.angle_min_rad) / params.angle_increment_rad);
      if (k >= bins) k = bins - 1;
      const float r = float(std::sqrt(r2));
      float& cell = scan.ranges[k];
      if (r < cell) cell = r;  // the empty marker exceeds range_max, so any return beats it
    };
    if (subset.empty())
      for (std::size_t i = 0; i < cloud.size(); ++i) consider(i);
    else
      for (std::uint32_t i : subset) consider(i);
  });
  return {};
}

}  // namespace lidarloc
