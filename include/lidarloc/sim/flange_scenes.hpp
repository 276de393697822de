#pragma once
/// @file
/// Synthetic LiDAR + camera scenes for the flange locator (paper 003 §4.2's test rig): two flanges
/// side by side on pipes, a chassis bracket below them, pipes further back, a wall, the ground and
/// clutter, seen by a 16-line LiDAR (RoboSense RS-16-like: ±15°, 2° apart, 0.2° azimuth steps,
/// ±2 cm range noise) and a pinhole camera with lens distortion, mounted as in the paper
/// (eq. (3)–(4): the LiDAR 0.78 m behind and 0.11 m above the camera).
///
/// A flange is modelled as a solid part: the face (an annulus, outer and hole radius), its side
/// wall (a cylinder of the outer radius, `flange_thickness_m` deep), the bore (the hole's inner
/// wall, closed far behind) and the pipe. At oblique views the side wall and the bore are seen
/// right next to the face's edges, within the range noise of the face plane — as on a real rig.
///
/// The camera side is simulated at the level of a circle detector's output: for each flange the
/// outer edge and the hole are detected with given probabilities, each as (u, v, r) = the centre
/// of the true image ellipse (through the distortion; not the projection of the 3D centre) plus
/// Gaussian pixel noise, r = the mean semi-axis plus noise; duplicates and spurious circles
/// (anywhere, any radius in the detector's range) are added. Edge pixels of the outer ellipse can
/// be drawn too, for the monocular ellipse baseline.
///
/// Stray circles (off by default, so the default scenes keep their seeds): circles whose pixel
/// radius matches one of the flanges' circles (outer edge or hole), near the pair in the image —
///  - bolt heads (a solid disc with a short side wall) and pipe ends (a thin-walled tube, closed
///    far behind), real 3D objects sized so that their image radius matches the flange circle
///    while they stand at another depth: camera depth = (1 ± [offset_min, offset_max]) × the
///    depth of the flange they mimic;
///  - pure image artefacts (a Hough circle with no 3D structure behind it).
/// Each is detected (one circle, the detector's noise) in addition to the circles above.
///
/// Frames: the scene's world frame IS the LiDAR frame (T_world_sensor = identity); truth is given
/// in the camera frame (x right, y down, z optical axis) and the LiDAR frame. Heap: the scene and
/// the output vectors. Thread safety: pure functions of their arguments (and the Rng).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lidarloc/camera/conic.hpp"
#include "lidarloc/camera/extrinsics.hpp"
#include "lidarloc/camera/pinhole_camera.hpp"
#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/rigid3.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/flange/candidates.hpp"
#include "lidarloc/flange/flange_geometry.hpp"
#include "lidarloc/sim/lidar_model.hpp"
#include "lidarloc/sim/primitives.hpp"
#include "lidarloc/sim/scene.hpp"
#include "lidarloc/sim/scene_builders.hpp"

