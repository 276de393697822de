#pragma once
/// @file
/// IntensityFilter — keeps the points whose intensity is at least a threshold, I ≥ min_intensity:
/// the first stage of the reflective-beacon segmentation (Reflective Fiducials, §III-A.1 "intensity
/// threshold filter": only returns as bright as the retro-reflective stripes survive, which
/// isolates them spatially and shrinks the frame from ~29k points to tens … a few thousand).
///
/// `apply(view)` or `apply(view, subset)` (only those points are examined; an empty subset
/// examines nothing) → FilterResult by value; the kept view indices, in input order, are
/// `indices()` until the next call. A non-empty view without an intensity field is an error
/// result (FilterStatus::missing_field), never a silent pass-through.
///
/// Cost: one pass, branch-free per point, one field-type dispatch per call (any intensity type:
/// float, uint8, uint16, ...). x, y, z are read only for the points that pass. A contiguous float
/// or uint8 column (PointCloud, Vlp16Frame) skips 64 points per test where nothing passes; a
/// uint8 column is compared as bytes against ceil(min_intensity), the same kept set as comparing
/// the bytes converted to float. Heap: only the index vector's growth (none once it has seen a
/// frame of the size). Thread safety: one object per thread.
/// Reference (Reflective Fiducials): "Reflective Fiducials for Localization With 3D Light Detection
///   and Ranging Scanners".

#include <cmath>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "lidarloc/core/point_view.hpp"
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

  /// nullptr when every field is valid, else static text naming the first bad field.
  const char* invalid_reason() const {
    return std::isnan(min_intensity) ? "IntensityFilterParams.min_intensity must not be NaN" : nullptr;
  }
};

namespace detail {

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
        // The four loads and compares written out (why: docs/algorithms/filters.md).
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

/// Smallest byte value b with float(b) >= t, as an int: 0 when every byte passes (t ≤ 0, −inf),
/// 256 when none does (t > 255, +inf). b is an integer, so float(b) >= t ⇔ b >= ceil(t) for t in
/// (0, 255]; this keeps the uint8 path's kept set exactly that of comparing the bytes as float.
inline int byte_threshold(float t) {
  if (!(t > 0.f)) return 0;  // also −0.f; NaN is refused before any filter runs
  if (t > 255.f) return 256;
  return static_cast<int>(std::ceil(t));
}

/// The predicate for a uint8 intensity (a VLP-16's native one-byte reflectivity): the same kept
/// set as the primary template's (each byte converted to float, then compared), but a contiguous
/// column (stride 1) is compared 16 bytes per instruction and skipped 64 bytes per test: a
/// 29k-point frame is a 29 KB stream instead of the float column's 116 KB.
template <>
struct IntensityPred<std::uint8_t> {
  TypedField<std::uint8_t> f;
  float t;
  int k = byte_threshold(t);  ///< keep ⇔ byte ≥ k (256: nothing is kept)
  bool operator()(std::uint32_t i) const { return int(f[i]) >= k; }
  bool contiguous() const { return f.stride == 1; }
#if defined(__SSE2__)
  template <typename Indices>
  std::uint32_t mask16(const Indices& ids, std::size_t i) const {
    if constexpr (std::is_same_v<Indices, AllIndices>) {
      if (contiguous()) {
        if (k > 255) return 0;
        // byte ≥ k ⇔ max(byte, k) == byte (SSE2 has only the unsigned max, no unsigned compare).
        const __m128i kv = _mm_set1_epi8(static_cast<char>(k));
        const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(f.data + i));
        return std::uint32_t(_mm_movemask_epi8(_mm_cmpeq_epi8(_mm_max_epu8(v, kv), v)));
      }
    }
    return generic_mask16(ids, i, *this);
  }
#endif
  /// True when none of the 64 points at i is kept: the maximum of the 64 bytes is below k. SSE2:
  /// four 16-byte loads and maxima, one compare, one movemask. Elsewhere (the aarch64 build) a
  /// plain maximum loop the compiler vectorises. Strided columns answer false (masks decide).
  bool none64(const AllIndices&, std::size_t i) const {
    if (k > 255) return true;
    if (!contiguous()) return false;
    const unsigned char* p = f.data + i;
#if defined(__SSE2__)
    const __m128i* q = reinterpret_cast<const __m128i*>(p);
    const __m128i m = _mm_max_epu8(_mm_max_epu8(_mm_loadu_si128(q), _mm_loadu_si128(q + 1)),
                                   _mm_max_epu8(_mm_loadu_si128(q + 2), _mm_loadu_si128(q + 3)));
    const __m128i kv = _mm_set1_epi8(static_cast<char>(k));
    return _mm_movemask_epi8(_mm_cmpeq_epi8(_mm_max_epu8(m, kv), m)) == 0;
#else
    unsigned char m = 0;
    for (unsigned j = 0; j < 64; ++j) m = p[j] > m ? p[j] : m;
    return int(m) < k;
#endif
  }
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

}  // namespace detail

class IntensityFilter : public detail::PointFilterBase<IntensityFilter, IntensityFilterParams> {
 public:
  explicit IntensityFilter(const IntensityFilterParams& params = {}) : PointFilterBase(params) {}

 private:
  friend class detail::PointFilterBase<IntensityFilter, IntensityFilterParams>;
  FilterResult select(const PointView& v, const IndexSpan* subset, std::vector<std::uint32_t>& out) const {
    if (!v.empty() && !v.has_intensity()) {
      out.clear();
      return FilterResult::failure(FilterStatus::missing_field, "intensity filter: the point view has no intensity field",
                                   subset ? subset->size() : v.size());
    }
    const detail::IntensityKeep keep{&v, params_.min_intensity};
    return detail::filter_to_indices(v, subset, params_.drop_non_finite, keep, out);
  }
};

}  // namespace lidarloc
