// simulate_kidnap — kidnapped-robot requests for `relocalize`, ray-cast on an occupancy map
// (docs/tools.md).
//
//   simulate_kidnap --map MAP.yaml --seed N --count K [options] > requests.jsonl
//
// Each line is a relocalize request ({"scan", "history", "imu_yaw", "laser_pose", "previous_scans",
// and with --odometry-scans N "odometry_scans"}) plus the ground truth: "truth": [x, y, yaw] (robot
// base in the map frame), "mode", "prior_valid" (truth inside the history's 3σ region),
// "history_end" and "people_fraction". relocalize ignores the extra keys. With --mode drive the K
// lines are the scans of one drive with a kidnapping (sim::KidnapDriveScenario) for
// `relocalize --track`: {"scan", "odom", "laser_pose"}, the first also "history" (the true start),
// plus "truth", "scan_index", "kidnap_scan", "kidnapped", "after_kidnap", "mode", "people_fraction".
#include <algorithm>
#include <cstdio>
#include <string>

#include "common/cli.hpp"
#include "common/laser_scan_json.hpp"
#include "lidarloc/io/map.hpp"
#include "lidarloc/sim/grid_worlds.hpp"
#include "lidarloc/sim/kidnap_drive.hpp"
#include "lidarloc/sim/kidnap_scenario.hpp"

using namespace lidarloc;

