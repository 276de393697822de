#pragma once
/// @file
/// RANSAC 2D line (2-point samples, residual = orthogonal distance, total-least-squares refit on
/// the inliers, inliers collected once more). Built on estimation/ransac.hpp; the problem type
/// is public for use with run_ransac directly.
///
/// Heap: the object's buffers grow to the largest input, then no allocation.
/// Thread safety: one object per thread.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/estimation/ransac.hpp"
#include "lidarloc/geometry/detail/ransac_fit.hpp"
#include "lidarloc/geometry/line.hpp"

namespace lidarloc {

template <typename Scalar>
struct Line2RansacProblem {
  using Model = Line2<Scalar>;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  static constexpr std::size_t sample_size = 2;

  const Vec2* points = nullptr;
  std::size_t count = 0;

  std::size_t size() const { return count; }
  std::size_t fit_sample(const std::uint32_t* ids, Model* out) const {
    return line_through_points(points[ids[0]], points[ids[1]], out[0]) ? 1 : 0;
  }
  Scalar residual(const Model& m, std::uint32_t i) const { return std::abs(m.signed_distance(points[i])); }
  bool refit(Span<const std::uint32_t> inliers, Model& m) const {
    const auto r = fit_line_2d(Span<const Vec2>(points, count), inliers);
    if (!r.ok()) return false;
    m = r.line;
    return true;
  }
};

template <typename Scalar>
struct LineRansacResult : RansacFitReport<Scalar> {
  Line2<Scalar> line;
};

/// RANSAC 2D line: parameters at construction (RansacParams: threshold in metres), `fit` per point
/// set (seeded from params.seed: deterministic), the inliers (indices into the points) in
/// `inliers()` until the next fit.
template <typename Scalar>
class LineRansac : public geometry_detail::RansacFitterBase<RansacParams, Eigen::Matrix<Scalar, 2, 1>> {
  using Base = geometry_detail::RansacFitterBase<RansacParams, Eigen::Matrix<Scalar, 2, 1>>;

 public:
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;

  explicit LineRansac(const RansacParams& params = {}) : Base(params) {}

  LineRansacResult<Scalar> fit(Span<const Vec2> points) { return run(points, nullptr, points.size()); }
  /// The same over points[subset[k]].
  LineRansacResult<Scalar> fit(Span<const Vec2> points, IndexSpan subset) {
    return run(points, subset.data(), subset.size());
  }

 private:
  using Base::params_, Base::points_, Base::ids_, Base::local_inliers_, Base::inliers_;

  LineRansacResult<Scalar> run(Span<const Vec2> points, const std::uint32_t* idx, std::size_t n) {
    LineRansacResult<Scalar> out;
    if (this->refuse(out)) return out;
    Vec2 ref = Vec2::Zero();
    out.n_skipped = geometry_detail::gather_finite_relative(points, idx, n, points_, ids_, ref);
    out.candidates = points_.size();
    if (points_.empty()) {
      out.reason = out.n_skipped > 0 ? "every point is non-finite" : "no points";
      return out;
    }
    Line2RansacProblem<Scalar> problem;
    problem.points = points_.data();
    problem.count = points_.size();
    Rng rng(params_.seed);
    const auto r = run_ransac(problem, params_, rng, local_inliers_);
    geometry_detail::take_ransac_outcome(r, "all points coincide", local_inliers_, ids_, out, inliers_);
    // n·(p − ref) + c = 0  ⇒  n·p + (c − n·ref) = 0.
    out.line.normal = r.model.normal;
    out.line.offset = r.model.offset - r.model.normal.dot(ref);
    return out;
  }

};

using LineRansacf = LineRansac<float>;
using LineRansacd = LineRansac<double>;

}  // namespace lidarloc
