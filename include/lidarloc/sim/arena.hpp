#pragma once
/// @file
/// MbzircArena — an MBZIRC 2020 challenge-2-like arena for the brick pipeline (paper 002, §1.2.1,
/// §4): 60 m × 40 m (x ∈ [−30, 30], y ∈ [−20, 20]), the four UGV brick piles in their pattern
/// (BrickPatternModel::mbzirc2020(), k_pile of Table 4.1, or closer: pile_gap_m), the W-shaped UAV destination wall
/// (k_destination), a ridge across the middle (ramps of `slope_rad` up to a plateau — the slope
/// that broke the thesis's fixed-z ground filter, §4.2), people walking, and trees (trunk and
/// crown) along the borders and a few inside. A VLP-16 path: a loop round the piles (front and
/// rear views), across the ridge, a loop round the wall, and back; the sensor `sensor_height_m`
/// above the terrain, pitched and rolled with it.
///
/// Truth: the pattern and wall poses, the pile centres, and the class of every primitive id (so a
/// simulated point's label tells which brick colour, pile and layer it hit, the wall, or none).
/// Deterministic: same params (seed) → same arena and path; people move with frame(k).
/// Heap: building allocates; set_frame() moves the people in place (no allocation).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>
#include <Eigen/Core>
#include "lidarloc/bricks/brick_types.hpp"
#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/rigid3.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/sim/scene.hpp"
#include "lidarloc/sim/scene_builders.hpp"

namespace lidarloc::sim {

struct ArenaParams {
  std::uint64_t seed = 1;
  double half_length_x_m = 30.0;  ///< arena x ∈ [−this, this]
  double half_width_y_m = 20.0;   ///< arena y ∈ [−this, this]
  /// The ridge: ramps of this slope from x = ±(plateau/2 + ramp) up to a plateau of width
  /// slope_plateau_m, across the whole arena.
  double slope_rad = deg_to_rad(8.0);
  double slope_ramp_m = 4.0;
  double slope_plateau_m = 4.0;
  int people = 6;
  double people_speed_m_per_frame = 0.12;
  int trees_border = 14;  ///< trees just outside the arena's long sides
  int trees_inside = 3;   ///< trees inside, away from the piles and the wall
  double wall_height_m = 1.7;
  double sensor_height_m = 0.45;  ///< thesis §4.2
  std::uint32_t frames = 200;     ///< path samples (frames)
  /// Loop round the piles: semi-axes along and across the pattern direction (m).
  double pile_loop_along_m = 6.2, pile_loop_across_m = 3.6;
  /// Gap between neighbouring piles' ends (m; BrickPatternModel::mbzirc2020): 0.5 is k_pile of
  /// Table 4.1 (red–green centres 1.9 m apart); 0.1–0.6 puts adjacent piles 1.5–2 m apart.
  double pile_gap_m = kPileGapM;
  double wall_loop_along_m = 6.5, wall_loop_across_m = 3.8;
  const char* invalid_reason() const {
    if (!(half_length_x_m >= 25.0 && half_width_y_m >= 15.0)) return "ArenaParams: the arena must be at least 50 m x 30 m";
    if (!(slope_rad >= 0.0 && slope_rad < deg_to_rad(20.0))) return "ArenaParams::slope_rad must be in [0, 20 deg)";
    if (!(slope_ramp_m > 0.0 && slope_plateau_m >= 0.0 && slope_ramp_m + 0.5 * slope_plateau_m <= 6.0))
      return "ArenaParams: ramp + plateau/2 must be in (0, 6] m";
    if (people < 0 || people > 100 || trees_border < 0 || trees_border > 200 || trees_inside < 0 || trees_inside > 50)
      return "ArenaParams: people in [0, 100], trees_border in [0, 200], trees_inside in [0, 50]";
    if (!(wall_height_m > 0.3 && wall_height_m < 5.0)) return "ArenaParams::wall_height_m must be in (0.3, 5) m";
    if (!(sensor_height_m > 0.1 && sensor_height_m < 3.0)) return "ArenaParams::sensor_height_m must be in (0.1, 3) m";
    if (frames < 1 || frames > 100000) return "ArenaParams::frames must be in [1, 100000]";
    if (!(pile_gap_m >= 0.1 && pile_gap_m <= 1.5)) return "ArenaParams::pile_gap_m must be in [0.1, 1.5] m";
    if (!(pile_loop_across_m > 2.0 && pile_loop_along_m > 4.5 && pile_loop_along_m < 8.0))
      return "ArenaParams: pile loop semi-axes: across > 2 m, along in (4.5, 8) m";
    if (!(wall_loop_across_m > 2.0 && wall_loop_along_m > 5.0 && wall_loop_along_m < 8.0))
      return "ArenaParams: wall loop semi-axes: across > 2 m, along in (5, 8) m";
    return nullptr;
  }
  Status validate() const {
    if (const char* why = invalid_reason()) return {ErrorCode::invalid_argument, why};
    return {};
  }
};

/// What a primitive is, for the ground truth of a point's label.
struct ArenaPrimitiveTruth {
  BrickClass cls = BrickClass::none;  ///< brick colour, wall, or none (ground, people, trees)
  std::int8_t pile = -1;              ///< pile index (= colour) of a brick
  std::int8_t layer = -1;             ///< layer of a brick
  std::int8_t brick = -1;             ///< index into BrickPatternModel::bricks
  enum Kind : std::uint8_t { ground, brick_k, wall_k, person, tree } kind = ground;
};

class MbzircArena {
 public:
  MbzircArena() = default;
  explicit MbzircArena(const ArenaParams& p) { build(p); }

