#pragma once
/// @file
/// refine_on_field — Gauss–Newton (Levenberg–Marquardt damped) refinement of a pose on the smoothed
/// likelihood field: minimises Σ_k w_k (1 − H(T p_k))², H the bilinear interpolation of the hit
/// values (LikelihoodField::interpolate), over T = (x, y, yaw). This is the sub-cell, sub-step
/// polish after the lattice search (the role Cartographer gives its Ceres scan matcher, and paper
/// 001 its "iterative optimization [that] maximizes the likelihood"). The covariance estimate is
/// s²·(JᵀWJ)⁻¹ with s² the residual variance.
///
/// polish_on_distance — the final polish after it: Gauss–Newton on the point-to-surface distance,
/// minimising Σ_k min(d(T p_k), c)² with d the bilinearly interpolated distance field
/// (LikelihoodField::interpolate_distance) and c the truncation (points farther are outliers and
/// drop out). Why a second objective: near the optimum the hit field is flat, 1 − H ≈ d²/2σ², so
/// Σ (1 − H)² grows like d⁴ and its minimum is decided by the points that fit worst (people,
/// clutter, the map's staircase edges); a short-range partial scan then comes out a few degrees
/// off in yaw although its position is right. The truncated squared distance has a proper
/// quadratic bowl in every inlier, so every wall point pulls the yaw back. Its covariance is
/// s²·(JᵀJ)⁻¹ over the inliers, s² = Σ d²/(n − 3).
///
/// Frames: points in the robot base frame, T_map_base. Heap: none. Thread safety: pure function.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/geometry/small_linalg.hpp"
#include "lidarloc/grid2d/likelihood_field.hpp"

namespace lidarloc {

struct FieldRefinementParams {
  int max_iterations = 15;
  double initial_lambda = 1e-3;          ///< Levenberg–Marquardt damping (relative to diag(JᵀJ))
  double min_step_m = 1e-5;              ///< stop when the step is this small …
  double min_step_rad = 1e-6;            ///< … in translation and in yaw
  double max_correction_m = 0.3;         ///< steps beyond this from the start are rejected (diverging)
  double max_correction_rad = 0.2;

  Status validate() const {
    if (max_iterations < 0) return {ErrorCode::invalid_argument, "FieldRefinementParams.max_iterations must be >= 0"};
    if (!(initial_lambda >= 0)) return {ErrorCode::invalid_argument, "FieldRefinementParams.initial_lambda must be >= 0"};
    if (!(max_correction_m > 0) || !(max_correction_rad > 0))
      return {ErrorCode::invalid_argument, "FieldRefinementParams.max_correction_* must be > 0"};
    return {};
  }
};

struct DistancePolishParams {
  int max_iterations = 20;          ///< 0 = no polish
  double truncation_m = 0.1;        ///< c, m: end points farther from a surface are outliers (≈ σ_hit)
  double max_correction_m = 0.1;    ///< the polish may move the pose this far …
  double max_correction_rad = 0.1;  ///< … and turn it this much (else the refined pose is kept)
  std::size_t min_inliers = 10;     ///< fewer inliers: no polish

