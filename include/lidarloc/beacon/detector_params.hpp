#pragma once
/// @file
/// BeaconDetectorParams — every threshold of the reflective-beacon pipeline (Reflective Fiducials,
/// §III-A), each with a default derived from the beacon geometry and the sensor's range accuracy as
/// the paper prescribes. A field left at 0 means "derive it" (the accessors below return the value
/// in use), and `invalid_reason()` says which field is wrong. Units: metres, radians, the sensor's
/// intensity units, squared metres for the eigenvalue bounds. Heap: none. Thread safety: a value type.
/// Reference (Reflective Fiducials): "Reflective Fiducials for Localization With 3D Light Detection
///   and Ranging Scanners".

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "lidarloc/beacon/design.hpp"
#include "lidarloc/beacon/pose.hpp"
#include "lidarloc/core/angles.hpp"

namespace lidarloc {

struct BeaconDetectorParams {
  /// The beacon (default: the paper's 6 m VLP-16 design, eq. (1)–(3)).
  BeaconGeometry geometry = default_beacon_geometry();

  // --- sensor ---
  /// Keep returns with intensity ≥ this (VLP-16 calibrated reflectivity: 0–100 diffuse, bright
  /// diffuse surfaces saturate at exactly 100; 101–255 retro-reflective).
  float min_intensity = 101.f;
  /// m, the sensor's specified range accuracy (VLP-16: ±3 cm). Sets the RANSAC threshold and the
  /// planarity bound.
  double range_accuracy_m = 0.03;
  /// rad, the sensor's actual azimuth step (VLP-16 at 10 Hz: 0.2°): used to correct the stripe
  /// edges for point spacing in the refined pose.
  double azimuth_step_rad = deg_to_rad(0.2);
  /// m, returns farther than this are ignored (0: no limit).
  double max_range_m = 0.0;

  // --- segmentation (0 = derive) ---
  double voxel_leaf_m = 0.0;          ///< 0 → 0.1·min(h, w) (paper §III-A.2)
  double cluster_distance_m = 0.0;    ///< l; 0 → max(h, w), eq. (4)
  /// i_d: neighbours join a cluster only when their intensities differ by at most this. The paper
  /// leaves it to experiment; 80 keeps retro-reflective tape (≈ 150–255) together while separating
  /// it from weakly retro-reflective neighbours.
  float max_intensity_diff = 80.f;
  std::uint32_t min_cluster_points = 3;     ///< after the voxel grid (paper: 3)
  std::uint32_t max_cluster_points = 1000;  ///< after the voxel grid (paper: ~1000)

  // --- per-cluster plane ---
  double ransac_threshold_m = 0.0;   ///< 0 → 2.5 × range_accuracy_m (paper: 2–3×)
  double min_inlier_ratio = 0.75;    ///< a cluster whose best plane holds fewer is rejected
  std::uint32_t ransac_max_iterations = 200;
  std::uint64_t seed = 0x6c6964617262636eULL;

  // --- identification (paper eq. (5)–(10); 0 = derive) ---
  double separation_tolerance = 0.3;       ///< t_s as a fraction of s + w (paper: 20–40 %)
  double max_normal_angle_rad = deg_to_rad(25.0);  ///< t_φ (paper: 20–30°)
  double offset_tolerance = 0.5;           ///< t_od as a fraction of s + w (paper: 40–60 %)
  /// Eigenvalue bounds (m²). Derived from the stripe's size: a uniform w × h rectangle has
  /// variances w²/12 and h²/12 in its plane. Half a stripe may be occluded and, seen obliquely,
  /// sampled by only two or three columns, so the lower bounds allow 0.4× the long extent and
  /// 0.25× the short one (a single column of points — a pole's edge — still fails); the upper
  /// bounds allow 1.5× (a larger reflective object is not a stripe). λ3 (the variance along the
  /// normal) is bounded by 1.5 × range_accuracy².
  double min_lambda1 = 0.0, max_lambda1 = 0.0;
  double min_lambda2 = 0.0, max_lambda2 = 0.0;
  double max_lambda3 = 0.0;
  /// The stripes are at the same height: the centroids may differ in z by at most this fraction
  /// of h (partial occlusion shifts a centroid by up to h/4 per half stripe hidden).
  double max_height_difference = 0.6;
  /// A cluster's extents across its plane may exceed the stripe's w and h by at most this
  /// fraction (plus one point spacing and one voxel leaf) — a wider reflective patch (a vest's
  /// curved front, a sign) is not a stripe.
  double max_width_excess = 0.25;

  /// rad, the largest tilt of a stripe's face from vertical: the beacon is upright (z_b up), so
  /// this covers the sensor's roll/pitch plus mounting tolerance.
  double max_face_tilt_rad = deg_to_rad(20.0);

  /// The pose from the identified pair (beacon/pose.hpp): refined (default) or the paper's.
  BeaconPoseMethod pose_method = BeaconPoseMethod::refined;

  /// Optional clock for stage timings (seconds, monotonic). nullptr: no timing — firmware need not
  /// have a clock. The tools pass std::chrono::steady_clock.
  double (*clock)() = nullptr;

