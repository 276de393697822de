#pragma once
/// @file
/// StampedPose2 — lidarloc's one stamped planar pose (a trajectory sample, motion-capture ground
/// truth: T_world_base at t_s), interpolation of a time-sorted sequence of them, and the one reader
/// of `t x y yaw` pose files.
///
/// Pose files: one pose per data line, `t x y yaw` (s, m, m, rad), fields separated by commas
/// and/or blanks; '#' comments and blank lines skipped anywhere, header lines before the first
/// data line skipped (core/detail/text_lines.hpp). What a file may contain beyond that is the
/// caller's contract (PoseFileRules): exactly four fields or more (extra columns ignored); times
/// non-decreasing or in any order (then sorted, stable). Any other content is an error naming
/// the source, the line and the cause.
///
/// Heap: the parsed poses. Thread safety: pure functions.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/detail/text_lines.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/span.hpp"

namespace lidarloc {

struct StampedPose2 {
  double t_s = 0;  ///< s
  Pose2d pose;     ///< T_world_base at t_s
};

/// Pose at time `t_s`, linear in x, y and in the (shortest) yaw difference between the two
/// neighbouring samples of `poses` (sorted by non-decreasing time). Returns false when t_s lies
/// outside [front().t_s, back().t_s] or is NaN. `hint` (in/out) is the index of the sample at or
/// before the previous query: sweeping increasing times costs O(1) per query.
inline bool interpolate_pose(Span<const StampedPose2> poses, double t_s, Pose2d& out, std::size_t& hint) {
  if (poses.empty() || !(t_s >= poses[0].t_s) || !(t_s <= poses[poses.size() - 1].t_s)) return false;
  if (hint >= poses.size() || poses[hint].t_s > t_s) hint = 0;
  while (hint + 1 < poses.size() && poses[hint + 1].t_s <= t_s) ++hint;
  const StampedPose2& a = poses[hint];
  if (hint + 1 == poses.size() || a.t_s == t_s) {
    out = a.pose;
    return true;
  }
  const StampedPose2& b = poses[hint + 1];
  const double u = (t_s - a.t_s) / (b.t_s - a.t_s);  // b.t_s > t_s > a.t_s here
  out = Pose2d(a.pose.x + u * (b.pose.x - a.pose.x), a.pose.y + u * (b.pose.y - a.pose.y),
               a.pose.yaw + u * angle_diff(b.pose.yaw, a.pose.yaw));
  return true;
}

/// Sorts by time, keeping the file order of equal stamps.
inline void sort_by_time(std::vector<StampedPose2>& poses) {
  std::stable_sort(poses.begin(), poses.end(),
                   [](const StampedPose2& a, const StampedPose2& b) { return a.t_s < b.t_s; });
}

/// What a pose file may contain besides `t x y yaw` lines (see the file comment).
struct PoseFileRules {
  bool extra_fields = false;  ///< true: columns after yaw are ignored; false: exactly 4 fields
  bool any_order = false;     ///< true: the poses are sorted by time; false: times must not decrease
};

/// Parses a pose file held in `text`; `source` names it in messages ("SOURCE:LINE: cause").
/// An empty file (no data line) is ErrorCode::empty_input.
inline Result<std::vector<StampedPose2>> parse_pose_file(std::string_view text, std::string_view source = "<poses>",
                                                         const PoseFileRules& rules = {}) {
  using namespace text_detail;
  std::vector<StampedPose2> poses;
  DataLineReader lines(text, source);
  LineFields f;
  while (lines.next(f)) {
    const std::size_t n = lines.line_number();
    if (rules.extra_fields ? f.count < 4 : f.count != 4)
      return Status(ErrorCode::parse_error, where(source, n) + (rules.extra_fields ? "expected at least" : "expected") +
                                                " 4 fields (t x y yaw), found " + std::to_string(f.count));
    double v[4] = {0, 0, 0, 0};
    if (Status bad = parse_stamped_pose_fields(f, source, n, v); !bad.ok()) return bad;
    if (!rules.any_order && !poses.empty() && v[0] < poses.back().t_s)
      return Status(ErrorCode::parse_error, where(source, n) + "time goes backwards");
    poses.push_back({v[0], Pose2d(v[1], v[2], v[3])});
  }
  if (!lines.status().ok()) return lines.status();
  if (poses.empty()) return Status(ErrorCode::empty_input, std::string(source) + ": no data lines");
  if (rules.any_order) sort_by_time(poses);
  return poses;
}

/// Reads and parses a pose file (see parse_pose_file).
inline Result<std::vector<StampedPose2>> read_pose_file(const std::string& path, const PoseFileRules& rules = {}) {
  Result<std::string> text = text_detail::read_text_file(path);
  if (!text.ok()) return text.status();
  return parse_pose_file(text.value(), path, rules);
}

}  // namespace lidarloc
