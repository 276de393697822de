#pragma once
/// @file
/// Exact Euclidean distance transform of a binary grid (Felzenszwalb & Huttenlocher, "Distance
/// Transforms of Sampled Functions", Theory of Computing 8, 2012): the squared distance, in cells,
/// from every cell centre to the nearest site cell centre, in linear time (one pass of the 1D
/// lower-envelope-of-parabolas transform over the columns, then one over the rows).
///
/// Sites are cells with a non-zero byte. With no site at all every output is `no_site_value()`.
/// Heap: the workspace grows to max(width, height) once; `out` is resized to width × height.
/// Thread safety: one workspace per thread.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "lidarloc/core/assert.hpp"

namespace lidarloc {

class DistanceTransform {
 public:
  /// Value reported when the grid has no site (larger than any real squared distance).
  static constexpr float no_site_value() { return 1e30f; }

  /// `sites` is row-major, width × height (row 0 first); `out` receives squared distances (cells²).
  void squared(const std::uint8_t* sites, int width, int height, std::vector<float>& out) {
    LIDARLOC_ASSERT(width >= 0 && height >= 0, "DistanceTransform: negative size");
    const std::size_t n = std::size_t(width) * std::size_t(height);
    out.resize(n);
    if (n == 0) return;
    LIDARLOC_ASSERT(sites != nullptr, "DistanceTransform: null sites");
    const int longest = std::max(width, height);
    f_.resize(std::size_t(longest));
    d_.resize(std::size_t(longest));
    v_.resize(std::size_t(longest));
    z_.resize(std::size_t(longest) + 1);
    for (std::size_t i = 0; i < n; ++i) out[i] = sites[i] ? 0.f : kInf;
    // Columns (stride width), then rows: separability of the squared Euclidean distance.
    for (int x = 0; x < width; ++x) {
      for (int y = 0; y < height; ++y) f_[std::size_t(y)] = out[std::size_t(y) * width + x];
      transform_1d(height);
      for (int y = 0; y < height; ++y) out[std::size_t(y) * width + x] = d_[std::size_t(y)];
    }
    for (int y = 0; y < height; ++y) {
      float* row = out.data() + std::size_t(y) * width;
      std::copy(row, row + width, f_.begin());
      transform_1d(width);
      std::copy(d_.begin(), d_.begin() + width, row);
    }
    for (std::size_t i = 0; i < n; ++i)
      if (out[i] >= kInf * 0.5f) out[i] = no_site_value();
  }

 private:
  // Finite "infinity": keeps (f(q) + q²) − (f(p) + p²) well defined (no inf − inf).
  static constexpr float kInf = 1e20f;

  /// d(p) = min_q ((p − q)² + f(q)) for p in [0, n): the lower envelope of the parabolas rooted at
  /// (q, f(q)), built left to right (F&H, Algorithm DT(f)). Values in double: exact for grids up
  /// to ~10⁷ cells per side.
  void transform_1d(int n) {
    int k = 0;
    v_[0] = 0;
    z_[0] = -std::numeric_limits<double>::infinity();
    z_[1] = std::numeric_limits<double>::infinity();
    for (int q = 1; q < n; ++q) {
      const double fq = double(f_[std::size_t(q)]) + double(q) * q;
      double s = 0;
      // Pop the parabolas that the new one hides; z[0] = −∞ stops the loop at k = 0.
      do {
        const int vk = v_[std::size_t(k)];
        const double fv = double(f_[std::size_t(vk)]) + double(vk) * vk;
        s = (fq - fv) / (2.0 * (q - vk));  // where parabola q overtakes parabola v[k]
      } while (s <= z_[std::size_t(k)] && --k >= 0);
      ++k;
      v_[std::size_t(k)] = q;
      z_[std::size_t(k)] = s;
      z_[std::size_t(k) + 1] = std::numeric_limits<double>::infinity();
    }
    k = 0;
    for (int p = 0; p < n; ++p) {
      while (z_[std::size_t(k) + 1] < p) ++k;
      const int vk = v_[std::size_t(k)];
      const double dp = double(p - vk) * (p - vk) + double(f_[std::size_t(vk)]);
      d_[std::size_t(p)] = float(std::min(dp, double(kInf)));
    }
  }

  std::vector<float> f_, d_;
  std::vector<int> v_;
  std::vector<double> z_;
};

}  // namespace lidarloc
