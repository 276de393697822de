#pragma once
/// @file
/// FlangeCalibration — the camera, the LiDAR → camera extrinsics and the flange's size, read from
/// the flat YAML file of the `flange_locate` tool (issue 6):
///
///     fx: 1430.53         # pixels
///     fy: 1430.67
///     cx: 641.6
///     cy: 346.85
///     width: 1280
///     height: 720
///     k1: -0.08           # Brown–Conrady
///     k2: 0.12
///     p1: 0.0008
///     p2: -0.0006
///     k3: 0.0             # optional
///     R: [0.106, -0.9941, 0.0216, -0.024, -0.0242, -0.994, 0.9941, 0.1054, -0.0264]  # row-major
///     t: [0.0563, -0.1091, -0.7796]   # p_cam = R·p_lidar + t, metres
///     flange_outer_diameter: 0.140    # metres
///     flange_inner_diameter: 0.045
///
/// Accepted: one `key: value` per line, `#` comments, numbers in any strtod form, sequences in flow
/// style (`[a, b, c]`, possibly continued over several lines) or block style (`- a` lines under
/// the key). Not accepted (reported with the line): nesting, unknown keys, duplicates, missing
/// required keys, wrong element counts, non-numbers, R farther than 0.05 (‖RᵀR − I‖_F) from a
/// rotation. R is re-orthonormalised: calibration files print 4 digits (the paper's R, eq. (3), is
/// 0.011 off). Never throws.
///
/// Frames: camera x right, y down, z optical axis; LiDAR REP-103.

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/camera/extrinsics.hpp"
#include "lidarloc/camera/pinhole_camera.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/rigid3.hpp"
#include "lidarloc/flange/flange_geometry.hpp"

namespace lidarloc {

struct FlangeCalibration {
  PinholeCamera<double> camera;
  Rigid3d T_cam_lidar = Rigid3d::Identity();  ///< p_cam = R·p_lidar + t
  FlangeGeometry geometry;
  double rotation_error = 0;                  ///< ‖RᵀR − I‖ of the file's R before re-orthonormalisation
};

namespace detail {

inline std::string calib_trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && (s[a] == ' ' || s[a] == '\t' || s[a] == '\r')) ++a;
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t' || s[b - 1] == '\r')) --b;
  return s.substr(a, b - a);
}

inline bool calib_number(const std::string& text, double& out) {
  const std::string s = calib_trim(text);
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && errno != ERANGE && std::isfinite(out);
}

/// Splits "a, b, c" into numbers; false (with the bad element in `bad`) on a non-number.
inline bool calib_numbers(const std::string& list, std::vector<double>& out, std::string& bad) {
  std::size_t start = 0;
  const std::string body = calib_trim(list);
  if (body.empty()) return true;
  while (start <= body.size()) {
    std::size_t comma = body.find(',', start);
    if (comma == std::string::npos) comma = body.size();
    double v = 0;
    const std::string item = body.substr(start, comma - start);
    if (!calib_number(item, v)) {
      bad = calib_trim(item);
      return false;
    }
    out.push_back(v);
    start = comma + 1;
  }
  return true;
}

}  // namespace detail

