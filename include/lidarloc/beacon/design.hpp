#pragma once
/// @file
/// Beacon design equations (Reflective Fiducials, §III, eq. 1–3) and their inverse.
///
/// The beacon is a vertical board with two retro-reflective stripes of width w and height h whose
/// inside edges are s apart (so the stripe centres are s + w apart), on a matte background.
/// For a sensor with vertical scanline separation φ and horizontal resolution θ, and a design
/// range r:
///   h = 2 r tan φ            (1)  — at least two scanlines on a stripe in the worst alignment
///   w = 2 r tan 2θ           (2)  — at least four returns per scanline
///   s = 3/2 · max(w, h)      (3)  — the two stripes stay distinct clusters
/// (1) and (2) are sensor/coverage.hpp's size_for_guaranteed_rays with n = 2 and n = 4.
/// Units: metres and radians. Heap: none. Thread safety: value types and pure functions.
/// Reference (Reflective Fiducials): "Reflective Fiducials for Localization With 3D Light Detection
///   and Ranging Scanners".

#include <algorithm>
#include <cmath>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/sensor/coverage.hpp"

namespace lidarloc {

/// A sensor's angular resolution, as the design equations need it.
struct ScannerResolution {
  double vertical_rad = deg_to_rad(2.0);    ///< φ: scanline separation (VLP-16: 2°)
  double horizontal_rad = deg_to_rad(0.4);  ///< θ: azimuth step (VLP-16 datasheet bound: 0.4°)

  /// nullptr when every field is valid, else static text naming the first bad field.
  const char* invalid_reason() const {
    if (!std::isfinite(vertical_rad) || !(vertical_rad > 0) || vertical_rad >= pi_v<double> / 4)
      return "ScannerResolution.vertical_rad must be in (0, pi/4)";
    if (!std::isfinite(horizontal_rad) || !(horizontal_rad > 0) || horizontal_rad >= pi_v<double> / 8)
      return "ScannerResolution.horizontal_rad must be in (0, pi/8)";
    return nullptr;
  }
};

/// Physical beacon geometry (m).
struct BeaconGeometry {
  double stripe_width_m = 0.0;   ///< w
  double stripe_height_m = 0.0;  ///< h
  double gap_m = 0.0;            ///< s: between the stripes' inside edges

  /// Distance between the two stripe centres: s + w.
  double centre_separation_m() const { return gap_m + stripe_width_m; }
  /// Overall width of the reflective pattern: s + 2w.
  double overall_width_m() const { return gap_m + 2.0 * stripe_width_m; }

  /// nullptr when every field is valid, else static text naming the first bad field.
  const char* invalid_reason() const {
    const auto bad = [](double v) { return !std::isfinite(v) || !(v > 0.0) || v > 100.0; };
    if (bad(stripe_width_m)) return "BeaconGeometry.stripe_width_m must be in (0, 100] m";
    if (bad(stripe_height_m)) return "BeaconGeometry.stripe_height_m must be in (0, 100] m";
    if (bad(gap_m)) return "BeaconGeometry.gap_m must be in (0, 100] m";
    return nullptr;
  }};

/// Eq. (1)–(3): the smallest beacon that works up to `design_range_m`.
inline BeaconGeometry design_beacon(double design_range_m, const ScannerResolution& res = {}) {
  BeaconGeometry g;
  g.stripe_height_m = size_for_guaranteed_rays(design_range_m, 2, res.vertical_rad);   // (1)
  g.stripe_width_m = size_for_guaranteed_rays(design_range_m, 4, res.horizontal_rad);  // (2)
  g.gap_m = 1.5 * std::max(g.stripe_width_m, g.stripe_height_m);                      // (3)
  return g;
}

/// The paper's 6 m VLP-16 design (w ≈ 0.168 m, h ≈ 0.419 m, s ≈ 0.629 m): beacon_locate's default.
inline BeaconGeometry default_beacon_geometry() { return design_beacon(6.0); }

/// The inverse: the range up to which each stripe still gets ≥ `min_scanlines` scanlines and
/// ≥ `min_returns_per_line` returns per scanline in the worst alignment, the beacon seen at
/// `view_angle_rad` from its face (π/2 = face-on; obliquity shrinks the horizontal extent).
struct BeaconRange {
  double range_m = 0.0;             ///< min of the two below
  double vertical_limit_m = 0.0;    ///< from the height and φ
  double horizontal_limit_m = 0.0;  ///< from the width and θ
};

inline BeaconRange beacon_design_range(const BeaconGeometry& g, const ScannerResolution& res = {},
                                       int min_scanlines = 2, int min_returns_per_line = 4,
                                       double view_angle_rad = pi_v<double> / 2) {
  BeaconRange r;
  r.vertical_limit_m =
      max_distance_for_guaranteed_rays(g.stripe_height_m, min_scanlines, res.vertical_rad);
  r.horizontal_limit_m = max_distance_for_guaranteed_rays(g.stripe_width_m, min_returns_per_line,
                                                          res.horizontal_rad, view_angle_rad);
  r.range_m = std::min(r.vertical_limit_m, r.horizontal_limit_m);
  return r;
}

}  // namespace lidarloc
