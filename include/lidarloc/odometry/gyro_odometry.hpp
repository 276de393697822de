#pragma once
/// @file
/// Gyro-corrected differential-drive odometry: distance from the wheels, heading from a z-gyro
/// whose bias is learnt while the robot stands still, wheel slip flagged when the wheels and the
/// gyro disagree about the turn rate — the "future work" of Sood 2017 (§5), in the spirit of
/// Borenstein & Feng's gyrodometry (ICRA 1996).
///
/// Per sample (counts dl, dr, yaw rate ω_g, duration dt):
///  1. wheels: d_L, d_R → ds_w, dθ_w (eq. 3.1–3.4);
///  2. stationary = both wheels still for ≥ stationary_min_duration_s and |ω_g − b| small;
///  3. bias b: a one-state Kalman filter, random-walk model b' = b + w (σ² = q²·dt), measured only
///     while stationary (then the true rate is 0, so ω_g = b + gyro noise);
///  4. heading: dθ = (ω̄_g − b)·dt with ω̄_g the mean of this and the previous rate sample
///     (trapezoid), or 0 while stationary (zero-rate update, hold_heading_when_stationary);
///  5. slip: |dθ_w − dθ|/dt > slip_threshold_rad_s. The gyro heading is kept; the translation is
///     then taken from the wheel that rolled less plus the gyro turn (a spinning wheel overcounts),
///     when slip_distance_from_slower_wheel;
///  6. pose: advance_arc(T_odom_base, ds, dθ) — the same exact arc as the wheel-only odometry.
/// During motion the bias is not observable from the wheels without trusting the wheelbase, so it
/// is not updated there: the filter stays a small, predictable one (documented deviation from a
/// full EKF that would also estimate wheel scale). Frames and units as in diff_drive.hpp.
/// Heap: none. Thread safety: one object per robot.
/// Reference (Sood 2017): V. Sood, "A 3D Data Acquisition Cart with Applications to Warehouse
///   Automation" (M.S. thesis, Lehigh University, 2017).

#include <cmath>
#include <cstdint>

#include "lidarloc/core/pose2.hpp"
#include "lidarloc/odometry/diff_drive.hpp"

namespace lidarloc {

template <typename Scalar>
struct GyroOdometryParams {
  Scalar initial_bias_rad_s = 0;                   ///< prior gyro bias
  Scalar initial_bias_sigma_rad_s = Scalar(0.02);  ///< 1σ of the prior (≈ 1°/s: a MEMS turn-on bias), > 0
  Scalar gyro_noise_rad_s = Scalar(0.005);         ///< white-noise 1σ of one rate sample, > 0
  Scalar bias_drift_rad_s_per_sqrt_s = Scalar(1e-4);  ///< bias random walk q, ≥ 0
  Scalar stationary_min_duration_s = Scalar(0.25);    ///< wheels still this long before "stationary", ≥ 0
  /// Still wheels but |ω_g − b| above this: the robot is being turned (not stationary), > 0.
  Scalar stationary_max_rate_rad_s = Scalar(0.1);
  Scalar slip_threshold_rad_s = Scalar(0.1);  ///< |ω_wheels − ω_gyro| above this flags slip, > 0
  bool hold_heading_when_stationary = true;   ///< zero-rate update: no heading change while stationary
  bool slip_distance_from_slower_wheel = true;  ///< during slip, ds from the wheel that rolled less

