#pragma once
/// @file
/// intensity_filter — keeps the points whose intensity is at least a threshold: the first stage
/// of the reflective-beacon segmentation (paper 000, §III-A.1 "intensity threshold filter": only
/// returns as bright as the retro-reflective stripes survive, which isolates them spatially and
/// shrinks the frame from ~29k points to tens … a few thousand).
///
/// Input: a PointView (+ optional IndexSpan subset: only those points are examined, and an empty
/// subset examines nothing). Output: the kept view indices in input order, written to a reused
/// std::vector (cleared, then reserved for the input size, so once it has seen a frame of this
/// size it never reallocates), or an owning PointCloud (unorganised copy with the view's
/// optional fields). A non-empty view without an intensity field is an error result
/// (FilterStatus::missing_field), never a silent pass-through.
///
/// Cost: one pass, branch-free per point, one field-type dispatch per call (any intensity type:
/// float, uint8, uint16, ...). x, y, z are read only for the points that pass. Heap: only the
/// output's growth. Thread safety: pure function.

#include <cmath>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/filters/detail/select.hpp"
#include "lidarloc/filters/filter_result.hpp"

namespace lidarloc {

struct IntensityFilterParams {
  /// Keep points with intensity ≥ this, in the sensor's units. 101 is the VLP-16 choice (its
  /// calibrated reflectivity is 0–100 for diffuse surfaces, 101–255 for retro-reflectors); lower
  /// it for dusty beacons (paper §III-A.1).
  float min_intensity = 101.f;
  /// Also drop kept points whose x, y or z is NaN/inf (organised clouds mark missing returns so).
  bool drop_non_finite = true;

