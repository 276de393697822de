// relocalize — kidnapped-robot relocalization of 2D laser scans on an occupancy map (docs/tools.md).
//
//   relocalize --map MAP.yaml --requests FILE.jsonl [options]
//   relocalize --map MAP.yaml --bag BAG [--topic T] [--odom-topic T] [--odom-frame F] [--base-frame F] [options]
//
// One JSON request per line: {"scan": {sensor_msgs/LaserScan fields}, "history": [[x, y, yaw], ...],
// "imu_yaw": rad, "laser_pose": [x, y, yaw], "previous_scans": [{scan}, ...] (same place, for the
// dynamic filter), "odometry_scans": [{"scan": {...}, "pose": [x, y, yaw]}, ...] (earlier scans with
// the robot pose then in the current base frame, from odometry)} — all but "scan" optional; a bare
// LaserScan object is taken as {"scan": it}. One JSON result per line, in order:
// {"found", "x", "y", "yaw", "score", "stage", "ms", ...} — the robot base pose in the map frame —
// or {"found": false, "reason": "ambiguous", "detail", "candidates": [...], ...} when distinct
// places explain the scan about equally well. A malformed line gives {"found": false, "error":
// "..."} and processing continues. With --track the lines are one robot's consecutive scans,
// followed by the library Tracker (with "odom") or the paper's loop (without): lines without a
// pose then carry "candidates", every line "tracker".
// --bag reads the requests from a recording instead: each sensor_msgs/LaserScan message of one
// topic is a request {"scan", "laser_pose": the base -> laser transform, "odom": T_odom_base at
// the scan's stamp from /tf or a nav_msgs/Odometry topic (when there)}; its line starts with
// "message" (index from 0) and "stamp" (s).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/bag_args.hpp"
#include "common/cli.hpp"
#include "common/image_writer.hpp"
#include "common/json_writer.hpp"
#include "common/laser_scan_json.hpp"
#include "lidarloc/io/map.hpp"
#include "lidarloc/reloc/relocalizer.hpp"
#include "lidarloc/reloc/tracker.hpp"

using namespace lidarloc;