namespace {

/// --mode drive: the scans of one drive with a kidnapping, one request per scan.
int drive(cli::Args& args, const sim::KidnapScenarioParams& kp, const OccupancyGrid& grid, const std::string& map_path,
          std::uint64_t seed, long long count) {
  sim::KidnapDriveParams dp;  // the drive's own sensor defaults (people kept 1 m away, no glass)
  dp.sensor.angle_min = kp.sensor.angle_min;
  dp.sensor.angle_increment = kp.sensor.angle_increment;
  dp.sensor.beams = kp.sensor.beams;
  dp.sensor.range_min = kp.sensor.range_min;
  dp.sensor.range_max = kp.sensor.range_max;
  dp.sensor.range_noise_sigma_m = kp.sensor.range_noise_sigma_m;
  dp.sensor.people_beam_fraction = args.get_double("--people", 0.12);
  dp.sensor.glass_panels = int(std::clamp<long long>(args.get_int("--glass", 0), -1, 1000));
  dp.T_base_laser = kp.T_base_laser;
  dp.scan_count = std::size_t(std::max<long long>(count, 0));
  dp.kidnap_scan = std::size_t(std::max<long long>(args.get_int("--kidnap-at", (count * 2) / 5), 0));
  dp.min_kidnap_distance_m = kp.min_kidnap_distance_m;
  dp.speed_mps = args.get_double("--speed", dp.speed_mps);
  dp.scan_rate_hz = args.get_double("--rate", dp.scan_rate_hz);
  const double odom_noise = args.get_double("--odom-noise", 1.0);
  if (!(odom_noise >= 0)) args.set_error("--odom-noise must be >= 0");
  if (!args.ok()) return args.fail();
  sim::OdometryNoiseParams& on = dp.odometry;
  for (double* v : {&on.rot_per_rot, &on.rot_per_trans, &on.trans_per_trans, &on.trans_per_rot, &on.scale_bias_sigma,
                    &on.heading_bias_rad_per_m})
    *v *= odom_noise;
  if (count == 0) return 0;
  if (Status s = dp.validate(); !s.ok()) {
    std::fprintf(stderr, "simulate_kidnap: %s\n", s.message().c_str());
    return 2;
  }
  sim::KidnapDriveScenario sc(grid, dp);
  sim::KidnapDrive run;
  Rng rng{seed};
  if (!sc.generate(rng, run)) {
    std::fprintf(stderr, "simulate_kidnap: %s: no region with %.2f m clearance to drive in\n", map_path.c_str(),
                 dp.clearance_m);
    return 1;
  }
  for (std::size_t k = 0; k < run.scans.size(); ++k) {
    const sim::DriveScan& d = run.scans[k];
    std::string s = "{\"scan\": " + cli::scan_to_json(d.scan);
    s += ", \"odom\": " + cli::pose_to_json(d.odom);
    s += ", \"laser_pose\": " + cli::pose_to_json(run.T_base_laser);
    if (k == 0) s += ", \"history\": [" + cli::pose_to_json(d.truth) + "]";
    s += ", \"truth\": " + cli::pose_to_json(d.truth);
    s += ", \"scan_index\": " + std::to_string(k) + ", \"kidnap_scan\": " + std::to_string(run.kidnap_scan);
    s += std::string(", \"kidnapped\": ") + (k == run.kidnap_scan ? "true" : "false");
    s += std::string(", \"after_kidnap\": ") + (d.after_kidnap ? "true" : "false");
    s += ", \"mode\": \"drive\", \"people_fraction\": ";
    cli::append_float(s, d.people_fraction, "%.4f");
    s += "}";
    std::puts(s.c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  cli::Args args(argc, argv, "simulate_kidnap --map MAP.yaml --seed N --count K [options]",
                 {{"--map", "MAP", "ROS map_server YAML (or a BeeSoft global_map[0] file)"},
                  {"--seed", "N", "random seed (same seed, same requests)"},
                  {"--count", "K", "number of requests"},
                  {"--mode", "M", "valid_prior | kidnapped | no_prior | mixed (default mixed: half valid, half kidnapped) | drive (K scans of one drive with a kidnapping)"},
                  {"--people", "F", "fraction of beams hitting moving people (default 0.15; drive 0.12)"},
                  {"--glass", "N", "glass sectors with dropouts (default 1; drive 0)"},
                  {"--noise", "M", "range noise sigma (m, default 0.02)"},
                  {"--previous-scans", "N", "scans before the current one, for the dynamic filter (default 3)"},
                  {"--sensor", "S", "360 (720 beams, 12 m; default) or hokuyo (512 beams over 180 deg, 5.6 m)"},
                  {"--laser-pose", "X,Y,YAW", "laser mount on the robot (default 0,0,0)"},
                  {"--no-imu", "", "omit imu_yaw"},
                  {"--odometry-scans", "N", "N earlier scans of the drive to the pose, with noisy odometry poses (default 0)"},
                  {"--min-kidnap-distance", "M", "kidnapped: pre-kidnap pose at least M away (default 5)"},
                  {"--kidnap-at", "I", "drive: index of the first scan after the carrying (default 0.4 K; >= K: none)"},
                  {"--speed", "V", "drive: cruise speed (m/s, default 0.5)"},
                  {"--rate", "HZ", "drive: scans per second (default 5)"},
                  {"--odom-noise", "F", "drive: scale of every odometry error term (default 1; 0 = exact odometry)"},
                  {"--write-office-map", "FILE", "write the generated 50 m x 50 m office map (bench_reloc's office50) as FILE.yaml + .pgm and exit"}});
  if (!args.ok()) return args.fail();
  if (args.has("--write-office-map")) {
    const std::string out = args.get_string("--write-office-map");
    if (Status s = save_map_yaml(sim::make_office_map(), out); !s.ok()) {
      std::fprintf(stderr, "simulate_kidnap: %s\n", s.message().c_str());
      return 1;
    }
    return 0;
  }
  const std::string map_path = args.get_string("--map");
  const long long seed = args.get_int("--seed", -1), count = args.get_int("--count", -1);
  if (map_path.empty() || seed < 0 || count < 0) {
    args.set_error("--map, --seed (>= 0) and --count (>= 0) are required");
    return args.fail();
  }
  if (!args.positional().empty()) {
    args.set_error("unexpected argument '" + args.positional().front() + "'");
    return args.fail();
  }
  sim::KidnapScenarioParams kp;
  kp.sensor.people_beam_fraction = args.get_double("--people", 0.15);
  kp.sensor.glass_panels = int(std::clamp<long long>(args.get_int("--glass", 1), -1, 1000));
  kp.sensor.range_noise_sigma_m = args.get_double("--noise", 0.02);
  kp.previous_scans = std::size_t(std::clamp<long long>(args.get_int("--previous-scans", 3), 0, 100));
  kp.with_imu = !args.has("--no-imu");
  kp.odometry_scans = std::size_t(std::clamp<long long>(args.get_int("--odometry-scans", 0), 0, 100));
  kp.min_kidnap_distance_m = args.get_double("--min-kidnap-distance", 5.0);
  const std::string sensor = args.get_string("--sensor", "360");
  if (sensor == "hokuyo") {
    const sim::GridScanSimulatorParams h = sim::hokuyo_urg_params();
    kp.sensor.angle_min = h.angle_min;
    kp.sensor.angle_increment = h.angle_increment;
    kp.sensor.beams = h.beams;
    kp.sensor.range_min = h.range_min;
    kp.sensor.range_max = h.range_max;
  } else if (sensor != "360") {
    args.set_error("--sensor must be 360 or hokuyo");
  }
  if (args.has("--laser-pose")) {
    double v[3];
    if (std::sscanf(args.get_string("--laser-pose").c_str(), "%lf,%lf,%lf", &v[0], &v[1], &v[2]) != 3)
      args.set_error("--laser-pose must be X,Y,YAW");
    else
      kp.T_base_laser = Pose2d(v[0], v[1], v[2]);
  }
  const std::string mode = args.get_string("--mode", "mixed");
  if (mode != "valid_prior" && mode != "kidnapped" && mode != "no_prior" && mode != "mixed" && mode != "drive")
    args.set_error("--mode must be valid_prior, kidnapped, no_prior, mixed or drive");
  if (!args.ok()) return args.fail();
  if (Status s = kp.sensor.validate(); !s.ok()) {
    std::fprintf(stderr, "simulate_kidnap: %s\n", s.message().c_str());
    return 2;
  }
  Result<OccupancyGrid> grid = load_map(map_path);
  if (!grid.ok()) {
    std::fprintf(stderr, "simulate_kidnap: %s\n", grid.error_message().c_str());
    return 1;
  }
  if (mode == "drive") return drive(args, kp, grid.value(), map_path, std::uint64_t(seed), count);
  Rng rng{static_cast<std::uint64_t>(seed)};
  for (long long k = 0; k < count; ++k) {
    sim::KidnapScenarioParams p = kp;
    if (mode == "valid_prior") p.mode = sim::HistoryMode::valid_prior;
    else if (mode == "kidnapped") p.mode = sim::HistoryMode::kidnapped;
    else if (mode == "no_prior") p.mode = sim::HistoryMode::no_prior;
    else p.mode = k % 2 == 0 ? sim::HistoryMode::valid_prior : sim::HistoryMode::kidnapped;
    sim::KidnapScenario sc(grid.value(), p);
    sim::KidnapTrial t;
    if (!sc.generate(rng, t)) {
      std::fprintf(stderr, "simulate_kidnap: %s: no free pose with %.2f m clearance\n", map_path.c_str(), p.clearance_m);
      return 1;
    }
    std::string s = "{\"scan\": " + cli::scan_to_json(t.scan);
    if (p.mode != sim::HistoryMode::no_prior) {
      s += ", \"history\": [";
      for (std::size_t i = 0; i < t.history.size(); ++i) s += (i ? ", " : "") + cli::pose_to_json(t.history[i]);
      s += "]";
    }
    if (t.has_imu_yaw) {
      s += ", \"imu_yaw\": ";
      cli::append_float(s, t.imu_yaw, "%.9g");
    }
    s += ", \"laser_pose\": " + cli::pose_to_json(t.T_base_laser);
    s += ", \"previous_scans\": [";
    for (std::size_t i = 0; i < t.previous_scans.size(); ++i) s += (i ? ", " : "") + cli::scan_to_json(t.previous_scans[i]);
    s += "]";
    if (!t.odometry_scans.empty()) {
      s += ", \"odometry_scans\": [";
      for (std::size_t i = 0; i < t.odometry_scans.size(); ++i)
        s += std::string(i ? ", " : "") + "{\"scan\": " + cli::scan_to_json(t.odometry_scans[i].scan) +
             ", \"pose\": " + cli::pose_to_json(t.odometry_scans[i].T_now_then) + "}";
      s += "]";
    }
    s += ", \"truth\": " + cli::pose_to_json(t.truth);
    s += ", \"history_end\": " + cli::pose_to_json(t.history_end);
    s += std::string(", \"mode\": \"") + sim::to_string(p.mode) + "\"";
    s += std::string(", \"prior_valid\": ") + (t.prior_valid ? "true" : "false");
    s += ", \"people_fraction\": ";
    cli::append_float(s, t.people_fraction, "%.4f");
    s += "}";
    std::puts(s.c_str());
  }
  return 0;
}