  Status validate() const {
    if (std::isnan(min_intensity))
      return {ErrorCode::invalid_argument, "IntensityFilterParams::min_intensity is NaN"};
    return {};
  }
};

namespace detail {
inline FilterResult check_intensity_input(const PointView& v, const IntensityFilterParams& p,
                                          std::size_t n) {
  if (std::isnan(p.min_intensity))
    return FilterResult::failure(FilterStatus::invalid_params,
                                 "intensity filter: IntensityFilterParams::min_intensity is NaN", n);
  if (!v.empty() && !v.has_intensity())
    return FilterResult::failure(FilterStatus::missing_field,
                                 "intensity filter: the point view has no intensity field", n);
  return {};
}

/// Typed predicate "intensity ≥ threshold" over a field of stored type T (NaN intensities fail
/// the comparison, so are dropped). Values are compared as float, whatever T is.
template <typename T>
struct IntensityPred {
  TypedField<T> f;
  float t;
  bool operator()(std::uint32_t i) const { return static_cast<float>(f[i]) >= t; }
#if defined(__SSE2__)
  /// Four loads into one SSE register, one compare and movemask per 4 points (same result as
  /// operator(), including NaN → not kept). For "all points" the addresses advance by the stride
  /// (no index load, no multiply); a contiguous float field is read four floats at a time.
  template <typename Indices>
  std::uint32_t mask16(const Indices& ids, std::size_t i) const {
    const __m128 tv = _mm_set1_ps(t);
    std::uint32_t m = 0;
    if constexpr (std::is_same_v<Indices, AllIndices>) {
      const unsigned char* p = f.data + i * f.stride;
      const std::size_t s = f.stride;
      if (std::is_same_v<T, float> && s == sizeof(float)) {
        // Written out: g++ -O2 keeps a four-trip loop here, which cost as many instructions as
        // the compares themselves.
        const float* const fp = reinterpret_cast<const float*>(p);
        const __m128 c0 = _mm_cmpge_ps(_mm_loadu_ps(fp), tv), c1 = _mm_cmpge_ps(_mm_loadu_ps(fp + 4), tv);
        const __m128 c2 = _mm_cmpge_ps(_mm_loadu_ps(fp + 8), tv), c3 = _mm_cmpge_ps(_mm_loadu_ps(fp + 12), tv);
        // Packs the four lane masks into 16 bits in order (saturating packs keep -1 / 0).
        const __m128i w01 = _mm_packs_epi32(_mm_castps_si128(c0), _mm_castps_si128(c1));
        const __m128i w23 = _mm_packs_epi32(_mm_castps_si128(c2), _mm_castps_si128(c3));
        return std::uint32_t(_mm_movemask_epi8(_mm_packs_epi16(w01, w23)));
      }
      for (unsigned q = 0; q < 4; ++q, p += 4 * s) {
        const __m128 v = _mm_set_ps(load(p + 3 * s), load(p + 2 * s), load(p + s), load(p));
        m |= std::uint32_t(_mm_movemask_ps(_mm_cmpge_ps(v, tv))) << (4 * q);
      }
    } else {
      for (unsigned q = 0; q < 4; ++q) {
        const std::size_t j = i + 4 * q;
        const __m128 v = _mm_set_ps(static_cast<float>(f[ids[j + 3]]), static_cast<float>(f[ids[j + 2]]),
                                    static_cast<float>(f[ids[j + 1]]), static_cast<float>(f[ids[j]]));
        m |= std::uint32_t(_mm_movemask_ps(_mm_cmpge_ps(v, tv))) << (4 * q);
      }
    }
    return m;
  }
  /// For "all points" of a contiguous float field: true when none of the 64 points at i is
  /// kept — sixteen compares OR-ed into one movemask (NaN compares false, as in operator()).
  /// Any other layout answers false (the caller then tests the masks).
  bool none64(const AllIndices&, std::size_t i) const {
    if (!(std::is_same_v<T, float> && f.stride == sizeof(float))) return false;
    const __m128 tv = _mm_set1_ps(t);
    const float* const fp = reinterpret_cast<const float*>(f.data + i * f.stride);
    __m128 a0 = _mm_cmpge_ps(_mm_loadu_ps(fp), tv), a1 = _mm_cmpge_ps(_mm_loadu_ps(fp + 4), tv);
    __m128 a2 = _mm_cmpge_ps(_mm_loadu_ps(fp + 8), tv), a3 = _mm_cmpge_ps(_mm_loadu_ps(fp + 12), tv);
    for (unsigned q = 16; q < 64; q += 16) {
      a0 = _mm_or_ps(a0, _mm_cmpge_ps(_mm_loadu_ps(fp + q), tv));
      a1 = _mm_or_ps(a1, _mm_cmpge_ps(_mm_loadu_ps(fp + q + 4), tv));
      a2 = _mm_or_ps(a2, _mm_cmpge_ps(_mm_loadu_ps(fp + q + 8), tv));
      a3 = _mm_or_ps(a3, _mm_cmpge_ps(_mm_loadu_ps(fp + q + 12), tv));
    }
    return _mm_movemask_ps(_mm_or_ps(_mm_or_ps(a0, a1), _mm_or_ps(a2, a3))) == 0;
  }
  static float load(const unsigned char* p) {
    T v;
    std::memcpy(&v, p, sizeof(T));
    return static_cast<float>(v);
  }
#endif
};

/// with_keep for the intensity filter: one dispatch on the stored intensity type.
struct IntensityKeep {
  const PointView* v;
  float threshold;
  template <typename Fn>
  void operator()(Fn&& fn) const {
    if (v->empty()) {
      fn([](std::uint32_t) { return false; });
      return;
    }
    visit_field(v->intensity, [&](const auto& f) {
      using T = std::decay_t<decltype(f[0])>;
      fn(IntensityPred<T>{f, threshold});
    });
  }
};

template <typename Out>
FilterResult intensity_filter_impl(const PointView& v, const IndexSpan* subset,
                                   const IntensityFilterParams& p, Out& out) {
  const std::size_t n = subset ? subset->size() : v.size();
  FilterResult bad = check_intensity_input(v, p, n);
  if (!bad.ok()) {
    out.clear();
    return bad;
  }
  const IntensityKeep keep{&v, p.min_intensity};
  if constexpr (std::is_same_v<Out, std::vector<std::uint32_t>>)
    return filter_to_indices(v, subset, p.drop_non_finite, keep, out);
  else
    return filter_to_cloud(v, subset, p.drop_non_finite, keep, out);
}
}  // namespace detail

/// Indices (into `v`) of the points with intensity ≥ params.min_intensity, in input order.
inline FilterResult intensity_filter(const PointView& v, const IntensityFilterParams& params,
                                     std::vector<std::uint32_t>& out_indices) {
  return detail::intensity_filter_impl(v, nullptr, params, out_indices);
}

/// As above over the points `subset` of `v` (indices into `v`; kept ones stay in subset order).
inline FilterResult intensity_filter(const PointView& v, IndexSpan subset, const IntensityFilterParams& params,
                                     std::vector<std::uint32_t>& out_indices) {
  return detail::intensity_filter_impl(v, &subset, params, out_indices);
}

/// The kept points copied into `out` (cleared first; keeps its capacity).
template <typename Scalar>
FilterResult intensity_filter(const PointView& v, const IntensityFilterParams& params, PointCloud<Scalar>& out) {
  return detail::intensity_filter_impl(v, nullptr, params, out);
}

template <typename Scalar>
FilterResult intensity_filter(const PointView& v, IndexSpan subset, const IntensityFilterParams& params,
                              PointCloud<Scalar>& out) {
  return detail::intensity_filter_impl(v, &subset, params, out);
}

}  // namespace lidarloc