  /// Builds the arena (scene, truth, path). Invalid params: an empty scene and the reason.
  Status build(const ArenaParams& p) {
    params_ = p;
    scene_.clear();
    truth_.clear();
    path_.clear();
    people_.clear();
    if (Status s = p.validate(); !s.ok()) return s;
    Rng rng(p.seed);
    model_ = BrickPatternModel::mbzirc2020(p.pile_gap_m);
    // Pattern (left of the ridge) and wall (right of it), random poses on flat ground.
    // Random draws go into named locals, in a fixed order: the order in which a call's arguments are
    // evaluated is unspecified, so draws inside one call would make the scene depend on the compiler.
    // (The order kept is the one g++ used, so every seed keeps its scene.)
    {
      const double yaw = rng.uniform(-pi_v<double>, pi_v<double>), y = rng.uniform(-8.0, 8.0), x = rng.uniform(-21.0, -15.0);
      T_map_pattern_ = Pose2d(x, y, yaw);
    }
    {
      const double yaw = rng.uniform(-pi_v<double>, pi_v<double>), y = rng.uniform(-8.0, 8.0), x = rng.uniform(15.0, 21.0);
      T_map_wall_ = Pose2d(x, y, yaw);
    }
    build_terrain();
    for (std::size_t i = 0; i < model_.bricks.size(); ++i) {
      const PatternBrick& b = model_.bricks[i];
      const Eigen::Vector2d c = T_map_pattern_ * Eigen::Vector2d(b.along_m, b.across_m);
      const double z = (double(b.layer) + 0.5) * b.height_m;
      add(add_box(scene_, Eigen::Vector3d(c.x(), c.y(), z), Eigen::Vector3d(b.length_m, b.depth_m, b.height_m),
                  T_map_pattern_.yaw, Surface{40.f}),
          {b.colour, std::int8_t(b.pile), std::int8_t(b.layer), std::int8_t(i), ArenaPrimitiveTruth::brick_k});
    }
    const auto segs = wall_segments_pattern_frame();
    for (const auto& s : segs) {
      const Eigen::Vector2d a = T_map_wall_ * s[0], b = T_map_wall_ * s[1];
      const Eigen::Vector2d c = 0.5 * (a + b), d = b - a;
      add(add_box(scene_, Eigen::Vector3d(c.x(), c.y(), 0.5 * p.wall_height_m),
                  Eigen::Vector3d(d.norm(), 0.2, p.wall_height_m), std::atan2(d.y(), d.x()), Surface{60.f}),
          {BrickClass::wall, -1, -1, -1, ArenaPrimitiveTruth::wall_k});
    }
    // Trees: along the long sides just outside the arena, and a few inside away from the objects.
    for (int t = 0; t < p.trees_border; ++t) {
      const double x = rng.uniform(-p.half_length_x_m, p.half_length_x_m);
      const double y = (t % 2 == 0 ? 1.0 : -1.0) * (p.half_width_y_m + rng.uniform(0.5, 4.0));
      add_tree(x, y, rng);
    }
    for (int t = 0; t < p.trees_inside; ++t) {
      for (int attempt = 0; attempt < 100; ++attempt) {
        const double x = rng.uniform(-p.half_length_x_m + 2, p.half_length_x_m - 2);
        const double y = rng.uniform(-p.half_width_y_m + 2, p.half_width_y_m - 2);
        if (!far_from_objects(x, y, 3.0) || std::abs(x) < ridge_half_extent() + 1.0) continue;
        add_tree(x, y, rng);
        break;
      }
    }
    build_path();
    // People: random walkers, kept 1.5 m from the bricks and the wall.
    for (int k = 0; k < p.people; ++k) {
      Walker w;
      for (int attempt = 0; attempt < 200; ++attempt) {
        w.x = rng.uniform(-p.half_length_x_m + 1, p.half_length_x_m - 1);
        w.y = rng.uniform(-p.half_width_y_m + 1, p.half_width_y_m - 1);
        if (far_from_objects(w.x, w.y, 1.5)) break;
      }
      w.heading = rng.uniform(-pi_v<double>, pi_v<double>);
      const std::uint64_t high = rng.next_u32(), low = rng.next_u32();  // named: see the constructor
      w.turn_seed = (high << 32) | low;
      w.x0 = w.x;
      w.y0 = w.y;
      w.heading0 = w.heading;
      PersonSpec spec;
      spec.radius_m = 0.2;
      w.id = add(add_person(scene_, w.x, w.y, spec, terrain_height(w.x, w.y)), {BrickClass::none, -1, -1, -1, ArenaPrimitiveTruth::person});
      people_.push_back(w);
    }
    frame_ = 0;
    return {};
  }

