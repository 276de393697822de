#pragma once
/// @file
/// PCA of 3D points: centroid, covariance and its eigen-decomposition (λ1 ≥ λ2 ≥ λ3, v1 v2 v3).
///
/// The beacon detector (Reflective Fiducials, §III-B) computes, per cluster, the centroid c = (1/n)
/// Σ x_k, the covariance P = (1/n) Σ (x_k − c)(x_k − c)ᵀ and its eigen-decomposition; v3 (least
/// variance) is the least-squares plane normal, λ1, λ2, λ3 feed the planarity tests. `compute_pca`
/// does exactly that, with 1/n by default and 1/(n − 1) on request.
///
/// Precision: the sums are accumulated about a reference point (the first finite point), not
/// about the origin, so a cluster 10 km from the origin keeps its sub-millimetre covariance in
/// float: only differences of nearby points are squared. Non-finite points (NaN returns of
/// organised clouds) are skipped and counted, never folded into the sums.
/// Heap: none. Thread safety: pure functions; MomentAccumulator3 is a value type.
/// Reference (Reflective Fiducials): "Reflective Fiducials for Localization With 3D Light Detection
///   and Ranging Scanners".

#include <cstddef>
#include <cstdint>

#include <Eigen/Core>

#include "lidarloc/core/enum.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/geometry/detail/point_loop.hpp"
#include "lidarloc/geometry/fit_status.hpp"
#include "lidarloc/geometry/symmetric_eigen.hpp"

namespace lidarloc {

/// The covariance's divisor: population (1/n, as in Reflective Fiducials eq. (6); λ3 is then the
/// mean squared plane distance) or sample (1/(n − 1), the unbiased estimate).
#define LIDARLOC_COVARIANCE_NORMALIZATION(X) X(population) X(sample)
LIDARLOC_ENUM(CovarianceNormalization, std::uint8_t, LIDARLOC_COVARIANCE_NORMALIZATION)

struct PcaParams {
  CovarianceNormalization normalization = CovarianceNormalization::population;
  Eigen3Method eigen_method = Eigen3Method::closed_form;
  /// Fewer finite points than this → FitStatus::too_few_points (≥ 1; 3 spans a plane).
  std::size_t min_points = 3;

  /// nullptr when every field is valid, else static text naming the first bad field.
  const char* invalid_reason() const {
    if (min_points < 1) return "PcaParams.min_points must be >= 1";
    if (normalization == CovarianceNormalization::sample && min_points < 2)
      return "PcaParams.min_points must be >= 2 with the 1/(n-1) normalization";
    return nullptr;
  }
};

template <typename Scalar>
struct PcaResult {
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Mat3 = Eigen::Matrix<Scalar, 3, 3>;

  FitStatus status = FitStatus::empty_input;
  const char* reason = "no points";
  std::size_t n_used = 0;     ///< finite points in the sums
  std::size_t n_skipped = 0;  ///< non-finite points ignored
  Vec3 centroid = Vec3::Zero();        ///< valid when n_used ≥ 1
  Mat3 covariance = Mat3::Zero();      ///< valid when n_used ≥ 1 (≥ 2 for 1/(n − 1))
  Vec3 eigenvalues = Vec3::Zero();     ///< λ1 ≥ λ2 ≥ λ3, valid with covariance
  Mat3 eigenvectors = Mat3::Identity();  ///< columns v1 v2 v3, orthonormal, right-handed

  bool ok() const { return status == FitStatus::ok; }
  /// v3: the least-squares plane normal (sign arbitrary; see orient_toward in plane.hpp).
  Vec3 normal() const { return eigenvectors.col(2); }
  /// v1: the direction of largest spread (a line's direction).
  Vec3 major_axis() const { return eigenvectors.col(0); }
  /// Surface variation λ3 / (λ1 + λ2 + λ3) ∈ [0, 1/3]; 0 when all eigenvalues are 0.
  Scalar surface_variation() const {
    const Scalar sum = eigenvalues.sum();
    return sum > Scalar(0) ? eigenvalues[2] / sum : Scalar(0);
  }
};

/// Running first and second moments of 3D points about a reference point (the first point
/// added). Adding is one subtraction and nine multiply-adds; merging is not supported (the
/// references would differ). Heap: none.
template <typename Scalar>
class MomentAccumulator3 {
 public:
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  using Mat3 = Eigen::Matrix<Scalar, 3, 3>;

  void reset() { *this = MomentAccumulator3(); }

