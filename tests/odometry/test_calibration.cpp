#include <cmath>
#include <vector>

#include <string>

#include <catch2/catch.hpp>

#include "lidarloc/odometry/calibration.hpp"

using namespace lidarloc;

TEST_CASE("Straight push reproduces the paper's calibration (eq. 3.11, 3.12)", "[odometry][calibration]") {
  // 5 m push, 2048-line encoders decoded x4, 83 630 left and 85 889 right counts.
  const StraightPushResult r = calibrate_straight_push(83630, 85889, 5.0, 2048.0 * 4);
  REQUIRE(r.ok());
  CHECK(r.wheel_diameter_left_m / 2 == Approx(0.07795).margin(5e-6));   // r_L = 0.07795 m
  CHECK(r.wheel_diameter_right_m / 2 == Approx(0.0759).margin(5e-6));   // r_R = 0.0759 m
  CHECK(r.wheel_diameter_left_m == Approx(0.1559).margin(5e-5));        // D_L = 0.1559 m
  // The paper prints D_R = 0.1519 m, but 2·r_R = 2·0.07590 = 0.1518 m (a rounding slip there).
  CHECK(r.wheel_diameter_right_m == Approx(0.1518).margin(5e-5));
  CHECK(r.counts_per_metre_left == Approx(16726.0));
  CHECK(r.counts_per_metre_right == Approx(17177.8));
  // The calibrated parameters give back the pushed distance for each wheel.
  const DiffDriveParams<double> p = r.apply(DiffDriveParams<double>::symmetric(8192, 0.1524, 0.5));
  CHECK(83630 * p.metres_per_tick_left() == Approx(5.0).epsilon(1e-12));
  CHECK(85889 * p.metres_per_tick_right() == Approx(5.0).epsilon(1e-12));
  // A backward push works the same.
  CHECK(calibrate_straight_push(-83630, -85889, -5.0, 8192).wheel_diameter_left_m == Approx(r.wheel_diameter_left_m));
}

TEST_CASE("Straight push rejects unusable measurements", "[odometry][calibration]") {
  CHECK(calibrate_straight_push(0, 1000, 5.0, 8192).status == OdometryCalibrationStatus::invalid_input);
  CHECK(calibrate_straight_push(1000, -1000, 5.0, 8192).status == OdometryCalibrationStatus::invalid_input);
  CHECK(calibrate_straight_push(1000, 1000, 0.0, 8192).status == OdometryCalibrationStatus::invalid_input);
  CHECK(calibrate_straight_push(1000, 1000, std::nan(""), 8192).status == OdometryCalibrationStatus::invalid_input);
  CHECK(calibrate_straight_push(1000, 1000, 5.0, 0).status == OdometryCalibrationStatus::invalid_input);
  CHECK(std::string(calibrate_straight_push(1000, -1000, 5.0, 8192).reason).find("polarity") != std::string::npos);
  CHECK(std::string(to_string(OdometryCalibrationStatus::degenerate)) == "degenerate");
}

TEST_CASE("Wheelbase from an in-place rotation of known angle", "[odometry][calibration]") {
  const DiffDriveParams<double> p = DiffDriveParams<double>::symmetric(8192, 0.1524, 0.5);
  const double true_wheelbase = 0.5123;
  // Five full CCW turns in place: each wheel rolls 5·π·L.
  const double arc = 5 * M_PI * true_wheelbase;
  const auto n = std::int64_t(std::llround(arc / p.metres_per_tick_right()));
  const WheelbaseCalibrationResult r = calibrate_wheelbase_rotation(-n, n, 10 * M_PI, p);
  REQUIRE(r.ok());
  CHECK(r.wheelbase_m == Approx(true_wheelbase).margin(1e-6));
  // Clockwise works with a negative angle; the wrong sign is caught.
  CHECK(calibrate_wheelbase_rotation(n, -n, -10 * M_PI, p).wheelbase_m == Approx(true_wheelbase).margin(1e-6));
  CHECK(calibrate_wheelbase_rotation(n, -n, 10 * M_PI, p).status == OdometryCalibrationStatus::invalid_input);
  CHECK(calibrate_wheelbase_rotation(-n, n, 0.0, p).status == OdometryCalibrationStatus::invalid_input);
  DiffDriveParams<double> bad = p;
  bad.wheel_diameter_left_m = -1;
  const WheelbaseCalibrationResult wb = calibrate_wheelbase_rotation(-n, n, 10 * M_PI, bad);
  CHECK(wb.status == OdometryCalibrationStatus::invalid_params);
  CHECK(std::string(wb.reason).find("DiffDriveParams.wheel_diameter_left_m") != std::string::npos);
}

