#pragma once
/// @file
/// PoseHistory — the Gaussian model of the last N accepted poses (paper 001 §2.1.1): mean, sample
/// covariance Σ_jk = 1/(n−1) Σ_i (p_ij − μ_j)(p_ik − μ_k) (eq. (1)) with the paper's clamps
/// (σ_xx², σ_yy² ≤ 0.25 m², σ_θθ² ≤ 0.09 rad²), the Mahalanobis distance of a new pose (eq. (2)),
/// the relocalization trigger d_M > T, and the k-σ search region: an ellipse from the eigen-
/// decomposition of the translation block and the yaw interval [μ_θ − kσ_θ, μ_θ + kσ_θ].
///
/// Yaw uses circular statistics: μ_θ = atan2(Σ sin θ_i, Σ cos θ_i) and deviations are wrapped
/// differences θ_i ⊖ μ_θ — the paper's arithmetic mean would put the mean of +179° and −179° at 0°.
/// Clamping: Σ' = D Σ D with D = diag(√min(1, clamp_j / Σ_jj)), so the diagonal is clamped exactly as
/// in the paper while the correlations are kept and Σ' stays positive semi-definite (clamping the
/// diagonal alone can make Σ indefinite). A variance floor keeps Σ invertible when the robot stood
/// still, and correlations bounded at 0.99 when it drove along a straight line. With one pose the
/// covariance is the clamp itself (nothing is known about the spread).
///
/// Frames: poses T_map_base (map frame). Heap: the ring buffer, sized at construction; add() never
/// allocates. Thread safety: const member functions are safe concurrently.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Cholesky>  // ldlt() of the covariance
#include <Eigen/LU>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/assert.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/geometry/symmetric_eigen.hpp"

namespace lidarloc {

struct PoseHistoryParams {
  std::size_t capacity = 10;                   ///< N: poses kept (paper: the last 10 localizations)
  double max_translation_variance_m2 = 0.25;   ///< clamp of σ_xx² and σ_yy² (paper: 0.25 m²)
  double max_yaw_variance_rad2 = 0.09;         ///< clamp of σ_θθ² (paper: 0.09 rad²)
  double min_translation_variance_m2 = 1e-4;   ///< floor (0.01 m)², keeps Σ invertible
  double min_yaw_variance_rad2 = 3e-4;         ///< floor (≈1°)²
  /// T of the trigger d_M > T; default √χ²₃(0.9973) = 3.76, the 3σ-equivalent for 3 dof.
  double trigger_threshold = 3.7625;
  double region_sigma = 3.0;                   ///< k of the k-σ search region (paper: 3)

  Status validate() const {
    if (capacity < 1) return {ErrorCode::invalid_argument, "PoseHistoryParams.capacity must be >= 1"};
    if (!(max_translation_variance_m2 > 0) || !(max_yaw_variance_rad2 > 0))
      return {ErrorCode::invalid_argument, "PoseHistoryParams.max_*_variance must be > 0"};
    if (!(min_translation_variance_m2 >= 0) || !(min_translation_variance_m2 <= max_translation_variance_m2))
      return {ErrorCode::invalid_argument, "PoseHistoryParams.min_translation_variance_m2 must be in [0, max]"};
    if (!(min_yaw_variance_rad2 >= 0) || !(min_yaw_variance_rad2 <= max_yaw_variance_rad2))
      return {ErrorCode::invalid_argument, "PoseHistoryParams.min_yaw_variance_rad2 must be in [0, max]"};
    if (!(trigger_threshold > 0)) return {ErrorCode::invalid_argument, "PoseHistoryParams.trigger_threshold must be > 0"};
    if (!(region_sigma > 0)) return {ErrorCode::invalid_argument, "PoseHistoryParams.region_sigma must be > 0"};
    return {};
  }
};

/// The k-σ search region of a pose Gaussian (map frame).
template <typename Scalar>
struct SearchEllipse {
  Eigen::Matrix<Scalar, 2, 1> center = Eigen::Matrix<Scalar, 2, 1>::Zero();  ///< m
  Eigen::Matrix<Scalar, 2, 2> covariance = Eigen::Matrix<Scalar, 2, 2>::Zero();  ///< m², translation block
  Scalar k = 3;                 ///< sigmas
  Scalar semi_major_m = 0;      ///< k·√λ_max
  Scalar semi_minor_m = 0;      ///< k·√λ_min
  Scalar orientation_rad = 0;   ///< direction of the major axis
  Scalar yaw_center = 0;        ///< μ_θ
  Scalar yaw_half_width = 0;    ///< k·σ_θ (rad); the interval is yaw_center ± yaw_half_width