  const ArenaParams& params() const { return params_; }
  const Scene& scene() const { return scene_; }
  const BrickPatternModel& model() const { return model_; }
  Pose2d T_map_pattern() const { return T_map_pattern_; }
  Pose2d T_map_wall() const { return T_map_wall_; }
  /// Centre of the pile of colour c (map frame).
  Eigen::Vector2d pile_center(BrickClass c) const { return model_.pile_center(T_map_pattern_, c); }
  /// Truth of primitive `id` (kNoHit or unknown: kind ground, class none).
  ArenaPrimitiveTruth truth(PrimitiveId id) const { return id < truth_.size() ? truth_[id] : ArenaPrimitiveTruth{}; }
  std::size_t frame_count() const { return path_.size(); }
  /// Sensor pose of frame k in the map frame.
  const Rigid3d& sensor_pose(std::size_t k) const { return path_[std::min(k, path_.size() - 1)]; }
  /// Terrain height at (x, y): 0 outside the ridge.
  double terrain_height(double x, double /*y*/) const {
    const double ax = std::abs(x), half_p = 0.5 * params_.slope_plateau_m, top = ramp_rise();
    if (ax <= half_p) return top;
    if (ax >= half_p + params_.slope_ramp_m) return 0.0;
    return top * (1.0 - (ax - half_p) / params_.slope_ramp_m);
  }
  /// Moves the people to where they are in frame k (deterministic in k; no allocation).
  void set_frame(std::size_t k) {
    if (k < frame_) {
      for (Walker& w : people_) {
        w.x = w.x0;
        w.y = w.y0;
        w.heading = w.heading0;
      }
      frame_ = 0;
    }
    for (; frame_ < k; ++frame_)
      for (Walker& w : people_) step(w, frame_);
    for (const Walker& w : people_) {
      Cylinder& c = scene_.cylinder(w.id);
      c.base_center = Eigen::Vector3d(w.x, w.y, terrain_height(w.x, w.y));
    }
  }

