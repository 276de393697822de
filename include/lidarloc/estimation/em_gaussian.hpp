#pragma once
/// @file
/// EM for the mean of one 2D Gaussian of fixed variance (paper 002, §2.3, Algorithm 2, eq. 2.4 and
/// 2.9): the core of the thesis's pile detector (§3.3: "2D multivariate Gaussian distribution with
/// variance fixed to one ... Only the mean value is optimized ... The stopping criterion is solely
/// the number of iterations").
///
///   init:  γ_n = w_n / Σ w  (the thesis: 1/N), or an informed start μ₀ (then E-step first)
///   M:     μ = Σ_n γ_n x_n                                        (eq. 2.4)
///   E:     γ_n = w_n N(x_n; μ, σ²I) / Σ_k w_k N(x_k; μ, σ²I)        (eq. 2.9; w = priors)
///
/// With γ normalised over the samples, this is the EM of "one of the samples is the object":
/// log L(μ) = log Σ_n w_n N(x_n; μ, σ²I) rises monotonically, μ climbs to a mode of that kernel
/// density (a mean shift with a Gaussian kernel) — so clutter far from the object loses its weight
/// as μ approaches it (thesis Fig. 3.3). Weights are computed with a max-shift, so far samples
/// never underflow every γ to zero.
/// Heap: none. Thread safety: pure function. No exceptions.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include <Eigen/Core>

#include "lidarloc/core/result.hpp"
#include "lidarloc/core/enum.hpp"
#include "lidarloc/core/span.hpp"

namespace lidarloc {

struct EmGaussianParams {
  double sigma_m = 1.0;            ///< fixed standard deviation (thesis §3.3: variance fixed to one)
  std::uint32_t iterations = 10;   ///< E+M rounds (the thesis's only stopping criterion)
  /// > 0: also stop once μ moves less than this (m) in a round; 0 = always run all iterations.
  double tolerance_m = 0.0;

  const char* invalid_reason() const {
    if (!std::isfinite(sigma_m) || !(sigma_m > 0.0)) return "EmGaussianParams.sigma_m must be finite and > 0";
    if (iterations < 1) return "EmGaussianParams.iterations must be >= 1";
    if (!std::isfinite(tolerance_m) || tolerance_m < 0.0) return "EmGaussianParams.tolerance_m must be >= 0";
    return nullptr;
  }
};

#define LIDARLOC_EM_STATUS(X)                                                                 \
  X(ok)                                                                                       \
  X(invalid_params)     /* the reason names the field */                                      \
  X(empty_input)        /* no finite sample with positive weight */                           \
  X(too_few_components) /* (pattern fit) fewer than two model components have samples */
LIDARLOC_ENUM(EmStatus, std::uint8_t, LIDARLOC_EM_STATUS)

template <typename Scalar>
struct EmGaussianResult {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  EmStatus status = EmStatus::empty_input;
  const char* reason = "no samples";
  Vec2 mean = Vec2::Zero();
  std::uint32_t iterations = 0;  ///< E+M rounds run
  bool converged = false;        ///< stopped by tolerance_m (always false with tolerance 0)
  double log_likelihood = -std::numeric_limits<double>::infinity();  ///< log Σ w N(x; μ, σ²I), w normalised
  std::size_t samples = 0;       ///< finite samples with positive weight

  bool ok() const { return status == EmStatus::ok; }
};

/// Algorithm 2 on `points` with optional prior weights (empty: all 1; non-finite points and
/// weights ≤ 0 are ignored). `init` (optional): an informed start μ₀.
template <typename Scalar>
EmGaussianResult<Scalar> fit_gaussian_mean_em(Span<const Eigen::Matrix<Scalar, 2, 1>> points, Span<const Scalar> weights,
                                              const EmGaussianParams& params,
                                              const Eigen::Matrix<Scalar, 2, 1>* init = nullptr) {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  EmGaussianResult<Scalar> r;
  if (const char* why = params.invalid_reason()) {
    r.status = EmStatus::invalid_params;
    r.reason = why;
    return r;
  }
  LIDARLOC_ASSERT(weights.empty() || weights.size() == points.size(), "one weight per point");
  auto weight = [&](std::size_t i) -> double {
    if (!points[i].allFinite()) return 0.0;
    if (weights.empty()) return 1.0;
    const double w = double(weights[i]);
    return (std::isfinite(w) && w > 0.0) ? w : 0.0;
  };
  // Initial M-step with γ ∝ w (Algorithm 2, line 1), unless informed.
  double wsum = 0.0;
  Eigen::Vector2d m = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double w = weight(i);
    if (w <= 0.0) continue;
    ++r.samples;
    wsum += w;
    m += w * points[i].template cast<double>();
  }
  if (r.samples == 0) {
    r.reason = points.empty() ? "no samples" : "no finite sample with a positive weight";
    return r;
  }
  Eigen::Vector2d mu = (init != nullptr && init->allFinite()) ? Eigen::Vector2d(init->template cast<double>()) : Eigen::Vector2d(m / wsum);
  const double inv2s2 = 1.0 / (2.0 * params.sigma_m * params.sigma_m);
  const double log_norm = -std::log(2.0 * 3.14159265358979323846 * params.sigma_m * params.sigma_m);
  auto max_log_term = [&](const Eigen::Vector2d& at) {
    double lmax = -std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < points.size(); ++i) {
      const double w = weight(i);
      if (w <= 0.0) continue;
      lmax = std::max(lmax, std::log(w) - (points[i].template cast<double>() - at).squaredNorm() * inv2s2);
    }
    return lmax;
  };
  for (std::uint32_t it = 0; it < params.iterations; ++it) {
    // E-step (eq. 2.9) with a max-shift, then M-step (eq. 2.4).
    const double lmax = max_log_term(mu);
    double gsum = 0.0;
    Eigen::Vector2d acc = Eigen::Vector2d::Zero();
    for (std::size_t i = 0; i < points.size(); ++i) {
      const double w = weight(i);
      if (w <= 0.0) continue;
      const Eigen::Vector2d x = points[i].template cast<double>();
      const double g = std::exp(std::log(w) - (x - mu).squaredNorm() * inv2s2 - lmax);
      gsum += g;
      acc += g * x;
    }
    const Eigen::Vector2d next = acc / gsum;
    const double step = (next - mu).norm();
    mu = next;
    r.iterations = it + 1;
    if (params.tolerance_m > 0.0 && step < params.tolerance_m) {
      r.converged = true;
      break;
    }
  }
  const double lmax = max_log_term(mu);
  double s = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double w = weight(i);
    if (w <= 0.0) continue;
    s += std::exp(std::log(w) - (points[i].template cast<double>() - mu).squaredNorm() * inv2s2 - lmax);
  }
  r.log_likelihood = lmax + std::log(s) + log_norm - std::log(wsum);
  r.mean = Vec2(Scalar(mu.x()), Scalar(mu.y()));
  r.status = EmStatus::ok;
  r.reason = "";
  return r;
}

}  // namespace lidarloc
