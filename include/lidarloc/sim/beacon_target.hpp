#pragma once
/// @file
/// The reflective beacon of Paper 000 ("Reflective fiducials for localization with 3D LiDAR",
/// Fig. 1) as scene primitives: a matte board carrying two vertical retro-reflective stripes of
/// width w and height h whose inside edges are s apart (so their centres are s + w apart, the
/// separation eq. (10) tests), with the exact beacon frame for ground truth.
///
/// Beacon frame (docs/algorithms, the frame of the paper's eq. (17)–(19)): origin at the beacon
/// centre — on the stripes' face plane, midway between the stripe centres, at their mid-height;
/// x_b = face normal toward the viewer, z_b up, y_b = z_b × x_b. Seen by a viewer facing the
/// beacon, y_b points to the viewer's right, so the paper's c_l ("left") stripe sits at
/// y_b = −(s + w)/2 and c_r at +(s + w)/2, and c_d = c_r − c_l is parallel to y_b.
/// The stripes lie on the plane x_b = 0; the board face is board_offset_m behind (tape thickness),
/// so the stripes are always the nearer surface and win the ray cast.

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include "lidarloc/beacon/design.hpp"
#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/assert.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/rigid3.hpp"
#include "lidarloc/sim/primitives.hpp"
#include "lidarloc/sim/scene.hpp"

namespace lidarloc::sim {

/// The physical target: the reflective pattern the detector knows (lidarloc::BeaconGeometry:
/// w, h, s) plus what only the simulator needs — the matte board around it and the surfaces.
/// Defaults: the paper's 6 m VLP-16 design, φ = 2°, θ = 0.4° (w ≈ 0.168 m, h ≈ 0.419 m,
/// s ≈ 0.629 m), from the same design equations the detector's tools use (beacon/design.hpp).
struct BeaconGeometry : lidarloc::BeaconGeometry {
  double board_margin_m = 0.05;        ///< matte board beyond the stripes on every side
  double board_offset_m = 0.002;       ///< board face behind the stripe faces
  bool with_board = true;
  Surface stripe_surface{230.f};  ///< micro-prismatic retro-reflective tape
  Surface board_surface{5.f};     ///< matte black foam board

  BeaconGeometry() : lidarloc::BeaconGeometry(default_beacon_geometry()) {}

  double board_width_m() const { return overall_width_m() + 2.0 * board_margin_m; }
  double board_height_m() const { return stripe_height_m + 2.0 * board_margin_m; }

  /// The paper's minimum design for range r with vertical scan-line spacing φ and horizontal
  /// resolution θ: h = 2r·tan φ (1), w = 2r·tan 2θ (2), s = 1.5·max(w, h) (3).
  static BeaconGeometry for_design_range(double range_m, double vertical_resolution_rad = deg_to_rad(2.0),
                                         double horizontal_resolution_rad = deg_to_rad(0.4)) {
    BeaconGeometry g;
    static_cast<lidarloc::BeaconGeometry&>(g) =
        design_beacon(range_m, ScannerResolution{vertical_resolution_rad, horizontal_resolution_rad});
    return g;
  }

  Status validate() const {
    if (Status st = lidarloc::BeaconGeometry::validate(); !st.ok()) return st;
    if (!std::isfinite(board_margin_m) || board_margin_m < 0.0)
      return {ErrorCode::invalid_argument, "BeaconGeometry: board_margin_m must be >= 0"};
    if (!std::isfinite(board_offset_m) || !(board_offset_m > 0.0))
      return {ErrorCode::invalid_argument, "BeaconGeometry: board_offset_m must be > 0"};
    return {};
  }
};

/// A beacon placed in a scene: its geometry, its pose and the ids of its parts.
struct PlacedBeacon {
  BeaconGeometry geometry;
  Rigid3d T_world_beacon = Rigid3d::Identity();
  PrimitiveId stripe_left = kNoHit;   ///< at y_b = −(s + w)/2 (the viewer's left)
  PrimitiveId stripe_right = kNoHit;  ///< at y_b = +(s + w)/2 (the viewer's right)
  PrimitiveId board = kNoHit;         ///< kNoHit when built without a board

