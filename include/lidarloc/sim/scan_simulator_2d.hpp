#pragma once
/// @file
/// ScanSimulator2D — a planar laser ray caster over line segments, for scan-matching tests and
/// benchmarks: rooms, corridors, polygons with obstacles.
///
/// A `Scene2D` is a list of segments in the world frame (REP-103, metres). `simulate_scan` casts
/// one ray per beam from the sensor pose T_world_sensor and returns the nearest hit, optionally with
/// Gaussian range noise drawn from a seeded lidarloc::Rng (same seed → same scan). Beams that hit
/// nothing within range_max get +inf (sensor_msgs/LaserScan convention for "no return").
/// Cost: O(beams × segments), meant for scenes of tens to hundreds of segments.
/// Heap: the scene's vector; simulate_scan reuses the output scan's buffer.

#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/core/laser_scan.hpp"

namespace lidarloc {

struct Segment2d {
  Eigen::Vector2d a = Eigen::Vector2d::Zero();  ///< m, world frame
  Eigen::Vector2d b = Eigen::Vector2d::Zero();  ///< m, world frame
};

/// A planar scene made of line segments (walls, obstacle outlines).
struct Scene2D {
  std::vector<Segment2d> segments;

  Scene2D& add_segment(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    segments.push_back({a, b});
    return *this;
  }
  /// Closed polygon through the vertices (last joined to first).
  Scene2D& add_polygon(const std::vector<Eigen::Vector2d>& vertices) {
    for (std::size_t i = 0; i < vertices.size(); ++i)
      add_segment(vertices[i], vertices[(i + 1) % vertices.size()]);
    return *this;
  }
  /// Axis-aligned box [x0, x1] × [y0, y1].
  Scene2D& add_box(double x0, double y0, double x1, double y1) {
    return add_polygon({{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}});
  }
  /// Regular polygon approximating a circle (a pillar).
  Scene2D& add_circle(const Eigen::Vector2d& c, double radius, int sides = 24) {
    std::vector<Eigen::Vector2d> v;
    for (int k = 0; k < sides; ++k) {
      const double a = 2.0 * pi_v<double> * k / sides;
      v.emplace_back(c.x() + radius * std::cos(a), c.y() + radius * std::sin(a));
    }
    return add_polygon(v);
  }

  /// A rectangular room [0, w] × [0, h] with a few obstacles that break its symmetry.
  static Scene2D room(double w = 8.0, double h = 6.0) {
    Scene2D s;
    s.add_box(0, 0, w, h);
    s.add_box(0.25 * w, 0.6 * h, 0.25 * w + 0.6, 0.6 * h + 0.4);   // a cabinet
    s.add_circle({0.7 * w, 0.3 * h}, 0.2);                          // a pillar
    s.add_segment({0.5 * w, h}, {0.5 * w, 0.8 * h});                // a partition wall
    s.add_box(0.85 * w, 0.75 * h, 0.85 * w + 0.5, 0.75 * h + 0.5);  // a table
    return s;
  }

  /// A straight corridor along x: two parallel walls y = ±width/2 over [−length/2, length/2],
  /// no end walls — featureless along x (the degenerate case for scan matching).
  static Scene2D corridor(double length = 60.0, double width = 2.0) {
    Scene2D s;
    s.add_segment({-0.5 * length, -0.5 * width}, {0.5 * length, -0.5 * width});
    s.add_segment({-0.5 * length, 0.5 * width}, {0.5 * length, 0.5 * width});
    return s;
  }
};

struct ScanSimulator2DParams {
  double angle_min_rad = -pi_v<double> / 2;
  double angle_increment_rad = pi_v<double> / 180;
  int beam_count = 181;
  double range_min_m = 0.05;
  double range_max_m = 30.0;
  double range_noise_sigma_m = 0.0;  ///< Gaussian range noise (0 = exact)
};

/// Distance along the ray origin + s·dir (|dir| = 1) to segment [a, b], or +inf if it misses.
inline double ray_segment_distance(const Eigen::Vector2d& origin, const Eigen::Vector2d& dir,
                                   const Segment2d& seg) {
  const Eigen::Vector2d e = seg.b - seg.a;
  const Eigen::Vector2d w = seg.a - origin;
  const double den = dir.x() * e.y() - dir.y() * e.x();  // cross(dir, e)
  if (std::abs(den) < 1e-15) return std::numeric_limits<double>::infinity();
  const double s = (w.x() * e.y() - w.y() * e.x()) / den;  // along the ray
  const double u = (w.x() * dir.y() - w.y() * dir.x()) / den;  // along the segment
  if (s <= 0.0 || u < 0.0 || u > 1.0) return std::numeric_limits<double>::infinity();
  return s;
}

/// Casts the scan from T_world_sensor into `out` (metadata set from params). With a noise sigma > 0,
/// `rng` must be given.
inline void simulate_scan(const Scene2D& scene, const Pose2d& T_world_sensor,
                          const ScanSimulator2DParams& params, LaserScan& out, Rng* rng = nullptr) {
  LIDARLOC_ASSERT(params.beam_count >= 0, "simulate_scan: negative beam_count");
  LIDARLOC_ASSERT(params.range_noise_sigma_m <= 0.0 || rng != nullptr,
                  "simulate_scan: noise needs an Rng");
  out.angle_min = float(params.angle_min_rad);
  out.angle_increment = float(params.angle_increment_rad);
  out.angle_max = float(params.angle_min_rad + params.angle_increment_rad * (params.beam_count - 1));
  out.range_min = float(params.range_min_m);
  out.range_max = float(params.range_max_m);
  out.time_increment = 0.f;
  out.scan_time = 0.f;
  out.intensities.clear();
  out.ranges.resize(std::size_t(params.beam_count));
  const Eigen::Vector2d origin = T_world_sensor.translation();
  for (int k = 0; k < params.beam_count; ++k) {
    // Beam angles in double from the double parameters, so the simulated truth is exact.
    const double a = T_world_sensor.yaw + params.angle_min_rad + k * params.angle_increment_rad;
    const Eigen::Vector2d dir(std::cos(a), std::sin(a));
    double best = std::numeric_limits<double>::infinity();
    for (const Segment2d& s : scene.segments) best = std::min(best, ray_segment_distance(origin, dir, s));
    if (best > params.range_max_m) {
      out.ranges[std::size_t(k)] = std::numeric_limits<float>::infinity();
      continue;
    }
    if (params.range_noise_sigma_m > 0.0) best += rng->normal(0.0, params.range_noise_sigma_m);
    out.ranges[std::size_t(k)] = float(best);
  }
}

inline LaserScan simulate_scan(const Scene2D& scene, const Pose2d& T_world_sensor,
                               const ScanSimulator2DParams& params, Rng* rng = nullptr) {
  LaserScan s;
  simulate_scan(scene, T_world_sensor, params, s, rng);
  return s;
}

}  // namespace lidarloc
