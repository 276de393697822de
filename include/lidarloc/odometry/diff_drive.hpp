#pragma once
/// @file
/// Differential-drive wheel odometry: encoder counts → wheel distances → pose, integrated along
/// exact circular arcs (Sood 2017, §3.2, eq. 3.1–3.8).
///
/// Frames (REP-103): the pose is T_odom_base — the robot base (midpoint of the wheel axle, x
/// forward, y left) in the odometry frame, which is the base frame at reset. Yaw is CCW, wrapped to
/// (−π, π]. Positive counts move a wheel forward. Heap: none. Thread safety: DiffDriveOdometry is a
/// value type with mutable state — one per robot; the free functions are pure.
/// Reference (Sood 2017): V. Sood, "A 3D Data Acquisition Cart with Applications to Warehouse
///   Automation" (M.S. thesis, Lehigh University, 2017).

#include <cmath>
#include <cstdint>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/enum.hpp"
#include "lidarloc/odometry/detail/sinc.hpp"
#include "lidarloc/odometry/encoder.hpp"

namespace lidarloc {

/// Kinematic parameters of a differential drive (the paper's r_L, r_R, L of Fig. 3.6, as diameters).
template <typename Scalar>
struct DiffDriveParams {
  /// Encoder counts per wheel revolution as the counter reports them, i.e. lines × quadrature
  /// (the paper's CPR × 4) × gear ratio; see EncoderParams::counts_per_wheel_rev(). > 0.
  Scalar ticks_per_rev = Scalar(8192);
  Scalar wheel_diameter_left_m = Scalar(0.1524);   ///< effective rolling diameter, > 0
  Scalar wheel_diameter_right_m = Scalar(0.1524);  ///< effective rolling diameter, > 0
  Scalar wheelbase_m = Scalar(0.5);                ///< distance between the wheel contact points (L), > 0

  /// Both wheels of diameter `wheel_diameter_m`.
  static DiffDriveParams symmetric(Scalar ticks_per_rev, Scalar wheel_diameter_m, Scalar wheelbase_m) {
    return {ticks_per_rev, wheel_diameter_m, wheel_diameter_m, wheelbase_m};
  }

  /// From per-wheel counts per metre (what a straight push measures); diameters follow for the
  /// given counts per revolution (any positive value if only the counts per metre matter).
  static DiffDriveParams from_counts_per_metre(Scalar counts_per_metre_left, Scalar counts_per_metre_right,
                                               Scalar wheelbase_m, Scalar ticks_per_rev = Scalar(1)) {
    const Scalar pi = pi_v<Scalar>;
    return {ticks_per_rev, ticks_per_rev / (pi * counts_per_metre_left),
            ticks_per_rev / (pi * counts_per_metre_right), wheelbase_m};
  }

  /// eq. (3.9): a count moves the wheel by 1/ticks_per_rev of its circumference π·D.
  Scalar metres_per_tick_left() const { return pi_v<Scalar> * wheel_diameter_left_m / ticks_per_rev; }
  Scalar metres_per_tick_right() const { return pi_v<Scalar> * wheel_diameter_right_m / ticks_per_rev; }
  Scalar counts_per_metre_left() const { return Scalar(1) / metres_per_tick_left(); }
  Scalar counts_per_metre_right() const { return Scalar(1) / metres_per_tick_right(); }

  /// nullptr when every field is valid, else static text naming the first bad field.
  const char* invalid_reason() const {
    const auto bad = [](Scalar v) { return !(v > Scalar(0)) || !std::isfinite(double(v)); };
    if (bad(ticks_per_rev)) return "DiffDriveParams.ticks_per_rev must be finite and > 0";
    if (bad(wheel_diameter_left_m))
      return "DiffDriveParams.wheel_diameter_left_m must be finite and > 0";
    if (bad(wheel_diameter_right_m))
      return "DiffDriveParams.wheel_diameter_right_m must be finite and > 0";
    if (bad(wheelbase_m)) return "DiffDriveParams.wheelbase_m must be finite and > 0";
    return nullptr;
  }