  /// Whether a map-frame point lies inside the ellipse.
  bool contains(const Eigen::Matrix<Scalar, 2, 1>& p) const {
    const Eigen::Matrix<Scalar, 2, 1> d = p - center;
    return d.dot(covariance.inverse() * d) <= k * k * Scalar(1 + 1e-9);
  }
  bool yaw_contains(Scalar yaw) const { return std::abs(angle_diff(yaw, yaw_center)) <= yaw_half_width; }
};

template <typename Scalar>
class PoseHistory {
 public:
  static constexpr double kMaxCorrelation = 0.99;  ///< bound of |ρ| in covariance()

  using Pose = Pose2<Scalar>;
  using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;

  explicit PoseHistory(const PoseHistoryParams& params = {}) : params_(params) {
    LIDARLOC_ASSERT(params.validate().ok(), "PoseHistory: invalid parameters (call validate())");
    ring_.resize(params.capacity);
  }

  const PoseHistoryParams& params() const { return params_; }
  std::size_t size() const { return count_; }
  bool empty() const { return count_ == 0; }
  bool full() const { return count_ == ring_.size(); }
  std::size_t capacity() const { return ring_.size(); }
  void clear() { count_ = head_ = 0; }

  /// Appends an accepted pose, dropping the oldest when full. Non-finite poses are ignored.
  void add(const Pose& T_map_base) {
    if (!T_map_base.is_finite()) return;
    ring_[head_] = T_map_base;
    head_ = (head_ + 1) % ring_.size();
    if (count_ < ring_.size()) ++count_;
  }

  /// Pose i, oldest first.
  const Pose& operator[](std::size_t i) const {
    LIDARLOC_ASSERT(i < count_, "PoseHistory: index out of range");
    return ring_[(head_ + ring_.size() - count_ + i) % ring_.size()];
  }
  const Pose& latest() const { return (*this)[count_ - 1]; }

  /// μ (circular mean for yaw). Identity when empty.
  Pose mean() const {
    if (count_ == 0) return Pose();
    Scalar sx = 0, sy = 0, ss = 0, sc = 0;
    for (std::size_t i = 0; i < count_; ++i) {
      const Pose& p = (*this)[i];
      sx += p.x;
      sy += p.y;
      ss += std::sin(p.yaw);
      sc += std::cos(p.yaw);
    }
    const Scalar n = Scalar(count_);
    return Pose(sx / n, sy / n, std::atan2(ss, sc));
  }

  /// The sample covariance of eq. (1), 1/(n−1), before clamping (zero for fewer than two poses).
  Matrix3 raw_covariance() const {
    Matrix3 c = Matrix3::Zero();
    if (count_ < 2) return c;
    const Pose mu = mean();
    for (std::size_t i = 0; i < count_; ++i) {
      const Pose& p = (*this)[i];
      const Eigen::Matrix<Scalar, 3, 1> d(p.x - mu.x, p.y - mu.y, angle_diff(p.yaw, mu.yaw));
      c += d * d.transpose();
    }
    return c / Scalar(count_ - 1);
  }

