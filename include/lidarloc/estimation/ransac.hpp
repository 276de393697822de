#pragma once
/// @file
/// Generic RANSAC (Fischler & Bolles 1981) with adaptive iteration count, degenerate-sample
/// rejection, early termination of hopeless scoring passes, and a least-squares refit with one
/// re-collection of the inliers. Plane, circle, line and 2D pattern fits plug in a *problem*.
///
/// ## The Problem interface (duck-typed; checked at compile time)
///
/// ```cpp
/// struct MyProblem {
///   using Model = ...;                          // copyable, default-constructible
///   static constexpr std::size_t sample_size = 3;   // minimal sample (1..16)
///   static constexpr std::size_t max_models = 1;    // optional (default 1): hypotheses a sample
///                                                    // may yield (2 for a circle of known radius)
///   std::size_t size() const;                   // number of data items, addressed 0..size()-1
///   // Fits the minimal sample `ids[0..sample_size)` (distinct items). Writes up to max_models
///   // hypotheses to models[] and returns how many; 0 = degenerate sample (collinear, ...).
///   std::size_t fit_sample(const std::uint32_t* ids, Model* models) const;
///   // Non-negative residual of item i under m, in the unit of RansacParams::threshold
///   // (metres for point–plane distance). Its type (float/double) is the result's Scalar.
///   Scalar residual(const Model& m, std::uint32_t i) const;
///   // Optional: refits m to the inliers (least squares); false keeps the sampled model.
///   bool refit(Span<const std::uint32_t> inliers, Model& m) const;
/// };
/// ```
///
/// ## What run_ransac does
/// 1. Draws `sample_size` distinct items uniformly (lidarloc::Rng: same seed → same result).
/// 2. Scores each hypothesis: inlier count (residual ≤ threshold; ties broken by the smaller sum
///    of squared inlier residuals), or the MSAC cost Σ min(r², t²) (Torr & Zisserman 2000).
///    A pass stops early once it can no longer beat the best hypothesis.
/// 3. After each improvement sets the iteration bound to the standard
///    N = ⌈log(1 − confidence) / log(1 − wˢ)⌉ (w = best inlier ratio, s = sample_size), clamped
///    to [min_iterations, max_iterations]. Degenerate draws count as iterations, so the loop is
///    bounded even when every sample is degenerate.
/// 4. Collects the best model's inliers; if `refit` and the problem has refit(): refits on them,
///    and if `recollect_after_refit` collects the inliers of the refitted model once more (the
///    returned inliers are then exactly the items within threshold of the returned model). A
///    refit whose consensus falls below min_inliers is discarded in favour of the sampled model.
///
/// Heap: none besides `inliers` (cleared, then filled; after the first call with the largest
/// size, no allocation). Thread safety: reentrant; the problem is only read.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include "lidarloc/core/result.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/core/span.hpp"

namespace lidarloc {

enum class RansacScore {
  inlier_count,  ///< classic RANSAC consensus size (tie-break: sum of squared inlier residuals)
  msac,          ///< truncated quadratic cost Σ min(r², t²): prefers tighter fits at equal count
};

struct RansacParams {
  double threshold = 0.05;           ///< inlier if residual ≤ threshold (problem's unit, e.g. m)
  double confidence = 0.99;          ///< probability of drawing one all-inlier sample, in (0, 1)
  std::uint32_t max_iterations = 1000;  ///< hard cap on samples drawn (≥ 1)
  std::uint32_t min_iterations = 0;  ///< draw at least this many samples even if N says fewer
  std::size_t min_inliers = 0;       ///< fewer → RansacStatus::too_few_inliers (0 = sample_size)
  bool refit = true;                 ///< least-squares refit on the inliers (if the problem can)
  bool recollect_after_refit = true; ///< then collect the refitted model's inliers once
  RansacScore score = RansacScore::inlier_count;
  std::uint64_t seed = 0x2545F4914F6CDD1DULL;  ///< Rng seed for the overload without an Rng

