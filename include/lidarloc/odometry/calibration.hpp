#pragma once
/// @file
/// Classic odometry calibrations of a differential drive from simple test motions:
///  - wheel diameters / counts per metre from a straight push of known length (Sood 2017, §3.3,
///    eq. 3.9–3.12),
///  - the wheelbase from a rotation of known angle (e.g. turning in place a few full turns),
///  - systematic errors E_d (diameter ratio) and E_b (wheelbase) from a UMBmark square run in both
///    directions (Borenstein & Feng 1996, "Measurement and correction of systematic odometry errors
///    in mobile robots", IEEE T-RA 12(6)); the formulas are re-derived here for REP-103 frames.
/// The calibration over a whole trajectory with ground truth is in trajectory_calibration.hpp.
///
/// All in double: calibration is offline. Heap: none. Thread safety: pure functions.
/// Reference (Sood 2017): V. Sood, "A 3D Data Acquisition Cart with Applications to Warehouse
///   Automation" (M.S. thesis, Lehigh University, 2017).

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/enum.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/odometry/diff_drive.hpp"

namespace lidarloc {

#define LIDARLOC_ODOMETRY_CALIBRATION_STATUS(X)                                               \
  X(ok)                                                                                       \
  X(invalid_params) /* a parameter struct is invalid (the reason names the field) */         \
  X(invalid_input)  /* a count, length or angle is zero, non-finite or inconsistent */       \
  X(degenerate)     /* the motion does not determine the parameters (see reason) */
LIDARLOC_ENUM(OdometryCalibrationStatus, std::uint8_t, LIDARLOC_ODOMETRY_CALIBRATION_STATUS)

// ---------------------------------------------------------------------------------------------
// Straight push (eq. 3.9–3.12)

struct StraightPushResult {
  OdometryCalibrationStatus status = OdometryCalibrationStatus::invalid_input;
  const char* reason = "";
  double wheel_diameter_left_m = 0;
  double wheel_diameter_right_m = 0;
  double counts_per_metre_left = 0;
  double counts_per_metre_right = 0;

  bool ok() const { return status == OdometryCalibrationStatus::ok; }

  /// `p` with the measured diameters (ticks_per_rev and wheelbase kept).
  DiffDriveParams<double> apply(DiffDriveParams<double> p) const {
    p.wheel_diameter_left_m = wheel_diameter_left_m;
    p.wheel_diameter_right_m = wheel_diameter_right_m;
    return p;
  }
};

/// Wheels pushed straight ahead over `distance_m` (measured) while the counters advanced by
/// `left_ticks` / `right_ticks`. eq. (3.9): distance = ticks / CPR₄ · π·D, so eq. (3.10)
/// D = distance · CPR₄ / (ticks · π), with CPR₄ = `ticks_per_rev` (lines × 4 for ×4 quadrature).
/// A straight push constrains each wheel on its own; a slightly curved push biases both by the
/// same first-order amount in opposite directions — push along a guide.
inline StraightPushResult calibrate_straight_push(std::int64_t left_ticks, std::int64_t right_ticks,
                                                  double distance_m, double ticks_per_rev) {
  StraightPushResult r;
  if (!(std::isfinite(distance_m) && distance_m != 0.0)) {
    r.reason = "distance_m must be finite and non-zero";
    return r;
  }
  if (!(std::isfinite(ticks_per_rev) && ticks_per_rev > 0.0)) {
    r.reason = "ticks_per_rev must be finite and > 0";
    return r;
  }
  if (left_ticks == 0 || right_ticks == 0) {
    r.reason = "a wheel did not count: check the encoder wiring";
    return r;
  }
  // A backward push is fine (both negative); opposite signs mean one encoder counts backwards.
  if ((double(left_ticks) > 0) != (distance_m > 0) || (double(right_ticks) > 0) != (distance_m > 0)) {
    r.reason = "a wheel counted against the push direction: check the encoder polarity";
    return r;
  }
  r.counts_per_metre_left = double(left_ticks) / distance_m;
  r.counts_per_metre_right = double(right_ticks) / distance_m;
  const double pi = pi_v<double>;
  r.wheel_diameter_left_m = ticks_per_rev / (pi * r.counts_per_metre_left);    // eq. (3.11)
  r.wheel_diameter_right_m = ticks_per_rev / (pi * r.counts_per_metre_right);  // eq. (3.12)
  r.status = OdometryCalibrationStatus::ok;
  return r;
}

// ---------------------------------------------------------------------------------------------
// Wheelbase from a rotation of known angle

struct WheelbaseCalibrationResult {
  OdometryCalibrationStatus status = OdometryCalibrationStatus::invalid_input;
  const char* reason = "";
  double wheelbase_m = 0;

