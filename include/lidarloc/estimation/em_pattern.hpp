#pragma once
/// @file
/// EmPatternFitter — EM fit of a line pattern of Gaussians (paper 002, §3.4.2, eq. 3.1–3.11): the
/// thesis's "cluster fitting" of the four brick piles (or the four UAV-wall segments) to the
/// objects of the symbolic map.
///
/// Model (eq. 3.1–3.2): component m explains the samples of its type; its centre is μ + k_m·v with
/// v = (cos φ, sin φ), covariance σ²I. Each component is the EM of "one of these samples is the
/// component" (like em_gaussian.hpp), with the samples' confidences as priors:
///   E:  γ_mn = w_n N(x_n; μ + k_m v, σ²I) / (ε + Σ_n' w_n' N(x_n'; μ + k_m v, σ²I))
///   log L = Σ_m log(ε + Σ_n w_n N(x_n; μ + k_m v, σ²I))       (components without samples: left out)
/// so every component (colour) carries the same weight whatever its number of samples — the
/// thesis's "equal contributions to all colors instead of the samples". ε (`outlier_weight`, 0 in
/// the thesis, 0.01 by default) lets a component whose samples are all far away fall silent
/// instead of pulling.
/// With g_m = Σ_n γ_mn and x̄_m = Σ_n γ_mn x_n / g_m the M-step is one of:
///  - PatternMStep::thesis: μ = Σ_m g_m (x̄_m − k_m v) / Σ g (eq. 3.10), then
///    φ = atan2(Σ_m g_m (x̄_m − μ)_y / k_m, Σ_m g_m (x̄_m − μ)_x / k_m) (eq. 3.11, quadrant-correct);
///  - PatternMStep::conditional: eq. 3.10, then the exact maximiser of the expected log-likelihood
///    over φ given μ: φ = atan2(Σ g k (x̄ − μ)_y, Σ g k (x̄ − μ)_x) — eq. 3.11 weights each colour
///    by 1/k_m, which amplifies the noise of the colours near the pattern's origin; this weights
///    by k_m (an ECM step: the likelihood never decreases);
///  - PatternMStep::joint (default): the exact joint maximiser (a weighted line fit with known
///    offsets): k̄ = Σ g k / Σ g, x̃ = Σ g x̄ / Σ g, v ∥ Σ g (k − k̄)(x̄ − x̃), μ = x̃ − k̄ v.
///
/// Local optima (§3.4.2, Fig. 3.7): with few samples EM can settle on a wrong rotation. The two
/// escapes the thesis proposes are implemented and reported: a restart from the converged
/// solution rotated by π (`flip_restart`), and a population of starts φ₀ + 2πj/P (`population`).
/// The run of highest likelihood wins; the result says which start won and whether each escape
/// improved on the plain run.
///
/// Confidence of the estimate: the mean over all components of min(1, S_m / confidence_saturation),
/// S_m = the prior weight of the samples of component m within 2σ of its predicted centre.
/// Heap: the fitter owns its buffers; after a fit of n samples, fits of ≤ n allocate nothing.
/// Thread safety: one fitter per thread. No exceptions. At most kMaxPatternComponents components.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/enum.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/estimation/em_gaussian.hpp"

namespace lidarloc {

constexpr std::size_t kMaxPatternComponents = 16;

/// One Gaussian of the pattern: the sample type it explains and its offset k_m along v (m).
struct PatternComponent {
  std::uint32_t type = 0;
  double offset_m = 0.0;
};

#define LIDARLOC_PATTERN_M_STEP(X) X(thesis) X(conditional) X(joint)
LIDARLOC_ENUM(PatternMStep, std::uint8_t, LIDARLOC_PATTERN_M_STEP)

struct EmPatternParams {
  double sigma_m = 0.3;              ///< Table 4.1: σx = σy = 0.3 m
  std::uint32_t max_iterations = 50; ///< per run
  /// Stop a run once μ moves less than this (m) and φ less than this / max|k| (rad); 0: run all.
  double tolerance_m = 1e-5;
  PatternMStep m_step = PatternMStep::joint;
  bool use_priors = true;            ///< sample weights (confidences) as priors in the E-step
  /// ε in the E-step's denominator, in units of weight × density (1/m²); 0 = the thesis. The
  /// default silences a component whose samples all lie beyond ~3σ (a pile not seen yet, only
  /// clutter of its colour), which with ε = 0 drags the fit (tests/estimation/test_em_pattern.cpp:
  /// the optimum lands in the right basin in 73 % of sparse random maps with ε = 0, 99.5 % with
  /// 0.01).
  double outlier_weight = 0.01;
  /// ε grows linearly from 0 to outlier_weight over the first this many iterations of each run, so
  /// that a start far from every sample (thesis Fig. 3.6: μ₀ = 0, φ₀ = 0) still pulls every
  /// component towards its samples before the far ones may fall silent.
  std::uint32_t outlier_warmup_iterations = 10;
  bool flip_restart = true;          ///< escape 1: restart from φ + π
  std::uint32_t population = 8;      ///< escape 2: starts φ₀ + 2πj/P, j = 0 … P − 1 (≤ 1: off)
  double confidence_saturation = 1.0;  ///< S_m giving full support to a component