namespace {

struct Request {
  LaserScan scan;
  std::vector<LaserScan> previous;
  std::vector<Eigen::Vector2d> extra;    // end points of "odometry_scans", current base frame
  std::vector<Eigen::Vector2d> origins;  // the laser origin of each of them, current base frame
  PoseHistory<double> history;
  bool has_history = false;
  bool has_imu = false;
  double imu_yaw = 0.0;
  Pose2d laser_pose;
  bool has_odom = false;
  Pose2d odom;  // robot pose in the odometry frame (for --track)
};

bool parse_request(const std::string& line, const Pose2d& default_laser, Request& r, std::string& error) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(line);
  } catch (const nlohmann::json::parse_error& e) {
    error = std::string("invalid JSON: ") + e.what();
    return false;
  }
  if (!j.is_object()) {
    error = "a request must be a JSON object";
    return false;
  }
  const nlohmann::json* scan = j.contains("scan") ? &j["scan"] : (j.contains("ranges") ? &j : nullptr);
  if (!scan) {
    error = "missing \"scan\"";
    return false;
  }
  if (!cli::scan_from_json(*scan, r.scan, error)) return false;
  r.history.clear();
  r.has_history = false;
  if (j.contains("history") && !j["history"].is_null()) {
    if (!j["history"].is_array()) {
      error = "\"history\" must be an array of [x, y, yaw]";
      return false;
    }
    for (const auto& p : j["history"]) {
      Pose2d pose;
      if (!cli::pose_from_json(p, pose, error, "each history entry")) return false;
      r.history.add(pose);
    }
    r.has_history = !r.history.empty();
  }
  r.has_imu = false;
  if (j.contains("imu_yaw") && !j["imu_yaw"].is_null()) {
    if (!j["imu_yaw"].is_number() || !std::isfinite(j["imu_yaw"].get<double>())) {
      error = "\"imu_yaw\" must be a finite number (rad)";
      return false;
    }
    r.has_imu = true;
    r.imu_yaw = j["imu_yaw"].get<double>();
  }
  r.laser_pose = default_laser;
  if (j.contains("laser_pose") && !j["laser_pose"].is_null() &&
      !cli::pose_from_json(j["laser_pose"], r.laser_pose, error, "\"laser_pose\""))
    return false;
  r.has_odom = false;
  if (j.contains("odom") && !j["odom"].is_null()) {
    if (!cli::pose_from_json(j["odom"], r.odom, error, "\"odom\"")) return false;
    r.has_odom = true;
  }
  r.extra.clear();
  r.origins.clear();
  if (j.contains("odometry_scans") && !j["odometry_scans"].is_null() && !j["odometry_scans"].is_array()) {
    error = "\"odometry_scans\" must be an array";
    return false;
  }
  if (j.contains("odometry_scans") && j["odometry_scans"].is_array()) {
    for (const auto& o : j["odometry_scans"]) {
      LaserScan p;
      Pose2d T_now_then;
      std::string e;
      if (!o.is_object() || !o.contains("scan") || !cli::scan_from_json(o["scan"], p, e) || !o.contains("pose") ||
          !cli::pose_from_json(o["pose"], T_now_then, e, "pose")) {
        error = "odometry_scans: each entry needs \"scan\" and \"pose\" [x, y, yaw]" + (e.empty() ? "" : ": " + e);
        return false;
      }
      std::vector<Eigen::Vector2d> pts;
      const Pose2d T_now_laser = T_now_then * r.laser_pose;
      scan_to_points(p, T_now_laser, pts);
      r.extra.insert(r.extra.end(), pts.begin(), pts.end());
      r.origins.insert(r.origins.end(), pts.size(), T_now_laser.translation());
    }
  }
  r.previous.clear();
  if (j.contains("previous_scans") && !j["previous_scans"].is_null() && !j["previous_scans"].is_array()) {
    error = "\"previous_scans\" must be an array of scans";
    return false;
  }
  if (j.contains("previous_scans") && j["previous_scans"].is_array()) {
    for (const auto& s : j["previous_scans"]) {
      LaserScan p;
      std::string e;
      if (!cli::scan_from_json(s, p, e)) {
        error = "previous_scans: " + e;
        return false;
      }
      r.previous.push_back(std::move(p));
    }
  }
  return true;
}

/// [{"x", "y", "yaw", "score", "free_space"}, ...] of candidates [first, count) of a list.
template <typename Candidates>
std::string candidates_json(const Candidates& list, std::size_t first, std::size_t count) {
  std::string s = "[";
  for (std::size_t i = first; i < count; ++i) {
    const RelocCandidate<double>& c = list[i];
    cli::JsonLine o;
    o.add("x", c.T_map_base.x).add("y", c.T_map_base.y).add("yaw", c.T_map_base.yaw).add("score", c.score);
    o.add("free_space", c.free_space_consistency);
    s += (i > first ? ", " : "") + o.str();
  }
  return s + "]";
}

void write_overlay(const std::string& path, const OccupancyGrid& g, const std::vector<Eigen::Vector2d>& points_base,
                   const Pose2d& T, double crop_m) {
  const int scale = crop_m > 0 ? 3 : 1;
  cli::RgbImage img = cli::draw_grid(g, scale);
  for (const auto& p : points_base) {
    int px, py;
    cli::to_pixel(g, scale, T * p, px, py);
    img.dot(px, py, {230, 30, 30}, scale > 1 ? 1 : 0);
  }
  int cx, cy, hx, hy;
  cli::to_pixel(g, scale, T.translation(), cx, cy);
  cli::to_pixel(g, scale, T * Eigen::Vector2d(0.6, 0.0), hx, hy);
  img.line(cx, cy, hx, hy, {20, 90, 230});
  img.dot(cx, cy, {20, 90, 230}, 2 * scale);
  if (crop_m > 0) {  // a window of ±crop_m around the pose
    const int half = int(crop_m / g.resolution()) * scale;
    cli::RgbImage c(2 * half, 2 * half, {190, 190, 190});
    for (int y = 0; y < c.height; ++y)
      for (int x = 0; x < c.width; ++x) {
        const int sx = cx - half + x, sy = cy - half + y;
        if (sx >= 0 && sy >= 0 && sx < img.width && sy < img.height) c.set(x, y, img.pixels[std::size_t(sy) * img.width + sx]);
      }
    img = std::move(c);
  }
  if (!cli::write_png(img, path)) std::fprintf(stderr, "relocalize: cannot write %s\n", path.c_str());
}

