#pragma once
/// @file
/// Random reflective-beacon scenes with ground truth, for the beacon tests, benchmarks, the
/// `simulate_beacon` tool and the demo.
///
/// World frame = the beacon frame of the frame's beacon (x_b out of its face, z up, origin on the
/// face at the stripes' mid-height projected to z = 0 + centre height). The beacon hangs on the
/// back wall of a room; the sensor stands in front of it at a random range and viewing angle
/// with a random heading (so the beacon appears anywhere in the 360° sweep, the ±180° seam
/// included), up to `max_tilt_rad` of roll and pitch, and a random height.
///
/// Around it, drawn at random per frame: diffuse clutter boxes, people, bright diffuse panels whose
/// returns saturate at exactly 100 (as real VLP-16 data does), a single reflective sign, a
/// reflective stripe pair with the wrong spacing, two stripe-sized patches on the two faces of a
/// corner, people in reflective vests (also two of them side by side, stripe-spaced), an occluder
/// hiding all of the matte centre and at least half of one stripe, and frames without a beacon.
/// Distractors never block the line of sight to the beacon (only the occluder does, on purpose).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/rigid3.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/sim/beacon_target.hpp"
#include "lidarloc/sim/primitives.hpp"
#include "lidarloc/sim/scene.hpp"
#include "lidarloc/sim/scene_builders.hpp"

namespace lidarloc::sim {

/// Distractor kinds (bit flags in BeaconSceneTruth::distractors).
enum BeaconDistractor : std::uint32_t {
  distractor_clutter = 1u << 0,         ///< diffuse boxes
  distractor_people = 1u << 1,          ///< diffuse people
  distractor_bright_diffuse = 1u << 2,  ///< panels whose returns saturate at exactly 100
  distractor_sign = 1u << 3,            ///< one reflective sign
  distractor_wrong_pair = 1u << 4,      ///< two stripes with the wrong spacing
  distractor_corner_pair = 1u << 5,     ///< two stripe patches on the two faces of a corner
  distractor_vests = 1u << 6,           ///< people with reflective vests
  distractor_twin_vests = 1u << 7,      ///< two vests side by side, stripe-spaced
};

inline const char* distractor_name(std::uint32_t bit) {
  switch (bit) {
    case distractor_clutter: return "clutter";
    case distractor_people: return "people";
    case distractor_bright_diffuse: return "bright_diffuse";
    case distractor_sign: return "reflective_sign";
    case distractor_wrong_pair: return "wrong_spacing_pair";
    case distractor_corner_pair: return "corner_pair";
    case distractor_vests: return "reflective_vests";
    case distractor_twin_vests: return "twin_vests";
    default: return "unknown";
  }
}

struct BeaconSceneParams {
  BeaconGeometry geometry;                       ///< the beacon (sim's geometry: the 6 m design)
  double min_range_m = 1.0;                      ///< sensor–beacon centre distance, horizontal
  double max_range_m = 10.0;
  double max_view_angle_rad = deg_to_rad(60.0);  ///< off the beacon's normal
  double max_tilt_rad = deg_to_rad(2.0);         ///< sensor roll and pitch, each uniform in ±this
  double max_height_offset_m = 0.3;              ///< sensor height vs the beacon centre, ±this
  double beacon_probability = 0.85;              ///< otherwise the frame has no beacon
  double occlusion_probability = 0.15;           ///< occluder over the centre and half a stripe
  double distractor_probability = 0.5;           ///< each distractor kind independently
  double seam_probability = 0.1;                 ///< force the beacon onto the sensor's ±180° seam

