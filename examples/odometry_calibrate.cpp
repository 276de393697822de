// odometry_calibrate — wheel diameters and wheelbase of a differential drive that best explain
// runs with ground truth, by least squares over the whole trajectory (lidarloc/odometry,
// calibrate_trajectory: Levenberg–Marquardt from a closed-form start, truth interpolated at the
// tick times, the tracked body's mount on the robot estimated as a nuisance unless --no-truth-mount).
//
//   odometry_calibrate --ticks FILE --truth FILE --ticks-per-rev N (--wheel-diameter D |
//                      --wheel-diameter-left DL --wheel-diameter-right DR) --wheelbase B
//                      [--increments] [options]
//
// Tick lines `t left_ticks right_ticks [gyro]` as for odometry_replay; truth lines `t x y yaw`
// (s, m, m, rad; any world frame: each run is compared relative to its first covered sample).
// Several runs: comma-separated lists of equal length (--ticks a,b --truth a_gt,b_gt) — pair a
// clockwise with a counter-clockwise run, one turning direction alone leaves the problem
// unobservable. Prints one JSON line:
//   {"wheel_diameter_left": m, "wheel_diameter_right": m, "wheelbase": m, "rms_before": m,
//    "rms_after": m, ...diagnostics}
// rms_* = position RMS of the wheel odometry against the truth as given, nominal vs calibrated.
// Exit codes: 0 ok, 1 unreadable/malformed input (FILE:LINE: cause on stderr), 2 usage,
// 3 calibrated but unobservable (the JSON is still printed; a warning on stderr).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "common/cli.hpp"
#include "common/json_writer.hpp"
#include "common/odometry_args.hpp"
#include "lidarloc/core/stamped_pose.hpp"
#include "lidarloc/odometry/tick_log.hpp"
#include "lidarloc/odometry/trajectory_calibration.hpp"

using namespace lidarloc;

int main(int argc, char** argv) {
  std::vector<cli::OptionSpec> specs = {{"--ticks", "FILE[,FILE..]", "tick log(s): t left right [gyro_z]"},
                                        {"--truth", "FILE[,FILE..]", "ground truth: t x y yaw, one per tick log"}};
  for (const auto& s : cli::wheel_option_specs()) specs.push_back(s);
  specs.push_back({"--heading-weight", "M_PER_RAD", "weight of heading residuals (m/rad, default 0: positions only)"});
  specs.push_back({"--huber", "M", "Huber threshold on the residuals (m, default 0: plain least squares)"});
  specs.push_back({"--no-truth-mount", "", "do not estimate the tracked body's offset/yaw on the robot"});
  specs.push_back({"--no-closed-form-start", "", "start Levenberg-Marquardt from the nominal parameters only"});
  specs.push_back({"--max-iterations", "N", "Levenberg-Marquardt iterations (default 100)"});
  cli::Args args(argc, argv,
                 "odometry_calibrate --ticks FILE --truth FILE --ticks-per-rev N (--wheel-diameter D | "
                 "--wheel-diameter-left DL --wheel-diameter-right DR) --wheelbase B [--increments] [options]",
                 specs);
  if (!args.ok()) return args.fail();
  if (!args.has("--ticks") || !args.has("--truth")) args.set_error("--ticks and --truth are required");
  const DiffDriveParams<double> nominal = cli::wheel_params_from(args);
  const int bits = cli::counter_bits_from(args);
  TrajectoryCalibrationParams cp;
  cp.heading_weight_m_per_rad = args.get_double("--heading-weight", cp.heading_weight_m_per_rad);
  cp.huber_m = args.get_double("--huber", cp.huber_m);
  cp.max_iterations = int(args.get_int("--max-iterations", cp.max_iterations));
  cp.estimate_truth_mount = !args.has("--no-truth-mount");
  cp.closed_form_start = !args.has("--no-closed-form-start");
  if (args.ok())
    if (const char* why = cp.invalid_reason()) args.set_error(why);
  const std::vector<std::string> tick_paths = cli::split_list(args.get_string("--ticks"));
  const std::vector<std::string> truth_paths = cli::split_list(args.get_string("--truth"));
  if (args.ok() && tick_paths.size() != truth_paths.size())
    args.set_error("--ticks and --truth need the same number of comma-separated files");
  if (!args.ok()) return args.fail();

  std::vector<CalibrationRun> runs;
  for (std::size_t r = 0; r < tick_paths.size(); ++r) {
    const Result<TickLog> log = cli::load_tick_log(tick_paths[r]);
    if (!log.ok()) {
      std::fprintf(stderr, "odometry_calibrate: %s\n", log.error_message().c_str());
      return 1;
    }
    const Result<std::vector<StampedPose2>> truth = read_pose_file(truth_paths[r]);
    if (!truth.ok()) {
      std::fprintf(stderr, "odometry_calibrate: %s\n", truth.error_message().c_str());
      return 1;
    }
    const std::vector<TickSample> samples = tick_log_to_samples(log.value(), !args.has("--increments"), bits);
    Result<CalibrationRun> run = make_calibration_run(samples, truth.value());
    if (!run.ok()) {
      std::fprintf(stderr, "odometry_calibrate: %s with %s: %s\n", tick_paths[r].c_str(), truth_paths[r].c_str(),
                   run.error_message().c_str());
      return 1;
    }
    runs.push_back(std::move(run).value());
  }

  const auto t0 = std::chrono::steady_clock::now();
  const TrajectoryCalibrationResult res = calibrate_trajectory(runs, nominal, cp);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (res.status == TrajectoryCalibrationStatus::invalid_input ||
      res.status == TrajectoryCalibrationStatus::invalid_params) {
    std::fprintf(stderr, "odometry_calibrate: %s\n", res.reason);
    return 1;
  }
  std::vector<double> end_before, end_after;
  for (const CalibrationRun& run : runs) {
    end_before.push_back(evaluate_trajectory(run, nominal).end_position_m);
    end_after.push_back(evaluate_trajectory(run, res.params).end_position_m);
  }
  cli::JsonLine j;
  j.add("wheel_diameter_left", res.params.wheel_diameter_left_m)
      .add("wheel_diameter_right", res.params.wheel_diameter_right_m)
      .add("wheelbase", res.params.wheelbase_m)
      .add("rms_before", res.rms_before_m)
      .add("rms_after", res.rms_after_m)
      .add("rms_fit", res.rms_fit_m)
      .add("end_error_before", end_before)
      .add("end_error_after", end_after)
      .add("status", res.ok() ? "converged" : to_string(res.status))  // the contract's word for ok
      .add("iterations", res.iterations)
      .add("samples", static_cast<unsigned long>(res.samples))
      .add("runs", static_cast<unsigned long>(runs.size()))
      .add("closed_form_start", res.closed_form_start_used)
      .add("condition_number", res.condition_number)
      .add("truth_mount_x", res.T_base_truth.x)
      .add("truth_mount_y", res.T_base_truth.y)
      .add("truth_mount_yaw", res.T_base_truth.yaw)
      .add("ms", ms);
  std::printf("%s\n", j.str().c_str());
  if (res.status == TrajectoryCalibrationStatus::unobservable) {
    std::fprintf(stderr, "odometry_calibrate: warning: %s (condition number %.3g)\n", res.reason, res.condition_number);
    return 3;
  }
  return 0;
}