  /// The covariance used for the trigger and the search region: clamped (paper's limits, with the
  /// correlation kept) and floored. With one pose: diag(clamp). Empty: zero.
  Matrix3 covariance() const {
    if (count_ == 0) return Matrix3::Zero();
    const Scalar tmax = Scalar(params_.max_translation_variance_m2), ymax = Scalar(params_.max_yaw_variance_rad2);
    if (count_ < 2) return Eigen::Matrix<Scalar, 3, 1>(tmax, tmax, ymax).asDiagonal();
    Matrix3 c = raw_covariance();
    const Scalar clamp[3] = {tmax, tmax, ymax};
    Eigen::Matrix<Scalar, 3, 1> dscale;
    for (int j = 0; j < 3; ++j)
      dscale(j) = c(j, j) > clamp[j] ? std::sqrt(clamp[j] / c(j, j)) : Scalar(1);
    c = dscale.asDiagonal() * c * dscale.asDiagonal();
    const Scalar floor[3] = {Scalar(params_.min_translation_variance_m2), Scalar(params_.min_translation_variance_m2),
                             Scalar(params_.min_yaw_variance_rad2)};
    for (int j = 0; j < 3; ++j)
      if (c(j, j) < floor[j]) c(j, j) = floor[j];
    // A drive along a straight diagonal line correlates x and y perfectly: Σ would be singular and
    // the Mahalanobis distance meaningless. Correlations are bounded at kMaxCorrelation.
    for (int i = 0; i < 3; ++i)
      for (int j = i + 1; j < 3; ++j) {
        const Scalar lim = Scalar(kMaxCorrelation) * std::sqrt(c(i, i) * c(j, j));
        c(i, j) = c(j, i) = std::clamp(c(i, j), -lim, lim);
      }
    return c;
  }

  /// d_M of eq. (2) for a new pose (yaw difference wrapped); +∞ when the history is empty.
  Scalar mahalanobis(const Pose& p) const {
    if (count_ == 0) return std::numeric_limits<Scalar>::infinity();
    const Pose mu = mean();
    const Eigen::Matrix<Scalar, 3, 1> d(p.x - mu.x, p.y - mu.y, angle_diff(p.yaw, mu.yaw));
    const Matrix3 c = covariance();
    const Eigen::Matrix<Scalar, 3, 1> x = c.ldlt().solve(d);
    return std::sqrt(std::max(Scalar(0), d.dot(x)));
  }

  /// The trigger: d_M > T (always true with an empty history).
  bool needs_relocalization(const Pose& p) const {
    return !(mahalanobis(p) <= Scalar(params_.trigger_threshold));
  }

  /// The k-σ region (k = params.region_sigma): ellipse of the translation block + yaw interval.
  SearchEllipse<Scalar> search_region() const {
    SearchEllipse<Scalar> e;
    const Pose mu = mean();
    const Matrix3 c = covariance();
    const Scalar k = Scalar(params_.region_sigma);
    e.k = k;
    e.center = {mu.x, mu.y};
    e.covariance = c.template topLeftCorner<2, 2>();
    const SymmetricEigen2<Scalar> es = symmetric_eigen2<Scalar>(e.covariance);
    const Eigen::Matrix<Scalar, 2, 1> ev = es.values.cwiseMax(Scalar(0));  // λ1 ≥ λ2
    e.semi_minor_m = k * std::sqrt(ev(1));
    e.semi_major_m = k * std::sqrt(ev(0));
    const Eigen::Matrix<Scalar, 2, 1> major = es.vectors.col(0);
    e.orientation_rad = wrap_angle(std::atan2(major.y(), major.x()));
    e.yaw_center = mu.yaw;
    e.yaw_half_width = std::min(k * std::sqrt(c(2, 2)), pi_v<Scalar>);
    return e;
  }

 private:
  PoseHistoryParams params_;
  std::vector<Pose> ring_;
  std::size_t head_ = 0;
  std::size_t count_ = 0;
};

}  // namespace lidarloc
