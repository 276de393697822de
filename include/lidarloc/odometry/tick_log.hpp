#pragma once
/// @file
/// Wheel-tick logs: text lines `t left_ticks right_ticks [gyro_z_rad_s]` (comma- and/or blank-
/// separated), as read by the odometry tools, and their conversion to per-sample increments.
///
/// Format rules (the odometry_replay / odometry_calibrate contract):
///  - blank lines and lines starting with '#' are skipped anywhere; lines before the first data line
///    whose first field is not a number are a header and skipped; a UTF-8 BOM is ignored;
///  - every data line has the field count of the first one (3, or 4 with the gyro's yaw rate in
///    rad/s, CCW positive); counts are integers (an integral decimal such as "42.0" is accepted);
///    times are finite, non-decreasing seconds;
///  - anything else is an error naming the source, the line number and the cause (never skipped:
///    a dropped line of cumulative counts would silently corrupt the increments that follow).
/// Heap: the parsed rows. Thread safety: pure functions.

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "lidarloc/core/result.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/core/detail/text_lines.hpp"
#include "lidarloc/odometry/encoder.hpp"

namespace lidarloc {

/// One line of a tick log as written (counts cumulative or per sample, depending on the log).
struct TickLogRow {
  double t_s = 0;
  std::int64_t left = 0;
  std::int64_t right = 0;
  double gyro_z_rad_s = std::numeric_limits<double>::quiet_NaN();  ///< NaN without a gyro column
};

struct TickLog {
  std::vector<TickLogRow> rows;
  bool has_gyro = false;
  std::vector<std::size_t> line_numbers;  ///< source line of each row (for messages)
};

/// One sample as the odometry consumes it: counts rolled since the previous sample.
struct TickSample {
  double t_s = 0;
  std::int64_t left_ticks = 0;
  std::int64_t right_ticks = 0;
  double gyro_z_rad_s = std::numeric_limits<double>::quiet_NaN();  ///< NaN without a gyro
};

/// Parses a tick log held in `text`; `source` names it in messages ("FILE:LINE: cause").
inline Result<TickLog> parse_tick_log(std::string_view text, std::string_view source = "<ticks>") {
  using namespace text_detail;
  TickLog log;
  DataLineReader lines(text, source);
  LineFields f;
  std::size_t fields_expected = 0;
  while (lines.next(f)) {
    const std::size_t n = lines.line_number();
    if (f.count != 3 && f.count != 4)
      return Status(ErrorCode::parse_error, where(source, n) + "expected 3 or 4 fields (t left_ticks right_ticks "
                                                               "[gyro_z_rad_s]), found " + std::to_string(f.count));
    if (fields_expected == 0) {
      fields_expected = f.count;
      log.has_gyro = f.count == 4;
    } else if (f.count != fields_expected) {
      return Status(ErrorCode::parse_error, where(source, n) + std::to_string(f.count) + " fields where the first data "
                                                               "line had " + std::to_string(fields_expected));
    }
    TickLogRow r;
    if (!parse_double(f.field[0], r.t_s))
      return Status(ErrorCode::parse_error, where(source, n) + "time '" + std::string(f.field[0]) + "' is not a finite number");
    if (!parse_count(f.field[1], r.left))
      return Status(ErrorCode::parse_error, where(source, n) + "left count '" + std::string(f.field[1]) + "' is not an integer");
    if (!parse_count(f.field[2], r.right))
      return Status(ErrorCode::parse_error, where(source, n) + "right count '" + std::string(f.field[2]) + "' is not an integer");
    if (log.has_gyro && !parse_double(f.field[3], r.gyro_z_rad_s))
      return Status(ErrorCode::parse_error,
                    where(source, n) + "gyro rate '" + std::string(f.field[3]) + "' is not a finite number");
    if (!log.rows.empty() && r.t_s < log.rows.back().t_s)
      return Status(ErrorCode::parse_error, where(source, n) + "time goes backwards");
    log.rows.push_back(r);
    log.line_numbers.push_back(n);
  }
  if (!lines.status().ok()) return lines.status();
  if (log.rows.empty()) return Status(ErrorCode::empty_input, std::string(source) + ": no data lines");
  return log;
}

/// Reads and parses a tick log file.
inline Result<TickLog> read_tick_log(const std::string& path) {
  Result<std::string> text = text_detail::read_text_file(path);
  if (!text.ok()) return text.status();
  return parse_tick_log(text.value(), path);
}

/// Per-sample increments from a log. `cumulative`: the rows hold readings of free-running
/// `counter_bits`-wide counters (wrap-around handled by tick_delta); otherwise they hold counts per
/// sample. Either way the first sample is the start and carries no motion (its counts happened
/// before its time stamp).
inline std::vector<TickSample> tick_log_to_samples(const TickLog& log, bool cumulative, int counter_bits = 64) {
  std::vector<TickSample> out(log.rows.size());
  for (std::size_t i = 0; i < log.rows.size(); ++i) {
    const TickLogRow& r = log.rows[i];
    TickSample& s = out[i];
    s.t_s = r.t_s;
    s.gyro_z_rad_s = r.gyro_z_rad_s;
    if (i == 0) continue;
    if (cumulative) {
      s.left_ticks = tick_delta(log.rows[i - 1].left, r.left, counter_bits);
      s.right_ticks = tick_delta(log.rows[i - 1].right, r.right, counter_bits);
    } else {
      s.left_ticks = r.left;
      s.right_ticks = r.right;
    }
  }
  return out;
}

}  // namespace lidarloc
