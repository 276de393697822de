#pragma once
/// @file
/// Calibration of a differential drive's wheel diameters D_L, D_R and wheelbase B from runs with
/// ground truth, by least squares over the whole trajectory (as OptiOdom does: Sousa et al.,
/// "OptiOdom: a generic approach for odometry calibration of wheeled mobile robots", JINT 2022),
/// rather than from the end pose alone.
///
/// Residuals: for every sample i of every run, the odometry pose integrated from the run's start
/// with (D_L, D_R, B) minus the ground truth interpolated at the sample's time, both relative to
/// the run's first sample: r_i = [x_i − x̂_i, y_i − ŷ_i, w_θ·wrap(θ_i − θ̂_i)] (w_θ in m/rad,
/// 0 = positions only). Minimised by Levenberg–Marquardt; the Jacobian is propagated exactly
/// through the arc integration (forward sensitivities of eq. 3.1–3.8), so one pass over the samples
/// gives JᵀJ and Jᵀr without storing J.
///
/// Robust start: the heading is linear in (D_R/B, D_L/B) — θ_i = (D_R/B)·S_R,i − (D_L/B)·S_L,i
/// with S the cumulative counts × π/ticks_per_rev — and, for fixed ratios, the positions scale
/// linearly with B. Solving these two linear least-squares problems gives a closed-form start;
/// LM starts from it or from the nominal parameters, whichever has the lower cost, so a poor
/// nominal guess (which makes long runs spiral away) cannot trap it far from the minimum.
/// Optionally a Huber loss on each sample's residual norm (huber_m > 0) down-weights outliers of
/// the ground truth (e.g. motion-capture occlusions).
///
/// Observability: a run that only turns one way at constant curvature leaves one combination of
/// (D_L, D_R, B) free; pair a CW with a CCW run (OptiOdom's circular paths, UMBmark's squares).
/// The result reports the condition number of the (scaled) normal matrix and flags such runs.
/// All in double. Heap: make_calibration_run allocates the run; calibrate_trajectory allocates
/// nothing. Thread safety: pure functions.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/enum.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/geometry/small_linalg.hpp"
#include "lidarloc/odometry/detail/sinc.hpp"
#include "lidarloc/odometry/diff_drive.hpp"
#include "lidarloc/odometry/tick_log.hpp"
#include "lidarloc/core/stamped_pose.hpp"

