#pragma once
// Simulated differential-drive runs for the odometry tests: a robot with known ("true") wheel
// parameters follows a sequence of constant (v, ω) segments; the encoders report integer counts of
// the true wheel rotation (quantised, optional per-sample noise and slip), the ground truth is the
// exact pose, and a gyro reports the true yaw rate plus bias and white noise. Fixed seeds only.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/odometry/diff_drive.hpp"
#include "lidarloc/odometry/tick_log.hpp"
#include "lidarloc/core/stamped_pose.hpp"

namespace lidarloc::test {

struct MotionSegment {
  double v_mps = 0;
  double omega_rad_s = 0;
  double duration_s = 0;
  double right_slip = 0;  ///< extra fraction the right wheel spins (counts) without moving the robot
};

struct SimOptions {
  double dt_s = 0.05;
  double wheel_noise_m = 0.0;     ///< 1σ per sample of each wheel's distance error (rolling noise)
  double gyro_bias_rad_s = 0.0;
  double gyro_noise_rad_s = 0.0;  ///< 1σ per sample
  std::uint64_t seed = 1;
};

struct SimRun {
  std::vector<TickSample> samples;  ///< increments; sample 0 is the start (no counts)
  std::vector<StampedPose2> truth;     ///< exact T_world_base at each sample time
};

/// The commanded (v, ω) of each segment is reached with bounded accelerations (1 m/s², 4 rad/s²)
/// so the motion is smooth, as a real robot's is; the truth is integrated in 20 sub-steps per
/// sample and the gyro reports the instantaneous rate at the sample time.
inline SimRun simulate_run(const DiffDriveParams<double>& true_params, const std::vector<MotionSegment>& segments,
                           const SimOptions& opt = {}) {
  constexpr int kSub = 20;
  const double h = opt.dt_s / kSub, max_dv = 1.0 * h, max_dw = 4.0 * h;
  Rng rng(opt.seed);
  SimRun run;
  double t = 0, cum_l = 0, cum_r = 0;  // true counts (fractional)
  double v = 0, w = 0;
  std::int64_t reported_l = 0, reported_r = 0;
  Pose2d pose;
  const auto gyro = [&](double rate) {
    return rate + opt.gyro_bias_rad_s + (opt.gyro_noise_rad_s > 0 ? rng.normal(0.0, opt.gyro_noise_rad_s) : 0.0);
  };
  TickSample s0;
  s0.gyro_z_rad_s = gyro(0.0);
  run.samples.push_back(s0);
  run.truth.push_back({0.0, pose});
  const auto approach = [](double x, double target, double step) {
    return x + std::max(-step, std::min(step, target - x));
  };
  for (const MotionSegment& seg : segments) {
    const int n = int(std::lround(seg.duration_s / opt.dt_s));
    for (int k = 0; k < n; ++k) {
      double dl = 0, dr = 0;
      for (int j = 0; j < kSub; ++j) {
        v = approach(v, seg.v_mps, max_dv);
        w = approach(w, seg.omega_rad_s, max_dw);
        const double ds = v * h, dth = w * h;
        dr += ds + dth * true_params.wheelbase_m / 2;
        dl += ds - dth * true_params.wheelbase_m / 2;
        pose = advance_arc(pose, ds, dth);
      }
      t += opt.dt_s;
      const bool moving = dl != 0.0 || dr != 0.0;  // a wheel at rest does not count noise
      const double nl = moving && opt.wheel_noise_m > 0 ? rng.normal(0.0, opt.wheel_noise_m) : 0.0;
      const double nr = moving && opt.wheel_noise_m > 0 ? rng.normal(0.0, opt.wheel_noise_m) : 0.0;
      cum_l += (dl + nl) / true_params.metres_per_tick_left();
      cum_r += (dr + nr) * (1.0 + seg.right_slip) / true_params.metres_per_tick_right();
      TickSample s;
      s.t_s = t;
      s.left_ticks = std::int64_t(std::floor(cum_l)) - reported_l;
      s.right_ticks = std::int64_t(std::floor(cum_r)) - reported_r;
      reported_l += s.left_ticks;
      reported_r += s.right_ticks;
      s.gyro_z_rad_s = gyro(w);
      run.samples.push_back(s);
      run.truth.push_back({t, pose});
    }
  }
  return run;
}

/// A figure-eight-like path with turns both ways, in-place turns and straights (≈ 60 s).
inline std::vector<MotionSegment> mixed_path() {
  return {{0.0, 0.0, 1.0},   {0.3, 0.0, 4.0},  {0.3, 0.5, 6.0},  {0.2, 0.0, 3.0},  {0.3, -0.6, 8.0},
          {0.0, 0.8, 3.0},   {0.25, 0.2, 6.0}, {0.0, -0.9, 4.0}, {0.3, -0.3, 6.0}, {0.2, 0.7, 6.0},
          {-0.15, 0.0, 3.0}, {0.3, 0.0, 4.0},  {0.0, 0.0, 1.0}};
}

}  // namespace lidarloc::test