namespace lidarloc::sim {

/// 16-line LiDAR like the paper's RoboSense RS-16: −15°…+15° in 2° steps, 1800 columns (0.2°) at
/// 10 Hz, 0.4–150 m, Gaussian range noise σ.
inline LidarModel rs16_model(double range_sigma_m = 0.02) {
  LidarModel m = LidarModel::uniform(16, deg_to_rad(-15.0), deg_to_rad(15.0), 1800);
  m.min_range_m = 0.4;
  m.max_range_m = 150.0;
  m.range_noise_sigma_m = range_sigma_m;
  m.range_resolution_m = 0.0;
  return m;
}

/// The paper's camera (eq. (2)) with a webcam's mild barrel distortion (the paper prints none).
inline PinholeCamera<double> flange_sim_camera() {
  PinholeCamera<double> c = PinholeCamera<double>::paper_c270();
  c.distortion = {-0.08, 0.12, 0.0008, -0.0006, 0.0};
  return c;
}

struct FlangeSceneParams {
  FlangeGeometry geometry;
  double flange_thickness_m = 0.02;
  double pipe_length_m = 0.6;
  double flange_spacing_m = 0.45;   ///< between the two flange centres
  double min_depth_m = 1.0;         ///< camera z of the right (target) flange centre
  double max_depth_m = 2.5;
  double min_yaw_rad = 0.0;         ///< |rotation of the faces about the camera's vertical| ∈ [min, max]
  double max_yaw_rad = deg_to_rad(45.0);
  double max_pitch_rad = deg_to_rad(5.0);
  double max_offset_ratio = 0.1;    ///< pair centre x, y within ± this × depth of the optical axis
  bool with_bracket = true;
  int background_pipes = 2;
  int clutter_boxes = 4;
  double wall_distance_m = 4.5;     ///< LiDAR x of the back wall (0 = none)
  double ground_z_m = -1.0;         ///< LiDAR z of the ground (NaN = none)
  PinholeCamera<double> camera = flange_sim_camera();
  Rigid3d T_cam_lidar = paper_extrinsics<double>();
  // Detector simulation.
  double center_sigma_px = 1.0;
  double radius_sigma_px = 1.0;
  double p_outer = 0.95;
  double p_hole = 0.85;
  double p_duplicate = 0.3;
  double spurious_mean = 1.5;       ///< Poisson mean of spurious circles per image
  double spurious_min_r_px = 10, spurious_max_r_px = 110;
  double edge_sigma_px = 0.5;
  int edge_points = 72;
  // Stray circles of a flange circle's pixel radius (see the file comment; 0 = none).
  double stray_object_mean = 0.0;      ///< Poisson mean of stray 3D objects (bolt heads, pipe ends) per scene
  double stray_artefact_mean = 0.0;    ///< Poisson mean of pure image artefacts per image
  double stray_pipe_end_share = 0.5;   ///< share of the stray objects that are pipe ends (the rest bolt heads)
  double stray_hole_share = 0.3;       ///< share of the strays that mimic a hole circle (the rest an outer edge)
  double stray_depth_offset_min = 0.05;  ///< |object depth / mimicked flange depth − 1| ∈ [min, max]
  double stray_depth_offset_max = 0.25;
  double stray_max_tilt_rad = deg_to_rad(15.0);  ///< object face: the rig's normal turned by up to this about the vertical
  double stray_region_outer_radii = 5.0;  ///< image region: the pair's box grown by this × the outer pixel radius
  double stray_min_separation_outer_radii = 2.5;  ///< from either flange's image centre and from other strays
  double pipe_end_wall_share = 0.15;   ///< a pipe end's wall thickness / its radius

