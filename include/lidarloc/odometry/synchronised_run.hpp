#pragma once
/// @file
/// Synchronised run files: ground truth and wheel counts of the same control cycle on one line,
/// `t x y yaw ticks_a ticks_b` (comma- and/or blank-separated) — the layout of OptiOdom's
/// `<id>_run-0N.csv` (the OptiOdom differential-drive data of Sousa et al. 2022: 20 Hz, no header,
/// counts *per cycle*, right wheel before left). Parsed into the tick samples and stamped poses that
/// make_calibration_run pairs (trajectory_calibration.hpp), so calibration and evaluation code read
/// the dataset in one place.
///
/// Format rules: blank lines and '#' comments are skipped anywhere; lines before the first data line
/// whose first field is not a number are a header; every data line has exactly six finite fields,
/// counts integral, times non-decreasing. Anything else is an error naming the source, the line and
/// the cause (a dropped line would silently lose one cycle's motion).
/// Heap: the parsed rows. Thread safety: pure functions.

#include <string>
#include <string_view>
#include <vector>

#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/detail/text_lines.hpp"
#include "lidarloc/odometry/tick_log.hpp"
#include "lidarloc/core/stamped_pose.hpp"
#include "lidarloc/odometry/trajectory_calibration.hpp"

namespace lidarloc {

/// Which count column is which wheel. OptiOdom writes the right wheel first (SOURCE.md).
struct SynchronisedRunLayout {
  bool right_wheel_first = true;
};

/// The run as parsed: one tick sample (per-cycle counts) and one ground-truth pose per line.
struct SynchronisedRun {
  std::vector<TickSample> samples;
  std::vector<StampedPose2> truth;  ///< T_world_base at each line's time
};

/// Parses a synchronised run held in `text`; `source` names it in messages ("FILE:LINE: cause").
inline Result<SynchronisedRun> parse_synchronised_run(std::string_view text, std::string_view source = "<run>",
                                                      SynchronisedRunLayout layout = {}) {
  using namespace text_detail;
  SynchronisedRun run;
  DataLineReader lines(text, source);
  LineFields f;
  while (lines.next(f)) {
    const std::size_t n = lines.line_number();
    double v[4] = {0, 0, 0, 0};
    if (f.count != 6)
      return Status(ErrorCode::parse_error, where(source, n) + "expected 6 fields (t x y yaw ticks ticks), found " +
                                                std::to_string(f.count));
    if (Status bad = parse_stamped_pose_fields(f, source, n, v); !bad.ok()) return bad;
    std::int64_t counts[2] = {0, 0};
    for (int k = 0; k < 2; ++k)
      if (!parse_count(f.field[4 + k], counts[k]))
        return Status(ErrorCode::parse_error, where(source, n) + "count '" + std::string(f.field[4 + k]) +
                                                  "' is not an integer");
    if (!run.samples.empty() && v[0] < run.samples.back().t_s)
      return Status(ErrorCode::parse_error, where(source, n) + "time goes backwards");
    TickSample s;
    s.t_s = v[0];
    s.right_ticks = layout.right_wheel_first ? counts[0] : counts[1];
    s.left_ticks = layout.right_wheel_first ? counts[1] : counts[0];
    run.samples.push_back(s);
    run.truth.push_back({v[0], Pose2d(v[1], v[2], v[3])});
  }
  if (!lines.status().ok()) return lines.status();
  if (run.samples.empty()) return Status(ErrorCode::empty_input, std::string(source) + ": no data lines");
  return run;
}

/// Reads a synchronised run file and pairs it for calibration (make_calibration_run).
inline Result<CalibrationRun> read_synchronised_calibration_run(const std::string& path,
                                                                SynchronisedRunLayout layout = {}) {
  Result<std::string> text = text_detail::read_text_file(path);
  if (!text.ok()) return text.status();
  Result<SynchronisedRun> run = parse_synchronised_run(text.value(), path, layout);
  if (!run.ok()) return run.status();
  Result<CalibrationRun> paired = make_calibration_run(run.value().samples, run.value().truth);
  if (!paired.ok()) return Status(paired.status().code(), path + ": " + paired.status().message());
  return paired;
}

}  // namespace lidarloc
