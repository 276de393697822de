#include <cmath>
#include <vector>

#include <string>

#include <catch2/catch.hpp>

#include "lidarloc/odometry/trajectory_calibration.hpp"
#include "odometry/odometry_sim.hpp"

using namespace lidarloc;
using lidarloc::test::MotionSegment;
using lidarloc::test::SimOptions;
using lidarloc::test::simulate_run;

namespace {
// OptiOdom-like robot: 64-line motor encoder × 43.7 gear, 84 mm wheels, 0.2 m wheelbase.
DiffDriveParams<double> nominal_drive() { return DiffDriveParams<double>::symmetric(64 * 43.7, 0.084, 0.2); }
DiffDriveParams<double> truth() {
  DiffDriveParams<double> p = nominal_drive();
  p.wheel_diameter_left_m = 0.0843;
  p.wheel_diameter_right_m = 0.0836;
  p.wheelbase_m = 0.2034;
  return p;
}
CalibrationRun make_run(const lidarloc::test::SimRun& s) {
  Result<CalibrationRun> r = make_calibration_run(s.samples, s.truth);
  REQUIRE(r.ok());
  return std::move(r).value();
}
// Ground truth of a tracked body mounted at T_base_body on the robot.
lidarloc::test::SimRun with_mount(lidarloc::test::SimRun s, const Pose2d& T_base_body) {
  for (StampedPose2& p : s.truth) p.pose = p.pose * T_base_body;
  return s;
}
}  // namespace

TEST_CASE("make_calibration_run aligns ticks with interpolated truth", "[odometry][trajectory_calibration]") {
  std::vector<TickSample> samples;
  for (int i = 0; i <= 20; ++i) samples.push_back({0.1 * i, 10, 12, std::nan("")});
  // Truth at 4 Hz from t = 0.25 to 1.75 s, in a world frame where the robot starts at (5, 5, π/2).
  std::vector<StampedPose2> truth;
  for (int k = 1; k <= 7; ++k) truth.push_back({0.25 * k, Pose2d(5.0, 5.0 + 0.1 * k, M_PI / 2)});
  Result<CalibrationRun> r = make_calibration_run(samples, truth);
  REQUIRE(r.ok());
  // The first sample inside [0.25, 1.75] is t = 0.3 (start); steps are 0.4 … 1.7.
  CHECK(r->t0_s == Approx(0.3));
  REQUIRE(r->steps.size() == 14);
  CHECK(r->t_s.front() == Approx(0.4));
  CHECK(r->t_s.back() == Approx(1.7));
  // Relative to the start: moving along the start heading is +x; interpolated linearly (0.4 m/s).
  CHECK(r->T_start_base[0].x == Approx(0.04).margin(1e-12));
  CHECK(r->T_start_base[0].y == Approx(0).margin(1e-12));
  CHECK(r->T_start_base.back().x == Approx(0.56).margin(1e-12));
  CHECK(r->steps[0].left == 10);
  // No overlap, too little overlap, unsorted truth.
  std::vector<StampedPose2> late = {{5.0, Pose2d()}, {6.0, Pose2d()}};
  CHECK(make_calibration_run(samples, late).status().code() == ErrorCode::empty_input);
  std::vector<StampedPose2> short_truth = {{0.0, Pose2d()}, {0.2, Pose2d()}};
  CHECK_FALSE(make_calibration_run(samples, short_truth).ok());
  std::vector<StampedPose2> unsorted = {{1.0, Pose2d()}, {0.5, Pose2d()}};
  CHECK(make_calibration_run(samples, unsorted).status().code() == ErrorCode::invalid_argument);
}

TEST_CASE("interpolate_pose takes the short way round in yaw", "[odometry][trajectory_calibration]") {
  const StampedPose2 poses[] = {{0.0, Pose2d(0, 0, 3.0)}, {1.0, Pose2d(1, 2, -3.0)}};
  Pose2d out;
  std::size_t hint = 0;
  REQUIRE(interpolate_pose(poses, 0.5, out, hint));
  CHECK(out.x == Approx(0.5));
  CHECK(out.y == Approx(1.0));
  CHECK(std::abs(out.yaw) == Approx(M_PI).margin(1e-9));  // halfway through ±π, not through 0
  CHECK_FALSE(interpolate_pose(poses, 1.5, out, hint));
  CHECK_FALSE(interpolate_pose(poses, std::nan(""), out, hint));
  CHECK(interpolate_pose(poses, 1.0, out, hint));
  CHECK(out.x == 1.0);
}