  const char* invalid_reason() const {
    if (!(threshold > 0.0) || !std::isfinite(threshold)) return "RansacParams::threshold must be > 0 and finite";
    if (!(confidence > 0.0 && confidence < 1.0)) return "RansacParams::confidence must be in (0, 1)";
    if (max_iterations < 1) return "RansacParams::max_iterations must be >= 1";
    if (min_iterations > max_iterations) return "RansacParams::min_iterations must be <= max_iterations";
    return nullptr;
  }
  Status validate() const {
    const char* bad = invalid_reason();
    return bad ? Status(ErrorCode::invalid_argument, bad) : Status::success();
  }
};

enum class RansacStatus {
  ok = 0,
  invalid_params,    ///< see the reason (names the field)
  empty_input,       ///< no data items
  too_few_points,    ///< fewer items than the minimal sample
  no_valid_sample,   ///< every sample drawn was degenerate (e.g. all points collinear)
  too_few_inliers,   ///< best consensus below min_inliers (model and inliers still filled)
};

inline const char* to_string(RansacStatus s) {
  switch (s) {
    case RansacStatus::ok: return "ok";
    case RansacStatus::invalid_params: return "invalid_params";
    case RansacStatus::empty_input: return "empty_input";
    case RansacStatus::too_few_points: return "too_few_points";
    case RansacStatus::no_valid_sample: return "no_valid_sample";
    case RansacStatus::too_few_inliers: return "too_few_inliers";
  }
  return "unknown";
}

template <typename Model, typename Scalar>
struct RansacResult {
  RansacStatus status = RansacStatus::empty_input;
  const char* reason = "no data";
  Model model{};                    ///< best (refitted) model; meaningful for ok / too_few_inliers
  std::size_t inlier_count = 0;     ///< = inliers.size()
  std::size_t candidates = 0;       ///< problem.size()
  std::uint32_t iterations = 0;     ///< samples drawn (degenerate ones included)
  std::uint32_t degenerate_samples = 0;
  std::uint32_t required_iterations = 0;  ///< final adaptive bound N (before clamping to max)
  bool refitted = false;            ///< the returned model is the least-squares refit
  Scalar rms = 0;                   ///< RMS residual over the returned inliers

  bool ok() const { return status == RansacStatus::ok; }
  double inlier_ratio() const { return candidates ? double(inlier_count) / double(candidates) : 0.0; }
};

/// What a model-specific fit built on run_ransac reports besides its model (the line, circle and
/// plane fits of lidarloc/geometry derive their results from it). `candidates` counts the finite
/// input points, `n_skipped` the non-finite ones the fit ignored.
template <typename Scalar>
struct RansacFitReport {
  RansacStatus status = RansacStatus::empty_input;
  const char* reason = "no points";
  std::size_t inlier_count = 0;
  std::size_t candidates = 0;     ///< finite points considered
  std::size_t n_skipped = 0;      ///< non-finite points ignored
  std::uint32_t iterations = 0;   ///< samples drawn (degenerate ones included)
  std::uint32_t degenerate_samples = 0;
  bool refitted = false;          ///< the model is the least-squares refit on the inliers
  Scalar rms = 0;                 ///< RMS inlier residual (the model's distance, metres)

