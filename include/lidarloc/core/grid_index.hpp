#pragma once
/// @file
/// floor_index / ceil_index — the integer grid index of a coordinate (already in cell units),
/// saturated. Converting a double outside an integer type's range is undefined behaviour in C++
/// (UBSan: "outside the range of representable values"), and such values do reach the grids from
/// data: a pose 1e20 m away in a poses file, a scan with an absurd range_max, an ill-conditioned
/// covariance's ellipse. The index is clamped to a quarter of Int's range on either side (int:
/// ±2²⁹ cells, int64: ±2⁶¹; powers of two, so exact as doubles), so that the sum of two indices, or an index plus a window offset, cannot overflow
/// either; NaN gives the lower bound. Such an index lies outside every grid, so the callers'
/// bounds checks reject it. Exact for every coordinate inside the bounds. Branch-free (two
/// min/max), so it costs nothing measurable in the hot loops that use it. Heap: none. Thread
/// safety: pure functions.

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

namespace lidarloc {

/// The saturation bound of floor_index / ceil_index for Int.
template <typename Int>
constexpr Int grid_index_bound() {
  static_assert(std::is_integral_v<Int> && std::is_signed_v<Int>, "lidarloc: grid indices are signed integers");
  return Int(Int(1) << (std::numeric_limits<Int>::digits - 2));
}

namespace detail {
// Clamps v to ±grid_index_bound<Int>(); std::max(lo, NaN) is lo (the comparison is false).
template <typename Int>
inline double clamp_to_grid_index(double v) {
  constexpr double hi = double(grid_index_bound<Int>());
  return std::min(hi, std::max(-hi, v));
}
}  // namespace detail

/// ⌊v⌋ as Int, saturated to ±grid_index_bound<Int>() (NaN: the lower bound).
template <typename Int>
inline Int floor_index(double v) {
  return Int(std::floor(detail::clamp_to_grid_index<Int>(v)));
}

/// ⌈v⌉ as Int, saturated to ±grid_index_bound<Int>() (NaN: the lower bound).
template <typename Int>
inline Int ceil_index(double v) {
  return Int(std::ceil(detail::clamp_to_grid_index<Int>(v)));
}

}  // namespace lidarloc