  Status validate() const {
    if (const char* why = geometry.invalid_reason()) return {ErrorCode::invalid_argument, why};
    if (!(min_range_m > 0.5) || !(max_range_m >= min_range_m) || max_range_m > 60)
      return {ErrorCode::invalid_argument, "BeaconSceneParams: need 0.5 < min_range_m <= max_range_m <= 60"};
    if (!(max_view_angle_rad >= 0) || max_view_angle_rad > deg_to_rad(80.0))
      return {ErrorCode::invalid_argument, "BeaconSceneParams.max_view_angle_rad must be in [0, 80 deg]"};
    if (!(max_tilt_rad >= 0) || max_tilt_rad > deg_to_rad(10.0))
      return {ErrorCode::invalid_argument, "BeaconSceneParams.max_tilt_rad must be in [0, 10 deg]"};
    for (double p : {beacon_probability, occlusion_probability, distractor_probability, seam_probability})
      if (!(p >= 0 && p <= 1)) return {ErrorCode::invalid_argument, "BeaconSceneParams: probabilities must be in [0, 1]"};
    return {};
  }
};

struct BeaconSceneTruth {
  bool has_beacon = false;
  Pose2d T_beacon_sensor;       ///< ground truth (the frame's beacon, or where it would hang)
  Rigid3d T_world_sensor = Rigid3d::Identity();
  double range_m = 0.0;         ///< horizontal distance sensor → beacon centre
  double view_angle_rad = 0.0;  ///< bearing of the sensor seen from the beacon, off its normal
  double bearing_in_sensor_rad = 0.0;  ///< where the beacon appears in the sensor's sweep
  bool occluded = false;        ///< the occluder hides the matte centre and ≥ half a stripe
  bool occluded_right = false;  ///< which stripe is partly hidden (the viewer's right / left)
  double occluded_fraction = 0.0;
  std::uint32_t distractors = 0;  ///< BeaconDistractor bits
  PlacedBeacon beacon;            ///< ids of the beacon's parts (kNoHit when absent)
};

namespace detail {

/// Horizontal line-of-sight test: does a disc at (x, y) of radius r stay clear of the segment
/// from the sensor to the beacon (widened by the beacon's half width)?
inline bool clear_of_sight(const Eigen::Vector2d& p, double r, const Eigen::Vector2d& sensor, double half_width) {
  const Eigen::Vector2d a = sensor, b(0.0, 0.0);
  const Eigen::Vector2d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  const double d = (a + t * ab - p).norm();
  return d > r + half_width * t + 0.4 && (p - sensor).norm() > r + 0.8 && p.norm() > r + 1.0;
}

/// A random floor position in the room, clear of the line of sight; false after many tries.
inline bool free_spot(Rng& rng, const Eigen::Vector2d& sensor, double radius, double half_width, double x_max,
                      double y_half, Eigen::Vector2d& out) {
  for (int attempt = 0; attempt < 60; ++attempt) {
    // Random draws go into named locals, in a fixed order: the order in which a call's arguments are
    // evaluated is unspecified, so draws inside one call would make the scene depend on the compiler.
    // (The order kept is the one g++ used, so every seed keeps its scene.)
    const double py = rng.uniform(-y_half + 0.6, y_half - 0.6), px = rng.uniform(0.6, x_max - 0.6);
    const Eigen::Vector2d p(px, py);
    if (clear_of_sight(p, radius, sensor, half_width)) {
      out = p;
      return true;
    }
  }
  return false;
}

/// A vertical stripe-sized retro-reflective rectangle centred at c facing yaw.
inline void add_patch(Scene& scene, const Eigen::Vector3d& c, double facing_yaw, double w, double h, float refl) {
  scene.add(Rectangle::vertical(c, facing_yaw, w, h), Surface::retro(refl));
}

}  // namespace detail

/// Builds one random beacon scene into `scene` (cleared first) and returns its truth.
/// `params` must validate (asserted: it is the caller's configuration, not data).
inline BeaconSceneTruth make_beacon_scene(const BeaconSceneParams& params, Rng& rng, Scene& scene) {
  LIDARLOC_ASSERT(params.validate().ok(), "make_beacon_scene: invalid BeaconSceneParams");
  using V3 = Eigen::Vector3d;
  using V2 = Eigen::Vector2d;
  scene.clear();
  BeaconSceneTruth t;
  const BeaconGeometry& g = params.geometry;
  const double sw = g.centre_separation_m();
  const double half_width = 0.5 * g.board_width_m();

  // Room: the beacon's wall just behind it, the far wall beyond the farthest sensor position.
  const double centre_z = rng.uniform(0.6, 1.2);
  RoomSpec room;
  room.min_x_m = -0.05;
  room.max_x_m = params.max_range_m + rng.uniform(2.0, 6.0);
  const double y_half = std::max(4.0, params.max_range_m * std::sin(params.max_view_angle_rad) + rng.uniform(1.5, 5.0));
  room.min_y_m = -y_half;
  room.max_y_m = y_half;
  room.height_m = 3.0;
  room.wall_surface = Surface::diffuse(float(rng.uniform(20.0, 80.0)));
  room.floor_surface = Surface::diffuse(float(rng.uniform(5.0, 40.0)));
  add_room(scene, room);

  // Sensor pose in the beacon frame.
  const double range = rng.uniform(params.min_range_m, params.max_range_m);
  const double view = rng.uniform(-params.max_view_angle_rad, params.max_view_angle_rad);
  const V2 sensor(range * std::cos(view), range * std::sin(view));
  const double bearing_world = std::atan2(-sensor.y(), -sensor.x());  // toward the beacon
  double yaw;
  if (rng.uniform01() < params.seam_probability)
    yaw = wrap_angle(bearing_world - pi_v<double> + rng.uniform(-deg_to_rad(1.5), deg_to_rad(1.5)));
  else
    yaw = rng.uniform(-pi_v<double>, pi_v<double>);
  const double dz = rng.uniform(-params.max_height_offset_m, params.max_height_offset_m);
  const double roll = rng.uniform(-params.max_tilt_rad, params.max_tilt_rad);
  const double pitch = rng.uniform(-params.max_tilt_rad, params.max_tilt_rad);
  t.T_world_sensor = rigid_from_xyz_rpy(sensor.x(), sensor.y(), centre_z + dz, roll, pitch, yaw);
  t.range_m = range;
  t.view_angle_rad = view;
  t.bearing_in_sensor_rad = wrap_angle(bearing_world - yaw);

  // The beacon (or, in a negative frame, the pose it would have, for the truth's record).
  BeaconGeometry beacon_geometry = g;
  beacon_geometry.stripe_surface = Surface::retro(float(rng.uniform(170.0, 250.0)));
  t.has_beacon = rng.uniform01() < params.beacon_probability;
  if (t.has_beacon) {
    t.beacon = add_beacon(scene, beacon_geometry, Pose2d(0.0, 0.0, 0.0), centre_z);
  } else {
    t.beacon.geometry = beacon_geometry;
    t.beacon.T_world_beacon = rigid_from_xyz_rpy(0.0, 0.0, centre_z, 0.0, 0.0, 0.0);
  }
  t.T_beacon_sensor = t.beacon.sensor_pose_2d(t.T_world_sensor);

  // Occluder: a matte panel between sensor and beacon covering the whole matte centre and a
  // fraction ≥ 0.5 of one stripe (its inner part), from the floor to above the stripes.
  if (t.has_beacon && rng.uniform01() < params.occlusion_probability) {
    t.occluded = true;
    t.occluded_right = rng.uniform01() < 0.5;
    t.occluded_fraction = rng.uniform(0.5, 0.6);
    const double s_half = 0.5 * g.gap_m;
    double y0 = -s_half, y1 = s_half + t.occluded_fraction * g.stripe_width_m;  // hides the right stripe's inner part
    if (!t.occluded_right) {
      y0 = -(s_half + t.occluded_fraction * g.stripe_width_m);
      y1 = s_half;
    }
    const double frac = rng.uniform(0.35, 0.65);  // where along the sight line the panel stands
    const double x_occ = sensor.x() * frac;
    // The sight line from the sensor to (0, y) crosses x = x_occ at y_s + (y − y_s)(1 − frac).
    auto at_panel = [&](double y) { return sensor.y() + (y - sensor.y()) * (1.0 - frac); };
    const double a = at_panel(y0), b = at_panel(y1);
    const double top = centre_z + 0.5 * g.stripe_height_m + 0.15;
    Rectangle panel;
    panel.center = V3(x_occ, 0.5 * (a + b), 0.5 * top);
    panel.axis_u = V3::UnitY();
    panel.axis_v = V3::UnitZ();
    panel.half_u_m = 0.5 * std::abs(b - a);
    panel.half_v_m = 0.5 * top + 0.1;
    scene.add(panel, Surface::diffuse(float(rng.uniform(10.0, 60.0))));
  }

  // Distractors.
  auto chance = [&]() { return rng.uniform01() < params.distractor_probability; };
  V2 spot;
  const double x_max = room.max_x_m;
  if (chance()) {
    t.distractors |= distractor_clutter;
    const int n = 3 + int(rng.uniform_index(6));
    for (int i = 0; i < n; ++i) {
      // Draws in named locals, in a fixed order (see detail::free_spot).
      const double sz = rng.uniform(0.4, 1.8), sy = rng.uniform(0.3, 1.2), sx = rng.uniform(0.3, 1.2);
      const V3 size(sx, sy, sz);
      if (detail::free_spot(rng, sensor, 0.5 * size.head<2>().norm(), half_width, x_max, y_half, spot)) {
        const float intensity = float(rng.uniform(5.0, 90.0));
        const double box_yaw = rng.uniform(-pi_v<double>, pi_v<double>);
        add_box_on_ground(scene, spot.x(), spot.y(), size, box_yaw, Surface::diffuse(intensity));
      }
    }
  }
  if (chance()) {
    t.distractors |= distractor_people;
    const int n = 1 + int(rng.uniform_index(3));
    for (int i = 0; i < n; ++i)
      if (detail::free_spot(rng, sensor, 0.3, half_width, x_max, y_half, spot)) add_person(scene, spot.x(), spot.y());
  }
  // Facing helper: a distractor at p faces the sensor (so it is seen well).
  auto facing_sensor = [&](const V2& p) { return std::atan2(sensor.y() - p.y(), sensor.x() - p.x()); };
  if (chance()) {
    t.distractors |= distractor_bright_diffuse;
    const int n = 1 + int(rng.uniform_index(2));
    for (int i = 0; i < n; ++i)
      if (detail::free_spot(rng, sensor, 0.6, half_width, x_max, y_half, spot)) {
        const float intensity = float(rng.uniform(120.0, 250.0));  // saturates at 100
        const double h = rng.uniform(0.4, 1.0), w = rng.uniform(0.4, 1.2), z = rng.uniform(0.6, 1.4);
        scene.add(Rectangle::vertical(V3(spot.x(), spot.y(), z), facing_sensor(spot), w, h), Surface::diffuse(intensity));
      }
  }
  if (chance()) {
    t.distractors |= distractor_sign;
    if (detail::free_spot(rng, sensor, 0.4, half_width, x_max, y_half, spot)) {
      const float intensity = float(rng.uniform(150.0, 250.0));
      const double h = rng.uniform(0.3, 0.6), w = rng.uniform(0.25, 0.6), z = rng.uniform(0.8, 1.6);
      scene.add(Rectangle::vertical(V3(spot.x(), spot.y(), z), facing_sensor(spot), w, h), Surface::retro(intensity));
    }
  }
  if (chance()) {
    t.distractors |= distractor_wrong_pair;
    if (detail::free_spot(rng, sensor, 1.2, half_width, x_max, y_half, spot)) {
      const double k = rng.uniform01() < 0.5 ? rng.uniform(1.6, 2.4) : rng.uniform(0.3, 0.55);
      const double yaw_f = facing_sensor(spot);
      const V3 along(-std::sin(yaw_f), std::cos(yaw_f), 0.0);
      const V3 c(spot.x(), spot.y(), rng.uniform(0.6, 1.2));
      const float refl = float(rng.uniform(170.0, 250.0));
      detail::add_patch(scene, c - 0.5 * k * sw * along, yaw_f, g.stripe_width_m, g.stripe_height_m, refl);
      detail::add_patch(scene, c + 0.5 * k * sw * along, yaw_f, g.stripe_width_m, g.stripe_height_m, refl);
    }
  }
  if (chance()) {
    t.distractors |= distractor_corner_pair;
    if (detail::free_spot(rng, sensor, 1.0, half_width, x_max, y_half, spot)) {
      // A box whose corner points at the sensor; one stripe patch on each of the two seen faces,
      // centred so that the two patches are s + w apart (the beacon's spacing).
      const double edge = rng.uniform(0.9, 1.4);
      const double to_sensor = facing_sensor(spot);
      const double box_yaw = to_sensor - pi_v<double> / 4;  // its +x and +y faces look toward the sensor
      add_box_on_ground(scene, spot.x(), spot.y(), V3(edge, edge, 1.8), box_yaw, Surface::diffuse(40.f));
      const V2 n1(std::cos(box_yaw), std::sin(box_yaw));                    // +x face normal
      const V2 n2(std::cos(box_yaw + pi_v<double> / 2), std::sin(box_yaw + pi_v<double> / 2));  // +y face normal
      const V2 corner = spot + 0.5 * edge * (n1 + n2);
      const double a = sw / std::sqrt(2.0);  // each patch centre this far from the corner edge
      const double z = rng.uniform(0.6, 1.2);
      const float refl = float(rng.uniform(170.0, 250.0));
      const V2 c1 = corner - a * n2 + 0.002 * n1, c2 = corner - a * n1 + 0.002 * n2;
      detail::add_patch(scene, V3(c1.x(), c1.y(), z), box_yaw, g.stripe_width_m, g.stripe_height_m, refl);
      detail::add_patch(scene, V3(c2.x(), c2.y(), z), box_yaw + pi_v<double> / 2, g.stripe_width_m, g.stripe_height_m, refl);
    }
  }
  if (chance()) {
    t.distractors |= distractor_vests;
    const int n = 1 + int(rng.uniform_index(2));
    PersonSpec vest;
    vest.reflective_vest = true;
    for (int i = 0; i < n; ++i)
      if (detail::free_spot(rng, sensor, 0.3, half_width, x_max, y_half, spot)) {
        vest.vest_surface = Surface::retro(float(rng.uniform(150.0, 250.0)));
        add_person(scene, spot.x(), spot.y(), vest);
      }
  }
  if (chance()) {
    t.distractors |= distractor_twin_vests;
    if (detail::free_spot(rng, sensor, 1.0, half_width, x_max, y_half, spot)) {
      const double yaw_f = facing_sensor(spot);
      const V2 along(-std::sin(yaw_f), std::cos(yaw_f));
      PersonSpec vest;
      vest.reflective_vest = true;
      vest.radius_m = rng.uniform(0.15, 0.22);
      vest.vest_surface = Surface::retro(float(rng.uniform(150.0, 250.0)));
      for (const double side : {-0.5, 0.5}) {
        const V2 p = spot + side * sw * along;
        add_person(scene, p.x(), p.y(), vest);
      }
    }
  }
  return t;
}

}  // namespace lidarloc::sim
