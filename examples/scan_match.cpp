// scan_match — PLICP scan-matching odometry over a CARMEN log (docs/tools.md).
//
//   scan_match --log FILE.clf [--max-iterations N] [...]
//   scan_match --bag BAG [--topic T] [--odom-topic T] [--odom-frame F] [--base-frame F] [...]
//
// Prints one line per front-laser scan to stdout: `timestamp x y yaw` (ipc_timestamp; the robot
// base pose in the frame of the first odometry pose; the laser mount from PARAM
// robot_frontlaser_offset when present). A summary goes to stderr, with the number of scans whose
// pose is only the prediction (every match rejected); --status FILE flags each scan. Defaults: the
// Table 4.1 matcher with a 5-keyframe local map and incremental mapping; a rejected match is
// retried (wider windows, correlative search) before the prediction is used; without wheel
// odometry (--no-odometry, or a log without it) each scan is first located by a correlative
// search around the constant-velocity prediction (see docs/tools.md).
// --bag reads a recording instead: the sensor_msgs/LaserScan messages of one topic (timestamp =
// the header stamp), the wheel odometry T_odom_base at each scan from /tf or a nav_msgs/Odometry
// topic as the guess, the laser mount from the transforms (static base -> laser).
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "common/bag_args.hpp"
#include "common/cli.hpp"
#include "lidarloc/io/carmen.hpp"
#include "lidarloc/scan2d/scan_odometry.hpp"

using namespace lidarloc;