  void add(const Vec3& p) {
    if (n_ == 0) ref_ = p;
    const Vec3 d = p - ref_;
    ++n_;
    sx_ += d.x(); sy_ += d.y(); sz_ += d.z();
    sxx_ += d.x() * d.x(); sxy_ += d.x() * d.y(); sxz_ += d.x() * d.z();
    syy_ += d.y() * d.y(); syz_ += d.y() * d.z(); szz_ += d.z() * d.z();
  }

  /// Sets the state from sums about `ref` (Σd, Σ d dᵀ upper triangle, d = p − ref) — for loops
  /// that keep the sums in registers (stores through `this` could alias the point data).
  void set_sums(const Vec3& ref, std::size_t n, const Scalar (&s1)[3], const Scalar (&s2)[6]) {
    ref_ = ref;
    n_ = n;
    sx_ = s1[0]; sy_ = s1[1]; sz_ = s1[2];
    sxx_ = s2[0]; sxy_ = s2[1]; sxz_ = s2[2]; syy_ = s2[3]; syz_ = s2[4]; szz_ = s2[5];
  }

  std::size_t count() const { return n_; }
  /// Mean of the points added (zero when none).
  Vec3 mean() const {
    if (n_ == 0) return Vec3::Zero();
    return ref_ + Vec3(sx_, sy_, sz_) / Scalar(n_);
  }
  /// Σ (p − mean)(p − mean)ᵀ divided by n or n − 1 (zero when that is < 1).
  Mat3 covariance(CovarianceNormalization norm = CovarianceNormalization::population) const {
    const Scalar denom = norm == CovarianceNormalization::population ? Scalar(n_) : Scalar(n_) - 1;
    if (n_ == 0 || !(denom > Scalar(0))) return Mat3::Zero();
    const Scalar inv_n = Scalar(1) / Scalar(n_);
    const Scalar mx = sx_ * inv_n, my = sy_ * inv_n, mz = sz_ * inv_n;
    const Scalar inv_d = Scalar(1) / denom;
    // Σ(d − m)(d − m)ᵀ = Σ d dᵀ − n m mᵀ, exact algebra; d is small, so little cancellation.
    Mat3 c;
    c(0, 0) = (sxx_ - sx_ * mx) * inv_d;
    c(0, 1) = (sxy_ - sx_ * my) * inv_d;
    c(0, 2) = (sxz_ - sx_ * mz) * inv_d;
    c(1, 1) = (syy_ - sy_ * my) * inv_d;
    c(1, 2) = (syz_ - sy_ * mz) * inv_d;
    c(2, 2) = (szz_ - sz_ * mz) * inv_d;
    // Rounding may leave a tiny negative variance for identical points: clamp.
    for (int i = 0; i < 3; ++i) c(i, i) = c(i, i) < Scalar(0) ? Scalar(0) : c(i, i);
    c(1, 0) = c(0, 1);
    c(2, 0) = c(0, 2);
    c(2, 1) = c(1, 2);
    return c;
  }