TEST_CASE("Trajectory Jacobian matches finite differences", "[odometry][trajectory_calibration]") {
  const auto sim = simulate_run(truth(), lidarloc::test::mixed_path());
  const CalibrationRun run = make_run(sim);
  TrajectoryCalibrationParams cp;
  cp.heading_weight_m_per_rad = 0.3;
  odometry_detail::Vector6d p;
  p << 0.0838, 0.0845, 0.1985, 0.02, 0.015, -0.01;  // away from the minimum, mount included
  odometry_detail::Matrix6d H;
  odometry_detail::Vector6d g;
  double cost = 0, pos2 = 0;
  REQUIRE(odometry_detail::trajectory_normal_equations(Span<const CalibrationRun>(&run, 1), 2796.8, p, cp, cost, pos2, &H, &g));
  for (int j = 0; j < 6; ++j) {
    const double h = 1e-7;
    odometry_detail::Vector6d a = p, b = p;
    a[j] += h;
    b[j] -= h;
    double ca = 0, cb = 0;
    odometry_detail::trajectory_normal_equations(Span<const CalibrationRun>(&run, 1), 2796.8, a, cp, ca, pos2, nullptr, nullptr);
    odometry_detail::trajectory_normal_equations(Span<const CalibrationRun>(&run, 1), 2796.8, b, cp, cb, pos2, nullptr, nullptr);
    // cost = Σ r², so ∂cost/∂p = 2 Jᵀr = 2 g.
    CHECK((ca - cb) / (2 * h) == Approx(2 * g[j]).epsilon(1e-5).margin(1e-9));
  }
  CHECK(H.isApprox(H.transpose(), 1e-12));
}

TEST_CASE("Trajectory calibration recovers wheel diameters and wheelbase from noisy ticks",
          "[odometry][trajectory_calibration]") {
  // The nominal parameters are off by +0.36 % (D_L), −0.48 % (D_R) and −1.7 % (B).
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    SimOptions opt;
    opt.wheel_noise_m = 2e-5;  // 0.02 mm per wheel per 50 ms sample (a random walk), plus count quantisation
    opt.seed = seed;
    const auto sim = simulate_run(truth(), lidarloc::test::mixed_path(), opt);
    const CalibrationRun run = make_run(sim);
    const TrajectoryCalibrationResult r = calibrate_trajectory(Span<const CalibrationRun>(&run, 1), nominal_drive());
    INFO("seed " << seed);
    REQUIRE(r.ok());
    CHECK(r.status == TrajectoryCalibrationStatus::ok);
    CHECK(r.params.wheel_diameter_left_m == Approx(0.0843).margin(1.2e-4));   // 0.14 %
    CHECK(r.params.wheel_diameter_right_m == Approx(0.0836).margin(1.2e-4));
    CHECK(r.params.wheelbase_m == Approx(0.2034).margin(3e-4));               // 0.15 %
    // The ratio (what makes the robot curve) is recovered far better than the scale.
    CHECK(r.params.wheel_diameter_right_m / r.params.wheel_diameter_left_m == Approx(0.0836 / 0.0843).epsilon(5e-4));
    CHECK(std::hypot(r.T_base_truth.x, r.T_base_truth.y) < 3e-3);  // no mount simulated
    CHECK(r.rms_after_m < r.rms_before_m / 10);
    CHECK(r.rms_after_m < 0.005);
    CHECK(r.condition_number < 1e5);
    CHECK(std::sqrt(r.covariance(2, 2)) > 0);
  }
  // Noise-free: exact to the count quantisation.
  const auto exact = make_run(simulate_run(truth(), lidarloc::test::mixed_path()));
  const TrajectoryCalibrationResult e = calibrate_trajectory(Span<const CalibrationRun>(&exact, 1), nominal_drive());
  CHECK(e.params.wheel_diameter_left_m == Approx(0.0843).margin(2e-6));
  CHECK(e.params.wheel_diameter_right_m == Approx(0.0836).margin(2e-6));
  CHECK(e.params.wheelbase_m == Approx(0.2034).margin(1e-5));
}

