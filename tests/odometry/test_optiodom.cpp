// Real odometry: OptiOdom's differential-drive robot (encoder ticks per 50 ms + OptiTrack truth,
// ../shared/data/optiodom-diff). Calibrate on the circular path (one CW and one CCW run), evaluate
// on the two free-path runs, wheel-only odometry against the motion-capture truth as given.
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/odometry/synchronised_run.hpp"
#include "lidarloc/odometry/trajectory_calibration.hpp"
#include "support/test_data.hpp"

using namespace lidarloc;

namespace {
// Synchronised run file: time, x, y, theta, ticks_right, ticks_left (per 50 ms cycle; SOURCE.md).
CalibrationRun load_optiodom_run(const std::string& path) {
  Result<CalibrationRun> run = read_synchronised_calibration_run(path);
  INFO(run.error_message());
  REQUIRE(run.ok());
  return std::move(run).value();
}
// Nominal parameters from the metadata: 64-count encoder × 43.7 gear, 84 mm wheels, 0.2 m base.
DiffDriveParams<double> nominal() { return DiffDriveParams<double>::symmetric(64 * 43.7, 0.084, 0.2); }
}  // namespace

TEST_CASE("OptiOdom free path with the nominal parameters matches SOURCE.md", "[odometry][optiodom]") {
  LIDARLOC_REQUIRE_DATA(path, "optiodom-diff/diff/free/030120210001/030120210001_run-01.csv");
  const CalibrationRun run = load_optiodom_run(path);
  REQUIRE(run.steps.size() == 1600);
  DiffDriveOdometry<double> odo(nominal());
  for (const TickIncrement& s : run.steps) odo.update_increments(s.left, s.right);
  // SOURCE.md: integrating run-01 gives (0.382, 0.111, 0.482 rad) vs ground truth (0.354, 0.118, 0.443).
  CHECK(odo.pose().x == Approx(0.382).margin(1e-3));
  CHECK(odo.pose().y == Approx(0.111).margin(1e-3));
  CHECK(odo.pose().yaw == Approx(0.482).margin(1e-3));
  CHECK(run.T_start_base.back().x == Approx(0.354).margin(1e-3));
  CHECK(run.T_start_base.back().yaw == Approx(0.443).margin(1e-3));
}

TEST_CASE("OptiOdom: calibrating on the circular path improves the free path", "[odometry][optiodom]") {
  LIDARLOC_REQUIRE_DATA(c1, "optiodom-diff/diff/circular/231220200157/231220200157_run-01.csv");
  LIDARLOC_REQUIRE_DATA(c2, "optiodom-diff/diff/circular/231220200157/231220200157_run-02.csv");
  LIDARLOC_REQUIRE_DATA(f1, "optiodom-diff/diff/free/030120210001/030120210001_run-01.csv");
  LIDARLOC_REQUIRE_DATA(f2, "optiodom-diff/diff/free/030120210001/030120210001_run-02.csv");
  const std::vector<CalibrationRun> circular = {load_optiodom_run(c1), load_optiodom_run(c2)};
  const std::vector<CalibrationRun> free_path = {load_optiodom_run(f1), load_optiodom_run(f2)};

  const TrajectoryCalibrationResult r = calibrate_trajectory(circular, nominal());
  REQUIRE(r.status == TrajectoryCalibrationStatus::ok);
  CHECK(r.condition_number < 1e4);  // CW + CCW: all parameters observable
  CHECK(r.params.wheel_diameter_left_m == Approx(0.084).epsilon(0.01));
  CHECK(r.params.wheel_diameter_right_m == Approx(0.084).epsilon(0.01));
  CHECK(r.params.wheelbase_m == Approx(0.2).epsilon(0.03));
  CHECK(r.rms_after_m < 0.6 * r.rms_before_m);  // on the calibration runs (0.045 → 0.023 m)
  CHECK(r.rms_fit_m < 0.01);                    // with the estimated marker mount (5.5 mm)

  // Evaluation on the free path, which the calibration never saw.
  const double before = trajectory_rms(free_path, nominal());
  const double after = trajectory_rms(free_path, r.params);
  INFO("free path pooled RMS: nominal " << before << " m, calibrated " << after << " m");
  CHECK(after < 0.85 * before);  // measured 0.0442 → 0.0345 m
  for (const CalibrationRun& run : free_path) {
    const TrajectoryError a = evaluate_trajectory(run, nominal()), b = evaluate_trajectory(run, r.params);
    INFO("free run: RMS " << a.rms_m << " → " << b.rms_m << " m, max " << a.max_m << " → " << b.max_m << " m, end "
                          << a.end_position_m << " → " << b.end_position_m << " m");
    CHECK(b.rms_m < a.rms_m);
    CHECK(b.max_m < a.max_m);
  }

  // Design check: fitting the wheels alone lets them absorb the marker body's offset on the
  // circles, which fits the circular runs better but transfers worse to the free path.
  TrajectoryCalibrationParams no_mount;
  no_mount.estimate_truth_mount = false;
  const TrajectoryCalibrationResult w = calibrate_trajectory(circular, nominal(), no_mount);
  REQUIRE(w.ok());
  CHECK(w.rms_after_m < r.rms_after_m);
  CHECK(trajectory_rms(free_path, w.params) > after);
}
