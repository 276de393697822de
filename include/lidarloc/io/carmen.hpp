#pragma once
/// @file
/// CARMEN log reader (the format of the Radish / Freiburg SLAM-evaluation logs, e.g. intel.clf).
///
/// One message per line, whitespace-separated, `#` lines are comments. Parsed messages:
///  - `FLASER n r1…rn x y θ odom_x odom_y odom_θ ipc_timestamp host logger_timestamp` (front laser;
///    `RLASER` is the rear laser, same layout): ranges in metres; x y θ is the laser's pose and
///    odom_* the robot's odometry pose, both in the odometry frame.
///  - `ROBOTLASER1 laser_type start_angle fov angular_res max_range accuracy remission_mode n r1…rn
///    m rem1…remm laser_x laser_y laser_θ robot_x robot_y robot_θ tv rv forward_safety
///    side_safety turn_axis ipc_timestamp host logger_timestamp`.
///  - `ODOM x y θ tv rv accel ipc_timestamp host logger_timestamp`.
///  - `PARAM name value [host logger_timestamp]` (e.g. `robot_frontlaser_offset`: the front
///    laser's offset along the robot's x axis, m).
/// Other message types are counted and skipped. A malformed line (too few fields, a non-number, a
/// reading count that does not fit) is skipped and reported as `file:line: cause` in `issues`;
/// the rest of the log is still read. Only an unreadable file fails the whole read.
///
/// FLASER/RLASER carry no beam geometry: the scan spans `flaser_fov_rad` (default 180°) starting
/// at −fov/2, with fov/n between beams for an even n (180 beams → 1°, as in the Intel and ACES
/// logs) and fov/(n−1) for an odd n (181 → 1°, both ends included). Max-range readings (the
/// scanner's "no return", e.g. 81.83 m in intel.clf, 50.00 m in aces.clf) are recognised by
/// `max_range_m`: 0 = automatic (the largest reading of the log, when it recurs in at least 0.1 %
/// of the readings (and 10 times), is taken as "no return" and range_max is set just below it).
///
/// Heap: the log is held in memory (≈ 1 KB per 180-beam scan). Thread safety: reentrant.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/laser_scan.hpp"

namespace lidarloc {

enum class CarmenLaserKind { flaser, rlaser, robotlaser1 };

inline const char* to_string(CarmenLaserKind k) {
  switch (k) {
    case CarmenLaserKind::flaser: return "FLASER";
    case CarmenLaserKind::rlaser: return "RLASER";
    case CarmenLaserKind::robotlaser1: return "ROBOTLASER1";
  }
  return "unknown";
}

struct CarmenLaser {
  CarmenLaserKind kind = CarmenLaserKind::flaser;
  LaserScan scan;             ///< stamp = ipc_timestamp
  Pose2d laser_pose;          ///< odometry frame (FLASER x y θ, ROBOTLASER1 laser_pose)
  Pose2d robot_pose;          ///< odometry frame (FLASER odom_*, ROBOTLASER1 robot_pose)
  int laser_type = -1;        ///< ROBOTLASER1 only
  double ipc_timestamp = 0;   ///< s (the key the Freiburg relation files refer to)
  double logger_timestamp = 0;
  std::size_t line = 0;       ///< 1-based line in the file
};

struct CarmenOdometry {
  Pose2d pose;                ///< odometry frame
  double tv = 0, rv = 0, accel = 0;  ///< m/s, rad/s, m/s²
  double ipc_timestamp = 0;
  double logger_timestamp = 0;
  std::size_t line = 0;
};

struct CarmenIssue {
  std::size_t line = 0;
  std::string message;        ///< "file:line: cause"
};

struct CarmenLog {
  std::vector<CarmenLaser> lasers;         ///< in file order, all kinds
  std::vector<CarmenOdometry> odometry;    ///< in file order
  std::vector<std::pair<std::string, std::string>> params;  ///< PARAM name, value
  std::vector<CarmenIssue> issues;         ///< malformed lines (skipped), first max_issues
  std::size_t issue_count = 0;             ///< all malformed lines
  std::size_t unknown_lines = 0;           ///< well-formed but unhandled message types
  std::size_t lines = 0;

  /// The PARAM value for `name`, if present (last one wins).
  std::optional<std::string> param(std::string_view name) const;
  /// `PARAM robot_frontlaser_offset` as a number, if present and numeric.
  std::optional<double> front_laser_offset_m() const;
  /// T_base_laser of the front laser: from robot_frontlaser_offset when present, else from the
  /// first ROBOTLASER1's robot→laser poses, else identity.
  Pose2d front_laser_mount() const;
};

struct CarmenReadOptions {
  double flaser_fov_rad = 3.14159265358979323846;  ///< angular span of FLASER/RLASER scans
  double max_range_m = 0.0;   ///< readings ≥ this are "no return"; 0 = automatic (see above)
  std::size_t max_issues = 1000;  ///< record at most this many issues (all are counted in issue_count)
};

/// Parses CARMEN text; `name` prefixes the issue messages. Never fails: bad lines become issues.
CarmenLog parse_carmen_log(std::string_view text, const std::string& name = "<memory>",
                           const CarmenReadOptions& options = {});

/// Reads a CARMEN log file; fails only when the file cannot be read.
Result<CarmenLog> read_carmen_log(const std::string& path, const CarmenReadOptions& options = {});

}  // namespace lidarloc
