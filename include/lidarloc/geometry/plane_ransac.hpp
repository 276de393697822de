#pragma once
/// @file
/// PlaneRansac — RANSAC plane fit over a PointView (+ optional IndexSpan subset): the beacon detector's
/// per-cluster outlier rejection (Reflective Fiducials §III-B, threshold 2–3× the sensor's range
/// accuracy) and the flange locator's plane (Flange Interface §3.5.3, 0.01 m). Built on
/// estimation/ransac.hpp.
///
/// The finite points are first gathered into the object's buffers relative to a reference point (the
/// first finite point), so distances are computed on small numbers: a float cloud far from the
/// origin keeps millimetre resolution. Non-finite points are skipped (counted). Samples whose
/// three points are (nearly) collinear or coincident are rejected. The winning plane is refitted
/// by least squares (PCA) on its inliers, whose set is then collected once more.
///
/// Heap: the object's buffers grow to the largest input seen, then no allocation.
/// Thread safety: one object per thread.
/// Reference (Reflective Fiducials): "Reflective Fiducials for Localization With 3D Light Detection
///   and Ranging Scanners".
/// Reference (Flange Interface): "Robust Localization of Flange Interface for LNG Tanker Loading
///   and Unloading Under Variable Illumination: a Fusion Approach of Monocular Vision and LiDAR".

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/estimation/ransac.hpp"
#include "lidarloc/geometry/detail/ransac_fit.hpp"
#include "lidarloc/geometry/detail/point_loop.hpp"
#include "lidarloc/geometry/pca.hpp"
#include "lidarloc/geometry/plane.hpp"

namespace lidarloc {

struct PlaneRansacParams {
  /// threshold: point–plane distance in metres (Reflective Fiducials: 2–3× range accuracy; Flange
  /// Interface: 0.01 m). min_inliers 0 means 3.
  RansacParams ransac{};
  /// A sample is degenerate when its angle at the first point is below asin(min_sample_sine).
  double min_sample_sine = 1e-3;
  Eigen3Method eigen_method = Eigen3Method::closed_form;  ///< for the least-squares refit

  const char* invalid_reason() const {
    if (const char* bad = ransac.invalid_reason()) return bad;
    if (!(min_sample_sine >= 0.0 && min_sample_sine < 1.0))
      return "PlaneRansacParams.min_sample_sine must be in [0, 1)";
    return nullptr;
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

/// RANSAC plane over a view: parameters at construction, `fit` per point set, the inliers of the
/// returned plane in `inliers()` until the next fit. Scalar is the precision of the gathered
/// points and of every residual.
template <typename Scalar>
class PlaneRansac : public geometry_detail::RansacFitterBase<PlaneRansacParams, Eigen::Matrix<Scalar, 3, 1>> {
  using Base = geometry_detail::RansacFitterBase<PlaneRansacParams, Eigen::Matrix<Scalar, 3, 1>>;

 public:
  explicit PlaneRansac(const PlaneRansacParams& params = {}) : Base(params) {}

  /// The plane of all points of the view; the generator is seeded from params.ransac.seed, so
  /// the same input gives the same answer on every call.
  PlaneRansacResult<Scalar> fit(const PointView& view) {
    Rng rng(params_.ransac.seed);
    return run(view, nullptr, view.size(), rng);
  }
  /// The same over the points `subset` of the view (an empty subset gives empty_input).
  PlaneRansacResult<Scalar> fit(const PointView& view, IndexSpan subset) {
    Rng rng(params_.ransac.seed);
    return run(view, subset.data(), subset.size(), rng);
  }
  /// With the caller's generator (its state advances: successive fits draw different samples).
  PlaneRansacResult<Scalar> fit(const PointView& view, Rng& rng) { return run(view, nullptr, view.size(), rng); }
  PlaneRansacResult<Scalar> fit(const PointView& view, IndexSpan subset, Rng& rng) {
    return run(view, subset.data(), subset.size(), rng);
  }

 private:
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Base::params_, Base::points_, Base::ids_, Base::local_inliers_, Base::inliers_;

  PlaneRansacResult<Scalar> run(const PointView& view, const std::uint32_t* idx, std::size_t n, Rng& rng) {
    PlaneRansacResult<Scalar> out;
    if (this->refuse(out)) return out;
    points_.clear();
    ids_.clear();
    points_.reserve(n);
    ids_.reserve(n);
    bool first = true;
    out.n_skipped = detail::for_each_finite_point<Scalar>(view, idx, n, [&](const Vec3& p, std::uint32_t i) {
      if (first) {
        reference_ = p;
        first = false;
      }
      points_.push_back(p - reference_);
      ids_.push_back(i);
    });
    out.candidates = points_.size();
    if (points_.empty()) {
      out.status = RansacStatus::empty_input;
      out.reason = out.n_skipped > 0 ? "every point is non-finite" : "no points";
      return out;
    }
    PlaneRansacProblem<Scalar> problem;
    problem.points = points_.data();
    problem.count = points_.size();
    problem.min_sample_sine = Scalar(params_.min_sample_sine);
    problem.eigen_method = params_.eigen_method;
    const auto r = run_ransac(problem, params_.ransac, rng, local_inliers_);
    geometry_detail::take_ransac_outcome(r, "the points are collinear or coincident", local_inliers_, ids_, out,
                                         inliers_);
    // Local plane n·q + d_l = 0 with q = p − ref  ⇒  n·p + (d_l − n·ref) = 0.
    out.plane.normal = r.model.normal;
    out.plane.offset = r.model.offset - r.model.normal.dot(reference_);
    return out;
  }

  Vec3 reference_ = Vec3::Zero();
};

using PlaneRansacf = PlaneRansac<float>;
using PlaneRansacd = PlaneRansac<double>;

}  // namespace lidarloc
