#pragma once
/// @file
/// Rigid 3D transforms: `Rigid3<Scalar>` is Eigen's isometry. Naming as for Pose2:
/// `T_a_b` maps p_b into frame a. Helpers build them from REP-103 roll/pitch/yaw (fixed axes
/// x, y, z: R = Rz(yaw)·Ry(pitch)·Rx(roll)) and reduce them to a planar Pose2. Units: metres and
/// radians. Heap: none. Thread safety: pure functions.

#include <cmath>

#include <Eigen/Geometry>

#include "lidarloc/core/pose2.hpp"

namespace lidarloc {

template <typename Scalar>
using Rigid3 = Eigen::Transform<Scalar, 3, Eigen::Isometry>;
using Rigid3f = Rigid3<float>;
using Rigid3d = Rigid3<double>;

/// R = Rz(yaw)·Ry(pitch)·Rx(roll) (REP-103 fixed-axis roll, pitch, yaw), radians.
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 3> rotation_from_rpy(Scalar roll, Scalar pitch, Scalar yaw) {
  using V = Eigen::Matrix<Scalar, 3, 1>;
  return (Eigen::AngleAxis<Scalar>(yaw, V::UnitZ()) * Eigen::AngleAxis<Scalar>(pitch, V::UnitY()) *
          Eigen::AngleAxis<Scalar>(roll, V::UnitX()))
      .toRotationMatrix();
}

template <typename Scalar>
Rigid3<Scalar> rigid_from_xyz_rpy(Scalar x, Scalar y, Scalar z, Scalar roll, Scalar pitch, Scalar yaw) {
  Rigid3<Scalar> t = Rigid3<Scalar>::Identity();
  t.linear() = rotation_from_rpy(roll, pitch, yaw);
  t.translation() << x, y, z;
  return t;
}

/// Roll, pitch, yaw of a rotation (inverse of rotation_from_rpy; pitch in [−π/2, π/2]).
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 1> rpy_from_rotation(const Eigen::Matrix<Scalar, 3, 3>& r) {
  const Scalar pitch = std::asin(std::max(Scalar(-1), std::min(Scalar(1), -r(2, 0))));
  const Scalar roll = std::atan2(r(2, 1), r(2, 2));
  const Scalar yaw = std::atan2(r(1, 0), r(0, 0));
  return {roll, pitch, yaw};
}

/// Planar part of a 3D transform: x, y of the translation and the heading of the x axis.
template <typename Scalar>
Pose2<Scalar> to_pose2(const Rigid3<Scalar>& t) {
  const auto& r = t.linear();
  return {t.translation().x(), t.translation().y(), std::atan2(r(1, 0), r(0, 0))};
}

/// Lifts a planar pose to 3D (z = 0, no roll or pitch).
template <typename Scalar>
Rigid3<Scalar> to_rigid3(const Pose2<Scalar>& p) {
  return rigid_from_xyz_rpy<Scalar>(p.x, p.y, Scalar(0), Scalar(0), Scalar(0), p.yaw);
}

}  // namespace lidarloc