int main(int argc, char** argv) {
  std::vector<cli::OptionSpec> opts = {
                  {"--log", "FILE", "CARMEN log (FLASER / ROBOTLASER1 scans, ODOM)"},
                  {"--max-iterations", "N", "PLICP iterations (Table 4.1: 40)"},
                  {"--max-correspondence-dist", "M", "m (Table 4.1: 0.4)"},
                  {"--max-angular-correction-deg", "DEG", "(Table 4.1: 45)"},
                  {"--max-linear-correction", "M", "m (Table 4.1: 0.5)"},
                  {"--epsilon-xy", "M", "stopping threshold, m (Table 4.1: 1e-6)"},
                  {"--epsilon-theta", "RAD", "stopping threshold, rad (Table 4.1: 1e-6)"},
                  {"--outliers-max-perc", "F", "fraction of correspondences kept (Table 4.1: 0.90)"},
                  {"--coarse-stride", "K", "PLICP coarse-to-fine: first every K-th point (speed; 1 = off)"},
                  {"--coarse-min-points", "N", "coarse-to-fine only when the coarse set keeps >= N points (120)"},
                  {"--coarse-min-conditioning", "F", "use the coarse answer only above this translation conditioning"},
                  {"--max-segment-length", "M", "drop correspondences on longer segments (0 = off)"},
                  {"--dense", "", "PLICP dense-scan preset (PlicpParams::dense_scan(); other PLICP flags apply on top)"},
                  {"--min-point-spacing-deg", "DEG", "query sensor points at least DEG apart in bearing (0 = all)"},
                  {"--normal-points", "K", "correspondence line fitted over K reference points (2 = Censi's segment; odd K >= 3)"},
                  {"--min-relative-error-decrease", "F", "also stop when the trimmed residual decreases by less than F (0 = off)"},
                  {"--point-to-point", "", "classic ICP metric instead of point-to-line"},
                  {"--keyframe-distance", "M", "new keyframe after this translation (default 0.10)"},
                  {"--keyframe-angle-deg", "DEG", "new keyframe after this rotation (default 10)"},
                  {"--local-map-keyframes", "K", "keyframes drawn into the reference (default 5)"},
                  {"--local-map-resolution-deg", "DEG", "bin width of the local map (default 0.5)"},
                  {"--odometry-only", "", "no incremental mapping (pure keyframe odometry; = --map-radius 0)"},
                  {"--map-radius", "M", "incremental mapping: also match to old keyframes within M (default 5; 0 = off)"},
                  {"--map-max-keyframes", "N", "cap on map keyframes drawn per reference (default 200)"},
                  {"--map-min-age", "N", "keyframes newer than N are the chain, not the map (default 100)"},
                  {"--map-accept-error", "M", "accept a map match up to this mean residual (default 0.03)"},
                  {"--map-gain", "F", "fraction of a map correction applied per scan (default 0.3)"},
                  {"--map-coarse-linear", "M", "coarse map-match max linear correction (default 1.0)"},
                  {"--map-coarse-angular-deg", "DEG", "coarse map-match max angular correction (default 20)"},
                  {"--map-coarse-dist", "M", "coarse map-match correspondence distance (default 1.0; 0 = off)"},
                  {"--occlusion-margin", "M", "a newer point replaces an older one only if nearer by M (default 0.2)"},
                  {"--no-odometry", "", "ignore wheel odometry (constant-velocity prediction)"},
                  {"--no-recovery", "", "no retry of a rejected match: its prediction is used (the former behaviour)"},
                  {"--no-tracking", "", "without odometry, no correlative search before PLICP (PLICP from the prediction)"},
                  {"--accept-min-valid-fraction", "F", "reject a match keeping fewer of the scan's points (default 0.3)"},
                  {"--retry-residual-ratio", "F", "retry when the mean residual exceeds F x the stream's level (default 3)"},
                  {"--accept-residual-ratio", "F", "never accept above F x the stream's level (default 6)"},
                  {"--retry-linear", "M", "retries: PLICP window and correlative search +-M (default 2, csm's)"},
                  {"--retry-angular-deg", "DEG", "retries: PLICP window and correlative search +-DEG (default 90, csm's)"},
                  {"--tracking-linear", "M", "no odometry: correlative search +-M around the prediction (default 0.3)"},
                  {"--tracking-angular-deg", "DEG", "no odometry: correlative search +-DEG (default 20)"},
                  {"--correlative-resolution", "M", "cell of the correlative searches' grid (default 0.025)"},
                  {"--status", "FILE", "per-scan status to FILE: timestamp status stage attempts"},
                  {"--max-range", "M", "readings >= M are no-return (default: automatic)"},
                  {"--fov-deg", "DEG", "FLASER angular span (default 180)"},
                  {"--laser-offset", "M", "front laser x offset on the base (overrides the log's PARAM)"},
                  {"--verbose", "", "per-scan match status on stderr"},
                  {"--quiet", "", "no summary on stderr"}};
  cli::add_bag_options(opts, "sensor_msgs/LaserScan", cli::BagOdometry::used);
  cli::Args args(argc, argv, "scan_match (--log FILE.clf | --bag BAG [--topic T]) [options]", opts);
  if (!args.ok()) return args.fail();
  const bool from_bag = args.has("--bag");
  cli::check_bag_args(args, args.has("--log"), "--log");
  if (from_bag && (args.has("--max-range") || args.has("--fov-deg")))
    args.set_error("--max-range and --fov-deg are CARMEN log options (a LaserScan carries range_max and its angles)");
  const std::string path = from_bag ? args.get_string("--bag") : args.get_string("--log");
  if (path.empty()) args.set_error("--log FILE or --bag BAG is required");
  if (!args.ok()) return args.fail();
  ScanOdometryParams p;
  // The tool's defaults: Table 4.1 matcher, a 5-keyframe local map and incremental mapping within
  // 5 m (tuned on Intel, checked on ACES: docs/algorithms/scan2d.md); --odometry-only turns the
  // mapping off, --local-map-keyframes 1 gives laser_scan_matcher's keyframe-to-scan scheme.
  p.local_map_keyframes = 5;
  p.map_radius_m = 5.0;
  if (args.has("--dense")) p.plicp = PlicpParams::dense_scan();
  p.plicp.max_iterations = int(args.get_int("--max-iterations", p.plicp.max_iterations));
  p.plicp.max_correspondence_dist_m = args.get_double("--max-correspondence-dist", p.plicp.max_correspondence_dist_m);
  p.plicp.max_angular_correction_deg = args.get_double("--max-angular-correction-deg", p.plicp.max_angular_correction_deg);
  p.plicp.max_linear_correction_m = args.get_double("--max-linear-correction", p.plicp.max_linear_correction_m);
  p.plicp.epsilon_xy_m = args.get_double("--epsilon-xy", p.plicp.epsilon_xy_m);
  p.plicp.epsilon_theta_rad = args.get_double("--epsilon-theta", p.plicp.epsilon_theta_rad);
  p.plicp.outliers_max_perc = args.get_double("--outliers-max-perc", p.plicp.outliers_max_perc);
  p.plicp.coarse_stride = int(args.get_int("--coarse-stride", p.plicp.coarse_stride));
  p.plicp.coarse_min_points = int(args.get_int("--coarse-min-points", p.plicp.coarse_min_points));
  p.plicp.coarse_min_conditioning = args.get_double("--coarse-min-conditioning", p.plicp.coarse_min_conditioning);
  p.plicp.max_segment_length_m = args.get_double("--max-segment-length", p.plicp.max_segment_length_m);
  p.plicp.min_point_spacing_deg = args.get_double("--min-point-spacing-deg", p.plicp.min_point_spacing_deg);
  p.plicp.normal_points = int(args.get_int("--normal-points", p.plicp.normal_points));
  p.plicp.min_relative_error_decrease = args.get_double("--min-relative-error-decrease", p.plicp.min_relative_error_decrease);
  if (args.has("--point-to-point")) p.plicp.metric = IcpMetric::point_to_point;
  p.plicp.compute_covariance = false;
  p.keyframe_distance_m = args.get_double("--keyframe-distance", p.keyframe_distance_m);
  p.keyframe_angle_deg = args.get_double("--keyframe-angle-deg", p.keyframe_angle_deg);
  p.local_map_keyframes = int(args.get_int("--local-map-keyframes", p.local_map_keyframes));
  p.local_map_resolution_deg = args.get_double("--local-map-resolution-deg", p.local_map_resolution_deg);
  p.map_radius_m = args.get_double("--map-radius", p.map_radius_m);
  if (args.has("--odometry-only")) p.map_radius_m = 0.0;
  p.map_max_keyframes = int(args.get_int("--map-max-keyframes", p.map_max_keyframes));
  p.map_occlusion_margin_m = args.get_double("--occlusion-margin", p.map_occlusion_margin_m);
  p.map_correction_gain = args.get_double("--map-gain", p.map_correction_gain);
  p.map_coarse_max_linear_correction_m = args.get_double("--map-coarse-linear", p.map_coarse_max_linear_correction_m);
  p.map_coarse_max_angular_correction_deg = args.get_double("--map-coarse-angular-deg", p.map_coarse_max_angular_correction_deg);
  p.map_coarse_correspondence_dist_m = args.get_double("--map-coarse-dist", p.map_coarse_correspondence_dist_m);
  p.map_min_age_keyframes = int(args.get_int("--map-min-age", p.map_min_age_keyframes));
  p.map_accept_mean_error_m = args.get_double("--map-accept-error", p.map_accept_mean_error_m);
  p.use_wheel_odometry = !args.has("--no-odometry");
  p.recover = !args.has("--no-recovery");
  p.correlative_without_odometry = !args.has("--no-tracking");
  p.accept_min_valid_fraction = args.get_double("--accept-min-valid-fraction", p.accept_min_valid_fraction);
  p.retry_residual_ratio = args.get_double("--retry-residual-ratio", p.retry_residual_ratio);
  p.accept_residual_ratio = args.get_double("--accept-residual-ratio", p.accept_residual_ratio);
  p.retry_max_linear_correction_m = args.get_double("--retry-linear", p.retry_max_linear_correction_m);
  p.retry_max_angular_correction_deg = args.get_double("--retry-angular-deg", p.retry_max_angular_correction_deg);
  p.tracking_window.linear_m = args.get_double("--tracking-linear", p.tracking_window.linear_m);
  p.tracking_window.angular_deg = args.get_double("--tracking-angular-deg", p.tracking_window.angular_deg);
  p.correlative.resolution_m = args.get_double("--correlative-resolution", p.correlative.resolution_m);
  const std::string status_path = args.get_string("--status");
  CarmenReadOptions ro;
  ro.max_range_m = args.get_double("--max-range", 0.0);
  ro.flaser_fov_rad = deg_to_rad(args.get_double("--fov-deg", 180.0));
  const double offset_override = args.get_double("--laser-offset", std::nan(""));
  if (!args.ok()) return args.fail();
  if (const Status st = p.validate(); !st.ok()) {
    args.set_error(st.message());
    return args.fail();
  }

  // The front-laser scans in order, each with its time and odometry pose (from the log or the bag).
  struct TimedScan {
    const LaserScan* scan;
    double t;
    Pose2d odom;  // non-finite: none
  };
  std::vector<TimedScan> input;
  std::vector<LaserScan> bag_scans;  // the bag's scans (the stream reuses its message)
  CarmenLog log;
  Pose2d T_base_laser;
  std::size_t odometry_samples = 0, malformed_lines = 0;
  if (from_bag) {
    BagSensorStream bag;
    if (!cli::open_bag("scan_match", args, {MessageKind::laser_scan}, bag)) return 1;
    const Pose2d none(std::nan(""), std::nan(""), std::nan(""));
    bool have_mount = false;
    while (bag.next()) {
      const cli::BagPlanarPoses poses = cli::planar_poses(bag);
      if (!have_mount && poses.has_mount) T_base_laser = poses.mount;
      have_mount = have_mount || poses.has_mount;
      bag_scans.push_back(bag.laser_scan().scan);
      input.push_back({nullptr, bag.stamp(), poses.has_odom ? poses.odom : none});
      odometry_samples += poses.has_odom;
    }
    if (!cli::bag_finished("scan_match", bag)) return 1;
    for (std::size_t k = 0; k < input.size(); ++k) input[k].scan = &bag_scans[k];
    if (!have_mount && !input.empty() && !std::isfinite(offset_override))
      std::fprintf(stderr, "scan_match: warning: %s: no transform %s -> %s: the laser is taken at the base origin\n",
                   path.c_str(), bag.base_frame().c_str(), bag.frame_id().c_str());
  } else {
    auto read = read_carmen_log(path, ro);
    if (!read.ok()) {
      std::fprintf(stderr, "scan_match: %s\n", read.error_message().c_str());
      return 1;
    }
    log = std::move(read.value());
    for (const CarmenIssue& is : log.issues) std::fprintf(stderr, "scan_match: warning: %s\n", is.message.c_str());
    T_base_laser = log.front_laser_mount();
    for (const CarmenLaser& l : log.lasers)
      if (l.kind != CarmenLaserKind::rlaser) input.push_back({&l.scan, l.ipc_timestamp, l.robot_pose});
    odometry_samples = log.odometry.size();
    malformed_lines = log.issue_count;
  }
  if (std::isfinite(offset_override)) T_base_laser = Pose2d(offset_override, 0, 0);

  // Does the input carry wheel odometry? The scans' odometry poses are the prediction; a log
  // without it (a hand-held or cart LiDAR; ODOM lines stripped) repeats one pose on every laser
  // line (zeros) or has non-finite ones, a bag has no odometry transform: then it is run as with
  // --no-odometry, and said so.
  std::size_t front = input.size(), finite_odom = 0;
  bool varies = false;
  const TimedScan* first_front = nullptr;
  for (const TimedScan& l : input) {
    if (!l.odom.is_finite()) continue;
    ++finite_odom;
    if (!first_front) first_front = &l;
    const Pose2d& a = first_front->odom;
    varies = varies || l.odom.x != a.x || l.odom.y != a.y || l.odom.yaw != a.yaw;
  }
  const bool log_has_odometry = front >= 2 && finite_odom >= 2 && varies;
  if (p.use_wheel_odometry && !log_has_odometry && front >= 2) {
    if (from_bag)
      std::fprintf(stderr,
                   "scan_match: the bag has no wheel odometry (%s): constant-velocity prediction, as with --no-odometry\n",
                   finite_odom >= 2 ? "the odometry pose never changes"
                                    : "no odometry transform at the scans' stamps; name it with --odom-topic or --odom-frame/--base-frame");
    else
      std::fprintf(stderr,
                   "scan_match: the log has no wheel odometry (%zu ODOM lines; the laser lines' odometry poses %s): "
                   "constant-velocity prediction, as with --no-odometry\n",
                   odometry_samples, finite_odom >= 2 ? "never change" : "are not finite");
    p.use_wheel_odometry = false;
  } else if (p.use_wheel_odometry && finite_odom < front) {
    std::fprintf(stderr, "scan_match: warning: %zu scans carry no finite odometry pose (constant-velocity prediction there)\n",
                 front - finite_odom);
  }
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> status(nullptr, &std::fclose);
  if (!status_path.empty()) {
    status.reset(std::fopen(status_path.c_str(), "w"));
    if (!status) {
      std::fprintf(stderr, "scan_match: cannot write %s\n", status_path.c_str());
      return 1;
    }
    std::fprintf(status.get(), "# timestamp status stage attempts (status: initialized matched recovered predicted invalid)\n");
  }

  ScanOdometry odo(p);
  bool started = false;
  std::size_t scans = 0, matched = 0, predicted = 0, invalid = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (const TimedScan& l : input) {
    const bool odom_ok = p.use_wheel_odometry && l.odom.is_finite();
    if (!started) {
      odo.reset(l.odom.is_finite() ? l.odom : Pose2d());  // the frame of the first odometry pose
      started = true;
    }
    const ScanOdometryResult r = odo.update(*l.scan, T_base_laser, odom_ok ? &l.odom : nullptr);
    ++scans;
    matched += r.status == ScanOdometryStatus::matched;
    predicted += r.status == ScanOdometryStatus::predicted;
    invalid += r.status == ScanOdometryStatus::invalid_input;
    const char* word = r.status == ScanOdometryStatus::initialized ? "initialized"
                       : r.status == ScanOdometryStatus::predicted ? "predicted"
                       : r.status == ScanOdometryStatus::invalid_input ? "invalid"
                       : r.recovered ? "recovered" : "matched";
    if (status) std::fprintf(status.get(), "%.6f %s %s %d\n", l.t, word, to_string(r.stage), r.attempts);
    if (args.has("--verbose"))
      std::fprintf(stderr, "%zu %.6f %s %s stage=%s attempts=%d first=\"%s\" it=%d corr=%d/%d err=%.4f kf=%d map=%d/%d %.4f\n", scans,
                   l.t, r.status == ScanOdometryStatus::predicted ? "PREDICTED" : word, r.reason, to_string(r.stage),
                   r.attempts, r.first_rejection, r.match.iterations, r.match.valid_correspondences, r.match.sensor_points,
                   r.match.mean_error_m, int(r.new_keyframe), int(r.map_tried), int(r.map_accepted), r.map_match.mean_error_m);
    std::printf("%.6f %.6f %.6f %.6f\n", l.t, r.T_world_base.x, r.T_world_base.y, r.T_world_base.yaw);
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!args.has("--quiet")) {
    std::fprintf(stderr,
                 "scan_match: %zu scans, %zu matched, %zu predicted (match failed), %zu invalid, %zu keyframes, "
                 "%zu map corrections, %.2f s (%.3f ms/scan), %zu malformed lines; odometry %s; %zu recovered by a retry "
                 "(PLICP from the prediction %zu, wide window %zu, correlative %zu), %zu located by the tracking search\n",
                 scans, matched, predicted, invalid, odo.keyframe_count(), odo.map_corrections(), secs, scans ? 1e3 * secs / double(scans) : 0.0,
                 malformed_lines, p.use_wheel_odometry ? "wheel" : "none (constant velocity)", odo.recoveries(),
                 // A recovery is a retry's match: wide window, correlative, or (after the tracking
                 // search was rejected) PLICP from the prediction.
                 odo.recoveries() - odo.accepted(ScanMatchStage::wide_window) - odo.accepted(ScanMatchStage::correlative),
                 odo.accepted(ScanMatchStage::wide_window), odo.accepted(ScanMatchStage::correlative), odo.accepted(ScanMatchStage::tracking));
    if (predicted > 0)
      std::fprintf(stderr, "scan_match: warning: %zu scan poses are the prediction only (every match rejected; --status FILE lists them)\n",
                   predicted);
  }
  return scans > 0 ? 0 : 1;
}
