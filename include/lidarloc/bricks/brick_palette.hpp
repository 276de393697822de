#pragma once
/// @file
/// BrickPalette — the reference paint colours of the four bricks (sRGB), by which a colour
/// cluster is named (colour_clusterer.hpp) and the simulated camera paints the arena; and
/// PaletteLabCache, their CIELAB recomputed only when the sRGB colours change.
///
/// Colours: core/colour.hpp (Rgb8, CIELAB). Heap: none. Thread safety: BrickPalette is a value;
/// a PaletteLabCache per thread.

#include <array>
#include <cstddef>

#include "lidarloc/bricks/brick_types.hpp"
#include "lidarloc/core/colour.hpp"

namespace lidarloc {

/// Reference paint colours of the four bricks (sRGB), for naming a cluster's colour.
struct BrickPalette {
  std::array<Rgb8, kBrickColourCount> rgb = {Rgb8{200, 30, 35}, Rgb8{40, 150, 60}, Rgb8{30, 70, 180}, Rgb8{240, 130, 20}};
  std::array<Lab, kBrickColourCount> lab() const {
    std::array<Lab, kBrickColourCount> l;
    for (std::size_t k = 0; k < kBrickColourCount; ++k) l[k] = rgb_to_lab(rgb[k]);
    return l;
  }
};

/// A palette's CIELAB, recomputed only when its sRGB colours change: rgb_to_lab costs three pow
/// and three cbrt per colour, and the clusterer names every cluster (once per segment in the
/// brick pipeline: hundreds per frame).
class PaletteLabCache {
 public:
  const std::array<Lab, kBrickColourCount>& get(const BrickPalette& p) {
    bool same = valid_;
    for (std::size_t k = 0; same && k < kBrickColourCount; ++k)
      same = p.rgb[k].r == rgb_[k].r && p.rgb[k].g == rgb_[k].g && p.rgb[k].b == rgb_[k].b;
    if (!same) {
      rgb_ = p.rgb;
      lab_ = p.lab();
      valid_ = true;
    }
    return lab_;
  }

 private:
  bool valid_ = false;
  std::array<Rgb8, kBrickColourCount> rgb_{};
  std::array<Lab, kBrickColourCount> lab_{};
};

}  // namespace lidarloc