/// Parses the calibration text; `name` (a file name) prefixes every error as "name:line: cause".
inline Result<FlangeCalibration> parse_flange_calibration(const std::string& text, const std::string& name = "calib") {
  struct Entry {
    const char* key;
    std::size_t count;  // numbers expected
    bool required;
    std::vector<double> values;
    int line = 0;
  };
  Entry entries[] = {{"fx", 1, true, {}},     {"fy", 1, true, {}},     {"cx", 1, true, {}},     {"cy", 1, true, {}},
                     {"width", 1, true, {}},  {"height", 1, true, {}}, {"k1", 1, true, {}},     {"k2", 1, true, {}},
                     {"p1", 1, true, {}},     {"p2", 1, true, {}},     {"k3", 1, false, {}},    {"R", 9, true, {}},
                     {"t", 3, true, {}},      {"flange_outer_diameter", 1, true, {}},
                     {"flange_inner_diameter", 1, true, {}}};
  auto where = [&](int line) { return name + ":" + std::to_string(line) + ": "; };
  auto error = [&](int line, const std::string& why) {
    return Result<FlangeCalibration>(ErrorCode::parse_error, where(line) + why);
  };

  std::istringstream in(text);
  std::string raw;
  int line_no = 0;
  Entry* open_block = nullptr;  // key awaiting "- x" lines
  Entry* open_flow = nullptr;   // "[" not yet closed
  std::string flow;
  int flow_line = 0;
  auto finish_flow = [&](std::string& why) {
    std::string bad;
    if (!detail::calib_numbers(flow, open_flow->values, bad)) {
      why = "'" + bad + "' is not a number in " + open_flow->key;
      return false;
    }
    open_flow = nullptr;
    return true;
  };
  while (std::getline(in, raw)) {
    ++line_no;
    if (raw.find('\0') != std::string::npos) return error(line_no, "binary data (NUL byte)");
    std::string line = raw;
    const std::size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    const std::string s = detail::calib_trim(line);
    if (s.empty() || s == "---" || s == "...") continue;
    if (open_flow) {
      const std::size_t close = s.find(']');
      if (close == std::string::npos) {
        flow += (flow.empty() ? "" : ",") + s;
        continue;
      }
      if (!detail::calib_trim(s.substr(close + 1)).empty()) return error(line_no, "text after ']'");
      flow += (flow.empty() ? "" : ",") + s.substr(0, close);
      // "a, b,\n c" leaves ",," — drop empty items produced by a trailing comma on a line.
      std::string cleaned;
      for (std::size_t i = 0; i < flow.size(); ++i)
        if (!(flow[i] == ',' && (cleaned.empty() || cleaned.back() == ','))) cleaned += flow[i];
      flow = cleaned;
      std::string why;
      if (!finish_flow(why)) return error(flow_line, why);
      continue;
    }
    if (s[0] == '-' && (s.size() == 1 || s[1] == ' ' || s[1] == '\t')) {
      if (!open_block) return error(line_no, "sequence item without a key");
      double v = 0;
      if (!detail::calib_number(s.substr(1), v))
        return error(line_no, "'" + detail::calib_trim(s.substr(1)) + "' is not a number in " + open_block->key);
      open_block->values.push_back(v);
      continue;
    }
    open_block = nullptr;
    if (line[0] == ' ' || line[0] == '\t') return error(line_no, "nested YAML is not supported (flat keys only)");
    const std::size_t colon = s.find(':');
    if (colon == std::string::npos) return error(line_no, "expected 'key: value'");
    const std::string key = detail::calib_trim(s.substr(0, colon));
    const std::string value = detail::calib_trim(s.substr(colon + 1));
    Entry* e = nullptr;
    for (Entry& cand : entries)
      if (key == cand.key) e = &cand;
    if (!e) return error(line_no, "unknown key '" + key + "'");
    if (e->line) return error(line_no, "duplicate key '" + key + "' (first on line " + std::to_string(e->line) + ")");
    e->line = line_no;
    if (value.empty()) {
      open_block = e;
      continue;
    }
    if (value[0] == '[') {
      const std::size_t close = value.find(']');
      open_flow = e;
      flow_line = line_no;
      if (close == std::string::npos) {
        flow = value.substr(1);
        if (!flow.empty() && flow.back() == ',') flow.pop_back();
        continue;
      }
      if (!detail::calib_trim(value.substr(close + 1)).empty()) return error(line_no, "text after ']'");
      flow = value.substr(1, close - 1);
      std::string why;
      if (!finish_flow(why)) return error(line_no, why);
      continue;
    }
    double v = 0;
    if (!detail::calib_number(value, v)) return error(line_no, "'" + value + "' is not a number (" + key + ")");
    e->values.push_back(v);
  }
  if (open_flow) return error(flow_line, std::string("unterminated '[' in ") + open_flow->key);
  for (const Entry& e : entries) {
    if (!e.line) {
      if (e.required) return Result<FlangeCalibration>(ErrorCode::parse_error, name + ": missing key '" + e.key + "'");
      continue;
    }
    if (e.values.size() != e.count)
      return error(e.line, std::string(e.key) + " needs " + std::to_string(e.count) + " number" + (e.count > 1 ? "s" : "") +
                               ", got " + std::to_string(e.values.size()));
  }
  auto get = [&](const char* key, std::size_t i = 0) {
    for (const Entry& e : entries)
      if (std::string(key) == e.key) return e.values.empty() ? 0.0 : e.values[i];
    return 0.0;
  };
  auto line_of = [&](const char* key) {
    for (const Entry& e : entries)
      if (std::string(key) == e.key) return e.line;
    return 0;
  };
  FlangeCalibration c;
  c.camera.fx = get("fx");
  c.camera.fy = get("fy");
  c.camera.cx = get("cx");
  c.camera.cy = get("cy");
  for (const char* k : {"width", "height"}) {
    const double v = get(k);
    if (!(v >= 1.0 && v <= 1e6 && v == std::floor(v))) return error(line_of(k), std::string(k) + " must be a positive integer");
  }
  c.camera.width = int(get("width"));
  c.camera.height = int(get("height"));
  c.camera.distortion.k1 = get("k1");
  c.camera.distortion.k2 = get("k2");
  c.camera.distortion.p1 = get("p1");
  c.camera.distortion.p2 = get("p2");
  c.camera.distortion.k3 = get("k3");
  if (Status s = lidarloc::validate(c.camera); !s.ok()) return error(line_of("fx"), s.message());
  Eigen::Matrix3d R;
  for (int i = 0; i < 9; ++i) R(i / 3, i % 3) = get("R", std::size_t(i));
  c.rotation_error = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
  if (!(c.rotation_error < 0.05) || !(R.determinant() > 0))
    return error(line_of("R"), "R is not a rotation matrix (RᵀR ≠ I or det ≤ 0)");
  c.T_cam_lidar.linear() = nearest_rotation(R);
  c.T_cam_lidar.translation() = Eigen::Vector3d(get("t", 0), get("t", 1), get("t", 2));
  c.geometry.outer_diameter_m = get("flange_outer_diameter");
  c.geometry.hole_diameter_m = get("flange_inner_diameter");
  if (const char* bad = c.geometry.invalid_reason())
    return error(line_of(std::string(bad).find("hole") != std::string::npos ? "flange_inner_diameter" : "flange_outer_diameter"),
                 std::string(bad) + " (flange_outer_diameter, flange_inner_diameter in metres)");
  return c;
}