  Status validate() const {
    if (max_iterations < 0) return {ErrorCode::invalid_argument, "DistancePolishParams.max_iterations must be >= 0"};
    if (!(truncation_m > 0) || !std::isfinite(truncation_m))
      return {ErrorCode::invalid_argument, "DistancePolishParams.truncation_m must be > 0"};
    if (!(max_correction_m > 0) || !(max_correction_rad > 0))
      return {ErrorCode::invalid_argument, "DistancePolishParams.max_correction_* must be > 0"};
    return {};
  }
};

template <typename Scalar>
struct FieldRefinementResult {
  Pose2<Scalar> T_map_base;
  double cost = 0.0;          ///< Σ w (1 − H)² at the result
  double initial_cost = 0.0;
  double mean_hit = 0.0;      ///< weighted mean of H at the result (interpolated)
  Eigen::Matrix<Scalar, 3, 3> covariance = Eigen::Matrix<Scalar, 3, 3>::Zero();  ///< x, y, yaw
  int iterations = 0;
  bool converged = false;
};

namespace detail {
template <typename Scalar>
double field_cost(const LikelihoodField& f, const std::vector<Eigen::Matrix<Scalar, 2, 1>>& pts,
                  const std::vector<float>& w, const Pose2<Scalar>& T, double* mean_hit = nullptr) {
  double cost = 0, hsum = 0, wsum = 0;
  for (std::size_t k = 0; k < pts.size(); ++k) {
    const double wk = w.empty() ? 1.0 : double(w[k]);
    const double h = double(f.interpolate<Scalar>(T * pts[k], nullptr));
    cost += wk * (1 - h) * (1 - h);
    hsum += wk * h;
    wsum += wk;
  }
  if (mean_hit) *mean_hit = wsum > 0 ? hsum / wsum : 0.0;
  return cost;
}
/// One Levenberg–Marquardt step of pose T from the normal equations (H, g): the damped solve, the
/// correction bound around `initial`, then acceptance when cost_of(candidate) is lower (λ shrinks)
/// or rejection (λ grows). False when the iteration should stop; `converged` says whether it did.
template <typename Scalar, typename Cost>
bool lm_step(const Eigen::Matrix3d& H, const Eigen::Vector3d& g, const Pose2<Scalar>& initial, double max_m,
             double max_rad, double min_step_m, double min_step_rad, const Cost& cost_of, Pose2<Scalar>& T,
             double& cost, double& lambda, bool& converged) {
  Eigen::Matrix3d A = H;
  A.diagonal() += lambda * H.diagonal().cwiseMax(1e-9);
  Eigen::Vector3d step;
  if (!cholesky_solve<double, 3>(A, -g, step)) return false;
  const Pose2<Scalar> cand(T.x + Scalar(step(0)), T.y + Scalar(step(1)), T.yaw + Scalar(step(2)));
  const bool too_far = (cand.translation() - initial.translation()).norm() > Scalar(max_m) ||
                       std::abs(angle_diff(cand.yaw, initial.yaw)) > Scalar(max_rad);
  const double new_cost = too_far ? cost + 1 : cost_of(cand);
  if (new_cost < cost) {
    T = cand;
    cost = new_cost;
    lambda = std::max(1e-9, lambda * 0.3);
    if (step.head<2>().norm() < min_step_m && std::abs(step(2)) < min_step_rad) {
      converged = true;
      return false;
    }
  } else {
    lambda *= 10;
    if (lambda > 1e6) {
      converged = true;  // no descent direction left: at a (local) minimum
      return false;
    }
  }
  return true;
}
}  // namespace detail

template <typename Scalar>
FieldRefinementResult<Scalar> refine_on_field(const LikelihoodField& field,
                                              const std::vector<Eigen::Matrix<Scalar, 2, 1>>& points_base,
                                              const std::vector<float>& weights, const Pose2<Scalar>& initial,
                                              const FieldRefinementParams& params = {}) {
  using V2 = Eigen::Matrix<Scalar, 2, 1>;
  FieldRefinementResult<Scalar> res;
  res.T_map_base = initial;
  if (points_base.empty() || field.empty()) return res;
  Pose2<Scalar> T = initial;
  double cost = detail::field_cost(field, points_base, weights, T);
  res.initial_cost = cost;
  double lambda = params.initial_lambda;
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (int it = 0; it < params.max_iterations; ++it) {
    res.iterations = it + 1;
    H.setZero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    const Scalar c = std::cos(T.yaw), s = std::sin(T.yaw);
    for (std::size_t k = 0; k < points_base.size(); ++k) {
      const double wk = weights.empty() ? 1.0 : double(weights[k]);
      const V2& p = points_base[k];
      const V2 rp(c * p.x() - s * p.y(), s * p.x() + c * p.y());  // R(yaw)·p
      V2 grad;
      const double h = double(field.interpolate<Scalar>(V2(rp + T.translation()), &grad));
      const double r = 1 - h;
      // ∂r/∂(x, y, yaw) = −∇H · ∂q/∂(x, y, yaw), ∂q/∂yaw = (−(Rp)_y, (Rp)_x).
      const Eigen::Vector3d J(-double(grad.x()), -double(grad.y()),
                              -(double(grad.x()) * -double(rp.y()) + double(grad.y()) * double(rp.x())));
      H += wk * J * J.transpose();
      g += wk * J * r;
    }
    const auto cost_of = [&](const Pose2<Scalar>& P) { return detail::field_cost(field, points_base, weights, P); };
    if (!detail::lm_step(H, g, initial, params.max_correction_m, params.max_correction_rad, params.min_step_m,
                         params.min_step_rad, cost_of, T, cost, lambda, res.converged))
      break;
  }
  res.T_map_base = T;
  res.cost = detail::field_cost(field, points_base, weights, T, &res.mean_hit);
  const double dof = double(points_base.size()) > 3 ? double(points_base.size()) - 3 : 1.0;
  const Eigen::Matrix3d Hr = H + 1e-9 * Eigen::Matrix3d::Identity();
  res.covariance = (Hr.inverse() * (res.cost / dof)).template cast<Scalar>();
  return res;
}

template <typename Scalar>
double truncated_distance_cost(const LikelihoodField& field, const std::vector<Eigen::Matrix<Scalar, 2, 1>>& pts,
                               const Pose2<Scalar>& T, double c) {
  double cost = 0;
  for (const auto& p : pts) {
    const double d = std::min(double(field.interpolate_distance<Scalar>(T * p, nullptr)), c);
    cost += d * d;
  }
  return cost;
}

/// The final polish (see the file comment); returns `initial` unchanged (converged = false) when
/// there are too few inliers or the polish would move beyond the allowed correction.
template <typename Scalar>
FieldRefinementResult<Scalar> polish_on_distance(const LikelihoodField& field,
                                                 const std::vector<Eigen::Matrix<Scalar, 2, 1>>& points_base,
                                                 const Pose2<Scalar>& initial, const DistancePolishParams& params = {}) {
  using V2 = Eigen::Matrix<Scalar, 2, 1>;
  FieldRefinementResult<Scalar> res;
  res.T_map_base = initial;
  if (points_base.empty() || field.empty() || params.max_iterations == 0) return res;
  const double c = params.truncation_m;
  Pose2<Scalar> T = initial;
  double cost = truncated_distance_cost(field, points_base, T, c);
  res.initial_cost = cost;
  double lambda = 1e-3;
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  std::size_t inliers = 0;
  double inlier_sq = 0;  // Σ d² of the inliers at the last linearisation point
  for (int it = 0; it < params.max_iterations; ++it) {
    res.iterations = it + 1;
    H.setZero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    inliers = 0;
    inlier_sq = 0;
    const Scalar cs = std::cos(T.yaw), sn = std::sin(T.yaw);
    for (const V2& p : points_base) {
      const V2 rp(cs * p.x() - sn * p.y(), sn * p.x() + cs * p.y());
      V2 grad;
      const double d = double(field.interpolate_distance<Scalar>(V2(rp + T.translation()), &grad));
      if (d >= c) continue;  // outlier: the truncated cost is flat there
      ++inliers;
      inlier_sq += d * d;
      const Eigen::Vector3d J(double(grad.x()), double(grad.y()),
                              double(grad.x()) * -double(rp.y()) + double(grad.y()) * double(rp.x()));
      H += J * J.transpose();
      g += J * d;
    }
    if (inliers < params.min_inliers) {
      res.iterations = 0;  // not polished: `initial` unchanged
      return res;
    }
    const auto cost_of = [&](const Pose2<Scalar>& P) { return truncated_distance_cost(field, points_base, P, c); };
    if (!detail::lm_step(H, g, initial, params.max_correction_m, params.max_correction_rad, 1e-5, 1e-6, cost_of, T,
                         cost, lambda, res.converged))
      break;
  }
  res.T_map_base = T;
  res.cost = cost;
  const double dof = inliers > 3 ? double(inliers) - 3 : 1.0;
  const Eigen::Matrix3d Hr = H + 1e-9 * Eigen::Matrix3d::Identity();
  res.covariance = (Hr.inverse() * (inlier_sq / dof)).template cast<Scalar>();
  return res;
}

}  // namespace lidarloc
