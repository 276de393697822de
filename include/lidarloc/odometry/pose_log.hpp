#pragma once
/// @file
/// Pose logs: text lines `t x y yaw` (s, m, m, rad; comma- and/or blank-separated), e.g. the
/// ground truth read by odometry_calibrate or the output of odometry_replay. Same rules as tick
/// logs (tick_log.hpp): '#' comments and blank lines skipped, header lines before the first data
/// line skipped, exactly 4 finite numbers per data line, non-decreasing times; anything else is an
/// error naming the source, line and cause. Heap: the parsed poses. Thread safety: pure functions.

#include <string>
#include <string_view>
#include <vector>

#include "lidarloc/core/result.hpp"
#include "lidarloc/odometry/detail/text_fields.hpp"
#include "lidarloc/odometry/timed_pose.hpp"

namespace lidarloc {

inline Result<std::vector<TimedPose>> parse_pose_log(std::string_view text, std::string_view source = "<poses>") {
  using namespace odometry_detail;
  std::vector<TimedPose> poses;
  DataLineReader lines(text, source);
  LineFields f;
  while (lines.next(f)) {
    const std::size_t n = lines.line_number();
    double v[4] = {0, 0, 0, 0};
    if (f.count != 4)
      return Status(ErrorCode::parse_error,
                    where(source, n) + "expected 4 fields (t x y yaw), found " + std::to_string(f.count));
    if (Status bad = parse_stamped_pose_fields(f, source, n, v); !bad.ok()) return bad;
    if (!poses.empty() && v[0] < poses.back().t_s)
      return Status(ErrorCode::parse_error, where(source, n) + "time goes backwards");
    poses.push_back({v[0], Pose2d(v[1], v[2], v[3])});
  }
  if (!lines.status().ok()) return lines.status();
  if (poses.empty()) return Status(ErrorCode::empty_input, std::string(source) + ": no data lines");
  return poses;
}

inline Result<std::vector<TimedPose>> read_pose_log(const std::string& path) {
  Result<std::string> text = odometry_detail::read_text_file(path);
  if (!text.ok()) return text.status();
  return parse_pose_log(text.value(), path);
}

}  // namespace lidarloc