  bool ok() const { return status == OdometryCalibrationStatus::ok; }
};

/// The robot turned by `rotation_rad` (CCW positive, NOT wrapped: 10 full turns = 20π) while the
/// counters advanced by `left_ticks` / `right_ticks`. eq. (3.3) integrated: Δθ = (d_R − d_L) / L,
/// so L = (d_R − d_L) / Δθ with the wheel distances from `params`' diameters — calibrate those
/// first (straight push). Valid for any motion whose total heading change is known, not only for
/// turning in place; several full turns reduce the effect of the angle measurement error.
inline WheelbaseCalibrationResult calibrate_wheelbase_rotation(std::int64_t left_ticks, std::int64_t right_ticks,
                                                               double rotation_rad,
                                                               const DiffDriveParams<double>& params) {
  WheelbaseCalibrationResult r;
  if (const char* why = params.invalid_reason()) {
    r.status = OdometryCalibrationStatus::invalid_params;
    r.reason = why;
    return r;
  }
  if (!std::isfinite(rotation_rad) || std::abs(rotation_rad) < 1e-3) {
    r.reason = "rotation_rad must be finite with |rotation| >= 1e-3 rad (turn at least a quarter turn)";
    return r;
  }
  const WheelDistances<double> d = ticks_to_wheel_distances(params, left_ticks, right_ticks);
  const double wheelbase = (d.right_m - d.left_m) / rotation_rad;
  if (!(wheelbase > 0.0)) {
    r.reason = "the wheels turned the robot the other way (or not at all): check the sign of rotation_rad";
    return r;
  }
  r.wheelbase_m = wheelbase;
  r.status = OdometryCalibrationStatus::ok;
  return r;
}

// ---------------------------------------------------------------------------------------------
// UMBmark (Borenstein & Feng 1996)

/// The square of the UMBmark test.
struct UmbmarkParams {
  double side_length_m = 4.0;  ///< L, side of the square driven by odometry, > 0 (Borenstein: 4 m)

  /// nullptr when every field is valid, else static text naming the first bad field.
  const char* invalid_reason() const {
    if (!(side_length_m > 0.0) || !std::isfinite(side_length_m))
      return "UmbmarkParams.side_length_m must be finite and > 0";
    return nullptr;
  }
};

/// One square run: where the robot really stopped minus where its odometry says it stopped,
/// expressed in the start frame (REP-103: x along the first leg, y to its left), m. The CCW run
/// turns left at each corner, the CW run right; both start along +x.
struct UmbmarkRun {
  double x_error_m = 0;
  double y_error_m = 0;
};

struct UmbmarkResult {
  OdometryCalibrationStatus status = OdometryCalibrationStatus::invalid_input;
  const char* reason = "";
  double x_cg_cw_m = 0, y_cg_cw_m = 0;    ///< centre of gravity of the CW end errors
  double x_cg_ccw_m = 0, y_cg_ccw_m = 0;  ///< centre of gravity of the CCW end errors
  double e_max_syst_m = 0;  ///< Borenstein's measure of odometric accuracy: max(|cg_cw|, |cg_ccw|)
  double alpha_rad = 0;     ///< wheelbase (type A) error: each odometric 90° turn really turns 90° − α
  double beta_rad = 0;      ///< diameter (type B) error: real heading change over each straight leg (CCW +)
  double e_d = 1;           ///< actual/used ratio of (right to left) metres per count; multiply D_R/D_L by it
  double e_b = 1;           ///< actual/used wheelbase
  DiffDriveParams<double> corrected;  ///< the used parameters with E_d and E_b applied

