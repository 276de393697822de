#pragma once
/// @file
/// LikelihoodPyramid — max-pooled multi-resolution copies of a likelihood field's hit values, the
/// "precomputation grids" of Hess et al., "Real-Time Loop Closure in 2D LIDAR SLAM" (ICRA 2016,
/// §V.C): level h holds, at cell (x, y), the maximum level-0 value over the 2^h × 2^h block
/// [x, x + 2^h) × [y, y + 2^h). A search node covering the translations (x..x+2^h−1, y..y+2^h−1)
/// therefore has, for every end point, an upper bound of its value in one lookup, and the sum over
/// the points bounds the score of every pose under the node (branch_and_bound.hpp).
///
/// Level 0 is the hit value quantised to 0…255 (scores are computed on it, so the bound is exact).
/// Each level keeps full resolution and extends 2^h − 1 cells below x = 0 and y = 0, so that
/// blocks straddling the low edge keep their maximum. Values outside are 0.
///
/// Owns its levels. Heap: Σ_h (W + 2^h − 1)(H + 2^h − 1) bytes, at build only (rebuild_from_bytes
/// reuses the previous build's storage).
/// Thread safety: const member functions are safe concurrently.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "lidarloc/core/assert.hpp"
#include "lidarloc/grid2d/likelihood_field.hpp"

namespace lidarloc {

class LikelihoodPyramid {
 public:
  /// One level: a (width + pad) × (height + pad) byte grid whose element (0, 0) is cell (−pad, −pad).
  struct Level {
    int pad = 0;     ///< 2^h − 1 cells below x = 0 and y = 0
    int stride = 0;  ///< elements per row: width + pad
    int rows = 0;    ///< height + pad
    std::vector<std::uint8_t> cells;

    std::uint8_t value(int ix, int iy) const {
      const int x = ix + pad, y = iy + pad;
      if (x < 0 || y < 0 || x >= stride || y >= rows) return 0;
      return cells[std::size_t(y) * stride + x];
    }
  };

  static constexpr int kMaxLevels = 16;

  /// Builds `levels` levels (≥ 1) from the field. Level 0 = round(255·hit).
  void build(const LikelihoodField& field, int levels) {
    std::vector<std::uint8_t> base(field.hits().size());
    for (std::size_t i = 0; i < base.size(); ++i)
      base[i] = static_cast<std::uint8_t>(std::lround(255.0 * double(field.hits()[i])));
    build_from_bytes(std::move(base), field.width(), field.height(), levels);
  }

  /// Builds the levels over any row-major byte grid (e.g. a 0/1 mask, where max-pooling is "any").
  void build_from_bytes(std::vector<std::uint8_t> base, int width, int height, int levels) {
    LIDARLOC_ASSERT(levels >= 1 && levels <= kMaxLevels, "LikelihoodPyramid: levels out of [1, 16]");
    LIDARLOC_ASSERT(base.size() == std::size_t(width) * std::size_t(height), "LikelihoodPyramid: size mismatch");
    width_ = width;
    height_ = height;
    levels_.assign(std::size_t(levels), Level{});
    levels_[0].cells = std::move(base);
    build_levels_();
  }

  /// The same levels as build_from_bytes, keeping the storage of the previous build (it grows only
  /// with the grid): for a caller that rebuilds per frame and must not allocate in steady state.
  void rebuild_from_bytes(const std::uint8_t* base, int width, int height, int levels) {
    LIDARLOC_ASSERT(levels >= 1 && levels <= kMaxLevels, "LikelihoodPyramid: levels out of [1, 16]");
    LIDARLOC_ASSERT(base != nullptr || std::size_t(width) * std::size_t(height) == 0, "LikelihoodPyramid: null base");
    width_ = width;
    height_ = height;
    if (levels_.size() < std::size_t(levels)) levels_.resize(std::size_t(levels));
    while (levels_.size() > std::size_t(levels)) {  // keep the buffers of unused levels for later
      spare_.push_back(std::move(levels_.back().cells));
      levels_.pop_back();
    }
    for (Level& l : levels_)
      if (l.cells.capacity() == 0 && !spare_.empty()) {
        l.cells = std::move(spare_.back());
        spare_.pop_back();
      }
    levels_[0].cells.assign(base, base + std::size_t(width) * std::size_t(height));
    build_levels_();
  }

  int levels() const { return int(levels_.size()); }
  int width() const { return width_; }
  int height() const { return height_; }
  const Level& level(int h) const {
    LIDARLOC_ASSERT(h >= 0 && h < levels(), "LikelihoodPyramid: level out of range");
    return levels_[std::size_t(h)];
  }

 private:
  // Level 0's geometry and levels 1… from level 0's cells (already in place).
  void build_levels_() {
    Level& l0 = levels_[0];
    l0.pad = 0;
    l0.stride = width_;
    l0.rows = height_;
    for (std::size_t h = 1; h < levels_.size(); ++h) {
      const Level& prev = levels_[h - 1];
      Level& cur = levels_[h];
      const int half = 1 << (h - 1);
      cur.pad = (1 << h) - 1;
      cur.stride = width_ + cur.pad;
      cur.rows = height_ + cur.pad;
      cur.cells.assign(std::size_t(cur.stride) * std::size_t(cur.rows), 0);
      // Block [x, x+2^h) = [x, x+half) ∪ [x+half, x+2^h): the max of four level h−1 blocks
      // (prev.value() inlined: cells outside the previous level are 0).
      const std::uint8_t* pc = prev.cells.data();
      auto at = [&](const std::uint8_t* row, int x) -> std::uint8_t {
        const int i = x + prev.pad;
        return row != nullptr && i >= 0 && i < prev.stride ? row[i] : std::uint8_t(0);
      };
      for (int y = -cur.pad; y < height_; ++y) {
        const int r0 = y + prev.pad, r1 = y + half + prev.pad;
        const std::uint8_t* row0 = r0 >= 0 && r0 < prev.rows ? pc + std::size_t(r0) * prev.stride : nullptr;
        const std::uint8_t* row1 = r1 >= 0 && r1 < prev.rows ? pc + std::size_t(r1) * prev.stride : nullptr;
        std::uint8_t* row = cur.cells.data() + std::size_t(y + cur.pad) * cur.stride;
        for (int x = -cur.pad; x < width_; ++x)
          row[x + cur.pad] = std::max(std::max(at(row0, x), at(row0, x + half)), std::max(at(row1, x), at(row1, x + half)));
      }
    }
  }

  int width_ = 0;
  int height_ = 0;
  std::vector<Level> levels_;
  std::vector<std::vector<std::uint8_t>> spare_;  // rebuild_from_bytes: storage of dropped levels
};

}  // namespace lidarloc
