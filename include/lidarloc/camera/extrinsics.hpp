#pragma once
/// @file
/// LiDAR → camera extrinsics as a `Rigid3` named `T_cam_lidar`: p_cam = R · p_lidar + t (Flange
/// Interface eq. (5)–(6)). Frames: the LiDAR's REP-103 frame (x forward, y left, z up) and the
/// camera frame (x right, y down, z along the optical axis).
///
/// Calibration files print R to a few digits (the paper's eq. (3) has det R ≈ 0.9997), so
/// `make_extrinsics` projects R onto the nearest rotation (SVD, polar decomposition) after
/// checking that it is within `tolerance` of one, and reports how far it was.
///
/// Heap: none. Thread safety: pure functions.
/// Reference (Flange Interface): "Robust Localization of Flange Interface for LNG Tanker Loading
///   and Unloading Under Variable Illumination: a Fusion Approach of Monocular Vision and LiDAR".

#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross(), unitOrthogonal()

#include "lidarloc/core/result.hpp"
#include "lidarloc/core/rigid3.hpp"
#include "lidarloc/geometry/symmetric_eigen.hpp"

namespace lidarloc {

/// The REP-103 → optical axes rotation: camera x = −LiDAR y, camera y = −LiDAR z, camera z =
/// LiDAR x (a camera looking along the LiDAR's forward axis, image rows horizontal).
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 3> rotation_optical_from_rep103() {
  Eigen::Matrix<Scalar, 3, 3> r;
  r << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  return r;
}

/// Nearest rotation matrix (Frobenius norm) to m: U diag(1, 1, ±1) Vᵀ of its SVD m = U Σ Vᵀ, the
/// sign making det = +1. `deviation` (optional) gets ‖m − R‖_F.
///
/// The SVD comes from the symmetric eigen-decomposition of mᵀm = V Σ² Vᵀ (symmetric_eigen3;
/// Eigen's JacobiSVD costs seconds of compile time per translation unit): the two leading left
/// singular vectors are u_i = m v_i / σ_i (re-orthonormalised), and with V right-handed the sign
/// fix makes the third column u1 × u2 whatever det m is. So R = [u1, u2, u1 × u2] Vᵀ, which only
/// needs rank m ≥ 2 (below that no rotation is nearest; a deterministic one is returned).
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 3> nearest_rotation(const Eigen::Matrix<Scalar, 3, 3>& m, Scalar* deviation = nullptr) {
  using Mat3 = Eigen::Matrix<Scalar, 3, 3>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  if (!m.allFinite()) {
    if (deviation) *deviation = std::numeric_limits<Scalar>::quiet_NaN();
    return Mat3::Constant(std::numeric_limits<Scalar>::quiet_NaN());
  }
  const SymmetricEigen3<Scalar> e = symmetric_eigen3<Scalar>(m.transpose() * m);
  Mat3 v = e.vectors;
  v.col(2) = v.col(0).cross(v.col(1));  // right-handed
  Vec3 u1 = m * v.col(0), u2 = m * v.col(1);
  const Scalar n1 = u1.norm();
  if (!(n1 > Scalar(0))) {  // m = 0: no information
    if (deviation) *deviation = (m - Mat3::Identity()).norm();
    return Mat3::Identity();
  }
  u1 /= n1;
  u2 -= u1.dot(u2) * u1;
  const Scalar n2 = u2.norm();
  if (n2 > std::numeric_limits<Scalar>::epsilon() * n1) {
    u2 /= n2;
  } else {  // rank 1: any unit vector orthogonal to u1
    u2 = u1.unitOrthogonal();
  }
  Mat3 u;
  u << u1, u2, u1.cross(u2);
  const Mat3 r = u * v.transpose();
  if (deviation) *deviation = (m - r).norm();
  return r;
}

/// T_cam_lidar from a printed rotation (row-major as in calibration files) and translation.
/// Errors: non-finite values, or R farther than `tolerance` (Frobenius) from a rotation.
template <typename Scalar>
Result<Rigid3<Scalar>> make_extrinsics(const Eigen::Matrix<Scalar, 3, 3>& R, const Eigen::Matrix<Scalar, 3, 1>& t,
                                       double tolerance = 1e-2) {
  if (!R.allFinite() || !t.allFinite())
    return Result<Rigid3<Scalar>>(ErrorCode::invalid_argument, "extrinsics: R and t must be finite");
  Scalar dev = 0;
  const Eigen::Matrix<Scalar, 3, 3> r = nearest_rotation(R, &dev);
  if (!(double(dev) <= tolerance))
    return Result<Rigid3<Scalar>>(ErrorCode::invalid_argument,
                                  "extrinsics: R is not a rotation (distance to the nearest rotation " +
                                      std::to_string(double(dev)) + " > " + std::to_string(tolerance) + ")");
  Rigid3<Scalar> T = Rigid3<Scalar>::Identity();
  T.linear() = r;
  T.translation() = t;
  return T;
}

/// Checks that T is finite with an orthonormal, right-handed rotation (to `tolerance`).
template <typename Scalar>
Status validate_extrinsics(const Rigid3<Scalar>& T_cam_lidar, double tolerance = 1e-4) {
  if (!T_cam_lidar.matrix().allFinite()) return {ErrorCode::invalid_argument, "extrinsics: T_cam_lidar is not finite"};
  const Eigen::Matrix<Scalar, 3, 3> r = T_cam_lidar.linear();
  const double err = double((r.transpose() * r - Eigen::Matrix<Scalar, 3, 3>::Identity()).norm());
  if (!(err <= tolerance) || !(r.determinant() > Scalar(0)))
    return {ErrorCode::invalid_argument, "extrinsics: the rotation of T_cam_lidar is not orthonormal and right-handed"};
  return {};
}

/// The paper's calibrated extrinsics (eq. (3)–(4)), projected onto the nearest rotation: the
/// LiDAR sits 0.78 m behind and 0.11 m above the camera, turned ≈ 6° about the vertical.
template <typename Scalar>
Rigid3<Scalar> paper_extrinsics() {
  Eigen::Matrix<Scalar, 3, 3> R;
  R << Scalar(0.1060), Scalar(-0.9941), Scalar(0.0216), Scalar(-0.0240), Scalar(-0.0242), Scalar(-0.994),
      Scalar(0.9941), Scalar(0.1054), Scalar(-0.0264);
  Rigid3<Scalar> T = Rigid3<Scalar>::Identity();
  T.linear() = nearest_rotation(R);
  T.translation() << Scalar(0.0563), Scalar(-0.1091), Scalar(-0.7796);
  return T;
}

}  // namespace lidarloc