namespace lidarloc {

/// Count increments of one sample.
struct TickIncrement {
  std::int64_t left = 0;
  std::int64_t right = 0;
};

/// One run prepared for calibration: the samples covered by ground truth and, after each, the
/// true pose relative to the pose before the first step (so the odometry starts at the identity).
struct CalibrationRun {
  std::vector<TickIncrement> steps;
  std::vector<Pose2d> T_start_base;  ///< ground truth after each step (same size as steps)
  std::vector<double> t_s;           ///< time of each step
  double t0_s = 0;                   ///< time of the start pose
};

/// Pairs tick samples with ground truth: the first sample inside the truth's time span becomes the
/// start (its own counts are not used), later samples until the truth ends become steps, each with
/// the truth interpolated at its time (interpolate_pose) and expressed relative to the start.
/// Fails when fewer than `min_steps` samples are covered.
inline Result<CalibrationRun> make_calibration_run(Span<const TickSample> samples, Span<const StampedPose2> truth,
                                                   std::size_t min_steps = 3) {
  for (std::size_t i = 1; i < truth.size(); ++i)
    if (!(truth[i].t_s >= truth[i - 1].t_s))
      return Status(ErrorCode::invalid_argument, "ground truth times must be non-decreasing");
  CalibrationRun run;
  std::size_t hint = 0;
  std::size_t i = 0;
  Pose2d T_world_start;
  while (i < samples.size() && !interpolate_pose(truth, samples[i].t_s, T_world_start, hint)) ++i;
  if (i == samples.size())
    return Status(ErrorCode::empty_input, "no tick sample lies within the ground truth's time span");
  run.t0_s = samples[i].t_s;
  const Pose2d T_start_world = T_world_start.inverse();
  for (++i; i < samples.size(); ++i) {
    Pose2d T_world_base;
    if (!interpolate_pose(truth, samples[i].t_s, T_world_base, hint)) break;
    run.steps.push_back({samples[i].left_ticks, samples[i].right_ticks});
    run.T_start_base.push_back(T_start_world * T_world_base);
    run.t_s.push_back(samples[i].t_s);
  }
  if (run.steps.size() < min_steps)
    return Status(ErrorCode::empty_input, "only " + std::to_string(run.steps.size()) +
                                              " tick samples overlap the ground truth (need " +
                                              std::to_string(min_steps) + ")");
  return run;
}

/// How far odometry with some parameters strays from the ground truth of a run.
struct TrajectoryError {
  double rms_m = 0;             ///< RMS of the position error over all samples
  double max_m = 0;             ///< largest position error
  double end_position_m = 0;    ///< position error at the last sample
  double end_heading_rad = 0;   ///< heading error at the last sample, (−π, π]
  std::size_t samples = 0;
};

/// Integrates `run` with `params` (wheel-only odometry from the identity) and compares.
inline TrajectoryError evaluate_trajectory(const CalibrationRun& run, const DiffDriveParams<double>& params) {
  TrajectoryError e;
  if (run.steps.empty() || params.invalid_reason()) return e;
  DiffDriveOdometry<double> odo(params);
  double sum2 = 0;
  for (std::size_t i = 0; i < run.steps.size(); ++i) {
    const Pose2d& p = odo.update_increments(run.steps[i].left, run.steps[i].right).T_odom_base;
    const Pose2d& g = run.T_start_base[i];
    const double err = std::hypot(p.x - g.x, p.y - g.y);
    sum2 += err * err;
    e.max_m = std::max(e.max_m, err);
    if (i + 1 == run.steps.size()) {
      e.end_position_m = err;
      e.end_heading_rad = angle_diff(p.yaw, g.yaw);
    }
  }
  e.samples = run.steps.size();
  e.rms_m = std::sqrt(sum2 / double(e.samples));
  return e;
}

/// Pooled RMS over several runs (each sample weighs the same).
inline double trajectory_rms(Span<const CalibrationRun> runs, const DiffDriveParams<double>& params) {
  double sum2 = 0;
  std::size_t n = 0;
  for (const CalibrationRun& r : runs) {
    const TrajectoryError e = evaluate_trajectory(r, params);
    sum2 += e.rms_m * e.rms_m * double(e.samples);
    n += e.samples;
  }
  return n ? std::sqrt(sum2 / double(n)) : 0.0;
}

struct TrajectoryCalibrationParams {
  int max_iterations = 100;               ///< LM iterations, ≥ 1
  double heading_weight_m_per_rad = 0.0;  ///< weight of the heading residual (m per rad), ≥ 0; 0 = positions only
  double huber_m = 0.0;                   ///< Huber threshold on a sample's residual norm (m), ≥ 0; 0 = plain LS
  bool closed_form_start = true;          ///< try the linear closed-form start (see file comment)
  /// Also estimate where the tracked ground-truth body sits on the robot — its yaw ψ and offset o
  /// in the base frame — as nuisance parameters. Motion capture tracks a marker body, not the axle
  /// midpoint: an offset o makes the tracked point run on a circle of another radius, which a fit
  /// of (D_L, D_R, B) alone would absorb as a false wheel scale; a yaw ψ rotates the whole path.
  bool estimate_truth_mount = true;
  double relative_tolerance = 1e-12;      ///< stop when the step or cost change is below this (relative), > 0
  double unobservable_condition = 1e6;    ///< condition number of the scaled normal matrix above which the result is flagged

