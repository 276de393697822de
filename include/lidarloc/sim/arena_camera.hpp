#pragma once
/// @file
/// The simulated arena's camera (sim/arena.hpp, paper 002 §3.6): a pinhole camera rigidly
/// mounted on the robot next to the VLP-16, and the sRGB albedo of every primitive of the arena
/// for CameraRenderer (camera_renderer.hpp).
///
/// Camera (arena_camera): 320 × 240 pixels, 100° horizontal field of view (fx = fy = 160 /
/// tan 50° ≈ 134.3 px, principal point at the image centre (159.5, 119.5)), no distortion — a
/// small wide-angle colour camera such as the thesis's RealSense colour stream, scaled down.
/// Mount (arena_T_cam_lidar(yaw)): the optical axis horizontal at azimuth `yaw` in the LiDAR frame
/// (default +90°: looking left), the camera centre 0.05 m out along it and 0.08 m below the
/// LiDAR's origin, image rows horizontal:
///   p_cam = R_opt · Rz(yaw)ᵀ · (p_lidar − c),  c = (0.05 cos yaw, 0.05 sin yaw, −0.08),
///   R_opt = rotation_optical_from_rep103().
/// Why left: the arena path (arena.hpp) circles the piles counter-clockwise, so they stay on the
/// robot's left. On seed 1, of the frames with a pile centre within 8 m, the centre is inside the
/// ±50° field of view in 7 % for a forward camera and 88 % for a left-looking one.
/// Colours (arena_albedo): the bricks in the palette of bricks/brick_palette.hpp (BrickPalette:
/// the MBZIRC red, green, blue, orange paints), the UAV wall light grey, the sand of the ground and
/// the ridge, tree trunks brown and crowns dark green, people in one of six clothing colours
/// (among them a red and a dark blue, on purpose: colour alone must not make a brick).
/// Heap: arena_albedo allocates its table. Thread safety: pure functions.

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lidarloc/bricks/brick_palette.hpp"
#include "lidarloc/camera/extrinsics.hpp"
#include "lidarloc/camera/pinhole_camera.hpp"
#include "lidarloc/core/rigid3.hpp"
#include "lidarloc/sim/arena.hpp"

namespace lidarloc::sim {

/// The arena camera's intrinsics at width × height (the field of view kept: 100° horizontal).
inline PinholeCamera<double> arena_camera(std::uint32_t width = 320, std::uint32_t height = 240) {
  PinholeCamera<double> c;
  c.width = width;
  c.height = height;
  c.fx = c.fy = 0.5 * double(width) / std::tan(deg_to_rad(50.0));
  c.cx = 0.5 * double(width) - 0.5;
  c.cy = 0.5 * double(height) - 0.5;
  return c;
}

/// LiDAR → camera: p_cam = R·p_lidar + t (the mount of the file comment; yaw in radians).
inline Rigid3d arena_T_cam_lidar(double yaw_rad = 0.5 * pi_v<double>) {
  Rigid3d T = Rigid3d::Identity();
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.linear() = rotation_optical_from_rep103<double>() * Rz.transpose();
  T.translation() = -(T.linear() * Eigen::Vector3d(0.05 * std::cos(yaw_rad), 0.05 * std::sin(yaw_rad), -0.08));
  return T;
}

/// sRGB albedo per primitive id of the arena's scene.
inline std::vector<Rgb8> arena_albedo(const MbzircArena& arena, const BrickPalette& palette = {}) {
  static constexpr Rgb8 kClothes[6] = {{60, 60, 65}, {35, 45, 95}, {150, 140, 100}, {215, 215, 210}, {165, 45, 45}, {90, 110, 70}};
  std::vector<Rgb8> a(arena.scene().size(), Rgb8{190, 170, 130});  // sand
  for (PrimitiveId id = 0; id < a.size(); ++id) {
    const ArenaPrimitiveTruth t = arena.truth(id);
    switch (t.kind) {
      case ArenaPrimitiveTruth::ground: break;
      case ArenaPrimitiveTruth::brick_k: a[id] = palette.rgb[index_of(t.cls)]; break;
      case ArenaPrimitiveTruth::wall_k: a[id] = Rgb8{185, 185, 180}; break;
      case ArenaPrimitiveTruth::person: a[id] = kClothes[id % 6]; break;
      case ArenaPrimitiveTruth::tree:
        a[id] = arena.scene().kind(id) == PrimitiveKind::cylinder && arena.scene().cylinders()[arena.scene().entry(id).index].radius_m > 0.5
                    ? Rgb8{45, 85, 40}
                    : Rgb8{95, 70, 45};
        break;
    }
  }
  return a;
}

}  // namespace lidarloc::sim