  template <typename Other>
  DiffDriveParams<Other> cast() const {
    return {Other(ticks_per_rev), Other(wheel_diameter_left_m), Other(wheel_diameter_right_m), Other(wheelbase_m)};
  }
};

/// Distances rolled by the two wheels in one sample, m (forward positive).
template <typename Scalar>
struct WheelDistances {
  Scalar left_m = 0;
  Scalar right_m = 0;
};

/// Body motion of one sample: arc length of the axle midpoint and heading change.
template <typename Scalar>
struct BodyMotion {
  Scalar ds_m = 0;        ///< eq. (3.4) integrated: (d_R + d_L) / 2
  Scalar dtheta_rad = 0;  ///< eq. (3.3) integrated: (d_R − d_L) / L
};

/// Count increments → wheel distances (eq. 3.1, 3.2, 3.9).
template <typename Scalar>
inline WheelDistances<Scalar> ticks_to_wheel_distances(const DiffDriveParams<Scalar>& p, std::int64_t left_ticks,
                                                       std::int64_t right_ticks) {
  return {Scalar(left_ticks) * p.metres_per_tick_left(), Scalar(right_ticks) * p.metres_per_tick_right()};
}

/// Wheel distances → body motion (eq. 3.3, 3.4 over one sample, velocities constant within it).
template <typename Scalar>
inline BodyMotion<Scalar> wheel_distances_to_motion(const WheelDistances<Scalar>& d, Scalar wheelbase_m) {
  return {(d.right_m + d.left_m) / Scalar(2), (d.right_m - d.left_m) / wheelbase_m};
}

/// Moves T_odom_base by arc length ds along a circle that turns the heading by dθ: the exact
/// solution of eq. (3.6)–(3.8) for constant v and ω over the sample. The chord has length
/// 2R·sin(dθ/2) = ds·sinc(dθ/2) and points along θ + dθ/2; sinc → 1 gives the straight line
/// without dividing by ω (no blow-up for ω → 0). Holds for ds = 0 (turn in place) as well.
template <typename Scalar>
inline Pose2<Scalar> advance_arc(const Pose2<Scalar>& T_odom_base, Scalar ds_m, Scalar dtheta_rad) {
  const Scalar half = dtheta_rad / Scalar(2);
  const Scalar chord = ds_m * odometry_detail::sinc(half);
  const Scalar heading = T_odom_base.yaw + half;
  return {T_odom_base.x + chord * std::cos(heading), T_odom_base.y + chord * std::sin(heading),
          T_odom_base.yaw + dtheta_rad};
}

/// ok, or invalid_params: the odometry's parameters are invalid (the reason names the field) and
/// the pose does not move.
#define LIDARLOC_ODOMETRY_STATUS(X) X(ok) X(invalid_params)
LIDARLOC_ENUM(OdometryStatus, std::uint8_t, LIDARLOC_ODOMETRY_STATUS)

/// One step of DiffDriveOdometry.
template <typename Scalar>
struct DiffDriveStep {
  OdometryStatus status = OdometryStatus::ok;
  const char* reason = "";        ///< static text; "" when ok
  WheelDistances<Scalar> wheels;  ///< m rolled by each wheel in this sample
  BodyMotion<Scalar> motion;      ///< arc length and heading change of this sample
  Pose2<Scalar> T_odom_base;      ///< pose after the sample

  bool ok() const { return status == OdometryStatus::ok; }
};

/// Dead reckoning from wheel counts (eq. 3.1–3.8). Feed either per-sample increments
/// (update_increments) or raw cumulative counter readings (update_counts, which handles the
/// counter's wrap-around and takes the first reading as the reference).
template <typename Scalar>
class DiffDriveOdometry {
 public:
  /// `counter_bits` is the width of the wrapping hardware counters (1…64, asserted: it is the
  /// caller's wiring, not data). Invalid parameters make every update return invalid_params.
  explicit DiffDriveOdometry(const DiffDriveParams<Scalar>& params, int counter_bits = 64)
      : left_(counter_bits), right_(counter_bits) {
    set_params(params);
  }

  /// Restarts at `T_odom_base`; the next update_counts() reading becomes the new reference.
  void reset(const Pose2<Scalar>& T_odom_base = Pose2<Scalar>()) {
    pose_ = T_odom_base;
    distance_m_ = 0;
    left_.reset();
    right_.reset();
  }

  /// Replaces and re-validates the kinematic parameters (e.g. after a calibration), keeping the pose.
  void set_params(const DiffDriveParams<Scalar>& params) {
    params_ = params;
    invalid_ = params_.invalid_reason();
    cache_params();
  }

  /// Counts rolled by each wheel since the previous sample.
  DiffDriveStep<Scalar> update_increments(std::int64_t left_ticks, std::int64_t right_ticks) {
    DiffDriveStep<Scalar> s;
    if (invalid_) {
      s.status = OdometryStatus::invalid_params;
      s.reason = invalid_;
      s.T_odom_base = pose_;
      return s;
    }
    s.wheels = {Scalar(left_ticks) * m_per_tick_left_, Scalar(right_ticks) * m_per_tick_right_};
    s.motion = wheel_distances_to_motion(s.wheels, params_.wheelbase_m);
    pose_ = advance_arc(pose_, s.motion.ds_m, s.motion.dtheta_rad);
    distance_m_ += std::abs(s.motion.ds_m);
    s.T_odom_base = pose_;
    return s;
  }

  /// Raw readings of free-running counters; the first reading after reset() moves nothing.
  DiffDriveStep<Scalar> update_counts(std::int64_t left_raw, std::int64_t right_raw) {
    const std::int64_t dl = left_.update(left_raw);
    const std::int64_t dr = right_.update(right_raw);
    return update_increments(dl, dr);
  }

  const Pose2<Scalar>& pose() const { return pose_; }
  const DiffDriveParams<Scalar>& params() const { return params_; }
  /// Path length of the axle midpoint since reset, m.
  Scalar distance_m() const { return distance_m_; }

 private:
  void cache_params() {
    m_per_tick_left_ = params_.metres_per_tick_left();
    m_per_tick_right_ = params_.metres_per_tick_right();
  }

  DiffDriveParams<Scalar> params_;
  const char* invalid_ = nullptr;  // params_.invalid_reason()
  TickCounter left_, right_;
  Pose2<Scalar> pose_;
  Scalar distance_m_ = 0;
  Scalar m_per_tick_left_ = 0, m_per_tick_right_ = 0;
};

}  // namespace lidarloc
