// odometry_replay — dead reckoning of a differential drive from a wheel-tick log (lidarloc/odometry).
//
//   odometry_replay --ticks FILE --ticks-per-rev N (--wheel-diameter D | --wheel-diameter-left DL
//                   --wheel-diameter-right DR) --wheelbase B [--increments] [options]
//
// Input lines `t left_ticks right_ticks [gyro_z_rad_s]` (comma- or blank-separated; '#' comments
// and a header line are skipped; FILE "-" reads stdin). Counts are cumulative counter readings
// (wrap-around of --counter-bits wide counters handled) unless --increments (counts per sample).
// Prints `t x y yaw` (s, m, m, rad in (−π, π]) per input line, starting at 0 0 0: the robot base in
// the frame of its first pose. Position is integrated along exact arcs. With a gyro column the
// heading comes from the bias-corrected gyro (bias learnt while the wheels stand still, slip flagged
// when wheels and gyro disagree: GyroOdometry); --no-gyro ignores the column (wheel-only heading).
// A malformed line is an error: FILE:LINE: cause on stderr, exit code 1, nothing on stdout.
#include <cstdio>
#include <string>
#include <vector>

#include "common/cli.hpp"
#include "common/odometry_args.hpp"
#include "lidarloc/odometry/diff_drive.hpp"
#include "lidarloc/odometry/gyro_odometry.hpp"
#include "lidarloc/odometry/tick_log.hpp"

using namespace lidarloc;

int main(int argc, char** argv) {
  std::vector<cli::OptionSpec> specs = {{"--ticks", "FILE", "tick log (t left right [gyro_z]); - for stdin"}};
  for (const auto& s : cli::wheel_option_specs()) specs.push_back(s);
  specs.push_back({"--no-gyro", "", "ignore a gyro column: heading from the wheels only"});
  specs.push_back({"--gyro-bias", "RAD_S", "initial gyro bias (rad/s, default 0)"});
  specs.push_back({"--slip-threshold", "RAD_S", "wheel/gyro turn-rate disagreement flagged as slip (default 0.1)"});
  specs.push_back({"--stationary-time", "S", "still wheels for this long before the bias is learnt (default 0.25)"});
  specs.push_back({"--verbose", "", "print a summary (samples, slip, bias) to stderr"});
  cli::Args args(argc, argv,
                 "odometry_replay --ticks FILE --ticks-per-rev N (--wheel-diameter D | --wheel-diameter-left DL "
                 "--wheel-diameter-right DR) --wheelbase B [--increments] [options]",
                 specs);
  if (!args.ok()) return args.fail();
  if (!args.has("--ticks")) args.set_error("--ticks is required");
  const DiffDriveParams<double> wheels = cli::wheel_params_from(args);
  const int bits = cli::counter_bits_from(args);
  GyroOdometryParams<double> gp;
  gp.initial_bias_rad_s = args.get_double("--gyro-bias", gp.initial_bias_rad_s);
  gp.slip_threshold_rad_s = args.get_double("--slip-threshold", gp.slip_threshold_rad_s);
  gp.stationary_min_duration_s = args.get_double("--stationary-time", gp.stationary_min_duration_s);
  if (args.ok())
    if (const char* why = gp.invalid_reason()) args.set_error(why);
  if (!args.ok()) return args.fail();

  const std::string path = args.get_string("--ticks");
  const Result<TickLog> log = cli::load_tick_log(path);
  if (!log.ok()) {
    std::fprintf(stderr, "odometry_replay: %s\n", log.error_message().c_str());
    return 1;
  }
  const std::vector<TickSample> samples = tick_log_to_samples(log.value(), !args.has("--increments"), bits);
  const bool use_gyro = log->has_gyro && !args.has("--no-gyro");

  static char buffer[1 << 16];
  std::setvbuf(stdout, buffer, _IOFBF, sizeof buffer);
  DiffDriveOdometry<double> odo(wheels);
  GyroOdometry<double> fused(wheels, gp);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const TickSample& s = samples[i];
    Pose2d pose;
    if (use_gyro) {
      const double dt = i ? s.t_s - samples[i - 1].t_s : 0.0;
      pose = fused.update(s.left_ticks, s.right_ticks, s.gyro_z_rad_s, dt).T_odom_base;
    } else {
      pose = odo.update_increments(s.left_ticks, s.right_ticks).T_odom_base;
    }
    std::printf("%.6f %.6f %.6f %.6f\n", s.t_s, pose.x, pose.y, pose.yaw);
  }
  std::fflush(stdout);
  if (args.has("--verbose")) {
    std::fprintf(stderr, "odometry_replay: %zu samples, heading from %s", samples.size(), use_gyro ? "gyro" : "wheels");
    if (use_gyro)
      std::fprintf(stderr, ", %ld slip samples, %ld stationary samples, bias %.6f rad/s", fused.slip_samples(),
                   fused.stationary_samples(), fused.bias_rad_s());
    std::fprintf(stderr, "\n");
  }
  return 0;
}
