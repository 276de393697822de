#pragma once
// Synthetic data for the filter / search / clustering benchmarks (bench_filters,
// bench_search_cluster): a VLP-16-like frame of a room with a two-stripe reflective beacon, and
// clouds shaped like the beacon pipeline's clustering input (voxelised stripe patches + clutter).
// Fixed seeds: every run benchmarks the same points.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/core/rng.hpp"

namespace lidarloc::bench {

/// Laid out like velodyne_pointcloud::PointXYZIRT (32 bytes, x y z padded to 16).
struct alignas(16) VelodynePoint {
  float x, y, z, pad;
  float intensity;
  std::uint16_t ring;
  float time;
};

/// The 6 m VLP-16 beacon of docs/tools.md: stripe w × h, inner gap s.
struct BeaconShape {
  double w = 0.168, h = 0.419, s = 0.629;
};

/// One VLP-16 rotation (16 rings from −15° to +15°, 1800 azimuth steps of 0.2°: 28 800 points)
/// inside a 24 m × 16 m × 4 m room, sensor at (0, 0, 0) 1 m above the floor, with a beacon whose
/// face is at x = beacon_range_m facing the sensor (stripes intensity 150–255, walls 0–60, a few
/// bright diffuse patches at exactly 100), plus `reflectors` small retro-reflective patches on the
/// walls (signs, vests). Range noise σ = 1 cm. Points without a return do not occur (closed room).
inline std::vector<VelodynePoint> make_vlp16_frame(double beacon_range_m, int reflectors = 6,
                                                  std::uint64_t seed = 1) {
  Rng rng(seed);
  const BeaconShape b;
  const double room_x0 = -8, room_x1 = 16, room_y0 = -8, room_y1 = 8, floor_z = -1, ceil_z = 3;
  struct Patch { double az, el, half_az, half_el; };
  std::vector<Patch> patches;
  for (int k = 0; k < reflectors; ++k)
    patches.push_back({rng.uniform(-3.1, 3.1), rng.uniform(-0.2, 0.2), 0.01 + 0.02 * rng.uniform01(),
                       0.02 + 0.05 * rng.uniform01()});
  std::vector<VelodynePoint> pts;
  pts.reserve(16 * 1800);
  const double kPi = 3.14159265358979323846;
  for (int step = 0; step < 1800; ++step) {
    const double az = -kPi + step * (2 * kPi / 1800);
    for (int ring = 0; ring < 16; ++ring) {
      const double el = (-15.0 + 2.0 * ring) * kPi / 180;
      const double dx = std::cos(el) * std::cos(az), dy = std::cos(el) * std::sin(az), dz = std::sin(el);
      double t = 1e9;
      auto hit = [&](double num, double den) {
        if (den != 0 && num / den > 0) t = std::min(t, num / den);
      };
      hit(room_x0, dx); hit(room_x1, dx); hit(room_y0, dy); hit(room_y1, dy); hit(floor_z, dz); hit(ceil_z, dz);
      double intensity = 60 * rng.uniform01();
      if (rng.uniform01() < 0.01) intensity = 100;  // bright diffuse surfaces saturate at 100
      if (dx > 0) {  // the beacon board (1.2 m × 0.8 m), stripes on it
        const double tb = beacon_range_m / dx;
        const double y = tb * dy, z = tb * dz;
        if (tb < t && std::abs(y) < 0.6 && std::abs(z) < 0.4) {
          t = tb;
          intensity = 20 + 20 * rng.uniform01();
          const double ay = std::abs(y);
          if (ay >= b.s / 2 && ay <= b.s / 2 + b.w && std::abs(z) <= b.h / 2) intensity = 150 + 105 * rng.uniform01();
        }
      }
      for (const Patch& p : patches)
        if (std::abs(az - p.az) < p.half_az && std::abs(el - p.el) < p.half_el) intensity = 120 + 100 * rng.uniform01();
      t += rng.normal(0, 0.01);
      VelodynePoint q{};
      q.x = float(t * dx); q.y = float(t * dy); q.z = float(t * dz);
      q.intensity = float(std::round(intensity));
      q.ring = std::uint16_t(ring);
      q.time = float(step * 5.55e-5);
      pts.push_back(q);
    }
  }
  return pts;
}

/// A cloud shaped like the clustering input of the beacon pipeline: `beacons` two-stripe beacons
/// as planar point patches on the voxel lattice (`leaf_m` spacing, small jitter, intensity
/// 150–255) plus `clutter_points` retro-reflective clutter in small blobs (1–12 points, 3 cm
/// spread) scattered over a 30 m × 30 m × 3 m area around the sensor. `stripe_scale` ≥ 1 enlarges
/// the stripes (closer range / denser sensor → more points per stripe).
inline PointCloudf make_beacon_cloud(int beacons, double stripe_scale, std::size_t clutter_points,
                                     double leaf_m = 0.017, std::uint64_t seed = 7) {
  Rng rng(seed);
  const BeaconShape b;
  PointCloudf c;
  c.has_intensity = true;
  for (int k = 0; k < beacons; ++k) {
    const double yaw = rng.uniform(-3.1, 3.1), range = rng.uniform(1.5, 8.0);
    const double cx = range * std::cos(yaw), cy = range * std::sin(yaw), cz = rng.uniform(-0.3, 0.3);
    const double ux = -std::sin(yaw), uy = std::cos(yaw);  // along the face, horizontal
    const double w = b.w * stripe_scale, h = b.h * stripe_scale, s = b.s * stripe_scale;
    for (int side = -1; side <= 1; side += 2) {
      for (double u = s / 2; u <= s / 2 + w; u += leaf_m)
        for (double v = -h / 2; v <= h / 2; v += leaf_m) {
          const double uu = side * u + rng.normal(0, 0.002);
          // Named draws in a fixed order (argument order is unspecified; this is g++'s).
          const double intensity = 150 + 105 * rng.uniform01(), nz = rng.normal(0, 0.002), ny = rng.normal(0, 0.003),
                       nx = rng.normal(0, 0.003);
          c.push_back(float(cx + uu * ux + nx), float(cy + uu * uy + ny), float(cz + v + nz), float(intensity));
        }
    }
  }
  std::size_t added = 0;
  while (added < clutter_points) {
    const double x = rng.uniform(-15, 15), y = rng.uniform(-15, 15), z = rng.uniform(-1, 2);
    const double base_i = 101 + 154 * rng.uniform01();
    const std::size_t blob = std::min<std::size_t>(1 + rng.uniform_index(12), clutter_points - added);
    for (std::size_t j = 0; j < blob; ++j) {
      const double ni = rng.normal(0, 5), nz = rng.normal(0, 0.03), ny = rng.normal(0, 0.03), nx = rng.normal(0, 0.03);
      c.push_back(float(x + nx), float(y + ny), float(z + nz), float(std::min(255.0, base_i + ni)));
    }
    added += blob;
  }
  // Scan order, roughly: sort by azimuth as a LiDAR frame would deliver the points.
  std::vector<std::uint32_t> order(c.size());
  for (std::uint32_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t bb) {
    return std::atan2(c.y[a], c.x[a]) < std::atan2(c.y[bb], c.x[bb]);
  });
  PointCloudf sorted;
  sorted.has_intensity = true;
  for (std::uint32_t i : order) sorted.push_back(c.x[i], c.y[i], c.z[i], c.intensity[i]);
  return sorted;
}

}  // namespace lidarloc::bench