 private:
  struct Walker {
    double x = 0, y = 0, heading = 0, x0 = 0, y0 = 0, heading0 = 0;
    std::uint64_t turn_seed = 0;
    PrimitiveId id = kNoHit;
  };
  double ramp_rise() const { return params_.slope_ramp_m * std::tan(params_.slope_rad); }
  double ridge_half_extent() const { return 0.5 * params_.slope_plateau_m + params_.slope_ramp_m; }

  PrimitiveId add(PrimitiveId id, ArenaPrimitiveTruth t) {
    if (truth_.size() <= id) truth_.resize(std::size_t(id) + 1);
    truth_[id] = t;
    return id;
  }

  void build_terrain() {
    add(add_ground(scene_, 0.0, Surface{20.f}), {});
    const double hp = 0.5 * params_.slope_plateau_m, r = params_.slope_ramp_m, top = ramp_rise();
    const double half_y = params_.half_width_y_m + 8.0;
    if (top <= 0.0) return;
    for (int side = -1; side <= 1; side += 2) {
      Rectangle ramp;
      ramp.center = Eigen::Vector3d(side * (hp + 0.5 * r), 0.0, 0.5 * top);
      ramp.axis_u = Eigen::Vector3d::UnitY();
      ramp.axis_v = Eigen::Vector3d(-side * r, 0.0, top).normalized();
      ramp.half_u_m = half_y;
      ramp.half_v_m = 0.5 * std::hypot(r, top);
      add(scene_.add(ramp, Surface{20.f}), {});
    }
    if (hp > 0.0) {
      Rectangle plateau;
      plateau.center = Eigen::Vector3d(0.0, 0.0, top);
      plateau.axis_u = Eigen::Vector3d::UnitX();
      plateau.axis_v = Eigen::Vector3d::UnitY();
      plateau.half_u_m = hp;
      plateau.half_v_m = half_y;
      add(scene_.add(plateau, Surface{20.f}), {});
    }
  }

  void add_tree(double x, double y, Rng& rng) {
    const double trunk = rng.uniform(0.1, 0.25), h = rng.uniform(3.0, 6.0);
    const double z0 = terrain_height(x, y);
    add(add_pole(scene_, x, y, trunk, h, Surface{25.f}, z0), {BrickClass::none, -1, -1, -1, ArenaPrimitiveTruth::tree});
    add(scene_.add(Cylinder::vertical(x, y, z0 + 0.6 * h, rng.uniform(1.0, 2.0), 0.6 * h), Surface{15.f}),
        {BrickClass::none, -1, -1, -1, ArenaPrimitiveTruth::tree});
  }

  /// Distance from (x, y) to the pattern's line and to the wall's centre both above `margin`.
  bool far_from_objects(double x, double y, double margin) const {
    const Eigen::Vector2d q = T_map_pattern_.inverse() * Eigen::Vector2d(x, y);
    const double wider = 1.5 * std::max(0.0, params_.pile_gap_m - kPileGapM);  // the end piles move out by this
    const bool near_piles = q.x() > -3.6 - wider - margin && q.x() < 3.7 + wider + margin && std::abs(q.y()) < 0.2 + margin;
    const Eigen::Vector2d w = T_map_wall_.inverse() * Eigen::Vector2d(x, y);
    const bool near_wall = std::abs(w.x()) < 4.3 + margin && std::abs(w.y()) < 1.5 + margin;
    return !near_piles && !near_wall;
  }

  void step(Walker& w, std::size_t k) const {
    Rng r(w.turn_seed ^ (0x9e3779b97f4a7c15ULL * (k + 1)));
    w.heading = wrap_angle(w.heading + r.uniform(-0.3, 0.3));
    double nx = w.x + params_.people_speed_m_per_frame * std::cos(w.heading);
    double ny = w.y + params_.people_speed_m_per_frame * std::sin(w.heading);
    const bool inside = std::abs(nx) < params_.half_length_x_m - 1 && std::abs(ny) < params_.half_width_y_m - 1;
    if (!inside || !far_from_objects(nx, ny, 1.0)) {
      w.heading = wrap_angle(w.heading + pi_v<double>);  // turn back
      return;
    }
    w.x = nx;
    w.y = ny;
  }

