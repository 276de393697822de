#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/odometry/gyro_odometry.hpp"
#include "odometry/odometry_sim.hpp"

using namespace lidarloc;
using lidarloc::test::MotionSegment;
using lidarloc::test::SimOptions;
using lidarloc::test::simulate_run;

namespace {
DiffDriveParams<double> robot() { return DiffDriveParams<double>::symmetric(8192, 0.1524, 0.5); }

// A run that starts and pauses standing still, with three episodes where the right wheel spins
// 25–40 % faster than the ground moves (wet floor, acceleration on a loose surface).
std::vector<MotionSegment> slipping_path() {
  return {{0.0, 0.0, 3.0},         {0.5, 0.0, 5.0},        {0.5, 0.0, 2.0, 0.3}, {0.4, 0.3, 6.0},
          {0.5, 0.0, 1.5, 0.4},    {0.4, -0.4, 5.0},       {0.0, 0.0, 2.0},      {0.0, 0.6, 4.0},
          {0.5, 0.1, 3.0, 0.25},   {0.5, -0.2, 6.0},       {0.0, 0.0, 1.0}};
}

struct DriftFigures {
  double wheel_heading_err = 0, fused_heading_err = 0;  // max |heading error| over the run
  double wheel_pos_err = 0, fused_pos_err = 0;          // end position error
  long slip_true = 0, slip_flagged_true = 0, slip_false = 0, steady = 0;
  double bias = 0;
};

template <typename Scalar>
DriftFigures run_drift(const lidarloc::test::SimRun& sim, const std::vector<MotionSegment>& path) {
  const DiffDriveParams<Scalar> p = robot().cast<Scalar>();
  DiffDriveOdometry<Scalar> wheels(p);
  GyroOdometry<Scalar> fused(p);
  DriftFigures f;
  // Which samples slip (ground truth of the simulation).
  std::vector<bool> slipping(sim.samples.size(), false);
  {
    std::size_t i = 1;
    for (const MotionSegment& s : path) {
      const int n = int(std::lround(s.duration_s / 0.05));
      for (int k = 0; k < n; ++k, ++i) slipping[i] = s.right_slip > 0;
    }
  }
  for (std::size_t i = 0; i < sim.samples.size(); ++i) {
    const TickSample& s = sim.samples[i];
    const Scalar dt = i ? Scalar(s.t_s - sim.samples[i - 1].t_s) : Scalar(0);
    const Pose2<Scalar> w = wheels.update_increments(s.left_ticks, s.right_ticks).T_odom_base;
    const GyroOdometryStep<Scalar> g = fused.update(s.left_ticks, s.right_ticks, Scalar(s.gyro_z_rad_s), dt);
    const Pose2d& t = sim.truth[i].pose;
    f.wheel_heading_err = std::max(f.wheel_heading_err, std::abs(angle_diff(double(w.yaw), t.yaw)));
    f.fused_heading_err = std::max(f.fused_heading_err, std::abs(angle_diff(double(g.T_odom_base.yaw), t.yaw)));
    if (slipping[i]) {
      ++f.slip_true;
      f.slip_flagged_true += g.slip ? 1 : 0;
    } else {
      ++f.steady;
      f.slip_false += g.slip ? 1 : 0;
    }
    if (i + 1 == sim.samples.size()) {
      f.wheel_pos_err = std::hypot(double(w.x) - t.x, double(w.y) - t.y);
      f.fused_pos_err = std::hypot(double(g.T_odom_base.x) - t.x, double(g.T_odom_base.y) - t.y);
    }
  }
  f.bias = double(fused.bias_rad_s());
  return f;
}
}  // namespace

TEMPLATE_TEST_CASE("Gyro fusion cuts the heading drift of a slipping run by at least 5x", "[odometry][gyro]", float,
                   double) {
  SimOptions opt;
  opt.gyro_bias_rad_s = 0.012;   // ≈ 0.7°/s turn-on bias, unknown to the filter
  opt.gyro_noise_rad_s = 0.004;  // white noise per 50 ms sample
  opt.wheel_noise_m = 0.0001;
  opt.seed = 11;
  const auto path = slipping_path();
  const auto sim = simulate_run(robot(), path, opt);
  const DriftFigures f = run_drift<TestType>(sim, path);
  INFO("wheel-only max heading error " << f.wheel_heading_err << " rad, fused " << f.fused_heading_err << " rad");
  CHECK(f.wheel_heading_err > 0.3);  // the slip really hurts the wheels
  CHECK(f.fused_heading_err * 5 <= f.wheel_heading_err);
  CHECK(f.fused_heading_err < 0.06);  // mostly the residual bias error × time
  // Slip is detected where it happens and rarely elsewhere.
  CHECK(double(f.slip_flagged_true) >= 0.9 * double(f.slip_true));
  CHECK(double(f.slip_false) <= 0.01 * double(f.steady));
  // Translation during slip from the slower wheel: the end position is better too.
  CHECK(f.fused_pos_err < f.wheel_pos_err / 3);
  // The bias was learnt while standing still.
  CHECK(f.bias == Approx(0.012).margin(1.5e-3));
}