  /// nullptr when every field is valid, else static text naming the first bad field.
  const char* invalid_reason() const {
    if (max_iterations < 1) return "TrajectoryCalibrationParams.max_iterations must be >= 1";
    if (!(heading_weight_m_per_rad >= 0) || !std::isfinite(heading_weight_m_per_rad))
      return "TrajectoryCalibrationParams.heading_weight_m_per_rad must be finite and >= 0";
    if (!(huber_m >= 0) || !std::isfinite(huber_m))
      return "TrajectoryCalibrationParams.huber_m must be finite and >= 0";
    if (!(relative_tolerance > 0) || !(relative_tolerance < 1))
      return "TrajectoryCalibrationParams.relative_tolerance must be in (0, 1)";
    if (!(unobservable_condition > 1))
      return "TrajectoryCalibrationParams.unobservable_condition must be > 1";
    return nullptr;
  }
};

/// ok: the LM step or cost change fell below relative_tolerance (converged). The others are
/// outcomes that still carry the best result found (max_iterations, unobservable) or none.
#define LIDARLOC_TRAJECTORY_CALIBRATION_STATUS(X)                                             \
  X(ok)                                                                                       \
  X(max_iterations) /* stopped at max_iterations (the result is still the best found) */     \
  X(unobservable)   /* converged, but the runs do not determine every parameter */           \
  X(invalid_params) /* the nominal or calibration parameters are invalid (names the field) */ \
  X(invalid_input)  /* no samples, or non-finite counts/truth (see reason) */
LIDARLOC_ENUM(TrajectoryCalibrationStatus, std::uint8_t, LIDARLOC_TRAJECTORY_CALIBRATION_STATUS)

struct TrajectoryCalibrationResult {
  TrajectoryCalibrationStatus status = TrajectoryCalibrationStatus::invalid_input;
  const char* reason = "";
  DiffDriveParams<double> params;  ///< calibrated (the nominal parameters when invalid_input)
  DiffDriveParams<double> start;   ///< where LM started
  bool closed_form_start_used = false;
  Pose2d T_base_truth;             ///< estimated mount of the tracked body (identity unless estimate_truth_mount)
  /// Position RMS against the ground truth as given, all runs pooled (what evaluate_trajectory
  /// reports; no mount correction), with the nominal and with the calibrated parameters.
  double rms_before_m = 0;
  double rms_after_m = 0;
  double rms_fit_m = 0;     ///< position RMS of the fitted model (with the estimated mount)
  double cost_before = 0;   ///< the minimised cost (Σ squared or Huber residuals) at the nominal
  double cost_after = 0;
  int iterations = 0;
  std::size_t samples = 0;
  double condition_number = 0;  ///< of the Jacobi-scaled JᵀJ at the solution (all estimated parameters)
  /// Of (D_L, D_R, B): σ²·(JᵀJ)⁻¹ — optimistic, as residuals along a trajectory are correlated.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();