  bool ok() const { return status == RansacStatus::ok; }
  double inlier_ratio() const { return candidates ? double(inlier_count) / double(candidates) : 0.0; }
};

namespace detail {

template <typename P, typename = void>
struct ransac_max_models : std::integral_constant<std::size_t, 1> {};
template <typename P>
struct ransac_max_models<P, std::void_t<decltype(P::max_models)>>
    : std::integral_constant<std::size_t, P::max_models> {};

template <typename P, typename = void>
struct ransac_has_refit : std::false_type {};
template <typename P>
struct ransac_has_refit<P, std::void_t<decltype(std::declval<const P&>().refit(
                               std::declval<Span<const std::uint32_t>>(),
                               std::declval<typename P::Model&>()))>> : std::true_type {};

/// N = log(1 − p) / log(1 − wˢ), as a saturating uint32.
inline std::uint32_t ransac_required_iterations(double inlier_ratio, std::size_t sample_size,
                                                double confidence) {
  const double ws = std::pow(inlier_ratio, double(sample_size));
  if (ws >= 1.0) return 1;
  if (ws <= 0.0) return std::numeric_limits<std::uint32_t>::max();
  const double n = std::log(1.0 - confidence) / std::log1p(-ws);
  if (!(n < 4.0e9)) return std::numeric_limits<std::uint32_t>::max();
  return n < 1.0 ? 1u : static_cast<std::uint32_t>(std::ceil(n));
}

/// Draws k distinct values of [0, n) (k ≤ n, k small) by rejection of duplicates.
inline void ransac_draw_sample(Rng& rng, std::uint32_t n, std::size_t k, std::uint32_t* out) {
  if (n == k) {  // the only sample
    for (std::size_t j = 0; j < k; ++j) out[j] = std::uint32_t(j);
    return;
  }
  for (std::size_t j = 0; j < k; ++j) {
    std::uint32_t v;
    bool dup;
    do {
      v = rng.uniform_index(n);
      dup = false;
      for (std::size_t q = 0; q < j; ++q) dup = dup || out[q] == v;
    } while (dup);
    out[j] = v;
  }
}

template <typename Scalar>
struct RansacScoreValue {
  std::size_t count = 0;
  Scalar cost = std::numeric_limits<Scalar>::infinity();  // sse of inliers, or MSAC cost
};

template <typename Scalar>
bool ransac_better(const RansacScoreValue<Scalar>& a, const RansacScoreValue<Scalar>& b, RansacScore mode) {
  if (mode == RansacScore::msac) return a.cost < b.cost;
  return a.count > b.count || (a.count == b.count && a.cost < b.cost);
}

/// Scores m; returns false as soon as m cannot beat `best` (the partial score is then invalid).
template <typename Problem, typename Model, typename Scalar>
bool ransac_score(const Problem& problem, const Model& m, Scalar t, RansacScore mode,
                  const RansacScoreValue<Scalar>& best, RansacScoreValue<Scalar>& out) {
  const std::size_t n = problem.size();
  const Scalar t2 = t * t;
  std::size_t count = 0;
  Scalar cost = 0;
  if (mode == RansacScore::msac) {
    for (std::size_t i = 0; i < n; ++i) {
      const Scalar r = problem.residual(m, std::uint32_t(i));
      const Scalar r2 = r * r;
      if (r <= t) {
        ++count;
        cost += r2;
      } else {
        cost += t2;  // NaN residuals land here too: an outlier
      }
      if ((i & 31u) == 31u && cost > best.cost) return false;
    }
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      const Scalar r = problem.residual(m, std::uint32_t(i));
      if (r <= t) {
        ++count;
        cost += r * r;
      } else if (count + (n - 1 - i) < best.count) {
        return false;  // even if every remaining item were an inlier, no improvement
      }
    }
  }
  out.count = count;
  out.cost = cost;
  return true;
}

template <typename Problem, typename Model, typename Scalar>
Scalar ransac_collect(const Problem& problem, const Model& m, Scalar t, std::vector<std::uint32_t>& inliers) {
  inliers.clear();
  Scalar sse = 0;
  const std::size_t n = problem.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Scalar r = problem.residual(m, std::uint32_t(i));
    if (r <= t) {
      inliers.push_back(std::uint32_t(i));
      sse += r * r;
    }
  }
  return sse;
}

}  // namespace detail

