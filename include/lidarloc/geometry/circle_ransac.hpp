#pragma once
/// @file
/// RANSAC circles in 2D, with outliers: free radius (3-point samples → circumcircle) or known
/// radius (2-point samples → the two circles of radius R through them; Flange Interface §3.5.4 fits
/// the flange rim with its physical radius). The consensus is refined by the geometric fit
/// (fit_circle_geometric) or the known-radius fit (fit_circle_fixed_radius) on the inliers, whose
/// set is then collected once more. Built on estimation/ransac.hpp.
///
/// Heap: the object's buffers grow to the largest input, then no allocation.
/// Thread safety: one object per thread.
/// Reference (Flange Interface): "Robust Localization of Flange Interface for LNG Tanker Loading
///   and Unloading Under Variable Illumination: a Fusion Approach of Monocular Vision and LiDAR".

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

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

  const char* invalid_reason() const {
    if (const char* bad = ransac.invalid_reason()) return bad;
    if (!(known_radius >= 0.0) || !std::isfinite(known_radius)) return "CircleRansacParams.known_radius must be >= 0";
    if (!(min_radius >= 0.0) || !(max_radius >= min_radius)) return "CircleRansacParams.min_radius/max_radius: need 0 <= min <= max";
    return refine.invalid_reason();
  }
};

template <typename Scalar>
struct CircleRansacResult : RansacFitReport<Scalar> {
  Circle2<Scalar> circle;
};

/// RANSAC circle over 2D points: parameters at construction, `fit` per point set, the inliers of
/// the returned circle (indices into the points) in `inliers()` until the next fit.
template <typename Scalar>
class CircleRansac : public geometry_detail::RansacFitterBase<CircleRansacParams, Eigen::Matrix<Scalar, 2, 1>> {
  using Base = geometry_detail::RansacFitterBase<CircleRansacParams, Eigen::Matrix<Scalar, 2, 1>>;

 public:
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;

  explicit CircleRansac(const CircleRansacParams& params = {}) : Base(params) {}

  /// The circle of all points; the generator is seeded from params.ransac.seed (deterministic).
  CircleRansacResult<Scalar> fit(Span<const Vec2> points) {
    Rng rng(params_.ransac.seed);
    return run(points, nullptr, points.size(), rng);
  }
  /// The same over points[subset[k]].
  CircleRansacResult<Scalar> fit(Span<const Vec2> points, IndexSpan subset) {
    Rng rng(params_.ransac.seed);
    return run(points, subset.data(), subset.size(), rng);
  }
  /// With the caller's generator (its state advances).
  CircleRansacResult<Scalar> fit(Span<const Vec2> points, IndexSpan subset, Rng& rng) {
    return run(points, subset.data(), subset.size(), rng);
  }

 private:
  using Base::params_, Base::points_, Base::ids_, Base::local_inliers_, Base::inliers_;

  template <typename Problem>
  void run_problem(const Problem& problem, Rng& rng, CircleRansacResult<Scalar>& out) {
    const auto r = run_ransac(problem, params_.ransac, rng, local_inliers_);
    geometry_detail::take_ransac_outcome(r, nullptr, local_inliers_, ids_, out, inliers_);
    out.circle = r.model;
    out.circle.center += reference_;
  }

  CircleRansacResult<Scalar> run(Span<const Vec2> points, const std::uint32_t* idx, std::size_t n, Rng& rng) {
    CircleRansacResult<Scalar> out;
    if (this->refuse(out)) return out;
    out.n_skipped = geometry_detail::gather_finite_relative(points, idx, n, points_, ids_, reference_);
    out.candidates = points_.size();
    if (points_.empty()) {
      out.reason = out.n_skipped > 0 ? "every point is non-finite" : "no points";
      return out;
    }
    inliers_.reserve(points_.size());
    if (params_.known_radius > 0.0) {
      FixedRadiusCircleRansacProblem<Scalar> problem;
      problem.points = points_.data();
      problem.count = points_.size();
      problem.radius = Scalar(params_.known_radius);
      problem.refine = params_.refine;
      run_problem(problem, rng, out);
    } else {
      CircleRansacProblem<Scalar> problem;
      problem.points = points_.data();
      problem.count = points_.size();
      problem.min_radius = Scalar(params_.min_radius);
      problem.max_radius = std::isfinite(params_.max_radius) ? Scalar(params_.max_radius)
                                                             : std::numeric_limits<Scalar>::infinity();
      problem.refine = params_.refine;
      run_problem(problem, rng, out);
    }
    return out;
  }

  Vec2 reference_ = Vec2::Zero();
};

using CircleRansacf = CircleRansac<float>;
using CircleRansacd = CircleRansac<double>;

}  // namespace lidarloc