  bool ok() const { return status == TrajectoryCalibrationStatus::ok; }
};

namespace odometry_detail {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using RowVector6d = Eigen::Matrix<double, 1, 6>;

/// Cost (and, when H/g are given, the Gauss–Newton normal equations JᵀWJ, JᵀWr) of the trajectory
/// residuals at p = (D_L, D_R, B, ψ, o_x, o_y). Returns false when a number is not finite.
inline bool trajectory_normal_equations(Span<const CalibrationRun> runs, double ticks_per_rev, const Vector6d& p,
                                        const TrajectoryCalibrationParams& cp, double& cost, double& position_sum2,
                                        Matrix6d* H, Vector6d* g) {
  const double k = pi_v<double> / ticks_per_rev;  // metres per count per metre of diameter
  const double DL = p[0], DR = p[1], B = p[2], ox = p[4], oy = p[5];
  const double cpsi = std::cos(p[3]), spsi = std::sin(p[3]);
  const double w = cp.heading_weight_m_per_rad;
  cost = position_sum2 = 0;
  if (H) H->setZero();
  if (g) g->setZero();
  for (const CalibrationRun& run : runs) {
    double x = 0, y = 0, th = 0;  // odometry pose, th unwrapped
    Eigen::RowVector3d Jx = Eigen::RowVector3d::Zero(), Jy = Jx, Jth = Jx;  // w.r.t. (D_L, D_R, B)
    for (std::size_t i = 0; i < run.steps.size(); ++i) {
      const double kl = k * double(run.steps[i].left), kr = k * double(run.steps[i].right);
      const double ds = (kl * DL + kr * DR) / 2, dth = (kr * DR - kl * DL) / B;
      const double h = dth / 2, f = sinc(h), c = ds * f, phi = th + h;
      const double cphi = std::cos(phi), sphi = std::sin(phi);
      if (H || g) {
        // Forward sensitivities of the exact arc step (advance_arc).
        const Eigen::RowVector3d dds(kl / 2, kr / 2, 0.0);
        const Eigen::RowVector3d ddth(-kl / B, kr / B, -dth / B);
        const Eigen::RowVector3d dc = dds * f + (ds * sinc_derivative(h) / 2) * ddth;
        const Eigen::RowVector3d dphi = Jth + ddth / 2;
        Jx += dc * cphi - (c * sphi) * dphi;
        Jy += dc * sphi + (c * cphi) * dphi;
        Jth += ddth;
      }
      x += c * cphi;
      y += c * sphi;
      th += dth;
      // Predicted truth: the tracked body at T_base_truth = (o, ψ) seen from its start pose,
      // m = R(−ψ)·(p + (R(θ) − I)·o).
      const double ct = std::cos(th), st = std::sin(th);
      const double vx = x + (ct - 1) * ox - st * oy, vy = y + st * ox + (ct - 1) * oy;
      const double mx = cpsi * vx + spsi * vy, my = -spsi * vx + cpsi * vy;
      const Pose2d& gt = run.T_start_base[i];
      const double rx = mx - gt.x, ry = my - gt.y, rth = w * angle_diff(th, gt.yaw);
      const double n2 = rx * rx + ry * ry + rth * rth;
      position_sum2 += rx * rx + ry * ry;
      // Huber: ρ(n) = n² for n ≤ δ, 2δn − δ² beyond; IRLS weight ρ'(n)/(2n).
      double weight = 1.0;
      if (cp.huber_m > 0 && n2 > cp.huber_m * cp.huber_m) {
        const double n = std::sqrt(n2);
        cost += 2 * cp.huber_m * n - cp.huber_m * cp.huber_m;
        weight = cp.huber_m / n;
      } else {
        cost += n2;
      }
      if (!H && !g) continue;
      const double dvx_dth = -st * ox - ct * oy, dvy_dth = ct * ox - st * oy;
      const Eigen::RowVector3d Jvx = Jx + dvx_dth * Jth, Jvy = Jy + dvy_dth * Jth;
      RowVector6d Jmx, Jmy, Jr = RowVector6d::Zero();
      Jmx << cpsi * Jvx + spsi * Jvy, -spsi * vx + cpsi * vy, cpsi * (ct - 1) + spsi * st, -cpsi * st + spsi * (ct - 1);
      Jmy << -spsi * Jvx + cpsi * Jvy, -cpsi * vx - spsi * vy, -spsi * (ct - 1) + cpsi * st, spsi * st + cpsi * (ct - 1);
      Jr.head<3>() = w * Jth;
      if (H) H->noalias() += weight * (Jmx.transpose() * Jmx + Jmy.transpose() * Jmy + Jr.transpose() * Jr);
      if (g) g->noalias() += weight * (Jmx.transpose() * rx + Jmy.transpose() * ry + Jr.transpose() * rth);
    }
  }
  return std::isfinite(cost) && std::isfinite(position_sum2);
}

/// The closed-form start (see the file comment) for (D_L, D_R, B); false when the runs do not
/// determine it.
inline bool trajectory_closed_form_start(Span<const CalibrationRun> runs, double ticks_per_rev, Eigen::Vector3d& p) {
  const double k = pi_v<double> / ticks_per_rev;
  // 1. Heading: θ̂_i ≈ a·S_R,i − b·S_L,i with a = D_R/B, b = D_L/B (linear least squares).
  double a11 = 0, a12 = 0, a22 = 0, r1 = 0, r2 = 0;
  for (const CalibrationRun& run : runs) {
    double sl = 0, sr = 0, th = 0, prev_yaw = 0;
    for (std::size_t i = 0; i < run.steps.size(); ++i) {
      sl += k * double(run.steps[i].left);
      sr += k * double(run.steps[i].right);
      th += angle_diff(run.T_start_base[i].yaw, prev_yaw);  // unwrap the truth's heading
      prev_yaw = run.T_start_base[i].yaw;
      a11 += sr * sr;
      a12 -= sr * sl;
      a22 += sl * sl;
      r1 += sr * th;
      r2 -= sl * th;
    }
  }
  const double det = a11 * a22 - a12 * a12;
  if (!(det > 1e-9 * (a11 * a22)) || !std::isfinite(det)) return false;  // e.g. one constant-curvature arc
  const double a = (a22 * r1 - a12 * r2) / det, b = (a11 * r2 - a12 * r1) / det;
  if (!(a > 0) || !(b > 0)) return false;
  // 2. Scale: with D_R = a·B, D_L = b·B the trajectory for B = 1 scales linearly with B.
  double uu = 0, ug = 0;
  for (const CalibrationRun& run : runs) {
    double x = 0, y = 0, th = 0;
    for (std::size_t i = 0; i < run.steps.size(); ++i) {
      const double kl = k * double(run.steps[i].left), kr = k * double(run.steps[i].right);
      const double ds = (kl * b + kr * a) / 2, dth = kr * a - kl * b;
      const double c = ds * sinc(dth / 2);
      x += c * std::cos(th + dth / 2);
      y += c * std::sin(th + dth / 2);
      th += dth;
      uu += x * x + y * y;
      ug += x * run.T_start_base[i].x + y * run.T_start_base[i].y;
    }
  }
  if (!(uu > 0) || !(ug > 0)) return false;
  const double B = ug / uu;
  p = Eigen::Vector3d(b * B, a * B, B);
  return p.allFinite();
}

/// Solves A·x = b on the active parameters (the others get x = 0); false if A is not positive definite.
inline bool solve_active(Matrix6d A, Vector6d b, int active, Vector6d& x) {
  for (int i = active; i < 6; ++i) {
    A.row(i).setZero();
    A.col(i).setZero();
    A(i, i) = 1;
    b[i] = 0;
  }
  return cholesky_solve<double, 6>(A, b, x);
}

}  // namespace odometry_detail

/// Calibrates D_L, D_R, B of `nominal` (ticks_per_rev is kept: it is not separable from the
/// diameters) on the runs. See the file comment for the method.
inline TrajectoryCalibrationResult calibrate_trajectory(Span<const CalibrationRun> runs,
                                                        const DiffDriveParams<double>& nominal,
                                                        const TrajectoryCalibrationParams& cp = {}) {
  using namespace odometry_detail;
  TrajectoryCalibrationResult res;
  res.params = res.start = nominal;
  if (const char* why = nominal.invalid_reason()) {
    res.status = TrajectoryCalibrationStatus::invalid_params;
    res.reason = why;
    return res;
  }
  if (const char* why = cp.invalid_reason()) {
    res.status = TrajectoryCalibrationStatus::invalid_params;
    res.reason = why;
    return res;
  }
  for (const CalibrationRun& r : runs) {
    if (r.T_start_base.size() != r.steps.size()) {
      res.reason = "a run has a different number of steps and truth poses";
      return res;
    }
    for (const Pose2d& g : r.T_start_base)
      if (!g.is_finite()) {
        res.reason = "a ground-truth pose is not finite";
        return res;
      }
    res.samples += r.steps.size();
  }
  if (res.samples < 6) {
    res.reason = "fewer than 6 samples";
    return res;
  }
  const int active = cp.estimate_truth_mount ? 6 : 3;
  const double N = nominal.ticks_per_rev;
  const auto to_params = [&](const Vector6d& v) {
    DiffDriveParams<double> q = nominal;
    q.wheel_diameter_left_m = v[0];
    q.wheel_diameter_right_m = v[1];
    q.wheelbase_m = v[2];
    return q;
  };

  Vector6d p = Vector6d::Zero();
  p.head<3>() << nominal.wheel_diameter_left_m, nominal.wheel_diameter_right_m, nominal.wheelbase_m;
  double cost = 0, pos2 = 0;
  if (!trajectory_normal_equations(runs, N, p, cp, cost, pos2, nullptr, nullptr)) {
    res.reason = "the odometry with the nominal parameters is not finite (absurd counts?)";
    return res;
  }
  res.cost_before = cost;
  res.rms_before_m = trajectory_rms(runs, nominal);
  Eigen::Vector3d p_cf;
  if (cp.closed_form_start && trajectory_closed_form_start(runs, N, p_cf)) {
    Vector6d q = p;
    q.head<3>() = p_cf;
    double cost_cf = 0;
    if (trajectory_normal_equations(runs, N, q, cp, cost_cf, pos2, nullptr, nullptr) && cost_cf < cost) {
      p = q;
      cost = cost_cf;
      res.closed_form_start_used = true;
    }
  }
  res.start = to_params(p);

  // Levenberg–Marquardt with Marquardt's diagonal scaling; steps that leave D, B > 0 or raise the
  // cost are rejected and the damping raised.
  double lambda = 1e-3;
  Matrix6d H;
  Vector6d g;
  res.status = TrajectoryCalibrationStatus::max_iterations;
  for (int it = 0; it < cp.max_iterations; ++it) {
    res.iterations = it + 1;
    double c0 = 0;
    trajectory_normal_equations(runs, N, p, cp, c0, pos2, &H, &g);
    bool accepted = false, converged = false;
    for (int tries = 0; tries < 30 && !accepted; ++tries) {
      Matrix6d A = H;
      A.diagonal() += lambda * H.diagonal().cwiseMax(1e-30);
      Vector6d delta;
      double c1 = 0;
      if (solve_active(A, -g, active, delta)) {
        const Vector6d q = p + delta;
        if ((q.head<3>().array() > 0).all() && trajectory_normal_equations(runs, N, q, cp, c1, pos2, nullptr, nullptr) &&
            c1 <= c0) {
          accepted = true;
          converged = delta.head<3>().norm() <= cp.relative_tolerance * p.head<3>().norm() ||
                      (c0 - c1) <= cp.relative_tolerance * c0;
          p = q;
          cost = c1;
          lambda = std::max(lambda / 3, 1e-12);
          continue;
        }
      }
      lambda *= 4;
    }
    if (!accepted || converged) {  // no step lowers the cost any more: at the minimum
      res.status = TrajectoryCalibrationStatus::ok;
      break;
    }
  }
  res.params = to_params(p);
  res.T_base_truth = Pose2d(p[4], p[5], p[3]);
  res.cost_after = cost;
  res.rms_after_m = trajectory_rms(runs, res.params);

  double c = 0;
  trajectory_normal_equations(runs, N, p, cp, c, pos2, &H, &g);
  res.rms_fit_m = std::sqrt(pos2 / double(res.samples));
  // Jacobi scaling gives a unit diagonal, so its eigenvalues bracket 1 and the identity rows put
  // in for the parameters not estimated leave the extreme eigenvalues unchanged.
  Matrix6d Hs = Matrix6d::Identity();
  for (int i = 0; i < active; ++i)
    for (int j = 0; j < active; ++j) Hs(i, j) = H(i, j) / std::sqrt(std::max(H(i, i) * H(j, j), 1e-300));
  // Singular values = eigenvalues for this symmetric positive semi-definite matrix.
  const SymmetricEigenN<double, 6> eig = symmetric_eigen_jacobi<double, 6>(Hs);
  const double lmax = std::abs(eig.values[0]), lmin = std::max(eig.values[5], 0.0);
  res.condition_number = lmin > 0 ? lmax / lmin : std::numeric_limits<double>::infinity();
  const std::size_t m = res.samples * (cp.heading_weight_m_per_rad > 0 ? 3 : 2);
  const double sigma2 = m > std::size_t(active) ? c / double(m - std::size_t(active)) : 0.0;
  if (lmin > 0) {
    Vector6d e;
    for (int j = 0; j < 3; ++j) {
      if (!solve_active(H, Vector6d::Unit(j), active, e)) break;
      res.covariance.col(j) = sigma2 * e.head<3>();
    }
  }
  if (res.condition_number > cp.unobservable_condition) {
    res.status = TrajectoryCalibrationStatus::unobservable;
    res.reason = "the runs do not determine all parameters (e.g. turning one way only): add a run turning the other way";
  }
  return res;
}

}  // namespace lidarloc