  Status validate() const {
    auto bad = [](const char* w) { return Status(ErrorCode::invalid_argument, std::string("FlangeSceneParams: ") + w); };
    if (Status s = geometry.validate(); !s.ok()) return s;
    if (!(flange_thickness_m > 0.0) || !(pipe_length_m > flange_thickness_m)) return bad("thickness/pipe length");
    if (!(flange_spacing_m > geometry.outer_diameter_m)) return bad("flange_spacing_m must exceed the outer diameter");
    if (!(min_depth_m > 0.3) || !(max_depth_m >= min_depth_m)) return bad("depth range");
    if (!(min_yaw_rad >= 0.0) || !(max_yaw_rad >= min_yaw_rad) || !(max_yaw_rad < deg_to_rad(80.0))) return bad("yaw range");
    if (!(max_pitch_rad >= 0.0) || !(max_offset_ratio >= 0.0)) return bad("pitch/offset");
    if (Status s = camera.validate(); !s.ok()) return s;
    if (!(center_sigma_px >= 0.0) || !(radius_sigma_px >= 0.0) || !(edge_sigma_px >= 0.0)) return bad("noise sigmas");
    if (!(p_outer >= 0 && p_outer <= 1 && p_hole >= 0 && p_hole <= 1 && p_duplicate >= 0 && p_duplicate <= 1))
      return bad("probabilities must be in [0, 1]");
    if (!(spurious_mean >= 0.0)) return bad("spurious_mean");
    if (!(stray_object_mean >= 0.0) || !(stray_artefact_mean >= 0.0) || !(stray_object_mean <= 50.0) || !(stray_artefact_mean <= 50.0))
      return bad("stray_object_mean / stray_artefact_mean must be in [0, 50]");
    if (!(stray_pipe_end_share >= 0 && stray_pipe_end_share <= 1 && stray_hole_share >= 0 && stray_hole_share <= 1))
      return bad("stray shares must be in [0, 1]");
    if (!(stray_depth_offset_min >= 0.0) || !(stray_depth_offset_max >= stray_depth_offset_min) || !(stray_depth_offset_max < 0.9))
      return bad("stray depth offsets: 0 <= min <= max < 0.9");
    if (!(stray_max_tilt_rad >= 0.0 && stray_max_tilt_rad < deg_to_rad(60.0))) return bad("stray_max_tilt_rad must be in [0, 60 deg)");
    if (!(stray_region_outer_radii > 0.0) || !(stray_min_separation_outer_radii >= 0.0)) return bad("stray region / separation");
    if (!(pipe_end_wall_share > 0.0 && pipe_end_wall_share < 1.0)) return bad("pipe_end_wall_share must be in (0, 1)");
    return {};
  }
};

/// Truth of one flange.
struct FlangeTruth {
  Eigen::Vector3d center_cam = Eigen::Vector3d::Zero(), normal_cam = -Eigen::Vector3d::UnitZ();  ///< normal toward the camera
  Eigen::Vector3d center_lidar = Eigen::Vector3d::Zero(), normal_lidar = -Eigen::Vector3d::UnitX();
  Ellipse2<double> outer_image, hole_image;  ///< image ellipses (distorted image, pixels)
  PrimitiveId face_id = kNoHit;
};

enum class StrayKind : std::uint8_t { bolt_head, pipe_end, artefact };

inline const char* to_string(StrayKind k) {
  switch (k) {
    case StrayKind::bolt_head: return "bolt_head";
    case StrayKind::pipe_end: return "pipe_end";
    case StrayKind::artefact: return "artefact";
  }
  return "unknown";
}

/// Truth of one stray circle.
struct StrayCircleTruth {
  StrayKind kind = StrayKind::artefact;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  ///< image centre (distorted image), px
  double radius_px = 0;          ///< mean semi-axis of its image (artefact: the drawn radius), px
  bool mimics_hole = false;      ///< its pixel radius is a hole circle's (else an outer edge's)
  int mimics_flange = 1;         ///< the flange whose circle it copies: 0 left, 1 right
  /// 3D objects: camera depth of the object / camera depth of the flange it mimics (NaN: artefact).
  double depth_ratio = std::numeric_limits<double>::quiet_NaN();
  Eigen::Vector3d center_cam = Eigen::Vector3d::Zero();  ///< 3D objects: face centre, camera frame
};

struct FlangeSceneTruth {
  FlangeTruth flanges[2];  ///< [0] left (smaller u), [1] right
  double yaw_rad = 0, pitch_rad = 0;
  bool ok = false;         ///< false when no placement with both flanges in view was found
  std::vector<StrayCircleTruth> strays;  ///< stray circles of a flange circle's pixel radius (see the file comment)
};

namespace detail {
inline bool image_ellipse(const PinholeCamera<double>& cam, const Eigen::Vector3d& c, const Eigen::Vector3d& n, double r,
                          Ellipse2<double>& out) {
  const Eigen::Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1);
  Eigen::Vector2d pts[72];
  for (int i = 0; i < 72; ++i) {
    const double a = 2.0 * pi_v<double> * i / 72.0;
    if (!cam.project(c + r * (std::cos(a) * e1 + std::sin(a) * e2), pts[i])) return false;
  }
  const EllipseFitResult<double> f = fit_ellipse<double>(Span<const Eigen::Vector2d>(pts, 72));
  if (!f.ok()) return false;
  out = f.ellipse;
  return true;
}

inline std::size_t poisson(Rng& rng, double mean) {
  const double l = std::exp(-mean);
  std::size_t k = 0;
  double p = rng.uniform01();
  while (p > l && k < 1000) {
    p *= rng.uniform01();
    ++k;
  }
  return k;
}
/// An open tube (a cylinder without caps) of `radius` from `base` along the unit `axis` for
/// `height`: a flange's side wall, bore and pipe, a bolt head's side, a pipe end.
inline Cylinder open_tube(const Eigen::Vector3d& base, const Eigen::Vector3d& axis, double radius, double height) {
  Cylinder c;
  c.base_center = base;
  c.axis = axis;
  c.radius_m = radius;
  c.height_m = height;
  c.capped = false;
  return c;
}

/// A stray's image position: in the pair's box grown by stray_region_outer_radii outer radii, at
/// least stray_min_separation_outer_radii outer radii from either flange and from earlier strays.
inline bool stray_position(const FlangeSceneParams& p, const FlangeSceneTruth& t, double outer_px, Rng& rng, Eigen::Vector2d& out) {
  const Eigen::Vector2d l = t.flanges[0].outer_image.center, r = t.flanges[1].outer_image.center;
  const double grow = p.stray_region_outer_radii * outer_px, sep = p.stray_min_separation_outer_radii * outer_px;
  const double u0 = std::max(0.0, std::min(l.x(), r.x()) - grow), u1 = std::min(double(p.camera.width), std::max(l.x(), r.x()) + grow);
  const double v0 = std::max(0.0, std::min(l.y(), r.y()) - grow), v1 = std::min(double(p.camera.height), std::max(l.y(), r.y()) + grow);
  for (int attempt = 0; attempt < 50; ++attempt) {
    const double u = rng.uniform(u0, u1), v = rng.uniform(v0, v1);  // named draws, fixed order
    const Eigen::Vector2d c(u, v);
    bool clear = (c - l).norm() >= sep && (c - r).norm() >= sep;
    for (const StrayCircleTruth& s : t.strays) clear = clear && (c - s.pixel).norm() >= sep;
    if (!clear) continue;
    out = c;
    return true;
  }
  return false;
}

/// Stray objects (bolt heads, pipe ends: added to `scene`) and image artefacts into t.strays.
inline void add_strays(const FlangeSceneParams& p, const Eigen::Vector3d& n_cam, Rng& rng, FlangeSceneTruth& t, Scene& scene) {
  const Rigid3d T_lc = p.T_cam_lidar.inverse();
  const std::size_t objects = p.stray_object_mean > 0.0 ? poisson(rng, p.stray_object_mean) : 0;
  const std::size_t artefacts = p.stray_artefact_mean > 0.0 ? poisson(rng, p.stray_artefact_mean) : 0;
  for (std::size_t k = 0; k < objects + artefacts; ++k) {
    StrayCircleTruth s;
    const bool object = k < objects;
    const double kind_draw = rng.uniform01(), hole_draw = rng.uniform01(), side_draw = rng.uniform01();
    s.kind = !object ? StrayKind::artefact : (kind_draw < p.stray_pipe_end_share ? StrayKind::pipe_end : StrayKind::bolt_head);
    s.mimics_hole = hole_draw < p.stray_hole_share && p.geometry.hole_radius_m() > 0.0;
    s.mimics_flange = side_draw < 0.5 ? 0 : 1;
    const FlangeTruth& f = t.flanges[s.mimics_flange];
    const Ellipse2<double>& mimic = s.mimics_hole ? f.hole_image : f.outer_image;
    const double outer_px = 0.5 * (f.outer_image.a + f.outer_image.b);
    if (!stray_position(p, t, outer_px, rng, s.pixel)) continue;
    if (!object) {
      s.radius_px = 0.5 * (mimic.a + mimic.b);
      t.strays.push_back(s);
      continue;
    }
    const double offset = rng.uniform(p.stray_depth_offset_min, p.stray_depth_offset_max);
    const double sign = rng.uniform01() < 0.5 ? -1.0 : 1.0;
    const double tilt = rng.uniform(-p.stray_max_tilt_rad, p.stray_max_tilt_rad);
    s.depth_ratio = 1.0 + sign * offset;
    const double depth = s.depth_ratio * f.center_cam.z();
    // Same image size at depth ratio s: the physical radius scales with s.
    const double radius = s.depth_ratio * (s.mimics_hole ? p.geometry.hole_radius_m() : p.geometry.outer_radius_m());
    const Eigen::Vector3d n = Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitY()) * n_cam;
    if (!p.camera.back_project(s.pixel, depth, s.center_cam)) continue;
    Ellipse2<double> image;
    if (!image_ellipse(p.camera, s.center_cam, n, radius, image)) continue;
    s.pixel = image.center;
    s.radius_px = 0.5 * (image.a + image.b);
    const Eigen::Vector3d c = T_lc * s.center_cam, nl = T_lc.linear() * n;
    const double deep = s.kind == StrayKind::pipe_end ? p.pipe_length_m : 0.6 * radius;
    const double inner = s.kind == StrayKind::pipe_end ? (1.0 - p.pipe_end_wall_share) * radius : 0.0;
    scene.add(Disc{c, nl, radius, inner}, Surface{50.f});
    scene.add(open_tube(c - deep * nl, nl, radius, deep), Surface{40.f});  // a bolt head's side, a pipe's outside
    if (s.kind == StrayKind::pipe_end) {
      scene.add(open_tube(c - deep * nl, nl, inner, deep), Surface{30.f});  // the pipe's inside, closed at the far end
      scene.add(Disc{c - deep * nl, nl, inner, 0.0}, Surface{30.f});
    }
    t.strays.push_back(s);
  }
}
}  // namespace detail

