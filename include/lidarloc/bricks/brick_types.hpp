#pragma once
/// @file
/// Brick classes and the MBZIRC 2020 challenge-2 layouts (paper 002, §1.2.1, Fig. 1.1–1.3,
/// Table 4.1): the four UGV brick colours and their lengths, the UAV destination wall, the pile
/// pattern (piles in a line at offsets k_pile along a direction φ) and the W-shaped wall pattern
/// (k_destination).
///
/// Pattern frame: origin μ, x axis v = (cos φ, sin φ) (eq. 3.2), y axis its left normal. Pile m
/// is centred at μ + k_m v (eq. 3.1). The bricks of a pile lie along v; "front" is the +y side.
///
/// The brick layout of each pile is not in the thesis's text (its Fig. 1.2 is an image); the
/// reconstruction here follows everything the text does say: two layers (a pile is 0.4 m high,
/// Fig. 2.3), 0.1 m between bricks of one colour (§3.2), the red and green piles have several
/// bricks side by side while the blue and orange ones are single stacks (is_pile rule (b) is
/// waived for them, §3.3), and k_pile = [−2.9, −1, 0.75, 2.75] m. Four red bricks of 0.3 m and two
/// green of 0.6 m per layer with 0.1 m gaps then leave exactly 0.5 m between neighbouring piles.
/// Heap: BrickPatternModel holds a vector of bricks (built once). No exceptions.

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/pose2.hpp"

namespace lidarloc {

/// What a line segment (or a symbolic-map object) is. Values index per-class arrays.
enum class BrickClass : std::uint8_t {
  red = 0,     ///< 0.30 m brick
  green = 1,   ///< 0.60 m brick
  blue = 2,    ///< 1.20 m brick
  orange = 3,  ///< 1.80 m brick
  wall = 4,    ///< a 4 m segment of the UAV destination wall
  none = 255,  ///< no class (rejected segment)
};

/// Number of real classes (red … wall).
constexpr std::size_t kBrickClassCount = 5;
/// Number of brick colours (red … orange).
constexpr std::size_t kBrickColourCount = 4;

inline const char* to_string(BrickClass c) {
  switch (c) {
    case BrickClass::red: return "red";
    case BrickClass::green: return "green";
    case BrickClass::blue: return "blue";
    case BrickClass::orange: return "orange";
    case BrickClass::wall: return "wall";
    case BrickClass::none: return "none";
  }
  return "unknown";
}

/// "red", "green", "blue", "orange", "wall" → the class; anything else → none.
inline BrickClass brick_class_from_string(const char* s) {
  for (std::size_t k = 0; k < kBrickClassCount; ++k)
    if (s != nullptr && std::strcmp(s, to_string(BrickClass(k))) == 0) return BrickClass(k);
  return BrickClass::none;
}

constexpr std::size_t index_of(BrickClass c) { return std::size_t(c); }
constexpr bool is_brick_colour(BrickClass c) { return std::size_t(c) < kBrickColourCount; }

/// Lengths of the classes (m): the brick sizes of Fig. 1.1 and the 4 m wall segments (Fig. 1.3b).
constexpr std::array<double, kBrickClassCount> kBrickLengthsM = {0.30, 0.60, 1.20, 1.80, 4.00};
constexpr double kBrickWidthM = 0.20;   ///< depth of every brick (across its long axis)
constexpr double kBrickHeightM = 0.20;  ///< height of one layer
/// k_pile of Table 4.1: offsets of the red, green, blue and orange pile centres along v (m).
constexpr std::array<double, kBrickColourCount> kPileOffsetsM = {-2.9, -1.0, 0.75, 2.75};
/// The gap between neighbouring piles' ends that k_pile leaves in the reconstructed layout (m):
/// red ends at −2.15, green spans −1.65…−0.35, blue 0.15…1.35, orange 1.85… (file comment).
constexpr double kPileGapM = 0.5;
/// k_destination of Table 4.1: offsets of the four wall segments' centres along v (m).
constexpr std::array<double, 4> kWallOffsetsM = {-6.0 / 1.4142135623730951, -2.0 / 1.4142135623730951,
                                                 2.0 / 1.4142135623730951, 6.0 / 1.4142135623730951};

/// One brick of a pile pattern, in the pattern frame.
struct PatternBrick {
  BrickClass colour = BrickClass::red;
  std::uint8_t layer = 0;        ///< 0 = on the ground, 1 = on top of layer 0
  std::uint8_t pile = 0;         ///< index of its pile (= colour index)
  double along_m = 0.0;          ///< centre along v
  double across_m = 0.0;         ///< centre across v (+: front)
  double length_m = 0.3;         ///< along v
  double depth_m = kBrickWidthM; ///< across v
  double height_m = kBrickHeightM;
};

/// Which faces a brick fit uses (thesis §3.4.1: the pile seen from the front or from behind).
enum class PatternSide : std::uint8_t { front = 0, rear = 1 };

inline const char* to_string(PatternSide s) { return s == PatternSide::front ? "front" : "rear"; }

/// A brick-pile pattern: its bricks and its piles' offsets.
struct BrickPatternModel {
  std::vector<PatternBrick> bricks;
  std::array<double, kBrickColourCount> pile_offsets_m = kPileOffsetsM;

