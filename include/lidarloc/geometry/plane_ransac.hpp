#pragma once
/// @file
/// RANSAC plane fit over a PointView (+ optional IndexSpan subset): the beacon detector's
/// per-cluster outlier rejection (paper 000 §III-B, threshold 2–3× the sensor's range accuracy)
/// and the flange locator's plane (paper 003 §3.5.3, 0.01 m). Built on estimation/ransac.hpp.
///
/// The finite points are first gathered into the workspace relative to a reference point (the
/// first finite point), so distances are computed on small numbers: a float cloud far from the
/// origin keeps millimetre resolution. Non-finite points are skipped (counted). Samples whose
/// three points are (nearly) collinear or coincident are rejected. The winning plane is refitted
/// by least squares (PCA) on its inliers, whose set is then collected once more.
///
/// Heap: the workspace's buffers and `inliers` grow to the largest input seen, then no
/// allocation. Thread safety: one workspace per thread.

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/estimation/ransac.hpp"
#include "lidarloc/geometry/detail/ransac_fit.hpp"
#include "lidarloc/geometry/detail/point_loop.hpp"
#include "lidarloc/geometry/pca.hpp"
#include "lidarloc/geometry/plane.hpp"

namespace lidarloc {

struct PlaneRansacParams {
  /// threshold: point–plane distance in metres (paper 000: 2–3× range accuracy; paper 003:
  /// 0.01 m). min_inliers 0 means 3.
  RansacParams ransac{};
  /// A sample is degenerate when its angle at the first point is below asin(min_sample_sine).
  double min_sample_sine = 1e-3;
  Eigen3Method eigen_method = Eigen3Method::closed_form;  ///< for the least-squares refit

  const char* first_invalid_field() const {
    if (const char* bad = ransac.first_invalid_field()) return bad;
    if (!(min_sample_sine >= 0.0 && min_sample_sine < 1.0))
      return "PlaneRansacParams::min_sample_sine must be in [0, 1)";
    return nullptr;
  }
  Status validate() const {
    const char* bad = first_invalid_field();
    return bad ? Status(ErrorCode::invalid_argument, bad) : Status::success();
  }
};

template <typename Scalar>
struct PlaneRansacResult : RansacFitReport<Scalar> {
  Plane<Scalar> plane;  ///< in the view's frame; sign arbitrary (see oriented_toward)
};

/// The RANSAC problem over a contiguous array of points (usable directly with run_ransac).
template <typename Scalar>
struct PlaneRansacProblem {
  using Model = Plane<Scalar>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  static constexpr std::size_t sample_size = 3;

  const Vec3* points = nullptr;
  std::size_t count = 0;
  Scalar min_sample_sine = Scalar(1e-3);
  Eigen3Method eigen_method = Eigen3Method::closed_form;