  /// nullptr when every field is valid, else static text naming the first bad field.
  const char* invalid_reason() const {
    const auto finite = [](Scalar v) { return std::isfinite(double(v)); };
    if (!finite(initial_bias_rad_s))
      return "GyroOdometryParams.initial_bias_rad_s must be finite";
    if (!(initial_bias_sigma_rad_s > 0) || !finite(initial_bias_sigma_rad_s))
      return "GyroOdometryParams.initial_bias_sigma_rad_s must be finite and > 0";
    if (!(gyro_noise_rad_s > 0) || !finite(gyro_noise_rad_s))
      return "GyroOdometryParams.gyro_noise_rad_s must be finite and > 0";
    if (!(bias_drift_rad_s_per_sqrt_s >= 0) || !finite(bias_drift_rad_s_per_sqrt_s))
      return "GyroOdometryParams.bias_drift_rad_s_per_sqrt_s must be finite and >= 0";
    if (!(stationary_min_duration_s >= 0) || !finite(stationary_min_duration_s))
      return "GyroOdometryParams.stationary_min_duration_s must be finite and >= 0";
    if (!(stationary_max_rate_rad_s > 0) || !finite(stationary_max_rate_rad_s))
      return "GyroOdometryParams.stationary_max_rate_rad_s must be finite and > 0";
    if (!(slip_threshold_rad_s > 0) || !finite(slip_threshold_rad_s))
      return "GyroOdometryParams.slip_threshold_rad_s must be finite and > 0";
    return nullptr;
  }
};

/// One step of GyroOdometry.
template <typename Scalar>
struct GyroOdometryStep {
  OdometryStatus status = OdometryStatus::ok;
  const char* reason = "";      ///< static text; "" when ok
  Pose2<Scalar> T_odom_base;    ///< pose after the sample
  Scalar ds_m = 0;              ///< translation used
  Scalar dtheta_rad = 0;        ///< heading change used (gyro)
  Scalar wheel_dtheta_rad = 0;  ///< heading change the wheels alone report
  Scalar bias_rad_s = 0;        ///< bias estimate after the sample
  bool stationary = false;      ///< bias measured, heading held
  bool slip = false;            ///< wheels and gyro disagree beyond slip_threshold_rad_s
  bool gyro_valid = true;       ///< false: the rate was not finite, the wheels' heading was used

  bool ok() const { return status == OdometryStatus::ok; }
};

template <typename Scalar>
class GyroOdometry {
 public:
  /// Invalid parameters (either set) make every update() return invalid_params naming the field.
  explicit GyroOdometry(const DiffDriveParams<Scalar>& wheels, const GyroOdometryParams<Scalar>& params = {})
      : wheels_(wheels), params_(params) {
    invalid_ = wheels_.invalid_reason();
    if (!invalid_) invalid_ = params_.invalid_reason();
    reset();
  }

  /// Restarts at `T_odom_base` with the prior bias (keep_bias: keep the bias learnt so far).
  void reset(const Pose2<Scalar>& T_odom_base = Pose2<Scalar>(), bool keep_bias = false) {
    pose_ = T_odom_base;
    if (!keep_bias) {
      bias_ = params_.initial_bias_rad_s;
      bias_var_ = params_.initial_bias_sigma_rad_s * params_.initial_bias_sigma_rad_s;
    }
    still_s_ = 0;
    has_rate_ = false;
    slip_samples_ = stationary_samples_ = 0;
  }