/// Builds a random two-flange scene into `scene` (cleared first), in the LiDAR frame.
inline FlangeSceneTruth make_flange_scene(const FlangeSceneParams& p, Rng& rng, Scene& scene) {
  FlangeSceneTruth t;
  scene.clear();
  const PinholeCamera<double>& cam = p.camera;
  const Rigid3d T_lc = p.T_cam_lidar.inverse();
  const double ro = p.geometry.outer_radius_m(), rh = p.geometry.hole_radius_m();
  Eigen::Vector3d h, up, n_cam, pair;
  for (int attempt = 0; attempt < 100 && !t.ok; ++attempt) {
    // Random draws go into named locals, in a fixed order: the order in which a call's arguments are
    // evaluated is unspecified, so draws inside one call would make the scene depend on the compiler.
    // (The order kept is the one g++ used, so every seed keeps its scene.)
    const double yaw_magnitude = rng.uniform(p.min_yaw_rad, p.max_yaw_rad);
    const double yaw = yaw_magnitude * (rng.uniform01() < 0.5 ? -1.0 : 1.0);
    const double pitch = rng.uniform(-p.max_pitch_rad, p.max_pitch_rad);
    // Rotation of the rig in the camera frame: yaw about the vertical (camera y), then pitch.
    const Eigen::Matrix3d rot =
        (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX())).toRotationMatrix();
    n_cam = rot * Eigen::Vector3d(0, 0, -1);
    h = rot * Eigen::Vector3d::UnitX();
    up = rot * Eigen::Vector3d(0, -1, 0);
    const double z_right = rng.uniform(p.min_depth_m, p.max_depth_m);
    const double ox = rng.uniform(-p.max_offset_ratio, p.max_offset_ratio), oy = rng.uniform(-p.max_offset_ratio, p.max_offset_ratio);
    const Eigen::Vector3d right_dir = 0.5 * p.flange_spacing_m * h;
    pair = Eigen::Vector3d(0, 0, z_right - right_dir.z());
    pair.x() = ox * pair.z();
    pair.y() = oy * pair.z();
    const Eigen::Vector3d centers[2] = {pair - right_dir, pair + right_dir};
    bool fine = true;
    for (int k = 0; k < 2 && fine; ++k) {
      FlangeTruth& f = t.flanges[k];
      f.center_cam = centers[k];
      f.normal_cam = n_cam;
      fine = detail::image_ellipse(cam, f.center_cam, n_cam, ro, f.outer_image) &&
             detail::image_ellipse(cam, f.center_cam, n_cam, rh, f.hole_image) &&
             cam.in_image(f.outer_image.center, f.outer_image.a + 2.0);
    }
    if (!fine || t.flanges[0].outer_image.center.x() >= t.flanges[1].outer_image.center.x()) continue;
    t.yaw_rad = yaw;
    t.pitch_rad = pitch;
    t.ok = true;
  }
  if (!t.ok) return t;

  // Geometry in the LiDAR frame.
  const Eigen::Matrix3d R_lc = T_lc.linear();
  const Eigen::Vector3d n_l = R_lc * n_cam, h_l = R_lc * h, up_l = R_lc * up;
  const double L = p.pipe_length_m, th = p.flange_thickness_m;
  for (FlangeTruth& f : t.flanges) {
    f.center_lidar = T_lc * f.center_cam;
    f.normal_lidar = n_l;
    const Eigen::Vector3d c = f.center_lidar;
    f.face_id = add_flange(scene, c, n_l, ro, rh, Surface{45.f});
    scene.add(detail::open_tube(c - th * n_l, n_l, ro, th), Surface{40.f});  // the flange's side wall
    scene.add(Disc{c - th * n_l, n_l, ro, rh + 0.004}, Surface{40.f});  // back of the flange
    scene.add(detail::open_tube(c - L * n_l, n_l, rh, L), Surface{30.f});  // the hole's inner wall, closed at the far end
    scene.add(Disc{c - L * n_l, n_l, rh, 0.0}, Surface{30.f});
    scene.add(detail::open_tube(c - L * n_l, n_l, rh + 0.004, L - th), Surface{35.f});  // the pipe
  }
  const Eigen::Vector3d pair_l = T_lc * pair;
  if (p.with_bracket) {
    Box b;
    b.center = pair_l - 0.3 * n_l - 0.12 * up_l;
    b.rotation.col(0) = h_l;
    b.rotation.col(1) = up_l;
    b.rotation.col(2) = h_l.cross(up_l);
    b.half_extents_m = Eigen::Vector3d(0.5 * p.flange_spacing_m + 0.2, 0.03, 0.05);
    scene.add(b, Surface{25.f});
  }
  for (int k = 0; k < p.background_pipes; ++k) {
    Cylinder c;
    const double back = rng.uniform(0.5, 1.2), height = rng.uniform(-0.3, 0.3), len = rng.uniform(1.0, 2.0);
    c.base_center = pair_l - back * n_l + height * up_l - 0.5 * len * h_l;
    c.axis = h_l;
    c.radius_m = rng.uniform(0.03, 0.08);
    c.height_m = len;
    scene.add(c, Surface{float(rng.uniform(20, 60))});
  }
  if (p.wall_distance_m > 0.0) scene.add(Plane{Eigen::Vector3d::UnitX(), std::max(p.wall_distance_m, pair_l.x() + 1.5)}, Surface{55.f});
  if (std::isfinite(p.ground_z_m)) add_ground(scene, p.ground_z_m, Surface{20.f});
  for (int k = 0; k < p.clutter_boxes; ++k) {
    const double x = rng.uniform(pair_l.x() + 0.8, pair_l.x() + 2.5), y = rng.uniform(-2.5, 2.5);
    const float intensity = float(rng.uniform(10, 80));  // named draws, fixed order (see above)
    const double yaw = rng.uniform(-3.1, 3.1);
    const double sz = rng.uniform(0.3, 1.5), sy = rng.uniform(0.2, 0.8), sx = rng.uniform(0.2, 0.8);
    add_box_on_ground(scene, x, y, Eigen::Vector3d(sx, sy, sz), yaw, Surface{intensity},
                      std::isfinite(p.ground_z_m) ? p.ground_z_m : -1.0);
  }
  // Strays last, and only when asked for: the draws above (hence every default scene) are unchanged.
  if (p.stray_object_mean > 0.0 || p.stray_artefact_mean > 0.0) detail::add_strays(p, n_cam, rng, t, scene);
  return t;
}