  std::size_t size() const { return count; }
  std::size_t fit_sample(const std::uint32_t* ids, Model* out) const {
    return plane_through_points(points[ids[0]], points[ids[1]], points[ids[2]], out[0], min_sample_sine) ? 1 : 0;
  }
  Scalar residual(const Model& m, std::uint32_t i) const { return std::abs(m.normal.dot(points[i]) + m.offset); }
  bool refit(Span<const std::uint32_t> inliers, Model& m) const {
    MomentAccumulator3<Scalar> acc;
    for (const std::uint32_t i : inliers) acc.add(points[i]);
    const SymmetricEigen3<Scalar> e = symmetric_eigen3(acc.covariance(), eigen_method);
    if (!(e.values[1] > Scalar(0))) return false;  // inliers collinear: keep the sampled plane
    m = Plane<Scalar>::from_point_normal(acc.mean(), e.vectors.col(2));
    return true;
  }
};

/// Buffers reused across calls: the gathered points (relative to `reference`) and their indices.
template <typename Scalar>
struct PlaneRansacWorkspace {
  std::vector<Eigen::Matrix<Scalar, 3, 1>> points;
  std::vector<std::uint32_t> ids;  ///< view index of points[k]
  std::vector<std::uint32_t> local_inliers;
  Eigen::Matrix<Scalar, 3, 1> reference = Eigen::Matrix<Scalar, 3, 1>::Zero();
};

namespace detail {
template <typename Scalar>
PlaneRansacResult<Scalar> plane_ransac_impl(const PointView& view, const std::uint32_t* idx, std::size_t n,
                                            const PlaneRansacParams& params, Rng& rng,
                                            PlaneRansacWorkspace<Scalar>& ws,
                                            std::vector<std::uint32_t>& inliers) {
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  PlaneRansacResult<Scalar> out;
  inliers.clear();
  if (const char* bad = params.first_invalid_field()) {
    out.status = RansacStatus::invalid_params;
    out.reason = bad;
    return out;
  }
  ws.points.clear();
  ws.ids.clear();
  ws.points.reserve(n);
  ws.ids.reserve(n);
  bool first = true;
  out.n_skipped = for_each_finite_point<Scalar>(view, idx, n, [&](const Vec3& p, std::uint32_t i) {
    if (first) {
      ws.reference = p;
      first = false;
    }
    ws.points.push_back(p - ws.reference);
    ws.ids.push_back(i);
  });
  out.candidates = ws.points.size();
  if (ws.points.empty()) {
    out.status = RansacStatus::empty_input;
    out.reason = out.n_skipped > 0 ? "every point is non-finite" : "no points";
    return out;
  }
  PlaneRansacProblem<Scalar> problem;
  problem.points = ws.points.data();
  problem.count = ws.points.size();
  problem.min_sample_sine = Scalar(params.min_sample_sine);
  problem.eigen_method = params.eigen_method;
  const auto r = run_ransac(problem, params.ransac, rng, ws.local_inliers);
  geometry_detail::take_ransac_outcome(r, "the points are collinear or coincident", ws.local_inliers, ws.ids, out,
                                       inliers);
  // Local plane n·q + d_l = 0 with q = p − ref  ⇒  n·p + (d_l − n·ref) = 0.
  out.plane.normal = r.model.normal;
  out.plane.offset = r.model.offset - r.model.normal.dot(ws.reference);
  return out;
}
}  // namespace detail

/// RANSAC plane over all points of the view, with a caller generator. `inliers` gets the view
/// indices (ascending within the view order) of the inliers of the returned plane.
template <typename Scalar = float>
PlaneRansacResult<Scalar> fit_plane_ransac(const PointView& view, const PlaneRansacParams& params, Rng& rng,
                                           PlaneRansacWorkspace<Scalar>& ws, std::vector<std::uint32_t>& inliers) {
  return detail::plane_ransac_impl<Scalar>(view, nullptr, view.size(), params, rng, ws, inliers);
}

/// RANSAC plane over the points `subset` of the view (an empty subset gives empty_input);
/// `inliers` gets view indices in subset order.
template <typename Scalar = float>
PlaneRansacResult<Scalar> fit_plane_ransac(const PointView& view, IndexSpan subset, const PlaneRansacParams& params,
                                           Rng& rng, PlaneRansacWorkspace<Scalar>& ws,
                                           std::vector<std::uint32_t>& inliers) {
  return detail::plane_ransac_impl<Scalar>(view, subset.data(), subset.size(), params, rng, ws, inliers);
}

/// Deterministic per call: the generator is seeded from params.ransac.seed.
template <typename Scalar = float>
PlaneRansacResult<Scalar> fit_plane_ransac(const PointView& view, const PlaneRansacParams& params,
                                           PlaneRansacWorkspace<Scalar>& ws, std::vector<std::uint32_t>& inliers) {
  Rng rng(params.ransac.seed);
  return detail::plane_ransac_impl<Scalar>(view, nullptr, view.size(), params, rng, ws, inliers);
}

template <typename Scalar = float>
PlaneRansacResult<Scalar> fit_plane_ransac(const PointView& view, IndexSpan subset, const PlaneRansacParams& params,
                                           PlaneRansacWorkspace<Scalar>& ws, std::vector<std::uint32_t>& inliers) {
  Rng rng(params.ransac.seed);
  return detail::plane_ransac_impl<Scalar>(view, subset.data(), subset.size(), params, rng, ws, inliers);
}

}  // namespace lidarloc