TEST_CASE("Trajectory calibration: a far-off nominal guess still converges (robust start)",
          "[odometry][trajectory_calibration]") {
  const auto sim = simulate_run(truth(), lidarloc::test::mixed_path());
  const CalibrationRun run = make_run(sim);
  DiffDriveParams<double> bad = nominal_drive();
  bad.wheel_diameter_left_m = 0.07;
  bad.wheel_diameter_right_m = 0.1;
  bad.wheelbase_m = 0.3;  // the path spirals away with this guess
  const TrajectoryCalibrationResult r = calibrate_trajectory(Span<const CalibrationRun>(&run, 1), bad);
  REQUIRE(r.ok());
  CHECK(r.closed_form_start_used);
  CHECK(r.rms_before_m > 1.0);
  CHECK(r.params.wheel_diameter_left_m == Approx(0.0843).margin(2e-6));
  CHECK(r.params.wheel_diameter_right_m == Approx(0.0836).margin(2e-6));
  CHECK(r.params.wheelbase_m == Approx(0.2034).margin(1e-5));
  // The closed-form start alone is already close on this noise-free run.
  CHECK(r.start.wheelbase_m == Approx(0.2034).epsilon(0.02));
}

TEST_CASE("Trajectory calibration separates the tracked body's mount from the wheel scale",
          "[odometry][trajectory_calibration]") {
  const Pose2d mount(0.03, -0.02, 0.015);  // markers 3 cm ahead, 2 cm right, rotated 0.86°
  const auto sim = with_mount(simulate_run(truth(), lidarloc::test::mixed_path()), mount);
  const CalibrationRun run = make_run(sim);
  const TrajectoryCalibrationResult r = calibrate_trajectory(Span<const CalibrationRun>(&run, 1), nominal_drive());
  REQUIRE(r.ok());
  CHECK(r.T_base_truth.x == Approx(0.03).margin(2e-4));
  CHECK(r.T_base_truth.y == Approx(-0.02).margin(2e-4));
  CHECK(r.T_base_truth.yaw == Approx(0.015).margin(2e-4));
  CHECK(r.params.wheel_diameter_left_m == Approx(0.0843).margin(5e-6));
  CHECK(r.params.wheel_diameter_right_m == Approx(0.0836).margin(5e-6));
  CHECK(r.params.wheelbase_m == Approx(0.2034).margin(2e-5));
  CHECK(r.rms_fit_m < 1e-3);
  // Without the mount model, the same data give biased wheel parameters.
  TrajectoryCalibrationParams no_mount;
  no_mount.estimate_truth_mount = false;
  const TrajectoryCalibrationResult b = calibrate_trajectory(Span<const CalibrationRun>(&run, 1), nominal_drive(), no_mount);
  REQUIRE(b.ok());
  const double err_b = std::abs(b.params.wheelbase_m - 0.2034), err_r = std::abs(r.params.wheelbase_m - 0.2034);
  CHECK(err_b > 10 * err_r);
  CHECK(b.rms_fit_m > 5 * r.rms_fit_m);
}

TEST_CASE("Trajectory calibration: Huber loss resists ground-truth outliers", "[odometry][trajectory_calibration]") {
  auto sim = simulate_run(truth(), lidarloc::test::mixed_path());
  // 5 % of the truth samples jump by 0.3 m (marker swaps / occlusions).
  Rng rng(3);
  for (std::size_t i = 10; i < sim.truth.size(); ++i)
    if (rng.uniform01() < 0.05) sim.truth[i].pose.x += 0.3;
  const CalibrationRun run = make_run(sim);
  TrajectoryCalibrationParams huber;
  huber.huber_m = 0.02;
  const TrajectoryCalibrationResult r = calibrate_trajectory(Span<const CalibrationRun>(&run, 1), nominal_drive(), huber);
  const TrajectoryCalibrationResult ls = calibrate_trajectory(Span<const CalibrationRun>(&run, 1), nominal_drive());
  REQUIRE(r.ok());
  const double err_h = std::abs(r.params.wheelbase_m - 0.2034), err_ls = std::abs(ls.params.wheelbase_m - 0.2034);
  CHECK(err_h < 5e-4);
  CHECK(err_h < err_ls);
}