  const char* invalid_reason() const {
    if (!std::isfinite(sigma_m) || !(sigma_m > 0.0)) return "EmPatternParams.sigma_m must be finite and > 0";
    if (max_iterations < 1) return "EmPatternParams.max_iterations must be >= 1";
    if (!std::isfinite(tolerance_m) || tolerance_m < 0.0) return "EmPatternParams.tolerance_m must be >= 0";
    if (!std::isfinite(outlier_weight) || outlier_weight < 0.0) return "EmPatternParams.outlier_weight must be >= 0";
    if (population > 360) return "EmPatternParams.population must be <= 360";
    if (!std::isfinite(confidence_saturation) || !(confidence_saturation > 0.0))
      return "EmPatternParams.confidence_saturation must be > 0";
    return nullptr;
  }
};

/// Which start produced the returned fit.
#define LIDARLOC_PATTERN_START(X) X(initial) X(flip) X(population)
LIDARLOC_ENUM(PatternStart, std::uint8_t, LIDARLOC_PATTERN_START)

template <typename Scalar>
struct EmPatternResult {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  EmStatus status = EmStatus::empty_input;
  const char* reason = "no samples";
  Vec2 mu = Vec2::Zero();   ///< pattern origin (map frame)
  Scalar phi = 0;           ///< pattern direction, (−π, π]
  double log_likelihood = -std::numeric_limits<double>::infinity();
  double confidence = 0.0;  ///< see the file comment, in [0, 1]
  std::uint32_t iterations = 0;        ///< of the winning run
  std::uint32_t total_iterations = 0;  ///< over all runs
  bool converged = false;              ///< the winning run met tolerance_m
  PatternStart start = PatternStart::initial;
  std::uint32_t start_index = 0;       ///< population member j when start == population
  double ll_initial = -std::numeric_limits<double>::infinity();  ///< the plain run's
  double ll_flip = -std::numeric_limits<double>::infinity();     ///< the φ + π restart's
  bool flip_improved = false;          ///< the flip restart beat the plain run
  bool population_improved = false;    ///< a population member beat both
  std::uint32_t active_components = 0; ///< components with samples of their type
  std::size_t samples = 0;             ///< usable samples

  bool ok() const { return status == EmStatus::ok; }
};

template <typename Scalar = double>
class EmPatternFitter {
 public:
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;

  explicit EmPatternFitter(const EmPatternParams& params = {}) { set_params(params); }

  /// Replaces and re-validates the parameters.
  void set_params(const EmPatternParams& params) {
    params_ = params;
    invalid_ = params_.invalid_reason();
  }
  const EmPatternParams& params() const { return params_; }