  /// Centre of a stripe's face in the beacon frame.
  Eigen::Vector3d stripe_center_beacon(bool right) const {
    return {0.0, (right ? 0.5 : -0.5) * geometry.centre_separation_m(), 0.0};
  }
  Eigen::Vector3d stripe_center_world(bool right) const { return T_world_beacon * stripe_center_beacon(right); }

  /// The sensor's pose in the beacon frame.
  Rigid3d T_beacon_sensor(const Rigid3d& T_world_sensor) const { return T_world_beacon.inverse() * T_world_sensor; }

  /// Ground truth of the paper's 2D output: the sensor's position (x, y) in the beacon frame and
  /// the heading of its x axis in the beacon's xy-plane (a tilted sensor is projected).
  Pose2d sensor_pose_2d(const Rigid3d& T_world_sensor) const { return to_pose2(T_beacon_sensor(T_world_sensor)); }

  /// The world pose of a sensor at (x, y, yaw) in the beacon frame, z_m above the beacon centre,
  /// with the given roll and pitch (REP-103 fixed axes, relative to the beacon frame).
  Rigid3d sensor_world_pose(const Pose2d& T_beacon_sensor_2d, double z_m = 0.0, double roll_rad = 0.0,
                            double pitch_rad = 0.0) const {
    return T_world_beacon * rigid_from_xyz_rpy(T_beacon_sensor_2d.x, T_beacon_sensor_2d.y, z_m, roll_rad,
                                               pitch_rad, T_beacon_sensor_2d.yaw);
  }
};

/// Adds the board (unless geometry.with_board is false) and the two stripes at T_world_beacon.
/// The geometry must pass validate() (asserted: it is the caller's code, not data).
inline PlacedBeacon add_beacon(Scene& scene, const BeaconGeometry& g, const Rigid3d& T_world_beacon) {
  LIDARLOC_ASSERT(g.validate().ok(), "add_beacon: invalid BeaconGeometry");
  PlacedBeacon b;
  b.geometry = g;
  b.T_world_beacon = T_world_beacon;
  const Eigen::Matrix3d R = T_world_beacon.linear();
  const Eigen::Vector3d y_b = R.col(1), z_b = R.col(2);
  if (g.with_board) {
    Rectangle board;
    board.center = T_world_beacon * Eigen::Vector3d(-g.board_offset_m, 0.0, 0.0);
    board.axis_u = y_b;
    board.axis_v = z_b;
    board.half_u_m = 0.5 * g.board_width_m();
    board.half_v_m = 0.5 * g.board_height_m();
    b.board = scene.add(board, g.board_surface);
  }
  for (const bool right : {false, true}) {
    Rectangle stripe;
    stripe.center = b.stripe_center_world(right);
    stripe.axis_u = y_b;  // normal = y_b × z_b = x_b
    stripe.axis_v = z_b;
    stripe.half_u_m = 0.5 * g.stripe_width_m;
    stripe.half_v_m = 0.5 * g.stripe_height_m;
    (right ? b.stripe_right : b.stripe_left) = scene.add(stripe, g.stripe_surface);
  }
  return b;
}

/// Upright beacon: its centre at (x, y) of `T_world_beacon_2d`, centre_height_m above z = 0, face
/// normal x_b pointing along the pose's yaw.
inline PlacedBeacon add_beacon(Scene& scene, const BeaconGeometry& g, const Pose2d& T_world_beacon_2d,
                               double centre_height_m) {
  return add_beacon(scene, g,
                    rigid_from_xyz_rpy(T_world_beacon_2d.x, T_world_beacon_2d.y, centre_height_m, 0.0, 0.0,
                                       T_world_beacon_2d.yaw));
}

/// The planar pose of a beacon at `beacon_xy` turned to face a viewer at `viewer_xy`.
inline Pose2d beacon_pose_facing(const Eigen::Vector2d& beacon_xy, const Eigen::Vector2d& viewer_xy) {
  const Eigen::Vector2d d = viewer_xy - beacon_xy;
  return {beacon_xy.x(), beacon_xy.y(), std::atan2(d.y(), d.x())};
}

}  // namespace lidarloc::sim
