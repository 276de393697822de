#pragma once
/// @file
/// The pixel radii at which a flange's circles can appear: the search window of an image circle
/// detector (the Hough passes of flange/opencv/circle_detector.hpp, one per circle).
///
/// A circle of radius R at camera depth Z images with radius r ≈ f·R/Z (pinhole, f in pixels).
/// Over the locator's depth window [Z_min, Z_max] the radius lies in [f·R/Z_max, f·R/Z_min];
/// the window widens that by the scales below (default −20 % / +20 %, the tolerance of the
/// candidate stage's radius filter) and never goes below 1 px:
///   r ∈ [max(1, min_scale · f·R/Z_max), max_scale · f·R/Z_min].
/// A geometry without a hole gives an empty hole window (max_px = 0: the pass is skipped).
///
/// Units: metres, pixels. Heap: none. Thread safety: pure functions.

#include <algorithm>

#include "lidarloc/flange/flange_geometry.hpp"

namespace lidarloc {

/// A radius interval of one detection pass, pixels; max_px ≤ 0 means no pass.
struct PixelRadiusRange {
  double min_px = 10;
  double max_px = 80;
};

/// The outer circle's and the hole's pixel radius windows.
struct FlangeRadiusWindow {
  PixelRadiusRange outer{};
  PixelRadiusRange hole{0, 0};
};

/// See the file comment. `focal_px` > 0 and 0 < min_depth_m ≤ max_depth_m are the caller's
/// (validated calibration and locator parameters).
inline FlangeRadiusWindow flange_radius_window(const FlangeGeometry& geometry, double focal_px, double min_depth_m,
                                               double max_depth_m, double min_scale = 0.8, double max_scale = 1.2) {
  const double ro = geometry.outer_radius_m(), rh = geometry.hole_radius_m();
  FlangeRadiusWindow w;
  w.outer = {std::max(1.0, min_scale * focal_px * ro / max_depth_m), max_scale * focal_px * ro / min_depth_m};
  w.hole = rh > 0 ? PixelRadiusRange{std::max(1.0, min_scale * focal_px * rh / max_depth_m), max_scale * focal_px * rh / min_depth_m}
                  : PixelRadiusRange{0, 0};
  return w;
}

}  // namespace lidarloc