  bool ok() const { return status == OdometryCalibrationStatus::ok; }
};

/// E_d and E_b from the end-position errors of square runs driven by the odometry with the
/// parameters `used`, in both directions (Borenstein recommends 5 runs each).
///
/// First-order model (re-derived for REP-103; Borenstein's eq. 10–17 use another sign
/// convention): each leg curves by β (diameter error, same sign in both directions) and each turn
/// falls short by α (wheelbase error). Summing the perturbed legs gives
///   CCW: x = 2L(β − α), y = −2L(β − α);   CW: x = −2L(β + α), y = −2L(β + α),
/// so β = [(x_ccw − x_cw) − (y_ccw + y_cw)] / 8L and α = [(y_ccw − y_cw) − (x_ccw + x_cw)] / 8L
/// (both coordinates used, as Borenstein does). A leg of length L curving by β is an arc of radius
/// R = (L/2)/sin(β/2) whose outer wheel rolls (R + b/2) for (R − b/2) of the inner one:
/// E_d = (R + b/2)/(R − b/2), computed as (1 + s)/(1 − s) with s = b·sin(β/2)/L (no division by β).
/// E_b = (π/2)/(π/2 − α). The two diameter corrections average to 1 (Borenstein eq. 17): UMBmark
/// does not observe the scale — calibrate it with a straight push first. One pass is first-order;
/// a second pass (new runs with the corrected parameters) removes most of the residual.
inline UmbmarkResult umbmark_calibrate(Span<const UmbmarkRun> cw, Span<const UmbmarkRun> ccw,
                                       const DiffDriveParams<double>& used, const UmbmarkParams& params = {}) {
  UmbmarkResult r;
  r.corrected = used;
  if (const char* why = params.invalid_reason()) {
    r.status = OdometryCalibrationStatus::invalid_params;
    r.reason = why;
    return r;
  }
  if (const char* why = used.invalid_reason()) {
    r.status = OdometryCalibrationStatus::invalid_params;
    r.reason = why;
    return r;
  }
  if (cw.empty() || ccw.empty()) {
    r.reason = "need at least one CW and one CCW run";
    return r;
  }
  const auto mean = [](Span<const UmbmarkRun> runs, double& mx, double& my) {
    mx = my = 0;
    for (const UmbmarkRun& u : runs) {
      mx += u.x_error_m;
      my += u.y_error_m;
    }
    mx /= double(runs.size());
    my /= double(runs.size());
    return std::isfinite(mx) && std::isfinite(my);
  };
  if (!mean(cw, r.x_cg_cw_m, r.y_cg_cw_m) || !mean(ccw, r.x_cg_ccw_m, r.y_cg_ccw_m)) {
    r.reason = "a run error is not finite";
    return r;
  }
  r.e_max_syst_m = std::max(std::hypot(r.x_cg_cw_m, r.y_cg_cw_m), std::hypot(r.x_cg_ccw_m, r.y_cg_ccw_m));

  const double L = params.side_length_m;
  r.beta_rad = ((r.x_cg_ccw_m - r.x_cg_cw_m) - (r.y_cg_ccw_m + r.y_cg_cw_m)) / (8.0 * L);
  r.alpha_rad = ((r.y_cg_ccw_m - r.y_cg_cw_m) - (r.x_cg_ccw_m + r.x_cg_cw_m)) / (8.0 * L);
  const double quarter = pi_v<double> / 2;
  if (!(std::abs(r.alpha_rad) < 0.5 * quarter) || !(std::abs(r.beta_rad) < 0.5 * quarter)) {
    r.status = OdometryCalibrationStatus::degenerate;
    r.reason = "errors beyond the first-order model (|alpha| or |beta| >= 45 deg): check the run data";
    return r;
  }
  r.e_b = quarter / (quarter - r.alpha_rad);
  const double wheelbase = used.wheelbase_m * r.e_b;
  const double s = wheelbase * std::sin(r.beta_rad / 2) / L;
  if (!(std::abs(s) < 0.5)) {
    r.status = OdometryCalibrationStatus::degenerate;
    r.reason = "the legs curve more tightly than the wheelbase allows: check the run data";
    return r;
  }
  r.e_d = (1.0 + s) / (1.0 - s);
  // Corrections c_L = 2/(E_d + 1), c_R = 2·E_d/(E_d + 1): ratio E_d, mean 1 (Borenstein eq. 17).
  r.corrected.wheel_diameter_left_m = used.wheel_diameter_left_m * 2.0 / (r.e_d + 1.0);
  r.corrected.wheel_diameter_right_m = used.wheel_diameter_right_m * 2.0 * r.e_d / (r.e_d + 1.0);
  r.corrected.wheelbase_m = wheelbase;
  r.status = OdometryCalibrationStatus::ok;
  return r;
}

}  // namespace lidarloc
