#pragma once
/// @file
/// Internal: a tiny dense Levenberg–Marquardt loop for N ≤ 3 parameters (circle fits). The
/// caller's functor accumulates JᵀJ, Jᵀr and the cost ½Σr² at x; no heap.

#include <cmath>
#include <cstdint>

#include <Eigen/Core>

#include "lidarloc/geometry/small_linalg.hpp"

namespace lidarloc::detail {

template <typename Scalar, int N>
struct SmallLmOutcome {
  Eigen::Matrix<Scalar, N, 1> x;
  Scalar cost = 0;             ///< ½ Σ r² at x
  std::uint32_t iterations = 0;
  bool converged = false;
  bool valid = true;           ///< false when the normal equations were never solvable
};

/// Minimises ½Σr(x)². `accumulate(x, JtJ, Jtr) -> cost` (JtJ, Jtr arrive zeroed).
/// Stops when the step is below tol·(‖x‖ + scale) — `scale` is the problem's length unit (e.g.
/// the spread of the points), so a solution near x = 0 still terminates — or when the cost
/// decrease is below tol²·cost, or when no damped step decreases the cost any more.
template <typename Scalar, int N, typename Accumulate>
SmallLmOutcome<Scalar, N> small_lm(Eigen::Matrix<Scalar, N, 1> x, std::uint32_t max_iterations, Scalar tol,
                                   Scalar scale, Accumulate&& accumulate) {
  using Mat = Eigen::Matrix<Scalar, N, N>;
  using Vec = Eigen::Matrix<Scalar, N, 1>;
  SmallLmOutcome<Scalar, N> out;
  Mat jtj = Mat::Zero();
  Vec jtr = Vec::Zero();
  Scalar cost = accumulate(x, jtj, jtr);
  Scalar lambda = Scalar(1e-3);
  bool solved_once = false;
  for (std::uint32_t it = 0; it < max_iterations; ++it) {
    out.iterations = it + 1;
    bool improved = false;
    // Marquardt's scaling: damp with diag(JᵀJ) so the step is invariant to parameter units.
    for (int attempt = 0; attempt < 8 && !improved; ++attempt) {
      Mat a = jtj;
      for (int i = 0; i < N; ++i) a(i, i) += lambda * (jtj(i, i) > Scalar(0) ? jtj(i, i) : Scalar(1));
      Vec step;
      if (!cholesky_solve<Scalar, N>(a, -jtr, step)) {  // not positive definite yet: damp more
        lambda *= Scalar(10);
        continue;
      }
      solved_once = true;
      const Vec xn = x + step;
      Mat jtj_n = Mat::Zero();
      Vec jtr_n = Vec::Zero();
      const Scalar cost_n = accumulate(xn, jtj_n, jtr_n);
      if (cost_n <= cost) {
        const Scalar decrease = cost - cost_n;
        const bool small_step = step.norm() <= tol * (x.norm() + scale);
        x = xn;
        jtj = jtj_n;
        jtr = jtr_n;
        const Scalar old_cost = cost;
        cost = cost_n;
        improved = true;
        lambda = lambda * Scalar(0.1) > Scalar(1e-12) ? lambda * Scalar(0.1) : Scalar(1e-12);
        if (small_step || decrease <= tol * tol * old_cost || cost == Scalar(0)) {
          out.converged = true;
        }
      } else {
        // A rejected step already below the resolution: x is the minimum to working precision.
        if (step.norm() <= tol * (x.norm() + scale)) {
          out.converged = true;
          break;
        }
        lambda *= Scalar(10);
      }
    }
    if (out.converged) break;
    if (!improved) {
      // No decrease even with heavy damping: x is a minimum to working precision.
      out.converged = solved_once || jtr.norm() == Scalar(0);
      break;
    }
    if (out.converged) break;
  }
  out.valid = solved_once || jtr.norm() == Scalar(0);
  out.x = x;
  out.cost = cost;
  return out;
}

}  // namespace lidarloc::detail
