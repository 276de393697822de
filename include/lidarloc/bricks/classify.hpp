#pragma once
/// @file
/// Segment → brick class (paper 002, §3.2): "It is possible to assign the color to the segment
/// because each brick type has a unique size ... a new constant max_err must be defined, which
/// thresholds out detections of incorrect size" (Table 4.1: max_err = 0.04 m). Besides the length
/// test, a segment must be straight (RMS to its line), have enough points and lie at a plausible
/// height above the local ground (bricks: within a pile's height; the wall: above the bricks);
/// the height also gives the brick's layer (the RANSAC pattern fit's correspondence test, §3.4.1).
///
/// Length estimate: the end points of a ring segment lie up to one point spacing inside the face
/// (the first and last rays that still hit it), so the measured length of a face of length L hit
/// by n rays is on average L·(n − 1)/n. `correct_for_spacing` divides that bias out, which matters
/// at range (a red brick at 8 m on a VLP-16 at 0.2°: 11 rays, 2.7 cm short — most of max_err).
/// Heap: none. Thread safety: pure functions.

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "lidarloc/bricks/brick_types.hpp"
#include "lidarloc/core/grid_index.hpp"
#include "lidarloc/core/result.hpp"

namespace lidarloc {

struct BrickClassifyParams {
  std::array<double, kBrickClassCount> length_m = kBrickLengthsM;        ///< nominal lengths (m)
  std::array<double, kBrickClassCount> max_err_m = {0.04, 0.04, 0.04, 0.04, 0.25};  ///< |L − nominal| bound
  std::array<bool, kBrickClassCount> enabled = {true, true, true, true, true};
  bool correct_for_spacing = true;  ///< length × n / (n − 1), see the file comment
  std::uint32_t min_points = 4;     ///< fewer points → none
  double max_rms_m = 0.03;          ///< RMS distance of the points to the segment's line
  /// Bricks: mean height above the local ground in [brick_min_height_m, brick_max_height_m]
  /// (a pile is two 0.2 m layers: 0.4 m, plus margin for the ground estimate).
  double brick_min_height_m = 0.03;
  double brick_max_height_m = 0.5;
  /// The wall: mean height above ground in this range (it stands far above the bricks).
  double wall_min_height_m = 0.1;
  double wall_max_height_m = 3.0;
  double layer_height_m = kBrickHeightM;  ///< layer = floor(height / layer_height_m)

  const char* invalid_reason() const {
    for (std::size_t k = 0; k < kBrickClassCount; ++k) {
      if (!std::isfinite(length_m[k]) || !(length_m[k] > 0.0)) return "BrickClassifyParams::length_m must be > 0";
      if (!std::isfinite(max_err_m[k]) || max_err_m[k] < 0.0) return "BrickClassifyParams::max_err_m must be >= 0";
    }
    if (min_points < 2) return "BrickClassifyParams::min_points must be >= 2";
    if (!(max_rms_m > 0.0)) return "BrickClassifyParams::max_rms_m must be > 0";
    if (!(brick_max_height_m > brick_min_height_m)) return "BrickClassifyParams::brick_max_height_m must exceed brick_min_height_m";
    if (!(wall_max_height_m > wall_min_height_m)) return "BrickClassifyParams::wall_max_height_m must exceed wall_min_height_m";
    if (!(layer_height_m > 0.0)) return "BrickClassifyParams::layer_height_m must be > 0";
    return nullptr;
  }
};

/// Why a segment got no class (for the per-class statistics of the pipeline).
enum class BrickRejection : std::uint8_t {
  accepted = 0,
  too_few_points,
  not_straight,
  no_length_match,
  bad_height,
};

inline const char* to_string(BrickRejection r) {
  switch (r) {
    case BrickRejection::accepted: return "accepted";
    case BrickRejection::too_few_points: return "too_few_points";
    case BrickRejection::not_straight: return "not_straight";
    case BrickRejection::no_length_match: return "no_length_match";
    case BrickRejection::bad_height: return "bad_height";
  }
  return "unknown";
}

struct BrickClassification {
  BrickClass cls = BrickClass::none;
  BrickRejection rejection = BrickRejection::no_length_match;
  double length_m = 0.0;        ///< the (corrected) length estimate
  double length_error_m = 0.0;  ///< estimate − nominal length of cls (or of the nearest class)
  int layer = 0;                ///< floor(height / layer_height_m), ≥ 0
};

/// The class whose nominal length is nearest to `length_m`, if within its max_err (else none).
inline BrickClass classify_length(double length_m, const BrickClassifyParams& p, double* error_m = nullptr) {
  BrickClass best = BrickClass::none;
  double best_err = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < kBrickClassCount; ++k) {
    if (!p.enabled[k]) continue;
    const double e = length_m - p.length_m[k];
    if (std::abs(e) < std::abs(best_err)) {
      best_err = e;
      best = std::abs(e) <= p.max_err_m[k] ? BrickClass(k) : BrickClass::none;
    }
  }
  if (error_m) *error_m = best_err;
  return best;
}

/// Classifies one segment from its xy length, point count, RMS line distance and mean height
/// above the local ground (m).
inline BrickClassification classify_segment(double length_m, std::uint32_t points, double rms_m, double height_m,
                                            const BrickClassifyParams& p) {
  BrickClassification c;
  c.length_m = (p.correct_for_spacing && points > 1) ? length_m * double(points) / double(points - 1) : length_m;
  c.layer = height_m > 0.0 ? floor_index<int>(height_m / p.layer_height_m) : 0;
  if (points < p.min_points) {
    c.rejection = BrickRejection::too_few_points;
    return c;
  }
  if (!(rms_m <= p.max_rms_m)) {
    c.rejection = BrickRejection::not_straight;
    return c;
  }
  const BrickClass cls = classify_length(c.length_m, p, &c.length_error_m);
  if (cls == BrickClass::none) {
    c.rejection = BrickRejection::no_length_match;
    return c;
  }
  const bool wall = cls == BrickClass::wall;
  const double lo = wall ? p.wall_min_height_m : p.brick_min_height_m;
  const double hi = wall ? p.wall_max_height_m : p.brick_max_height_m;
  if (!(height_m >= lo && height_m <= hi)) {
    c.rejection = BrickRejection::bad_height;
    return c;
  }
  c.cls = cls;
  c.rejection = BrickRejection::accepted;
  return c;
}

}  // namespace lidarloc