/// Runs RANSAC on `problem` with the caller's generator (its state advances). `inliers` receives
/// the item ids (0..size()-1, ascending) of the returned model's inliers.
template <typename Problem>
auto run_ransac(const Problem& problem, const RansacParams& params, Rng& rng,
                std::vector<std::uint32_t>& inliers)
    -> RansacResult<typename Problem::Model,
                    std::decay_t<decltype(problem.residual(std::declval<const typename Problem::Model&>(), 0u))>> {
  using Model = typename Problem::Model;
  using Scalar = std::decay_t<decltype(problem.residual(std::declval<const Model&>(), 0u))>;
  constexpr std::size_t s = Problem::sample_size;
  constexpr std::size_t max_models = detail::ransac_max_models<Problem>::value;
  static_assert(s >= 1 && s <= 16, "Problem::sample_size must be in [1, 16]");
  static_assert(max_models >= 1 && max_models <= 8, "Problem::max_models must be in [1, 8]");
  static_assert(std::is_floating_point<Scalar>::value, "Problem::residual must return float or double");

  RansacResult<Model, Scalar> res;
  inliers.clear();
  res.candidates = problem.size();
  if (const char* bad = params.invalid_reason()) {
    res.status = RansacStatus::invalid_params;
    res.reason = bad;
    return res;
  }
  const std::size_t n = problem.size();
  if (n == 0) {
    res.status = RansacStatus::empty_input;
    res.reason = "no data items";
    return res;
  }
  if (n < s) {
    res.status = RansacStatus::too_few_points;
    res.reason = "fewer data items than the minimal sample";
    return res;
  }
  LIDARLOC_ASSERT(n <= std::numeric_limits<std::uint32_t>::max(), "RANSAC problem too large");
  inliers.reserve(n);
  const std::size_t min_inliers = params.min_inliers > 0 ? params.min_inliers : s;
  const Scalar t = Scalar(params.threshold);

  detail::RansacScoreValue<Scalar> best;
  best.count = 0;
  bool have_model = false;
  Model best_model{};
  std::uint32_t sample[s];
  Model hyp[max_models];
  std::uint32_t bound = params.max_iterations;
  res.required_iterations = std::numeric_limits<std::uint32_t>::max();

  std::uint32_t it = 0;
  while (it < bound || it < params.min_iterations) {
    ++it;
    detail::ransac_draw_sample(rng, std::uint32_t(n), s, sample);
    const std::size_t k = problem.fit_sample(sample, hyp);
    LIDARLOC_ASSERT(k <= max_models, "fit_sample returned more models than Problem::max_models");
    if (k == 0) {
      ++res.degenerate_samples;
      continue;
    }
    for (std::size_t h = 0; h < k; ++h) {
      detail::RansacScoreValue<Scalar> sc;
      if (!detail::ransac_score(problem, hyp[h], t, params.score, best, sc)) continue;
      if (have_model && !detail::ransac_better(sc, best, params.score)) continue;
      if (sc.count == 0 && params.score == RansacScore::inlier_count) continue;
      best = sc;
      best_model = hyp[h];
      have_model = true;
      res.required_iterations = detail::ransac_required_iterations(
          double(sc.count) / double(n), s, params.confidence);
      bound = res.required_iterations < params.max_iterations ? res.required_iterations
                                                              : params.max_iterations;
    }
    if (n == s && have_model) break;  // one possible sample: nothing more to draw
  }
  res.iterations = it;

  if (!have_model) {
    res.status = RansacStatus::no_valid_sample;
    res.reason = "every sample was degenerate";
    return res;
  }

  Scalar sse = detail::ransac_collect(problem, best_model, t, inliers);
  if constexpr (detail::ransac_has_refit<Problem>::value) {
    if (params.refit && inliers.size() >= s) {
      Model refined = best_model;
      if (problem.refit(Span<const std::uint32_t>(inliers.data(), inliers.size()), refined)) {
        if (params.recollect_after_refit) {
          const std::size_t before = inliers.size();
          const Scalar sse_r = detail::ransac_collect(problem, refined, t, inliers);
          if (inliers.size() >= min_inliers || inliers.size() >= before) {
            best_model = refined;
            sse = sse_r;
            res.refitted = true;
          } else {
            sse = detail::ransac_collect(problem, best_model, t, inliers);  // revert
          }
        } else {
          // Inliers stay those of the sample model; report the refit's residual over them.
          Scalar sse_r = 0;
          for (const std::uint32_t i : inliers) {
            const Scalar r = problem.residual(refined, i);
            sse_r += r * r;
          }
          best_model = refined;
          sse = sse_r;
          res.refitted = true;
        }
      }
    }
  }

  res.model = best_model;
  res.inlier_count = inliers.size();
  res.rms = inliers.empty() ? Scalar(0) : std::sqrt(sse / Scalar(inliers.size()));
  if (inliers.size() < min_inliers) {
    res.status = RansacStatus::too_few_inliers;
    res.reason = "best consensus is below RansacParams::min_inliers";
    return res;
  }
  res.status = RansacStatus::ok;
  res.reason = "";
  return res;
}

/// The same with a generator seeded from params.seed (deterministic per call).
template <typename Problem>
auto run_ransac(const Problem& problem, const RansacParams& params, std::vector<std::uint32_t>& inliers) {
  Rng rng(params.seed);
  return run_ransac(problem, params, rng, inliers);
}

}  // namespace lidarloc