/// Reads and parses a calibration file (io_error when it cannot be read).
inline Result<FlangeCalibration> read_flange_calibration(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return Result<FlangeCalibration>(ErrorCode::io_error, path + ": cannot open");
  std::ostringstream ss;
  ss << f.rdbuf();
  if (f.bad()) return Result<FlangeCalibration>(ErrorCode::io_error, path + ": read error");
  return parse_flange_calibration(ss.str(), path);
}

/// The flat YAML text of a calibration (what read_flange_calibration reads back).
inline std::string format_flange_calibration(const FlangeCalibration& c) {
  std::string s;
  char buf[160];
  auto line = [&](const char* k, double v) {
    std::snprintf(buf, sizeof buf, "%s: %.12g\n", k, v);
    s += buf;
  };
  line("fx", c.camera.fx);
  line("fy", c.camera.fy);
  line("cx", c.camera.cx);
  line("cy", c.camera.cy);
  line("width", c.camera.width);
  line("height", c.camera.height);
  line("k1", c.camera.distortion.k1);
  line("k2", c.camera.distortion.k2);
  line("p1", c.camera.distortion.p1);
  line("p2", c.camera.distortion.p2);
  line("k3", c.camera.distortion.k3);
  s += "R: [";
  for (int i = 0; i < 9; ++i) {
    std::snprintf(buf, sizeof buf, "%s%.12g", i ? ", " : "", c.T_cam_lidar.linear()(i / 3, i % 3));
    s += buf;
  }
  s += "]  # row-major, p_cam = R p_lidar + t\nt: [";
  for (int i = 0; i < 3; ++i) {
    std::snprintf(buf, sizeof buf, "%s%.12g", i ? ", " : "", c.T_cam_lidar.translation()(i));
    s += buf;
  }
  s += "]\n";
  line("flange_outer_diameter", c.geometry.outer_diameter_m);
  line("flange_inner_diameter", c.geometry.hole_diameter_m);
  return s;
}

}  // namespace lidarloc