TEST_CASE("Trajectory calibration flags runs that turn one way only", "[odometry][trajectory_calibration]") {
  // A single constant-curvature arc (like one circular run): one combination of D_L, D_R, B is free.
  const std::vector<MotionSegment> arc = {{0.1, -0.12, 25.0}};
  const CalibrationRun one = make_run(simulate_run(truth(), arc));
  const TrajectoryCalibrationResult r = calibrate_trajectory(Span<const CalibrationRun>(&one, 1), nominal_drive());
  CHECK(r.status == TrajectoryCalibrationStatus::unobservable);
  CHECK(r.condition_number > 1e6);
  // Adding the mirrored run (CW + CCW, as OptiOdom's circular path) makes it observable.
  const std::vector<MotionSegment> mirrored = {{0.1, 0.12, 25.0}};
  const CalibrationRun runs[] = {one, make_run(simulate_run(truth(), mirrored))};
  TrajectoryCalibrationParams cp;
  cp.estimate_truth_mount = false;
  const TrajectoryCalibrationResult both = calibrate_trajectory(runs, nominal_drive(), cp);
  REQUIRE(both.ok());
  CHECK(both.params.wheel_diameter_left_m == Approx(0.0843).margin(5e-6));
  CHECK(both.params.wheel_diameter_right_m == Approx(0.0836).margin(5e-6));
  CHECK(both.params.wheelbase_m == Approx(0.2034).margin(2e-5));
}

TEST_CASE("Trajectory calibration rejects invalid input", "[odometry][trajectory_calibration]") {
  CHECK(calibrate_trajectory({}, nominal_drive()).status == TrajectoryCalibrationStatus::invalid_input);
  CalibrationRun run = make_run(simulate_run(truth(), lidarloc::test::mixed_path()));
  DiffDriveParams<double> bad = nominal_drive();
  bad.wheelbase_m = 0;
  const TrajectoryCalibrationResult rb = calibrate_trajectory(Span<const CalibrationRun>(&run, 1), bad);
  CHECK(rb.status == TrajectoryCalibrationStatus::invalid_params);
  CHECK(std::string(rb.reason).find("DiffDriveParams.wheelbase_m") != std::string::npos);
  TrajectoryCalibrationParams cp;
  cp.max_iterations = 0;
  CHECK(validate(cp).message().find("max_iterations") != std::string::npos);
  CHECK(calibrate_trajectory(Span<const CalibrationRun>(&run, 1), nominal_drive(), cp).status ==
        TrajectoryCalibrationStatus::invalid_params);
  run.T_start_base[5].x = std::nan("");
  const TrajectoryCalibrationResult r = calibrate_trajectory(Span<const CalibrationRun>(&run, 1), nominal_drive());
  CHECK(r.status == TrajectoryCalibrationStatus::invalid_input);
  CHECK(std::string(r.reason).find("finite") != std::string::npos);
  run.T_start_base.pop_back();
  CHECK(calibrate_trajectory(Span<const CalibrationRun>(&run, 1), nominal_drive()).status ==
        TrajectoryCalibrationStatus::invalid_input);
  CHECK(std::string(to_string(TrajectoryCalibrationStatus::unobservable)) == "unobservable");
}

TEST_CASE("evaluate_trajectory: zero error with the true parameters", "[odometry][trajectory_calibration]") {
  const CalibrationRun run = make_run(simulate_run(truth(), lidarloc::test::mixed_path()));
  const TrajectoryError e = evaluate_trajectory(run, truth());
  CHECK(e.samples == run.steps.size());
  CHECK(e.rms_m < 2e-4);  // count quantisation only
  CHECK(e.max_m < 5e-4);
  const TrajectoryError n = evaluate_trajectory(run, nominal_drive());
  CHECK(n.rms_m > 10 * e.rms_m);
  CHECK(n.end_position_m > 0);
  CHECK(evaluate_trajectory(CalibrationRun{}, truth()).samples == 0);
}
