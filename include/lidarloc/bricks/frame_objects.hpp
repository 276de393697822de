#pragma once
/// @file
/// What the brick pipeline (pipeline.hpp) reports per frame: the classified line segments, the
/// accepted piles, and a pattern estimate (the pose of eq. 3.1's pattern and which fit gave it).
///
/// Frames: the map frame (metres, radians). Heap: none (values). Thread safety: values.

#include <cstdint>

#include <Eigen/Core>

#include "lidarloc/bricks/brick_types.hpp"
#include "lidarloc/core/enum.hpp"
#include "lidarloc/core/pose2.hpp"

namespace lidarloc {

/// A classified line segment of the frame, map frame.
struct BrickSegment {
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();  ///< endpoints (map frame)
  Eigen::Vector2d mid = Eigen::Vector2d::Zero();  ///< xy midpoint (map frame)
  double length_m = 0.0;   ///< corrected length estimate
  double height_m = 0.0;   ///< mean height above the local ground
  BrickClass cls = BrickClass::none;
  int layer = 0;
  std::uint32_t segment = 0;  ///< index into BrickPipeline::line_segments()
  /// Colour path: a partial face assigned by its colour (pile evidence, not a RANSAC brick).
  bool partial = false;
};

/// A pile accepted by the EM pile detector in this frame.
struct BrickPile {
  BrickClass colour = BrickClass::red;
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  ///< map frame (footprint_center() applied)
  Eigen::Vector2d detector_center = Eigen::Vector2d::Zero();  ///< the pile detector's (EM + mean shift)
  std::uint32_t members = 0;                         ///< segments within the pile radius
  /// Unit direction of its row (map frame) from its members (detail::pile_axis); zero when their
  /// directions disagree (footprint_min_coherence).
  Eigen::Vector2d axis = Eigen::Vector2d::Zero();
};

/// Which fit produced a pattern estimate.
#define LIDARLOC_PATTERN_SOURCE(X) X(none) X(em) X(ransac)
LIDARLOC_ENUM(PatternSource, std::uint8_t, LIDARLOC_PATTERN_SOURCE)

struct BrickPatternEstimate {
  PatternSource source = PatternSource::none;
  Pose2d T_map_pattern;     ///< (x, y, φ): μ and the direction v of eq. 3.1
  double confidence = 0.0;  ///< EM: support in [0, 1]; RANSAC: 1
  std::uint32_t frame = 0;  ///< frame of the estimate
  bool valid() const { return source != PatternSource::none; }
};

}  // namespace lidarloc
