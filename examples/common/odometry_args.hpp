#pragma once
// Wheel parameters and tick-log loading shared by odometry_replay and odometry_calibrate
// (examples/, not part of the library).

#include <cstdio>
#include <iostream>
#include <iterator>
#include <string>
#include <vector>

#include "common/cli.hpp"
#include "lidarloc/odometry/diff_drive.hpp"
#include "lidarloc/odometry/tick_log.hpp"

namespace lidarloc::cli {

inline std::vector<OptionSpec> wheel_option_specs() {
  return {{"--ticks-per-rev", "N", "encoder counts per wheel revolution as logged (required)"},
          {"--quadrature", "K", "multiply --ticks-per-rev by K (1, 2 or 4) when N is the encoder's line count (default 1)"},
          {"--wheel-diameter", "D", "diameter of both wheels (m)"},
          {"--wheel-diameter-left", "DL", "left wheel diameter (m), with --wheel-diameter-right"},
          {"--wheel-diameter-right", "DR", "right wheel diameter (m), with --wheel-diameter-left"},
          {"--wheelbase", "B", "distance between the wheels (m, required)"},
          {"--increments", "", "counts are per sample (default: cumulative counter readings)"},
          {"--counter-bits", "N", "width of the wrapping counters for cumulative counts: 8..64 (default 64)"}};
}

/// Reads the wheel options; on a problem records it in args (check args.ok()).
inline DiffDriveParams<double> wheel_params_from(Args& args) {
  DiffDriveParams<double> p;
  if (!args.has("--ticks-per-rev")) args.set_error("--ticks-per-rev is required");
  if (!args.has("--wheelbase")) args.set_error("--wheelbase is required");
  const bool both = args.has("--wheel-diameter-left") && args.has("--wheel-diameter-right");
  const bool one = args.has("--wheel-diameter-left") || args.has("--wheel-diameter-right");
  if (args.has("--wheel-diameter") == one || (one && !both))
    args.set_error("give either --wheel-diameter D or both --wheel-diameter-left DL and --wheel-diameter-right DR");
  const long long quadrature = args.get_int("--quadrature", 1);
  if (quadrature != 1 && quadrature != 2 && quadrature != 4) args.set_error("--quadrature must be 1, 2 or 4");
  p.ticks_per_rev = args.get_double("--ticks-per-rev", 0.0) * double(quadrature);
  const double d = args.get_double("--wheel-diameter", 0.0);
  p.wheel_diameter_left_m = both ? args.get_double("--wheel-diameter-left", 0.0) : d;
  p.wheel_diameter_right_m = both ? args.get_double("--wheel-diameter-right", 0.0) : d;
  p.wheelbase_m = args.get_double("--wheelbase", 0.0);
  if (!args.ok()) return p;
  if (const char* why = p.invalid_reason()) args.set_error(why);
  return p;
}

inline int counter_bits_from(Args& args) {
  const long long bits = args.get_int("--counter-bits", 64);
  if (bits < 8 || bits > 64) args.set_error("--counter-bits must be in [8, 64]");
  return int(bits);
}

/// A tick log from a file, or from stdin for "-".
inline Result<TickLog> load_tick_log(const std::string& path) {
  if (path != "-") return read_tick_log(path);
  const std::string text((std::istreambuf_iterator<char>(std::cin)), std::istreambuf_iterator<char>());
  return parse_tick_log(text, "<stdin>");
}

/// Splits "a,b,c" (paths of several runs).
inline std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::size_t b = 0;
  while (b <= s.size()) {
    const std::size_t e = s.find(',', b);
    out.push_back(s.substr(b, e == std::string::npos ? std::string::npos : e - b));
    if (e == std::string::npos) break;
    b = e + 1;
  }
  return out;
}

}  // namespace lidarloc::cli