 private:
  Vec3 ref_ = Vec3::Zero();
  std::size_t n_ = 0;
  Scalar sx_ = 0, sy_ = 0, sz_ = 0;
  Scalar sxx_ = 0, sxy_ = 0, sxz_ = 0, syy_ = 0, syz_ = 0, szz_ = 0;
};

namespace detail {

template <typename Scalar>
PcaResult<Scalar> pca_finish(const MomentAccumulator3<Scalar>& acc, std::size_t skipped,
                             const PcaParams& params) {
  PcaResult<Scalar> r;
  r.n_skipped = skipped;
  if (const char* bad = params.invalid_reason()) {
    r.status = FitStatus::invalid_params;
    r.reason = bad;
    return r;
  }
  r.n_used = acc.count();
  if (r.n_used == 0) {
    r.status = FitStatus::empty_input;
    r.reason = skipped > 0 ? "every point is non-finite" : "no points";
    return r;
  }
  r.centroid = acc.mean();
  r.covariance = acc.covariance(params.normalization);
  const SymmetricEigen3<Scalar> e = symmetric_eigen3(r.covariance, params.eigen_method);
  r.eigenvalues = e.values;
  r.eigenvectors = e.vectors;
  if (r.n_used < params.min_points ||
      (params.normalization == CovarianceNormalization::sample && r.n_used < 2)) {
    r.status = FitStatus::too_few_points;
    r.reason = "fewer finite points than PcaParams.min_points";
    return r;
  }
  r.status = FitStatus::ok;
  r.reason = "";
  return r;
}

/// Moments of the finite points of (view, idx[0..n)) about the first finite one. Sums live in
/// locals: the view reads through unsigned char*, which may alias any member variable.
template <typename Scalar>
std::size_t accumulate_moments(const PointView& view, const std::uint32_t* idx, std::size_t n,
                               MomentAccumulator3<Scalar>& acc) {
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  if (view.empty() || n == 0) return 0;
  return visit_xyz(view, [&](const auto& pts) {
    std::size_t k = 0, skipped = 0;
    const auto index = [&](std::size_t j) {
      const std::size_t i = idx != nullptr ? std::size_t(idx[j]) : j;
      LIDARLOC_ASSERT(i < view.size(), "point index outside the view");
      return i;
    };
    Vec3 ref = Vec3::Zero();
    for (; k < n; ++k) {  // reference: the first finite point
      ref = pts.template operator[]<Scalar>(index(k));
      if (ref.allFinite()) break;
      ++skipped;
    }
    if (k == n) return skipped;
    Scalar s1[3] = {0, 0, 0};
    Scalar s2[6] = {0, 0, 0, 0, 0, 0};
    std::size_t used = 0;
    for (; k < n; ++k) {
      const Vec3 p = pts.template operator[]<Scalar>(index(k));
      if (!p.allFinite()) {
        ++skipped;
        continue;
      }
      const Scalar dx = p.x() - ref.x(), dy = p.y() - ref.y(), dz = p.z() - ref.z();
      s1[0] += dx; s1[1] += dy; s1[2] += dz;
      s2[0] += dx * dx; s2[1] += dx * dy; s2[2] += dx * dz;
      s2[3] += dy * dy; s2[4] += dy * dz; s2[5] += dz * dz;
      ++used;
    }
    acc.set_sums(ref, used, s1, s2);
    return skipped;
  });
}

template <typename Scalar>
PcaResult<Scalar> pca_impl(const PointView& view, const std::uint32_t* idx, std::size_t n,
                           const PcaParams& params) {
  MomentAccumulator3<Scalar> acc;
  const std::size_t skipped = accumulate_moments<Scalar>(view, idx, n, acc);
  return pca_finish(acc, skipped, params);
}

}  // namespace detail

/// PCA of all points of the view. Status: ok, empty_input (no finite point), too_few_points
/// (fewer than params.min_points; centroid/covariance/eigen are still filled when n_used ≥ 1),
/// invalid_params. Degenerate clouds (collinear, identical) are *not* an error here: they come
/// back as ok with λ2 = λ3 = 0 or all λ = 0; callers judge planarity from the eigenvalues.
template <typename Scalar>
PcaResult<Scalar> compute_pca(const PointView& view, const PcaParams& params = {}) {
  return detail::pca_impl<Scalar>(view, nullptr, view.size(), params);
}

/// PCA of the points `subset` of the view (indices into the view; an empty subset gives
/// empty_input).
template <typename Scalar>
PcaResult<Scalar> compute_pca(const PointView& view, IndexSpan subset, const PcaParams& params = {}) {
  return detail::pca_impl<Scalar>(view, subset.data(), subset.size(), params);
}

/// PCA of an array of Eigen points (non-finite points skipped). Same contract.
template <typename Scalar>
PcaResult<Scalar> compute_pca(Span<const Eigen::Matrix<Scalar, 3, 1>> points, const PcaParams& params = {}) {
  MomentAccumulator3<Scalar> acc;
  std::size_t skipped = 0;
  for (const auto& p : points) {
    if (p.allFinite()) acc.add(p);
    else ++skipped;
  }
  return detail::pca_finish(acc, skipped, params);
}

namespace detail {
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 1> centroid_impl(const PointView& view, const std::uint32_t* idx,
                                          std::size_t n, std::size_t* count) {
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  Vec3 ref = Vec3::Zero(), sum = Vec3::Zero();
  std::size_t used = 0;
  for_each_finite_point<Scalar>(view, idx, n, [&](const Vec3& p, std::uint32_t) {
    if (used == 0) ref = p;  // same reference-point trick as the moments
    sum += p - ref;
    ++used;
  });
  if (count != nullptr) *count = used;
  return used == 0 ? Vec3::Zero() : Vec3(ref + sum / Scalar(used));
}
}  // namespace detail

/// Centroid of the finite points (Reflective Fiducials eq. (4)); zero, with *count = 0, when there
/// are none. Cheaper than compute_pca when only c is needed.
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 1> compute_centroid(const PointView& view, IndexSpan subset,
                                             std::size_t* count = nullptr) {
  return detail::centroid_impl<Scalar>(view, subset.data(), subset.size(), count);
}

template <typename Scalar>
Eigen::Matrix<Scalar, 3, 1> compute_centroid(const PointView& view, std::size_t* count = nullptr) {
  return detail::centroid_impl<Scalar>(view, nullptr, view.size(), count);
}

}  // namespace lidarloc