  /// Loop of semi-axes (a along, b across) round pose T, from angle t0, n samples per turn.
  static void loop(std::vector<Eigen::Vector2d>& out, const Pose2d& T, double a, double b, double t0, double turns) {
    const int n = int(std::ceil(200 * turns));
    for (int i = 0; i <= n; ++i) {
      const double t = t0 + 2.0 * pi_v<double> * turns * double(i) / double(n);
      out.push_back(T * Eigen::Vector2d(a * std::cos(t), b * std::sin(t)));
    }
  }
  // a and b by value: callers pass out.back(), which a push_back may move.
  static void line(std::vector<Eigen::Vector2d>& out, const Eigen::Vector2d a, const Eigen::Vector2d b) {
    const int n = std::max(2, int(std::ceil((b - a).norm() / 0.1)));
    for (int i = 1; i <= n; ++i) out.push_back(a + (b - a) * (double(i) / double(n)));
  }

  void build_path() {
    const ArenaParams& p = params_;
    std::vector<Eigen::Vector2d> pts;
    // Start in front of the piles (+y side of the pattern), one loop counter-clockwise.
    loop(pts, T_map_pattern_, p.pile_loop_along_m, p.pile_loop_across_m, pi_v<double> / 2, 1.0);
    const Eigen::Vector2d wall_start = T_map_wall_ * Eigen::Vector2d(0.0, -p.wall_loop_across_m);
    line(pts, pts.back(), wall_start);
    loop(pts, T_map_wall_, p.wall_loop_along_m, p.wall_loop_across_m, -pi_v<double> / 2, 1.0);
    line(pts, pts.back(), T_map_pattern_ * Eigen::Vector2d(0.0, -p.pile_loop_across_m));
    loop(pts, T_map_pattern_, p.pile_loop_along_m, p.pile_loop_across_m, -pi_v<double> / 2, 0.5);
    // Arc-length resampling into `frames` poses.
    std::vector<double> s(pts.size(), 0.0);
    for (std::size_t i = 1; i < pts.size(); ++i) s[i] = s[i - 1] + (pts[i] - pts[i - 1]).norm();
    const double total = s.back();
    path_.reserve(p.frames);
    std::size_t j = 0;
    for (std::uint32_t k = 0; k < p.frames; ++k) {
      const double sk = p.frames == 1 ? 0.0 : total * double(k) / double(p.frames - 1);
      while (j + 2 < pts.size() && s[j + 1] < sk) ++j;
      const double u = s[j + 1] > s[j] ? std::min(1.0, std::max(0.0, (sk - s[j]) / (s[j + 1] - s[j]))) : 0.0;
      const Eigen::Vector2d xy = pts[j] + u * (pts[j + 1] - pts[j]);
      const Eigen::Vector2d d = pts[j + 1] - pts[j];
      const double yaw = std::atan2(d.y(), d.x());
      // Tilt with the terrain: slopes along and across the heading (the ridge varies in x only).
      const double e = 0.05;
      const double gx = (terrain_height(xy.x() + e, 0) - terrain_height(xy.x() - e, 0)) / (2 * e);
      const double g_fwd = gx * std::cos(yaw), g_left = -gx * std::sin(yaw);
      const double pitch = -std::atan(g_fwd), roll = std::atan(g_left);
      const Rigid3d T_ground = rigid_from_xyz_rpy<double>(xy.x(), xy.y(), terrain_height(xy.x(), xy.y()), roll, pitch, yaw);
      Rigid3d T = T_ground;
      T.translation() += T_ground.linear() * Eigen::Vector3d(0.0, 0.0, p.sensor_height_m);
      path_.push_back(T);
    }
  }

  ArenaParams params_{};
  Scene scene_;
  BrickPatternModel model_;
  Pose2d T_map_pattern_, T_map_wall_;
  std::vector<ArenaPrimitiveTruth> truth_;
  std::vector<Rigid3d> path_;
  std::vector<Walker> people_;
  std::size_t frame_ = 0;
};

}  // namespace lidarloc::sim