/// Detector output for a scene (appended to `out` after clearing it).
inline void simulate_flange_candidates(const FlangeSceneTruth& t, const FlangeSceneParams& p, Rng& rng,
                                       std::vector<CircleCandidate>& out) {
  out.clear();
  if (!t.ok) return;
  auto detect = [&](const Ellipse2<double>& e) {
    CircleCandidate c;
    c.u = e.center.x() + rng.normal(0.0, p.center_sigma_px);
    c.v = e.center.y() + rng.normal(0.0, p.center_sigma_px);
    c.r = std::max(1.0, 0.5 * (e.a + e.b) + rng.normal(0.0, p.radius_sigma_px));
    c.score = 1.0;
    out.push_back(c);
  };
  for (const FlangeTruth& f : t.flanges) {
    if (rng.uniform01() < p.p_outer) detect(f.outer_image);
    if (rng.uniform01() < p.p_duplicate) detect(f.outer_image);
    if (rng.uniform01() < p.p_hole) detect(f.hole_image);
  }
  const std::size_t spurious = detail::poisson(rng, p.spurious_mean);
  for (std::size_t k = 0; k < spurious; ++k) {
    CircleCandidate c;
    c.u = rng.uniform(0.0, double(p.camera.width));
    c.v = rng.uniform(0.0, double(p.camera.height));
    c.r = rng.uniform(p.spurious_min_r_px, p.spurious_max_r_px);
    c.score = 0.5;
    out.push_back(c);
  }
  for (const StrayCircleTruth& s : t.strays) {
    CircleCandidate c;
    c.u = s.pixel.x() + rng.normal(0.0, p.center_sigma_px);
    c.v = s.pixel.y() + rng.normal(0.0, p.center_sigma_px);
    c.r = std::max(1.0, s.radius_px + rng.normal(0.0, p.radius_sigma_px));
    c.score = 0.5;
    out.push_back(c);
  }
  // Detector output order carries no meaning: shuffle (Fisher–Yates).
  for (std::size_t i = out.size(); i > 1; --i) std::swap(out[i - 1], out[rng.uniform_index(std::uint32_t(i))]);
}