  /// Fits the pattern `components` to samples (xy[i], type[i], weight[i]); `weight` may be empty
  /// (all 1). `init_mu` / `init_phi` (optional, both or neither): the start; otherwise μ₀ from the
  /// components' weighted centroids and φ₀ = 0.
  EmPatternResult<Scalar> fit(Span<const Vec2> xy, Span<const std::uint32_t> type, Span<const Scalar> weight,
                              Span<const PatternComponent> components, const Vec2* init_mu = nullptr,
                              const Scalar* init_phi = nullptr) {
    EmPatternResult<Scalar> res;
    if (invalid_) {
      res.status = EmStatus::invalid_params;
      res.reason = invalid_;
      return res;
    }
    if (components.size() < 2 || components.size() > kMaxPatternComponents) {
      res.status = EmStatus::invalid_params;
      res.reason = "EmPatternFitter: between 2 and kMaxPatternComponents components are needed";
      return res;
    }
    const EmPatternParams& params = params_;
    LIDARLOC_ASSERT(type.size() == xy.size(), "one type per sample");
    LIDARLOC_ASSERT(weight.empty() || weight.size() == xy.size(), "one weight per sample");
    prepare(xy, type, weight, components, res);
    if (res.samples == 0) {
      res.reason = xy.empty() ? "no samples" : "no finite sample of a component's type with a positive weight";
      return res;
    }
    if (res.active_components < 2 || !offsets_distinct()) {
      res.status = EmStatus::too_few_components;
      res.reason = "fewer than two components with distinct offsets have samples: the rotation is unobservable";
      return res;
    }
    // Start: informed, or the active components' weighted centroids with φ₀ = 0.
    State s0;
    if (init_mu != nullptr && init_phi != nullptr && init_mu->allFinite() && std::isfinite(double(*init_phi))) {
      s0.mu = init_mu->template cast<double>();
      s0.phi = double(*init_phi);
    } else {
      Eigen::Vector2d c = Eigen::Vector2d::Zero();
      double kbar = 0.0;
      for (std::size_t m = 0; m < nc_; ++m) {
        if (!active_[m]) continue;
        c += centroid_[m];
        kbar += k_[m];
      }
      c /= double(res.active_components);
      kbar /= double(res.active_components);
      s0.phi = 0.0;
      s0.mu = c - kbar * Eigen::Vector2d(1.0, 0.0);
    }
    // The plain run, then the escapes.
    State best = run(s0, res);
    res.ll_initial = best.ll;
    res.start = PatternStart::initial;
    const double eps_ll = 1e-9;
    if (params.flip_restart) {
      State f{best.mu, best.phi + pi_v<double>, 0.0, 0, false};
      f = run(f, res);
      res.ll_flip = f.ll;
      if (f.ll > best.ll + eps_ll * (1.0 + std::abs(best.ll))) {
        res.flip_improved = true;
        best = f;
        res.start = PatternStart::flip;
      }
    }
    if (params.population > 1) {
      const double before = best.ll;
      for (std::uint32_t j = 1; j < params.population; ++j) {
        State p{s0.mu, s0.phi + 2.0 * pi_v<double> * double(j) / double(params.population), 0.0, 0, false};
        p = run(p, res);
        if (p.ll > best.ll + eps_ll * (1.0 + std::abs(best.ll))) {
          best = p;
          res.start = PatternStart::population;
          res.start_index = j;
        }
      }
      res.population_improved = best.ll > before + eps_ll * (1.0 + std::abs(before));
    }
    res.mu = Vec2(Scalar(best.mu.x()), Scalar(best.mu.y()));
    res.phi = Scalar(wrap_angle(best.phi));
    res.log_likelihood = best.ll;
    res.iterations = best.iterations;
    res.converged = best.converged;
    res.confidence = support(best);
    res.status = EmStatus::ok;
    res.reason = "";
    return res;
  }

  /// log L of a pattern pose over the samples of the last fit() (e.g. to plot Fig. 3.7's profile).
  double log_likelihood_at(const Vec2& mu, Scalar phi) const {
    State s{mu.template cast<double>(), double(phi), 0.0, 0, false};
    return log_likelihood(s);
  }

 private:
  struct State {
    Eigen::Vector2d mu = Eigen::Vector2d::Zero();
    double phi = 0.0;
    double ll = -std::numeric_limits<double>::infinity();
    std::uint32_t iterations = 0;
    bool converged = false;
  };

