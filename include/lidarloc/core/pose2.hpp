#pragma once
/// @file
/// Pose2 — a rigid transform in the plane (x, y, yaw), REP-103 (x forward, y left, yaw CCW).
///
/// Naming: a `Pose2 T_a_b` maps points expressed in frame b into frame a (p_a = T_a_b * p_b), so
/// `T_a_c = T_a_b * T_b_c`. Yaw is kept wrapped to (−π, π]. Units: metres and radians. Plain value
/// type, no heap; thread safety: a value type.

#include <cmath>

#include <Eigen/Core>

#include "lidarloc/core/angles.hpp"

namespace lidarloc {

template <typename Scalar>
struct Pose2 {
  Scalar x = 0;    ///< m
  Scalar y = 0;    ///< m
  Scalar yaw = 0;  ///< rad, (−π, π]

  Pose2() = default;
  Pose2(Scalar x_m, Scalar y_m, Scalar yaw_rad) : x(x_m), y(y_m), yaw(wrap_angle(yaw_rad)) {}

  static Pose2 identity() { return {}; }

  Eigen::Matrix<Scalar, 2, 1> translation() const { return {x, y}; }

  Eigen::Matrix<Scalar, 2, 2> rotation() const {
    const Scalar c = std::cos(yaw), s = std::sin(yaw);
    Eigen::Matrix<Scalar, 2, 2> r;
    r << c, -s, s, c;
    return r;
  }

  /// Homogeneous 3×3 matrix.
  Eigen::Matrix<Scalar, 3, 3> matrix() const {
    Eigen::Matrix<Scalar, 3, 3> m = Eigen::Matrix<Scalar, 3, 3>::Identity();
    m.template topLeftCorner<2, 2>() = rotation();
    m(0, 2) = x;
    m(1, 2) = y;
    return m;
  }

  /// T_a_b * T_b_c = T_a_c.
  Pose2 operator*(const Pose2& o) const {
    const Scalar c = std::cos(yaw), s = std::sin(yaw);
    return {x + c * o.x - s * o.y, y + s * o.x + c * o.y, yaw + o.yaw};
  }

  /// T_b_a from T_a_b.
  Pose2 inverse() const {
    const Scalar c = std::cos(yaw), s = std::sin(yaw);
    return {-(c * x + s * y), s * x - c * y, -yaw};
  }

  /// p_a = T_a_b * p_b.
  Eigen::Matrix<Scalar, 2, 1> operator*(const Eigen::Matrix<Scalar, 2, 1>& p) const {
    const Scalar c = std::cos(yaw), s = std::sin(yaw);
    return {x + c * p.x() - s * p.y(), y + s * p.x() + c * p.y()};
  }

  /// The relative pose T_this_other = this⁻¹ * other (e.g. odometry increment between two poses).
  Pose2 between(const Pose2& other) const { return inverse() * other; }

  template <typename Other>
  Pose2<Other> cast() const {
    return {Other(x), Other(y), Other(yaw)};
  }

  bool is_finite() const { return std::isfinite(x) && std::isfinite(y) && std::isfinite(yaw); }
};

using Pose2f = Pose2<float>;
using Pose2d = Pose2<double>;

}  // namespace lidarloc