namespace {
// A robot whose odometry uses `used` drives a square of side L (its odometry closes it exactly);
// it really moves with `actual`. Returns where it really stops (the odometry says 0, 0).
UmbmarkRun umbmark_square(const DiffDriveParams<double>& used, const DiffDriveParams<double>& actual, double L, bool ccw) {
  const double ratio_l = actual.wheel_diameter_left_m / used.wheel_diameter_left_m;
  const double ratio_r = actual.wheel_diameter_right_m / used.wheel_diameter_right_m;
  Pose2d real, odo;
  const auto move = [&](double used_dl, double used_dr) {
    // The odometry believes (used_dl, used_dr); the same counts roll (ratio·used) in reality.
    const BodyMotion<double> m_odo = wheel_distances_to_motion<double>({used_dl, used_dr}, used.wheelbase_m);
    const BodyMotion<double> m_real =
        wheel_distances_to_motion<double>({used_dl * ratio_l, used_dr * ratio_r}, actual.wheelbase_m);
    odo = advance_arc(odo, m_odo.ds_m, m_odo.dtheta_rad);
    real = advance_arc(real, m_real.ds_m, m_real.dtheta_rad);
  };
  const double turn = (ccw ? 1.0 : -1.0) * used.wheelbase_m * M_PI / 4;  // each wheel's arc for 90°
  for (int leg = 0; leg < 4; ++leg) {
    move(L, L);
    move(-turn, turn);
  }
  REQUIRE(std::hypot(odo.x, odo.y) < 1e-9);
  return {real.x - odo.x, real.y - odo.y};
}
}  // namespace

TEST_CASE("UMBmark recovers E_d and E_b from simulated CW/CCW squares", "[odometry][calibration][umbmark]") {
  const DiffDriveParams<double> used = DiffDriveParams<double>::symmetric(8192, 0.1524, 0.5);
  DiffDriveParams<double> actual = used;
  actual.wheel_diameter_left_m = 0.1524 * (1 - 0.002);  // E_d ≈ 1.004 (Borenstein's typical range)
  actual.wheel_diameter_right_m = 0.1524 * (1 + 0.002);
  actual.wheelbase_m = 0.5 * 1.02;  // E_b = 1.02
  const double L = 4.0;
  const UmbmarkRun cw = umbmark_square(used, actual, L, false), ccw = umbmark_square(used, actual, L, true);
  const UmbmarkRun cws[] = {cw, cw}, ccws[] = {ccw, ccw};
  const UmbmarkResult r = umbmark_calibrate(cws, ccws, used, UmbmarkParams{L});
  REQUIRE(r.ok());
  const double true_ed = 1.002 / 0.998, true_eb = 1.02;
  CHECK(r.e_d == Approx(true_ed).epsilon(2e-4));
  CHECK(r.e_b == Approx(true_eb).epsilon(2e-3));
  CHECK(r.e_max_syst_m > 0.1);  // the uncalibrated robot misses by decimetres
  // Driving the squares again with the corrected parameters: the errors shrink by well over 10×.
  const UmbmarkRun cw2 = umbmark_square(r.corrected, actual, L, false), ccw2 = umbmark_square(r.corrected, actual, L, true);
  const UmbmarkResult r2 = umbmark_calibrate(Span<const UmbmarkRun>(&cw2, 1), Span<const UmbmarkRun>(&ccw2, 1),
                                             r.corrected, UmbmarkParams{L});
  REQUIRE(r2.ok());
  CHECK(r2.e_max_syst_m < r.e_max_syst_m / 10);
  // A second pass tightens further (first-order method, iterated).
  const UmbmarkRun cw3 = umbmark_square(r2.corrected, actual, L, false), ccw3 = umbmark_square(r2.corrected, actual, L, true);
  CHECK(std::hypot(cw3.x_error_m, cw3.y_error_m) < r2.e_max_syst_m);
  CHECK(std::hypot(ccw3.x_error_m, ccw3.y_error_m) < r2.e_max_syst_m);
  // The mean diameter (the scale) is untouched.
  CHECK(r.corrected.wheel_diameter_left_m + r.corrected.wheel_diameter_right_m == Approx(2 * 0.1524).epsilon(1e-9));
}

