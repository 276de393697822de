#pragma once
/// @file
/// RANSAC 2D line (2-point samples, residual = orthogonal distance, total-least-squares refit on
/// the inliers, inliers collected once more). Built on estimation/ransac.hpp; the problem type
/// is public for use with run_ransac directly.
///
/// Heap: workspace buffers and `inliers` grow to the largest input, then no allocation.
/// Thread safety: one workspace per thread.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/result.hpp"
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

template <typename Scalar>
struct LineRansacWorkspace {
  std::vector<Eigen::Matrix<Scalar, 2, 1>> points;  ///< finite points − reference
  std::vector<std::uint32_t> ids;
  std::vector<std::uint32_t> local_inliers;
};

/// RANSAC line over points[subset[k]] (all points when `subset` is null); `inliers` gets indices
/// into `points`. Threshold: params.threshold (m). Seeded from params.seed.
template <typename Scalar>
LineRansacResult<Scalar> fit_line_ransac(Span<const Eigen::Matrix<Scalar, 2, 1>> points, const IndexSpan* subset,
                                         const RansacParams& params, LineRansacWorkspace<Scalar>& ws,
                                         std::vector<std::uint32_t>& inliers) {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  LineRansacResult<Scalar> out;
  inliers.clear();
  if (const char* bad = params.first_invalid_field()) {
    out.status = RansacStatus::invalid_params;
    out.reason = bad;
    return out;
  }
  const std::size_t n = subset ? subset->size() : points.size();
  Vec2 ref = Vec2::Zero();
  out.n_skipped = geometry_detail::gather_finite_relative(points, subset ? subset->data() : nullptr, n, ws.points,
                                                          ws.ids, ref);
  out.candidates = ws.points.size();
  if (ws.points.empty()) {
    out.reason = out.n_skipped > 0 ? "every point is non-finite" : "no points";
    return out;
  }
  Line2RansacProblem<Scalar> problem;
  problem.points = ws.points.data();
  problem.count = ws.points.size();
  Rng rng(params.seed);
  const auto r = run_ransac(problem, params, rng, ws.local_inliers);
  geometry_detail::take_ransac_outcome(r, "all points coincide", ws.local_inliers, ws.ids, out, inliers);
  // n·(p − ref) + c = 0  ⇒  n·p + (c − n·ref) = 0.
  out.line.normal = r.model.normal;
  out.line.offset = r.model.offset - r.model.normal.dot(ref);
  return out;
}

template <typename Scalar>
LineRansacResult<Scalar> fit_line_ransac(Span<const Eigen::Matrix<Scalar, 2, 1>> points, const RansacParams& params,
                                         LineRansacWorkspace<Scalar>& ws, std::vector<std::uint32_t>& inliers) {
  return fit_line_ransac(points, static_cast<const IndexSpan*>(nullptr), params, ws, inliers);
}

template <typename Scalar>
LineRansacResult<Scalar> fit_line_ransac(Span<const Eigen::Matrix<Scalar, 2, 1>> points, IndexSpan subset,
                                         const RansacParams& params, LineRansacWorkspace<Scalar>& ws,
                                         std::vector<std::uint32_t>& inliers) {
  return fit_line_ransac(points, &subset, params, ws, inliers);
}

}  // namespace lidarloc
