#pragma once
/// @file
/// RANSAC circles in 2D, with outliers: free radius (3-point samples → circumcircle) or known
/// radius (2-point samples → the two circles of radius R through them; paper 003 §3.5.4 fits the
/// flange rim with its physical radius). The consensus is refined by the geometric fit
/// (fit_circle_geometric) or the known-radius fit (fit_circle_fixed_radius) on the inliers, whose
/// set is then collected once more. Built on estimation/ransac.hpp.
///
/// Heap: workspace buffers and `inliers` grow to the largest input, then no allocation.
/// Thread safety: one workspace per thread.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/result.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/estimation/ransac.hpp"
#include "lidarloc/geometry/detail/ransac_fit.hpp"
#include "lidarloc/geometry/circle.hpp"

namespace lidarloc {

/// Free-radius circle problem over contiguous points (3-point samples).
template <typename Scalar>
struct CircleRansacProblem {
  using Model = Circle2<Scalar>;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  static constexpr std::size_t sample_size = 3;

  const Vec2* points = nullptr;
  std::size_t count = 0;
  Scalar min_radius = 0;                                        ///< hypotheses outside are degenerate
  Scalar max_radius = std::numeric_limits<Scalar>::infinity();
  CircleFitParams refine{};

  std::size_t size() const { return count; }
  std::size_t fit_sample(const std::uint32_t* ids, Model* out) const {
    if (!circle_through_points(points[ids[0]], points[ids[1]], points[ids[2]], out[0])) return 0;
    return out[0].radius >= min_radius && out[0].radius <= max_radius ? 1 : 0;
  }
  Scalar residual(const Model& m, std::uint32_t i) const { return std::abs((points[i] - m.center).norm() - m.radius); }
  bool refit(Span<const std::uint32_t> inliers, Model& m) const {
    const auto r = fit_circle_geometric(Span<const Vec2>(points, count), inliers, refine);
    if (r.status != FitStatus::ok && r.status != FitStatus::not_converged) return false;
    if (!(r.circle.radius >= min_radius && r.circle.radius <= max_radius)) return false;
    m = r.circle;
    return true;
  }
};

/// Known-radius circle problem over contiguous points (2-point samples, up to 2 hypotheses).
template <typename Scalar>
struct FixedRadiusCircleRansacProblem {
  using Model = Circle2<Scalar>;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  static constexpr std::size_t sample_size = 2;
  static constexpr std::size_t max_models = 2;

  const Vec2* points = nullptr;
  std::size_t count = 0;
  Scalar radius = 1;
  CircleFitParams refine{};

  std::size_t size() const { return count; }
  std::size_t fit_sample(const std::uint32_t* ids, Model* out) const {
    return circles_through_two_points(points[ids[0]], points[ids[1]], radius, out);
  }
  Scalar residual(const Model& m, std::uint32_t i) const { return std::abs((points[i] - m.center).norm() - m.radius); }
  bool refit(Span<const std::uint32_t> inliers, Model& m) const {
    const Vec2 seed = m.center;  // keeps the side of the arc the consensus chose
    const auto r = fit_circle_fixed_radius(Span<const Vec2>(points, count), inliers, radius, refine, &seed);
    if (r.status != FitStatus::ok && r.status != FitStatus::not_converged) return false;
    m = r.circle;
    return true;
  }
};

struct CircleRansacParams {
  /// threshold: |‖p − c‖ − r| in metres. min_inliers 0 means the sample size.
  RansacParams ransac{};
  double known_radius = 0.0;  ///< > 0: fit circles of this radius (m); 0: free radius
  double min_radius = 0.0;    ///< free radius: hypotheses with r outside [min, max] are rejected
  double max_radius = std::numeric_limits<double>::infinity();
  CircleFitParams refine{};   ///< for the least-squares refit on the inliers

