#pragma once
/// @file
/// How many rays of a scanning sensor hit an object — the geometry behind the beacon design
/// equations (Reflective Fiducials, eq. 1–2) and the thesis's detection-range analysis (Rozsypálek,
/// §2.1, eq. 2.1–2.3), written once for both.
///
/// Model: a flat target of extent `size_m` (along the scan direction considered: width for the
/// horizontal resolution, height for the vertical one), its centre at `distance_m` from the sensor,
/// seen at `view_angle_rad` β between the line of sight and the target's surface (β = π/2: face-on,
/// the thesis's best case). Rays are `resolution_rad` apart. The target subtends an angle Θ; the
/// rays that hit it number floor(Θ/α) in the worst alignment and floor(Θ/α) + 1 in the best.
/// "Guaranteed" below means the worst alignment. Units: metres and radians.
/// Heap: none. Thread safety: pure functions.
/// Reference (Reflective Fiducials): "Reflective Fiducials for Localization With 3D Light Detection
///   and Ranging Scanners".
/// Reference (Rozsypálek): Z. Rozsypálek, "Brick Detection for MBZIRC Competition" (master's
///   thesis).

#include <cmath>

#include "lidarloc/core/angles.hpp"

namespace lidarloc {

/// Angle subtended at the sensor by the target (rad). 0 for a non-positive size or distance.
inline double subtended_angle(double size_m, double distance_m, double view_angle_rad = pi_v<double> / 2) {
  if (!(size_m > 0) || !(distance_m > 0)) return 0.0;
  // Endpoints at ±size/2 along the target, which is tilted β from the line of sight (x axis).
  const double hx = 0.5 * size_m * std::cos(view_angle_rad);
  const double hy = 0.5 * size_m * std::sin(view_angle_rad);
  const double a1 = std::atan2(hy, distance_m + hx);
  const double a2 = std::atan2(-hy, distance_m - hx);
  return std::abs(a1 - a2);
}

struct RayCount {
  int guaranteed = 0;  ///< rays hitting in the worst alignment: floor(Θ/α)
  int best_case = 0;   ///< rays hitting in the best alignment: floor(Θ/α) + 1
  double subtended_rad = 0.0;
};

inline RayCount rays_on_target(double size_m, double distance_m, double resolution_rad,
                               double view_angle_rad = pi_v<double> / 2) {
  RayCount c;
  if (!(resolution_rad > 0)) return c;
  c.subtended_rad = subtended_angle(size_m, distance_m, view_angle_rad);
  const double n = std::floor(c.subtended_rad / resolution_rad + 1e-12);
  c.guaranteed = n > 1e9 ? 1000000000 : int(n);
  c.best_case = c.guaranteed + (c.subtended_rad > 0 ? 1 : 0);
  return c;
}

/// The thesis's eq. (2.3): N = arccos(1 − a²/(2b²)) / α, with b the distance to both ends of the
/// target (β = 90°). Real-valued, as plotted in the thesis's Fig. 2.2–2.3.
inline double thesis_ray_count(double size_m, double distance_m, double resolution_rad) {
  if (!(size_m > 0) || !(distance_m > 0) || !(resolution_rad > 0)) return 0.0;
  const double c = 1.0 - size_m * size_m / (2.0 * distance_m * distance_m);
  return std::acos(c < -1.0 ? -1.0 : c) / resolution_rad;
}

/// Face-on target size whose subtended angle is n·α at distance r: 2·r·tan(n·α/2). With n = 2
/// and α = φ this is the beacon height of eq. (1), with n = 4 and α = θ the stripe width of eq. (2).
inline double size_for_guaranteed_rays(double distance_m, int n, double resolution_rad) {
  return 2.0 * distance_m * std::tan(0.5 * n * resolution_rad);
}

/// The largest distance (m) at which at least `n` rays are guaranteed to hit the target
/// (the inverse of rays_on_target); 0 if not even at the sensor; +inf never happens for n ≥ 1.
inline double max_distance_for_guaranteed_rays(double size_m, int n, double resolution_rad,
                                               double view_angle_rad = pi_v<double> / 2) {
  if (!(size_m > 0) || !(resolution_rad > 0) || n < 1) return 0.0;
  const double needed = n * resolution_rad;
  if (needed >= pi_v<double>) return 0.0;
  // Θ(b) decreases monotonically with b for b > size/2: bisection, seeded by the face-on closed form.
  double lo = 0.5 * size_m, hi = std::max(lo * 2, size_m / (2.0 * std::tan(0.5 * needed)) * 4 + 1.0);
  if (subtended_angle(size_m, lo, view_angle_rad) < needed) return 0.0;
  for (int it = 0; it < 200 && hi - lo > 1e-9 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (subtended_angle(size_m, mid, view_angle_rad) >= needed ? lo : hi) = mid;
  }
  return lo;
}

}  // namespace lidarloc
