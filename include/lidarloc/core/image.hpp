#pragma once
/// @file
/// Image — a small owning image for the camera module: width × height pixels of 1 (grey) or 3
/// (RGB) channels, samples 0…maxval (maxval 1…65535, so 8- and 16-bit files fit one type), rows
/// top to bottom, channels interleaved. Read and written as PGM/PPM by io/pnm.hpp.
///
/// Why not io/map.hpp's GrayImage: it holds one channel (map_server maps); colouring a cloud
/// needs RGB. Pixel (u, v) of the camera model (pinhole_camera.hpp: the centre of pixel (0, 0) at
/// u = v = 0) is sample row round(v), column round(u).
///
/// Heap: the sample vector (resize() keeps its capacity). Thread safety: value type.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "lidarloc/core/assert.hpp"

namespace lidarloc {

struct Image {
  std::uint32_t width = 0, height = 0;
  std::uint32_t channels = 3;  ///< 1 (grey) or 3 (RGB)
  std::uint32_t maxval = 255;  ///< 1…65535
  std::vector<std::uint16_t> samples;  ///< row-major, channels interleaved

  bool empty() const { return width == 0 || height == 0; }
  /// Sets the size (samples zeroed only where new; capacity reused).
  void resize(std::uint32_t w, std::uint32_t h, std::uint32_t ch, std::uint32_t max = 255) {
    LIDARLOC_ASSERT(ch == 1 || ch == 3, "Image: 1 or 3 channels");
    width = w;
    height = h;
    channels = ch;
    maxval = max;
    samples.resize(std::size_t(w) * h * ch);
  }
  std::size_t index(std::uint32_t x, std::uint32_t y) const { return (std::size_t(y) * width + x) * channels; }
  std::uint16_t at(std::uint32_t x, std::uint32_t y, std::uint32_t c = 0) const {
    LIDARLOC_ASSERT(x < width && y < height && c < channels, "Image: pixel out of range");
    return samples[index(x, y) + c];
  }
  /// The pixel as 8-bit RGB (grey replicated; scaled from maxval with rounding).
  void rgb8(std::uint32_t x, std::uint32_t y, std::uint8_t out[3]) const {
    const std::size_t i = index(x, y);
    for (std::uint32_t c = 0; c < 3; ++c) {
      const std::uint32_t s = samples[i + (channels == 3 ? c : 0)];
      out[c] = maxval == 255 ? std::uint8_t(s) : std::uint8_t((s * 255u + maxval / 2) / maxval);
    }
  }
};

}  // namespace lidarloc