  // --- derived values ---
  double leaf() const { return voxel_leaf_m > 0 ? voxel_leaf_m : 0.1 * std::min(geometry.stripe_height_m, geometry.stripe_width_m); }
  double link_distance() const { return cluster_distance_m > 0 ? cluster_distance_m : std::max(geometry.stripe_height_m, geometry.stripe_width_m); }
  double plane_threshold() const { return ransac_threshold_m > 0 ? ransac_threshold_m : 2.5 * range_accuracy_m; }
  double big_side() const { return std::max(geometry.stripe_height_m, geometry.stripe_width_m); }
  double small_side() const { return std::min(geometry.stripe_height_m, geometry.stripe_width_m); }
  double lambda1_min() const { return min_lambda1 > 0 ? min_lambda1 : sq(0.4 * big_side()) / 12.0; }
  double lambda1_max() const { return max_lambda1 > 0 ? max_lambda1 : sq(1.5 * big_side()) / 12.0 + sq(range_accuracy_m); }
  double lambda2_min() const { return min_lambda2 > 0 ? min_lambda2 : sq(0.25 * small_side()) / 12.0; }
  double lambda2_max() const { return max_lambda2 > 0 ? max_lambda2 : sq(1.5 * small_side()) / 12.0 + sq(range_accuracy_m); }
  double lambda3_max() const { return max_lambda3 > 0 ? max_lambda3 : 1.5 * sq(range_accuracy_m); }
  double separation() const { return geometry.centre_separation_m(); }

  /// nullptr when every field is valid, else static text naming the first bad field (the
  /// geometry's own text for a bad BeaconGeometry).
  const char* invalid_reason() const {
    if (const char* why = geometry.invalid_reason()) return why;
    if (std::isnan(min_intensity)) return "BeaconDetectorParams.min_intensity must not be NaN";
    if (!std::isfinite(range_accuracy_m) || !(range_accuracy_m > 0) || range_accuracy_m > 1.0)
      return "BeaconDetectorParams.range_accuracy_m must be in (0, 1] m";
    if (!std::isfinite(azimuth_step_rad) || azimuth_step_rad < 0 || azimuth_step_rad > 0.2)
      return "BeaconDetectorParams.azimuth_step_rad must be in [0, 0.2] rad";
    if (!std::isfinite(max_range_m) || max_range_m < 0) return "BeaconDetectorParams.max_range_m must be >= 0 (0: no limit)";
    const auto derived_bad = [](double v) { return !std::isfinite(v) || v < 0; };
    if (derived_bad(voxel_leaf_m)) return "BeaconDetectorParams.voxel_leaf_m must be >= 0 (0: derive)";
    if (derived_bad(cluster_distance_m)) return "BeaconDetectorParams.cluster_distance_m must be >= 0 (0: derive)";
    if (derived_bad(ransac_threshold_m)) return "BeaconDetectorParams.ransac_threshold_m must be >= 0 (0: derive)";
    if (derived_bad(min_lambda1)) return "BeaconDetectorParams.min_lambda1 must be >= 0 (0: derive)";
    if (derived_bad(max_lambda1)) return "BeaconDetectorParams.max_lambda1 must be >= 0 (0: derive)";
    if (derived_bad(min_lambda2)) return "BeaconDetectorParams.min_lambda2 must be >= 0 (0: derive)";
    if (derived_bad(max_lambda2)) return "BeaconDetectorParams.max_lambda2 must be >= 0 (0: derive)";
    if (derived_bad(max_lambda3)) return "BeaconDetectorParams.max_lambda3 must be >= 0 (0: derive)";
    if (leaf() >= link_distance()) return "BeaconDetectorParams.voxel_leaf_m must be smaller than the cluster distance";
    if (std::isnan(max_intensity_diff) || max_intensity_diff < 0) return "BeaconDetectorParams.max_intensity_diff must be >= 0";
    if (min_cluster_points < 3)
      return "BeaconDetectorParams.min_cluster_points must be >= 3 (a plane needs three points)";
    if (max_cluster_points < min_cluster_points)
      return "BeaconDetectorParams.max_cluster_points must be >= min_cluster_points";
    if (!(min_inlier_ratio > 0 && min_inlier_ratio <= 1)) return "BeaconDetectorParams.min_inlier_ratio must be in (0, 1]";
    if (ransac_max_iterations < 1) return "BeaconDetectorParams.ransac_max_iterations must be >= 1";
    if (!(separation_tolerance > 0 && separation_tolerance < 1))
      return "BeaconDetectorParams.separation_tolerance must be in (0, 1)";
    if (!(max_normal_angle_rad > 0 && max_normal_angle_rad < pi_v<double> / 2))
      return "BeaconDetectorParams.max_normal_angle_rad must be in (0, pi/2)";
    if (!(offset_tolerance > 0 && offset_tolerance < 2)) return "BeaconDetectorParams.offset_tolerance must be in (0, 2)";
    if (!(max_height_difference > 0) || !std::isfinite(max_height_difference))
      return "BeaconDetectorParams.max_height_difference must be > 0";
    if (!(max_face_tilt_rad > 0 && max_face_tilt_rad < pi_v<double> / 2))
      return "BeaconDetectorParams.max_face_tilt_rad must be in (0, pi/2)";
    if (!(max_width_excess >= 0) || !std::isfinite(max_width_excess))
      return "BeaconDetectorParams.max_width_excess must be >= 0";
    if (lambda1_min() >= lambda1_max()) return "BeaconDetectorParams.min_lambda1 must be below max_lambda1";
    if (lambda2_min() >= lambda2_max()) return "BeaconDetectorParams.min_lambda2 must be below max_lambda2";
    return nullptr;
  }

 private:
  static double sq(double v) { return v * v; }
};

}  // namespace lidarloc