TEST_CASE("UMBmark: signs of the two error types in REP-103", "[odometry][calibration][umbmark]") {
  const DiffDriveParams<double> used = DiffDriveParams<double>::symmetric(8192, 0.1524, 0.5);
  // Only a larger right wheel: the legs curve left (β > 0), no turn error.
  DiffDriveParams<double> a = used;
  a.wheel_diameter_right_m *= 1.003;
  a.wheel_diameter_left_m *= 0.997;
  UmbmarkRun cw = umbmark_square(used, a, 4, false), ccw = umbmark_square(used, a, 4, true);
  UmbmarkResult r = umbmark_calibrate(Span<const UmbmarkRun>(&cw, 1), Span<const UmbmarkRun>(&ccw, 1), used);
  CHECK(r.beta_rad > 0);
  CHECK(std::abs(r.alpha_rad) < 0.05 * r.beta_rad);
  CHECK(r.e_d > 1);
  CHECK(r.e_b == Approx(1).margin(1e-3));
  // Only a larger real wheelbase: every turn falls short (α > 0), the legs stay straight.
  DiffDriveParams<double> b = used;
  b.wheelbase_m *= 1.01;
  cw = umbmark_square(used, b, 4, false);
  ccw = umbmark_square(used, b, 4, true);
  r = umbmark_calibrate(Span<const UmbmarkRun>(&cw, 1), Span<const UmbmarkRun>(&ccw, 1), used);
  CHECK(r.alpha_rad > 0);
  CHECK(std::abs(r.beta_rad) < 0.05 * r.alpha_rad);
  CHECK(r.e_b == Approx(1.01).epsilon(1e-3));
  CHECK(r.e_d == Approx(1).margin(1e-4));
}

TEST_CASE("UMBmark rejects missing or absurd runs", "[odometry][calibration][umbmark]") {
  const DiffDriveParams<double> used = DiffDriveParams<double>::symmetric(8192, 0.1524, 0.5);
  const UmbmarkRun one{0.1, 0.1};
  CHECK(umbmark_calibrate({}, Span<const UmbmarkRun>(&one, 1), used).status == OdometryCalibrationStatus::invalid_input);
  const UmbmarkRun nan_run{std::nan(""), 0};
  CHECK(umbmark_calibrate(Span<const UmbmarkRun>(&nan_run, 1), Span<const UmbmarkRun>(&one, 1), used).status ==
        OdometryCalibrationStatus::invalid_input);
  const UmbmarkRun huge{40, 40};
  CHECK(umbmark_calibrate(Span<const UmbmarkRun>(&huge, 1), Span<const UmbmarkRun>(&one, 1), used).status ==
        OdometryCalibrationStatus::degenerate);
  CHECK(umbmark_calibrate(Span<const UmbmarkRun>(&one, 1), Span<const UmbmarkRun>(&one, 1), used, UmbmarkParams{0}).status ==
        OdometryCalibrationStatus::invalid_params);
}
