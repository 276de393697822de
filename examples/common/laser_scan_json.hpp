#pragma once
// sensor_msgs/LaserScan as JSON for the tools (not part of the library): parsing with nlohmann-json
// (field names of sensor_msgs/LaserScan; a range that is null, NaN, non-numeric, below range_min
// or above range_max is "no return") and compact writing (no return → null).

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <nlohmann/json.hpp>

#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/laser_scan.hpp"

namespace lidarloc::cli {

/// Fills `scan` from a JSON object; false with `error` set when a required field is missing or
/// has the wrong type. Required: angle_min, range_max, ranges, and angle_increment or angle_max.
inline bool scan_from_json(const nlohmann::json& j, LaserScan& scan, std::string& error) {
  if (!j.is_object()) {
    error = "a scan must be a JSON object";
    return false;
  }
  auto number = [&](const char* key, float& out, bool required) {
    auto it = j.find(key);
    if (it == j.end() || it->is_null()) {
      if (required) error = std::string("scan: missing \"") + key + "\"";
      return !required;
    }
    if (!it->is_number()) {
      error = std::string("scan: \"") + key + "\" must be a number";
      return false;
    }
    out = it->get<float>();
    return true;
  };
  scan = LaserScan{};
  if (!number("angle_min", scan.angle_min, true) || !number("range_max", scan.range_max, true) ||
      !number("range_min", scan.range_min, false) || !number("angle_max", scan.angle_max, false) ||
      !number("time_increment", scan.time_increment, false) || !number("scan_time", scan.scan_time, false))
    return false;
  auto r = j.find("ranges");
  if (r == j.end() || !r->is_array()) {
    error = "scan: \"ranges\" must be an array";
    return false;
  }
  scan.ranges.reserve(r->size());
  for (const auto& v : *r) scan.ranges.push_back(v.is_number() ? v.get<float>() : std::numeric_limits<float>::quiet_NaN());
  auto inc = j.find("angle_increment");
  if (inc != j.end() && inc->is_number()) {
    scan.angle_increment = inc->get<float>();
  } else if (j.contains("angle_max") && j["angle_max"].is_number() && scan.ranges.size() > 1) {
    scan.angle_increment = (scan.angle_max - scan.angle_min) / float(scan.ranges.size() - 1);
  } else {
    error = "scan: missing \"angle_increment\" (and no angle_max to derive it)";
    return false;
  }
  if (j.contains("stamp") && j["stamp"].is_number()) scan.stamp = j["stamp"].get<double>();
  if (j.contains("intensities") && j["intensities"].is_array() && j["intensities"].size() == scan.ranges.size())
    for (const auto& v : j["intensities"]) scan.intensities.push_back(v.is_number() ? v.get<float>() : 0.f);
  const Status s = scan.validate();
  if (!s.ok()) {
    error = s.message();
    return false;
  }
  return true;
}

/// [x, y, yaw] → pose; false with `error` if not three finite numbers.
inline bool pose_from_json(const nlohmann::json& j, Pose2d& out, std::string& error, const char* what) {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number()) {
    error = std::string(what) + " must be [x, y, yaw]";
    return false;
  }
  out = Pose2d(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
  if (!out.is_finite()) {
    error = std::string(what) + " must be finite";
    return false;
  }
  return true;
}

inline void append_float(std::string& s, double v, const char* fmt = "%.6g") {
  if (!std::isfinite(v)) {
    s += "null";
    return;
  }
  char buf[40];
  std::snprintf(buf, sizeof buf, fmt, v);
  s += buf;
}

inline std::string pose_to_json(const Pose2d& p) {
  std::string s = "[";
  append_float(s, p.x, "%.9g");
  s += ", ";
  append_float(s, p.y, "%.9g");
  s += ", ";
  append_float(s, p.yaw, "%.9g");
  return s + "]";
}

/// A LaserScan as a JSON object with sensor_msgs/LaserScan field names; no return → null.
inline std::string scan_to_json(const LaserScan& scan) {
  std::string s = "{\"stamp\": ";
  append_float(s, scan.stamp, "%.9g");
  s += ", \"angle_min\": ";
  append_float(s, scan.angle_min, "%.9g");
  s += ", \"angle_max\": ";
  append_float(s, scan.angle_max, "%.9g");
  s += ", \"angle_increment\": ";
  append_float(s, scan.angle_increment, "%.9g");
  s += ", \"time_increment\": ";
  append_float(s, scan.time_increment);
  s += ", \"scan_time\": ";
  append_float(s, scan.scan_time);
  s += ", \"range_min\": ";
  append_float(s, scan.range_min);
  s += ", \"range_max\": ";
  append_float(s, scan.range_max);
  s += ", \"ranges\": [";
  for (std::size_t k = 0; k < scan.ranges.size(); ++k) {
    if (k) s += ", ";
    const float r = scan.ranges[k];
    if (scan.is_valid_range(r)) append_float(s, r, "%.4f");
    else s += "null";
  }
  return s + "]}";
}

}  // namespace lidarloc::cli