/// The end points of a request's scan in the robot base frame (valid beams through the mount).
std::vector<Eigen::Vector2d> scan_points_base(const Request& r) {
  std::vector<Eigen::Vector2d> pts;
  scan_to_points(r.scan, r.laser_pose, pts);
  return pts;
}

/// --track: one scan of a stream through the library Tracker (docs/algorithms/reloc.md, "Tracking").
TrackerResult<double> track_request(Tracker<double>& tracker, const Request& r) {
  TrackerRequest<double> tq;
  tq.scan = &r.scan;
  tq.T_base_laser = r.laser_pose;
  tq.has_odom = r.has_odom;
  tq.T_odom_base = r.odom;
  tq.history = r.has_history ? &r.history : nullptr;
  tq.previous_scans = Span<const LaserScan>(r.previous.data(), r.previous.size());
  tq.extra_points_base = Span<const Eigen::Vector2d>(r.extra.data(), r.extra.size());
  tq.has_imu_yaw = r.has_imu;
  tq.imu_yaw = r.imu_yaw;
  return tracker.track(tq);
}

/// The output line of a tracked scan: relocalize's keys, plus "tracker" and, without a pose,
/// "candidates" (the hypotheses, best first).
void add_track_result(cli::JsonLine& out, const TrackerResult<double>& t, const Relocalizer<double>& rel,
                      const std::vector<Eigen::Vector2d>& scan_base, double ms) {
  out.add("found", t.ok());
  const bool lost = t.status == TrackerStatus::suspect || t.status == TrackerStatus::relocalizing ||
                    t.status == TrackerStatus::ambiguous || t.status == TrackerStatus::lost;
  if (t.ok()) {
    out.add("x", t.T_map_base.x).add("y", t.T_map_base.y).add("yaw", t.T_map_base.yaw).add("score", t.score);
    out.add("stage", to_string(t.stage));
  } else if (lost) {  // as relocalize's ambiguous lines: the status, the detail, the hypotheses
    out.add("reason", to_string(t.status)).add("detail", t.reason);
    out.add_raw("candidates", candidates_json(t.candidates, 0, t.candidate_count));
  } else {
    out.add("reason", std::string(to_string(t.status)) + ": " + t.reason);
  }
  out.add("ms", ms);
  if (t.ok()) {
    out.add("free_space", t.free_space_consistency).add("runner_up", t.runner_up_score);
    std::vector<Eigen::Vector2d> ends(scan_base.size());
    for (std::size_t i = 0; i < ends.size(); ++i) ends[i] = t.T_map_base * scan_base[i];
    out.add("aligned_fraction", rel.grid().fraction_near_occupied(ends, 0.1));
    out.add("cov", std::vector<double>{t.covariance(0, 0), t.covariance(1, 1), t.covariance(2, 2)});
  }
  out.add("points", t.static_points).add("dynamic_removed", t.dynamic_removed);
  out.add("reduction_ratio", t.reduction_ratio).add("spiral_rings", t.spiral_rings);
  out.add("nodes", t.nodes_scored);
  // The contract's word for a tracked pose is "tracking" (the library's TrackerStatus::ok).
  out.add("tracker", t.ok() ? "tracking" : to_string(t.status)).add("unfit_scans", t.unfit_scans).add("mahalanobis", t.mahalanobis);
  out.add("submap_points", t.submap_points).add("global_searches", t.global_searches);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<cli::OptionSpec> opts = {
                  {"--map", "MAP", "ROS map_server YAML (or a BeeSoft global_map[0] file, .gz ok)"},
                  {"--requests", "FILE", "JSON Lines requests ('-' = stdin)"},
                  {"--laser-pose", "X,Y,YAW", "laser mount on the robot when a request has no laser_pose (0,0,0)"},
                  {"--min-score", "S", "final score needed in every stage (default: per stage 0.6/0.85/0.5)"},
                  {"--sigma-hit", "M", "likelihood-field fall-off sigma_hit (m; default max(0.1, 2 map cells))"},
                  {"--min-free-space", "F", "fraction of beams that must not cross occupied cells (0.6)"},
                  {"--global-candidates", "N", "coarse optima re-searched in the global stage (12)"},
                  {"--ambiguity-margin", "M", "rank gap below which distinct places are ambiguous (0.01; 0 = never ambiguous)"},
                  {"--no-imu", "", "ignore imu_yaw (ablation)"},
                  {"--no-history", "", "ignore history (ablation: global search only)"},
                  {"--no-dynamic", "", "no dynamic-obstacle filter (ablation)"},
                  {"--no-features", "", "no feature selection (ablation)"},
                  {"--no-global", "", "never fall back to the global search"},
                  {"--beesoft-transpose", "", "BeeSoft maps: each line of values is a row of constant y"},
                  {"--beesoft-occupancy", "", "BeeSoft maps: values are occupancy probabilities (instruct.txt's polarity)"},
                  {"--track", "", "the requests are consecutive scans of one robot (with \"odom\"): the library Tracker follows them, notices a kidnapping and relocalizes"},
                  {"--overlay-all", "FILE", "write one PNG with every found pose and its scan"},
                  {"--overlay-dir", "DIR", "write DIR/reloc_NNNN.png: the scan on the map at each found pose"},
                  {"--overlay-crop", "M", "crop the overlay to +-M metres around the pose (0 = whole map)"}};
  cli::add_bag_options(opts, "sensor_msgs/LaserScan", cli::BagOdometry::used);
  cli::Args args(argc, argv, "relocalize --map MAP.yaml (--requests FILE.jsonl | --bag BAG [--topic T]) [options]", opts);
  if (!args.ok()) return args.fail();
  const bool from_bag = args.has("--bag");
  cli::check_bag_args(args, args.has("--requests"), "--requests");
  if (!args.ok()) return args.fail();
  const std::string map_path = args.get_string("--map"), req_path = args.get_string("--requests");
  if (map_path.empty() || (req_path.empty() && !from_bag)) {
    args.set_error("--map and --requests (or --bag) are required");
    return args.fail();
  }
  if (!args.positional().empty()) {
    args.set_error("unexpected argument '" + args.positional().front() + "'");
    return args.fail();
  }
  Pose2d default_laser;
  if (args.has("--laser-pose")) {
    double v[3];
    if (std::sscanf(args.get_string("--laser-pose").c_str(), "%lf,%lf,%lf", &v[0], &v[1], &v[2]) != 3) {
      args.set_error("--laser-pose must be X,Y,YAW");
      return args.fail();
    }
    default_laser = Pose2d(v[0], v[1], v[2]);
  }
  RelocalizerParams params;
  if (args.has("--min-score")) {
    const double s = args.get_double("--min-score", 0.5);
    params.accept_score = params.spiral_accept_score = params.global_accept_score = s;
    params.search_min_score = std::min(params.search_min_score, s);
    params.global_search_min_score = std::min(params.global_search_min_score, s);
  }
  const double sigma_arg = args.get_double("--sigma-hit", 0.0);  // 0: max(0.1 m, 2 map cells)
  params.min_free_space_consistency = args.get_double("--min-free-space", params.min_free_space_consistency);
  params.global_candidates = int(std::clamp<long long>(args.get_int("--global-candidates", params.global_candidates), 0, 1000));
  if (args.has("--ambiguity-margin")) {
    params.ambiguity_margin = args.get_double("--ambiguity-margin", params.ambiguity_margin);
    if (params.ambiguity_margin == 0) params.ambiguity_misfit_fraction = 0;
  }
  params.use_imu = !args.has("--no-imu");
  params.use_history = !args.has("--no-history");
  params.use_dynamic_filter = !args.has("--no-dynamic");
  params.use_features = !args.has("--no-features");
  params.enable_global = !args.has("--no-global");
  const std::string overlay_dir = args.get_string("--overlay-dir");
  const std::string overlay_all = args.get_string("--overlay-all");
  const bool track = args.has("--track");
  if (track) {
    // The paper's loop: the history is the loop's own last answers, so the answers of its stages
    // (prior, spiral) are not cross-checked by the whole-map search, which guards a relocalization
    // request against a stale history; the global stage still answers ambiguous when it is.
    params.prior_global_check = params.spiral_global_check = false;
    params.prior_trust_score = params.accept_score;
  }
  const double crop = args.get_double("--overlay-crop", 0.0);
  if (!args.ok()) return args.fail();
  if (Status s = validate(params); !s.ok()) {
    std::fprintf(stderr, "relocalize: %s\n", s.message().c_str());
    return 2;
  }

  const bool yaml = map_path.size() > 5 && (map_path.substr(map_path.size() - 5) == ".yaml" ||
                                            map_path.substr(map_path.size() - 4) == ".yml");
  BeesoftMapOptions bee;
  bee.outer_index_is_x = !args.has("--beesoft-transpose");
  bee.value_is_free_probability = !args.has("--beesoft-occupancy");
  Result<OccupancyGrid> grid = yaml ? load_map_yaml(map_path) : load_beesoft_map(map_path, bee);
  if (!grid.ok()) {
    std::fprintf(stderr, "relocalize: %s\n", grid.error_message().c_str());
    return 1;
  }
  params.field.sigma_hit_m = sigma_arg > 0 ? sigma_arg : std::max(0.1, 2.0 * grid->resolution());
  Relocalizer<double> rel(params);
  if (Status s = rel.build(grid.value()); !s.ok()) {
    std::fprintf(stderr, "relocalize: %s: %s\n", map_path.c_str(), s.message().c_str());
    return 1;
  }
  std::ifstream file;
  std::istream* in = &std::cin;
  if (!from_bag && req_path != "-") {
    file.open(req_path);
    if (!file) {
      std::fprintf(stderr, "relocalize: cannot open %s\n", req_path.c_str());
      return 1;
    }
    in = &file;
  }
  std::string line;
  long line_no = 0, index = 0;
  Request r;
  Tracker<double> tracker;
  if (track) {
    TrackerParams tp;
    // The relocalizer's score and free-space options hold for the tracked scans too.
    if (args.has("--min-score")) tp.track_min_score = params.accept_score;
    tp.min_free_space_consistency = params.min_free_space_consistency;
    tracker.set_params(tp);
    if (Status s = tracker.init(rel); !s.ok()) {
      std::fprintf(stderr, "relocalize: %s\n", s.message().c_str());
      return 2;
    }
  }
  cli::RgbImage all_img;
  if (!overlay_all.empty()) all_img = cli::draw_grid(grid.value());
  std::vector<Pose2d> all_poses;
  // Answers the request in `r` and prints its line (`out` may already hold the request's keys).
  auto answer = [&](cli::JsonLine& out) {
    if (track) {
      const auto t0 = std::chrono::steady_clock::now();
      const TrackerResult<double> t = track_request(tracker, r);
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      const std::vector<Eigen::Vector2d> scan_base = scan_points_base(r);
      add_track_result(out, t, rel, scan_base, ms);
      std::puts(out.str().c_str());
      std::fflush(stdout);
      if (t.ok() && !overlay_all.empty()) {
        for (const auto& p : scan_base) {
          int px, py;
          cli::to_pixel(rel.grid(), 1, t.T_map_base * p, px, py);
          all_img.set(px, py, {230, 30, 30});
        }
        all_poses.push_back(t.T_map_base);
      }
      if (t.ok() && !overlay_dir.empty()) {
        char name[64];
        std::snprintf(name, sizeof name, "/reloc_%04ld.png", index);
        write_overlay(overlay_dir + name, rel.grid(), scan_base, t.T_map_base, crop);
      }
      return;
    }
    RelocalizationRequest<double> req;
    req.scan = &r.scan;
    req.T_base_laser = r.laser_pose;
    req.previous_scans = Span<const LaserScan>(r.previous.data(), r.previous.size());
    req.extra_points_base = Span<const Eigen::Vector2d>(r.extra.data(), r.extra.size());
    req.extra_origins_base = Span<const Eigen::Vector2d>(r.origins.data(), r.origins.size());
    req.history = r.has_history ? &r.history : nullptr;
    req.has_imu_yaw = r.has_imu;
    req.imu_yaw = r.imu_yaw;
    const auto t0 = std::chrono::steady_clock::now();
    const RelocalizationResult<double> res = rel.relocalize(req);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    out.add("found", res.ok());
    if (res.ok()) {
      out.add("x", res.T_map_base.x).add("y", res.T_map_base.y).add("yaw", res.T_map_base.yaw).add("score", res.score);
      out.add("stage", to_string(res.stage));
    } else if (res.status == RelocStatus::ambiguous) {
      out.add("reason", "ambiguous").add("detail", res.reason);
      out.add_raw("candidates", candidates_json(res.candidates, 0, res.candidate_count));
    } else {
      out.add("reason", std::string(to_string(res.status)) + ": " + res.reason);
    }
    out.add("ms", ms);
    if (res.ok()) {
      out.add("free_space", res.free_space_consistency).add("runner_up", res.runner_up_score);
      // Alignment check used on real data: end points within 0.1 m of an occupied cell.
      std::vector<Eigen::Vector2d> ends(rel.static_points().size());
      for (std::size_t i = 0; i < ends.size(); ++i) ends[i] = res.T_map_base * rel.static_points()[i];
      out.add("aligned_fraction", rel.grid().fraction_near_occupied(ends, 0.1));
      out.add("cov", std::vector<double>{res.covariance(0, 0), res.covariance(1, 1), res.covariance(2, 2)});
      if (res.candidate_count > 1)  // the runner-ups
        out.add_raw("candidates", candidates_json(res.candidates, 1, res.candidate_count));
    }
    out.add("points", res.static_points).add("dynamic_removed", res.dynamic_removed);
    out.add("reduction_ratio", res.reduction_ratio).add("spiral_rings", res.spiral_rings);
    out.add("nodes", res.nodes_scored);
    std::puts(out.str().c_str());
    std::fflush(stdout);
    if (res.ok() && !overlay_all.empty()) {
      for (const auto& p : rel.static_points()) {
        int px, py;
        cli::to_pixel(rel.grid(), 1, res.T_map_base * p, px, py);
        all_img.set(px, py, {230, 30, 30});
      }
      all_poses.push_back(res.T_map_base);
    }
    if (res.ok() && !overlay_dir.empty()) {
      char name[64];
      std::snprintf(name, sizeof name, "/reloc_%04ld.png", index);
      write_overlay(overlay_dir + name, rel.grid(), rel.static_points(), res.T_map_base, crop);
    }
  };
  if (from_bag) {
    BagSensorStream bag;
    if (!cli::open_bag("relocalize", args, {MessageKind::laser_scan}, bag)) return 1;
    while (bag.next()) {
      const cli::BagPlanarPoses poses = cli::planar_poses(bag);
      r.scan = bag.laser_scan().scan;
      r.laser_pose = poses.has_mount ? poses.mount : default_laser;
      r.has_odom = poses.has_odom;
      r.odom = poses.odom;
      r.previous.clear();
      r.extra.clear();
      r.origins.clear();
      r.history.clear();
      r.has_history = r.has_imu = false;
      cli::JsonLine out;
      out.add("message", static_cast<unsigned long>(bag.index())).add_raw("stamp", cli::json_seconds(bag.stamp_ns()));
      answer(out);
      ++index;
    }
    if (!cli::bag_finished("relocalize", bag)) return 1;
  }
  while (!from_bag && std::getline(*in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;  // blank lines are not requests
    cli::JsonLine out;
    std::string error;
    if (!parse_request(line, default_laser, r, error)) {
      out.add("found", false).add("error", req_path + ":" + std::to_string(line_no) + ": " + error);
      std::puts(out.str().c_str());
      ++index;
      continue;
    }
    answer(out);
    ++index;
  }
  if (!overlay_all.empty()) {
    for (const Pose2d& T : all_poses) {
      int px, py;
      cli::to_pixel(rel.grid(), 1, T.translation(), px, py);
      all_img.dot(px, py, {20, 90, 230}, 1);
    }
    if (!cli::write_png(all_img, overlay_all)) std::fprintf(stderr, "relocalize: cannot write %s\n", overlay_all.c_str());
  }
  return 0;
}