  /// Counts rolled since the previous sample, the yaw rate sampled now (rad/s, CCW +) and the time
  /// since the previous sample (s, ≥ 0; 0 for duplicated stamps). A non-finite rate falls back to
  /// the wheels for this sample (gyro_valid = false); a non-finite or negative dt counts as 0.
  GyroOdometryStep<Scalar> update(std::int64_t left_ticks, std::int64_t right_ticks, Scalar gyro_z_rad_s, Scalar dt_s) {
    GyroOdometryStep<Scalar> s;
    if (invalid_) {
      s.status = OdometryStatus::invalid_params;
      s.reason = invalid_;
      s.T_odom_base = pose_;
      s.bias_rad_s = bias_;
      return s;
    }
    if (!(dt_s >= 0) || !std::isfinite(double(dt_s))) dt_s = 0;  // data problem: treat as no time elapsed
    const WheelDistances<Scalar> d = ticks_to_wheel_distances(wheels_, left_ticks, right_ticks);
    const BodyMotion<Scalar> w = wheel_distances_to_motion(d, wheels_.wheelbase_m);
    s.wheel_dtheta_rad = w.dtheta_rad;

    if (!std::isfinite(double(gyro_z_rad_s))) {
      // A missing/corrupt gyro sample: dead-reckon this sample on the wheels alone.
      s.gyro_valid = false;
      s.ds_m = w.ds_m;
      s.dtheta_rad = w.dtheta_rad;
      still_s_ = 0;
      pose_ = advance_arc(pose_, s.ds_m, s.dtheta_rad);
      s.T_odom_base = pose_;
      s.bias_rad_s = bias_;
      return s;
    }
    const Scalar mean_rate = has_rate_ ? (last_rate_ + gyro_z_rad_s) / Scalar(2) : gyro_z_rad_s;
    last_rate_ = gyro_z_rad_s;
    has_rate_ = true;

    // Kalman prediction: the bias wanders as a random walk.
    bias_var_ += params_.bias_drift_rad_s_per_sqrt_s * params_.bias_drift_rad_s_per_sqrt_s * dt_s;

    const bool wheels_still = left_ticks == 0 && right_ticks == 0;
    still_s_ = wheels_still ? still_s_ + dt_s : Scalar(0);
    s.stationary = wheels_still && still_s_ >= params_.stationary_min_duration_s &&
                   std::abs(gyro_z_rad_s - bias_) <= params_.stationary_max_rate_rad_s;
    if (s.stationary) {
      // Kalman update with z = ω_g = b + v (the true rate is zero).
      const Scalar r = params_.gyro_noise_rad_s * params_.gyro_noise_rad_s;
      const Scalar k = bias_var_ / (bias_var_ + r);
      bias_ += k * (gyro_z_rad_s - bias_);
      bias_var_ *= Scalar(1) - k;
      ++stationary_samples_;
    }

    s.dtheta_rad = s.stationary && params_.hold_heading_when_stationary ? Scalar(0) : (mean_rate - bias_) * dt_s;
    s.ds_m = w.ds_m;
    if (!s.stationary && dt_s > 0 &&
        std::abs(w.dtheta_rad - s.dtheta_rad) > params_.slip_threshold_rad_s * dt_s) {
      s.slip = true;
      ++slip_samples_;
      if (params_.slip_distance_from_slower_wheel) {
        // d_R − d_L = dθ·L with the gyro's dθ, anchored at the wheel that rolled less.
        const Scalar half_turn = s.dtheta_rad * wheels_.wheelbase_m / Scalar(2);
        s.ds_m = std::abs(d.left_m) <= std::abs(d.right_m) ? d.left_m + half_turn : d.right_m - half_turn;
      }
    }
    pose_ = advance_arc(pose_, s.ds_m, s.dtheta_rad);
    s.T_odom_base = pose_;
    s.bias_rad_s = bias_;
    return s;
  }

  const Pose2<Scalar>& pose() const { return pose_; }
  Scalar bias_rad_s() const { return bias_; }
  Scalar bias_sigma_rad_s() const { return std::sqrt(bias_var_); }
  long slip_samples() const { return slip_samples_; }
  long stationary_samples() const { return stationary_samples_; }
  const DiffDriveParams<Scalar>& wheel_params() const { return wheels_; }
  const GyroOdometryParams<Scalar>& params() const { return params_; }

 private:
  DiffDriveParams<Scalar> wheels_;
  GyroOdometryParams<Scalar> params_;
  const char* invalid_ = nullptr;  // the first of wheels_ / params_ invalid_reason()
  Pose2<Scalar> pose_;
  Scalar bias_ = 0, bias_var_ = 0;
  Scalar still_s_ = 0;
  Scalar last_rate_ = 0;
  bool has_rate_ = false;
  long slip_samples_ = 0, stationary_samples_ = 0;
};

}  // namespace lidarloc
