#pragma once
/// @file
/// LaserScan — a planar range scan mirroring sensor_msgs/LaserScan, and its conversion to points.
///
/// Beam k points at angle angle_min + k·angle_increment in the sensor frame (REP-103: x forward,
/// y left, angles CCW from x). A beam whose range is NaN, infinite, below range_min or above
/// range_max is "no return". Owns its ranges; reuse one object per stream to avoid reallocation.

#include <cmath>
#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"

namespace lidarloc {

struct LaserScan {
  float angle_min = 0.f;        ///< rad, angle of beam 0
  float angle_max = 0.f;        ///< rad, angle of the last beam (informative; angle_increment rules)
  float angle_increment = 0.f;  ///< rad between beams (negative for clockwise scanners)
  float time_increment = 0.f;   ///< s between beams
  float scan_time = 0.f;        ///< s between scans
  float range_min = 0.f;        ///< m
  float range_max = 0.f;        ///< m
  std::vector<float> ranges;       ///< m
  std::vector<float> intensities;  ///< empty or one per beam
  double stamp = 0.0;              ///< s, acquisition time of beam 0

  std::size_t size() const { return ranges.size(); }

  float angle(std::size_t k) const { return angle_min + float(k) * angle_increment; }

  bool is_valid_range(float r) const {
    return std::isfinite(r) && r >= range_min && r <= range_max && r > 0.f;
  }
  bool is_valid(std::size_t k) const { return is_valid_range(ranges[k]); }

  std::size_t valid_count() const {
    std::size_t n = 0;
    for (float r : ranges) n += is_valid_range(r) ? 1u : 0u;
    return n;
  }

  /// Says what is wrong with the scan's metadata (not with individual ranges, which may be invalid).
  Status validate() const {
    if (!std::isfinite(angle_min) || !std::isfinite(angle_increment) || angle_increment == 0.f)
      return {ErrorCode::invalid_argument, "LaserScan: angle_min/angle_increment must be finite and increment non-zero"};
    if (!std::isfinite(range_max) || !(range_max > 0.f) || !(range_min >= 0.f) || range_min >= range_max)
      return {ErrorCode::invalid_argument, "LaserScan: need 0 <= range_min < range_max (finite)"};
    if (!intensities.empty() && intensities.size() != ranges.size())
      return {ErrorCode::invalid_argument, "LaserScan: intensities must be empty or one per range"};
    if (std::abs(double(angle_increment) * double(ranges.size())) > 4.0 * pi_v<double>)
      return {ErrorCode::invalid_argument, "LaserScan: beams span more than two turns"};
    return {};
  }
};

/// End points of the valid beams in the sensor frame, appended to `out` after clearing it.
/// `beam_index` (optional) receives the beam number of each point, keeping the angular order.
template <typename Scalar>
void scan_to_points(const LaserScan& scan, std::vector<Eigen::Matrix<Scalar, 2, 1>>& out,
                    std::vector<int>* beam_index = nullptr) {
  out.clear();
  if (beam_index) beam_index->clear();
  for (std::size_t k = 0; k < scan.ranges.size(); ++k) {
    const float r = scan.ranges[k];
    if (!scan.is_valid_range(r)) continue;
    const double a = double(scan.angle_min) + double(k) * double(scan.angle_increment);
    out.emplace_back(Scalar(r * std::cos(a)), Scalar(r * std::sin(a)));
    if (beam_index) beam_index->push_back(int(k));
  }
}

/// As scan_to_points, then mapped through T_frame_sensor (e.g. the laser mount on the robot base).
template <typename Scalar>
void scan_to_points(const LaserScan& scan, const Pose2<Scalar>& T_frame_sensor,
                    std::vector<Eigen::Matrix<Scalar, 2, 1>>& out,
                    std::vector<int>* beam_index = nullptr) {
  scan_to_points(scan, out, beam_index);
  for (auto& p : out) p = T_frame_sensor * p;
}

}  // namespace lidarloc