/// Noisy edge pixels of a flange's outer edge in the (distorted) image.
inline void simulate_edge_pixels(const FlangeTruth& f, const FlangeSceneParams& p, Rng& rng,
                                 std::vector<Eigen::Vector2d>& out) {
  out.clear();
  const Eigen::Vector3d e1 = f.normal_cam.unitOrthogonal(), e2 = f.normal_cam.cross(e1);
  for (int i = 0; i < p.edge_points; ++i) {
    const double a = 2.0 * pi_v<double> * (i + rng.uniform01()) / p.edge_points;
    Eigen::Vector2d px;
    if (!p.camera.project(f.center_cam + p.geometry.outer_radius_m() * (std::cos(a) * e1 + std::sin(a) * e2), px)) continue;
    const double ny = rng.normal(0.0, p.edge_sigma_px), nx = rng.normal(0.0, p.edge_sigma_px);  // fixed order
    out.push_back(px + Eigen::Vector2d(nx, ny));
  }
}

/// T_cam_lidar with a random calibration error: rotation about a random axis by N(0, σ_rot),
/// translation N(0, σ_t) per axis.
inline Rigid3d perturb_extrinsics(const Rigid3d& T, double sigma_rot_rad, double sigma_t_m, Rng& rng) {
  // Named draws in a fixed order (argument order is unspecified; this is g++'s, seeds keep their data).
  const double az = rng.normal(), ay = rng.normal(), ax = rng.normal();
  Eigen::Vector3d axis(ax, ay, az);
  if (!(axis.norm() > 0)) axis = Eigen::Vector3d::UnitZ();
  Rigid3d out = T;
  out.linear() = Eigen::AngleAxisd(rng.normal(0.0, sigma_rot_rad), axis.normalized()).toRotationMatrix() * T.linear();
  const double tz = rng.normal(0.0, sigma_t_m), ty = rng.normal(0.0, sigma_t_m), tx = rng.normal(0.0, sigma_t_m);
  out.translation() += Eigen::Vector3d(tx, ty, tz);
  return out;
}

}  // namespace lidarloc::sim