TEST_CASE("Gyro bias is learnt only while stationary, and the heading is held", "[odometry][gyro]") {
  GyroOdometryParams<double> gp;
  gp.stationary_min_duration_s = 0.2;
  GyroOdometry<double> g(robot(), gp);
  Rng rng(5);
  // 0.2 s of stillness before it counts: the first 3 samples integrate the (biased) gyro.
  GyroOdometryStep<double> s;
  for (int k = 0; k < 100; ++k) s = g.update(0, 0, 0.02 + rng.normal(0, 0.003), 0.05);
  CHECK(s.stationary);
  CHECK(g.bias_rad_s() == Approx(0.02).margin(1e-3));
  CHECK(g.bias_sigma_rad_s() < 0.001);
  CHECK(g.stationary_samples() == 97);
  const double held = g.pose().yaw;
  for (int k = 0; k < 20; ++k) g.update(0, 0, 0.02, 0.05);
  CHECK(g.pose().yaw == held);  // zero-rate update
  CHECK(std::abs(held) < 0.03 * 0.05 * 3);
  // Moving: the bias is not touched.
  const double b = g.bias_rad_s();
  for (int k = 0; k < 20; ++k) s = g.update(100, 100, 0.02, 0.05);
  CHECK_FALSE(s.stationary);
  CHECK(g.bias_rad_s() == b);
  // The bias-corrected gyro says (nearly) straight: only the bias estimate's error integrates.
  CHECK(g.pose().yaw == Approx(held + 20 * 0.05 * (0.02 - b)).margin(1e-12));
  // Still wheels but the gyro sees a real turn (robot being rotated): neither stationary nor quiet.
  s = g.update(0, 0, 0.5, 0.05);
  CHECK_FALSE(s.stationary);
  CHECK(s.slip);
  // reset keeps the learnt bias on request.
  g.reset(Pose2d(), true);
  CHECK(g.bias_rad_s() == b);
  g.reset();
  CHECK(g.bias_rad_s() == 0.0);
}

TEST_CASE("Gyro odometry equals wheel odometry when the wheels and an ideal gyro agree", "[odometry][gyro]") {
  SimOptions opt;  // no slip, no noise, no bias
  const auto path = lidarloc::test::mixed_path();
  const auto sim = simulate_run(robot(), path, opt);
  const DriftFigures f = run_drift<double>(sim, path);
  CHECK(f.slip_false == 0);
  CHECK(f.fused_heading_err < 5e-3);  // trapezoid error at the kinks of the rate ramps only (2.5 mrad)
  CHECK(f.wheel_heading_err < 1e-3);
}

TEST_CASE("GyroOdometryParams validation names the field; bad dt is harmless", "[odometry][gyro]") {
  GyroOdometryParams<double> p;
  CHECK(p.invalid_reason() == nullptr);
  p.gyro_noise_rad_s = 0;
  CHECK(validate(p).message().find("gyro_noise_rad_s") != std::string::npos);
  p = {};
  p.slip_threshold_rad_s = std::nan("");
  CHECK(validate(p).message().find("slip_threshold_rad_s") != std::string::npos);
  p = {};
  p.stationary_min_duration_s = -1;
  CHECK(validate(p).message().find("stationary_min_duration_s") != std::string::npos);
  GyroOdometry<double> g(robot());
  const GyroOdometryStep<double> s = g.update(10, 10, 0.1, std::nan(""));
  CHECK(s.T_odom_base.is_finite());
  CHECK(s.dtheta_rad == 0.0);
  CHECK(g.update(10, 10, 0.1, -1.0).T_odom_base.is_finite());
  // A missing gyro sample: the wheels carry the step.
  const Pose2d before = g.pose();
  const GyroOdometryStep<double> m = g.update(-100, 100, std::nan(""), 0.05);
  CHECK_FALSE(m.gyro_valid);
  CHECK(m.T_odom_base.is_finite());
  CHECK(m.dtheta_rad == Approx(m.wheel_dtheta_rad));
  CHECK(angle_diff(g.pose().yaw, before.yaw) == Approx(m.wheel_dtheta_rad));
}