  void prepare(Span<const Vec2> xy, Span<const std::uint32_t> type, Span<const Scalar> weight,
               Span<const PatternComponent> components, EmPatternResult<Scalar>& res) {
    nc_ = components.size();
    x_.clear();
    lw_.clear();
    w_.clear();
    // Per component: the samples of its type (CSR; a sample may serve several components).
    begin_.fill(0);
    idx_.clear();
    std::size_t used = 0;
    for (std::size_t m = 0; m < nc_; ++m) {
      k_[m] = components[m].offset_m;
      begin_[m] = std::uint32_t(idx_.size());
      Eigen::Vector2d c = Eigen::Vector2d::Zero();
      double ws = 0.0;
      for (std::size_t i = 0; i < xy.size(); ++i) {
        if (type[i] != components[m].type || !xy[i].allFinite()) continue;
        double w = weight.empty() || !params_.use_priors ? 1.0 : double(weight[i]);
        if (!weight.empty() && !(double(weight[i]) > 0.0)) continue;  // a zero prior removes the sample
        if (!std::isfinite(w)) continue;
        idx_.push_back(std::uint32_t(x_.size()));
        x_.push_back(xy[i].template cast<double>());
        w_.push_back(w);
        lw_.push_back(std::log(w));
        c += w * x_.back();
        ws += w;
      }
      begin_[m + 1] = std::uint32_t(idx_.size());
      active_[m] = begin_[m + 1] > begin_[m];
      centroid_[m] = ws > 0.0 ? Eigen::Vector2d(c / ws) : Eigen::Vector2d::Zero();
      used += begin_[m + 1] - begin_[m];
      if (active_[m]) ++res.active_components;
    }
    res.samples = used;
    log_eps_ = params_.outlier_weight > 0.0 ? std::log(params_.outlier_weight) : -std::numeric_limits<double>::infinity();
    inv2s2_ = 1.0 / (2.0 * params_.sigma_m * params_.sigma_m);
    log_norm_ = -std::log(2.0 * pi_v<double> * params_.sigma_m * params_.sigma_m);
  }

  bool offsets_distinct() const {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t m = 0; m < nc_; ++m)
      if (active_[m]) {
        lo = std::min(lo, k_[m]);
        hi = std::max(hi, k_[m]);
      }
    return hi - lo > 1e-9;
  }

  /// log(ε + Σ_n w_n N(x_n; c, σ²I)) over component m's samples, and (optionally) its γ sums;
  /// `log_eps` = log ε (−inf: ε = 0).
  double component_terms(std::size_t m, const Eigen::Vector2d& c, double* g_sum, Eigen::Vector2d* gx,
                         double log_eps) const {
    double lmax = log_eps;
    for (std::uint32_t q = begin_[m]; q < begin_[m + 1]; ++q) {
      const std::uint32_t i = idx_[q];
      lmax = std::max(lmax, lw_[i] - (x_[i] - c).squaredNorm() * inv2s2_ + log_norm_);
    }
    double s = std::isfinite(log_eps) ? std::exp(log_eps - lmax) : 0.0;
    double gs = 0.0;
    Eigen::Vector2d acc = Eigen::Vector2d::Zero();
    for (std::uint32_t q = begin_[m]; q < begin_[m + 1]; ++q) {
      const std::uint32_t i = idx_[q];
      const double e = std::exp(lw_[i] - (x_[i] - c).squaredNorm() * inv2s2_ + log_norm_ - lmax);
      s += e;
      gs += e;
      acc += e * x_[i];
    }
    const double log_l = lmax + std::log(s);
    if (g_sum) *g_sum = gs / s;        // Σ_n γ_mn
    if (gx) *gx = acc / s;             // Σ_n γ_mn x_n
    return log_l;
  }

  double log_likelihood(const State& s) const {
    const Eigen::Vector2d v(std::cos(s.phi), std::sin(s.phi));
    double ll = 0.0;
    for (std::size_t m = 0; m < nc_; ++m)
      if (active_[m]) ll += component_terms(m, s.mu + k_[m] * v, nullptr, nullptr, log_eps_);
    return ll;
  }