  /// The MBZIRC 2020 UGV layout reconstructed as described in the file comment: per layer four
  /// red, two green, one blue, one orange; two layers (16 bricks). `pile_gap_m`: the gap between
  /// neighbouring piles' ends (kPileGapM gives k_pile of Table 4.1); another gap moves the piles
  /// symmetrically about the green–blue gap — centre distances red–green 1.4 + g, green–blue
  /// 1.25 + g, blue–orange 1.5 + g (adjacent piles 1.5–2 m apart: g in [0.1, 0.6]).
  static BrickPatternModel mbzirc2020(double pile_gap_m = kPileGapM) {
    BrickPatternModel m;
    const double shift[kBrickColourCount] = {1.5, 0.5, -0.5, -1.5};
    for (std::size_t c = 0; c < kBrickColourCount; ++c) m.pile_offsets_m[c] = kPileOffsetsM[c] + (kPileGapM - pile_gap_m) * shift[c];
    const double gap = 0.1;
    const int per_layer[kBrickColourCount] = {4, 2, 1, 1};
    for (std::uint8_t layer = 0; layer < 2; ++layer)
      for (std::size_t c = 0; c < kBrickColourCount; ++c) {
        const double len = kBrickLengthsM[c];
        const int n = per_layer[c];
        const double span = n * len + (n - 1) * gap;
        for (int i = 0; i < n; ++i) {
          PatternBrick b;
          b.colour = BrickClass(c);
          b.layer = layer;
          b.pile = std::uint8_t(c);
          b.along_m = m.pile_offsets_m[c] - 0.5 * span + 0.5 * len + i * (len + gap);
          b.length_m = len;
          m.bricks.push_back(b);
        }
      }
    return m;
  }

  /// Pattern-frame position of a brick's visible face centre (x along v, y across) from `side`.
  static Eigen::Vector2d face_point(const PatternBrick& b, PatternSide side) {
    const double off = 0.5 * b.depth_m * (side == PatternSide::front ? 1.0 : -1.0);
    return {b.along_m, b.across_m + off};
  }

  /// Pile centre of colour c in the map frame for the pattern pose (x, y, φ): μ + k_c v.
  Eigen::Vector2d pile_center(const Pose2d& T_map_pattern, BrickClass c) const {
    return T_map_pattern * Eigen::Vector2d(pile_offsets_m[index_of(c)], 0.0);
  }
};

/// The W-shaped UAV destination wall (Fig. 1.3b): four 4 m segments at right angles, centred at
/// k_destination along v, alternately at +45° and −45° to v. Endpoints in the pattern frame.
inline std::array<std::array<Eigen::Vector2d, 2>, 4> wall_segments_pattern_frame() {
  std::array<std::array<Eigen::Vector2d, 2>, 4> s;
  const double h = 2.0 / 1.4142135623730951;  // half a segment along and across v
  for (int k = 0; k < 4; ++k) {
    const double sign = (k % 2 == 0) ? 1.0 : -1.0;
    s[std::size_t(k)][0] = Eigen::Vector2d(kWallOffsetsM[std::size_t(k)] - h, -sign * h);
    s[std::size_t(k)][1] = Eigen::Vector2d(kWallOffsetsM[std::size_t(k)] + h, sign * h);
  }
  return s;
}

}  // namespace lidarloc