  const char* first_invalid_field() const {
    if (const char* bad = ransac.first_invalid_field()) return bad;
    if (!(known_radius >= 0.0) || !std::isfinite(known_radius)) return "CircleRansacParams::known_radius must be >= 0";
    if (!(min_radius >= 0.0) || !(max_radius >= min_radius)) return "CircleRansacParams::min_radius/max_radius: need 0 <= min <= max";
    return refine.first_invalid_field();
  }
  Status validate() const {
    const char* bad = first_invalid_field();
    return bad ? Status(ErrorCode::invalid_argument, bad) : Status::success();
  }
};

template <typename Scalar>
struct CircleRansacResult : RansacFitReport<Scalar> {
  Circle2<Scalar> circle;
};

template <typename Scalar>
struct CircleRansacWorkspace {
  std::vector<Eigen::Matrix<Scalar, 2, 1>> points;  ///< finite points − reference
  std::vector<std::uint32_t> ids;                   ///< caller index of points[k]
  std::vector<std::uint32_t> local_inliers;
  Eigen::Matrix<Scalar, 2, 1> reference = Eigen::Matrix<Scalar, 2, 1>::Zero();
};

namespace detail {
template <typename Scalar, typename Problem>
void circle_ransac_run(const Problem& problem, const CircleRansacParams& params, Rng& rng,
                       CircleRansacWorkspace<Scalar>& ws, std::vector<std::uint32_t>& inliers,
                       CircleRansacResult<Scalar>& out) {
  const auto r = run_ransac(problem, params.ransac, rng, ws.local_inliers);
  geometry_detail::take_ransac_outcome(r, nullptr, ws.local_inliers, ws.ids, out, inliers);
  out.circle = r.model;
  out.circle.center += ws.reference;
}

template <typename Scalar>
CircleRansacResult<Scalar> circle_ransac_impl(Span<const Eigen::Matrix<Scalar, 2, 1>> points,
                                              const std::uint32_t* idx, std::size_t n,
                                              const CircleRansacParams& params, Rng& rng,
                                              CircleRansacWorkspace<Scalar>& ws,
                                              std::vector<std::uint32_t>& inliers) {
  CircleRansacResult<Scalar> out;
  inliers.clear();
  if (const char* bad = params.first_invalid_field()) {
    out.status = RansacStatus::invalid_params;
    out.reason = bad;
    return out;
  }
  out.n_skipped = geometry_detail::gather_finite_relative(points, idx, n, ws.points, ws.ids, ws.reference);
  out.candidates = ws.points.size();
  if (ws.points.empty()) {
    out.reason = out.n_skipped > 0 ? "every point is non-finite" : "no points";
    return out;
  }
  inliers.reserve(ws.points.size());
  if (params.known_radius > 0.0) {
    FixedRadiusCircleRansacProblem<Scalar> problem;
    problem.points = ws.points.data();
    problem.count = ws.points.size();
    problem.radius = Scalar(params.known_radius);
    problem.refine = params.refine;
    circle_ransac_run(problem, params, rng, ws, inliers, out);
  } else {
    CircleRansacProblem<Scalar> problem;
    problem.points = ws.points.data();
    problem.count = ws.points.size();
    problem.min_radius = Scalar(params.min_radius);
    problem.max_radius = std::isfinite(params.max_radius) ? Scalar(params.max_radius)
                                                          : std::numeric_limits<Scalar>::infinity();
    problem.refine = params.refine;
    circle_ransac_run(problem, params, rng, ws, inliers, out);
  }
  return out;
}
}  // namespace detail

/// RANSAC circle over all points; `inliers` gets indices into `points`. Seeded from
/// params.ransac.seed (deterministic per call).
template <typename Scalar>
CircleRansacResult<Scalar> fit_circle_ransac(Span<const Eigen::Matrix<Scalar, 2, 1>> points,
                                             const CircleRansacParams& params, CircleRansacWorkspace<Scalar>& ws,
                                             std::vector<std::uint32_t>& inliers) {
  Rng rng(params.ransac.seed);
  return detail::circle_ransac_impl(points, nullptr, points.size(), params, rng, ws, inliers);
}

/// The same over points[subset[k]]; `inliers` gets indices into `points`.
template <typename Scalar>
CircleRansacResult<Scalar> fit_circle_ransac(Span<const Eigen::Matrix<Scalar, 2, 1>> points, IndexSpan subset,
                                             const CircleRansacParams& params, CircleRansacWorkspace<Scalar>& ws,
                                             std::vector<std::uint32_t>& inliers) {
  Rng rng(params.ransac.seed);
  return detail::circle_ransac_impl(points, subset.data(), subset.size(), params, rng, ws, inliers);
}

/// With the caller's generator (its state advances).
template <typename Scalar>
CircleRansacResult<Scalar> fit_circle_ransac(Span<const Eigen::Matrix<Scalar, 2, 1>> points, IndexSpan subset,
                                             const CircleRansacParams& params, Rng& rng,
                                             CircleRansacWorkspace<Scalar>& ws, std::vector<std::uint32_t>& inliers) {
  return detail::circle_ransac_impl(points, subset.data(), subset.size(), params, rng, ws, inliers);
}

}  // namespace lidarloc