  State run(State s, EmPatternResult<Scalar>& res) const {
    double kmax = 0.0;
    for (std::size_t m = 0; m < nc_; ++m) kmax = std::max(kmax, std::abs(k_[m]));
    for (std::uint32_t it = 0; it < params_.max_iterations; ++it) {
      // E-step.
      Eigen::Vector2d v(std::cos(s.phi), std::sin(s.phi));
      std::array<double, kMaxPatternComponents> g{};
      std::array<Eigen::Vector2d, kMaxPatternComponents> xbar;
      double G = 0.0;
      const double log_eps =
          !std::isfinite(log_eps_) || it >= params_.outlier_warmup_iterations
              ? log_eps_
              : (it == 0 ? -std::numeric_limits<double>::infinity()
                         : log_eps_ + std::log(double(it) / double(params_.outlier_warmup_iterations)));
      for (std::size_t m = 0; m < nc_; ++m) {
        g[m] = 0.0;
        xbar[m] = Eigen::Vector2d::Zero();
        if (!active_[m]) continue;
        Eigen::Vector2d gx;
        component_terms(m, s.mu + k_[m] * v, &g[m], &gx, log_eps);
        if (g[m] > 1e-300) xbar[m] = gx / g[m];
        else g[m] = 0.0;
        G += g[m];
      }
      ++res.total_iterations;
      s.iterations = it + 1;
      if (!(G > 0.0)) break;  // every component silent (only with ε > 0): keep the state
      // M-step.
      Eigen::Vector2d mu = s.mu;
      double phi = s.phi;
      if (params_.m_step == PatternMStep::joint) {
        double kbar = 0.0;
        Eigen::Vector2d xt = Eigen::Vector2d::Zero();
        for (std::size_t m = 0; m < nc_; ++m) {
          kbar += g[m] * k_[m];
          xt += g[m] * xbar[m];
        }
        kbar /= G;
        xt /= G;
        Eigen::Vector2d c = Eigen::Vector2d::Zero();
        for (std::size_t m = 0; m < nc_; ++m) c += g[m] * (k_[m] - kbar) * (xbar[m] - xt);
        if (c.squaredNorm() > 0.0) phi = std::atan2(c.y(), c.x());
        v = Eigen::Vector2d(std::cos(phi), std::sin(phi));
        mu = xt - kbar * v;
      } else {
        // eq. (3.10) with the current v.
        mu = Eigen::Vector2d::Zero();
        for (std::size_t m = 0; m < nc_; ++m) mu += g[m] * (xbar[m] - k_[m] * v);
        mu /= G;
        Eigen::Vector2d c = Eigen::Vector2d::Zero();
        for (std::size_t m = 0; m < nc_; ++m) {
          if (g[m] <= 0.0) continue;
          if (params_.m_step == PatternMStep::thesis) {
            if (std::abs(k_[m]) > 1e-9) c += g[m] * (xbar[m] - mu) / k_[m];  // eq. (3.11)
          } else {
            c += g[m] * k_[m] * (xbar[m] - mu);
          }
        }
        if (c.squaredNorm() > 0.0) phi = std::atan2(c.y(), c.x());
      }
      const double dmu = (mu - s.mu).norm();
      const double dphi = std::abs(angle_diff(phi, s.phi));
      s.mu = mu;
      s.phi = phi;
      const bool warming = std::isfinite(log_eps_) && it + 1 < params_.outlier_warmup_iterations;
      if (!warming && params_.tolerance_m > 0.0 && dmu < params_.tolerance_m && dphi * kmax < params_.tolerance_m) {
        s.converged = true;
        break;
      }
    }
    s.ll = log_likelihood(s);
    return s;
  }

  double support(const State& s) const {
    const Eigen::Vector2d v(std::cos(s.phi), std::sin(s.phi));
    const double gate2 = 4.0 * params_.sigma_m * params_.sigma_m;
    double total = 0.0;
    for (std::size_t m = 0; m < nc_; ++m) {
      if (!active_[m]) continue;
      const Eigen::Vector2d c = s.mu + k_[m] * v;
      double sm = 0.0;
      for (std::uint32_t q = begin_[m]; q < begin_[m + 1]; ++q)
        if ((x_[idx_[q]] - c).squaredNorm() <= gate2) sm += w_[idx_[q]];
      total += std::min(1.0, sm / params_.confidence_saturation);
    }
    return total / double(nc_);
  }

  EmPatternParams params_{};
  const char* invalid_ = nullptr;  ///< params_.invalid_reason(), or nullptr
  std::size_t nc_ = 0;
  std::array<double, kMaxPatternComponents> k_{};
  std::array<bool, kMaxPatternComponents> active_{};
  std::array<Eigen::Vector2d, kMaxPatternComponents> centroid_;
  std::array<std::uint32_t, kMaxPatternComponents + 1> begin_{};
  std::vector<std::uint32_t> idx_;
  std::vector<Eigen::Vector2d> x_;
  std::vector<double> w_, lw_;
  double log_eps_ = 0.0, inv2s2_ = 1.0, log_norm_ = 0.0;
};

}  // namespace lidarloc
