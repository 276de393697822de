#pragma once
/// @file
/// Internal: the selection engine shared by the point filters, and their common object shape
/// (PointFilterBase). Not part of the public API.
///
/// Why masks and blocks: a filter over a 29k-point frame that keeps a few hundred points is
/// decided by its per-point cost. A plain `if (keep) out.push_back(i)` mispredicts on every run
/// boundary and collapses when about half the points pass; the branch-free `buf[k] = i; k +=
/// keep;` serialises every point on the cursor k. Testing 16 points
/// into a bit mask has no such chain, and visiting only the set bits makes the common frame
/// (almost nothing passes) cost one test of the mask per 16 points. Kept indices collect in a
/// small stack buffer that is handed on a block at a time (one append per block) — no heap.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <utility>
#include <vector>

#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/filters/filter_result.hpp"

namespace lidarloc::detail {

inline constexpr std::size_t kSelectBlock = 256;

/// Index source "every point of the view": i → i.
struct AllIndices {
  std::size_t n = 0;
  std::size_t size() const { return n; }
  std::uint32_t operator[](std::size_t i) const { return static_cast<std::uint32_t>(i); }
};

/// Index source "these points of the view".
struct SubsetIndices {
  const std::uint32_t* p = nullptr;
  std::size_t n = 0;
  std::size_t size() const { return n; }
  std::uint32_t operator[](std::size_t i) const { return p[i]; }
};

/// True when every index of `subset` names a point of a view of `n` points. Branch-free max
/// reduction (the compiler vectorises it), so checking costs far less than the filter itself.
inline bool subset_in_range(IndexSpan subset, std::size_t n) {
  if (subset.empty()) return true;
  if (n == 0) return false;
  std::uint32_t m = 0;
  const std::uint32_t* p = subset.data();
  for (std::size_t i = 0; i < subset.size(); ++i) m = std::max(m, p[i]);
  return std::size_t(m) < n;
}

/// Index of the lowest set bit of a non-zero mask.
inline unsigned lowest_bit(std::uint32_t m) {
#if defined(__GNUC__) || defined(__clang__)
  return static_cast<unsigned>(__builtin_ctz(m));
#else
  unsigned k = 0;
  while ((m & 1u) == 0) {
    m >>= 1;
    ++k;
  }
  return k;
#endif
}

/// Portable 16-point mask: bit j set when keep(ids[i + j]). The 16 tests are independent (no
/// loop-carried dependency through an output cursor), so they overlap in the pipeline.
template <typename Indices, typename Keep>
inline std::uint32_t generic_mask16(const Indices& ids, std::size_t i, const Keep& keep) {
  std::uint32_t m0 = 0, m1 = 0, m2 = 0, m3 = 0;  // four independent chains
  for (unsigned j = 0; j < 16; j += 4) {
    m0 |= std::uint32_t(keep(ids[i + j]) ? 1u : 0u) << j;
    m1 |= std::uint32_t(keep(ids[i + j + 1]) ? 1u : 0u) << (j + 1);
    m2 |= std::uint32_t(keep(ids[i + j + 2]) ? 1u : 0u) << (j + 2);
    m3 |= std::uint32_t(keep(ids[i + j + 3]) ? 1u : 0u) << (j + 3);
  }
  return (m0 | m1) | (m2 | m3);
}

template <typename Keep, typename = void>
struct has_mask16 : std::false_type {};
template <typename Keep>
struct has_mask16<Keep, std::void_t<decltype(std::declval<const Keep&>().mask16(AllIndices{}, std::size_t(0)))>>
    : std::true_type {};

/// keep.none64(ids, i): true only when none of ids[i, i + 64) is kept (false is always allowed:
/// it just means "test these 64 one mask at a time").
template <typename Keep, typename Indices, typename = void>
struct has_none64 : std::false_type {};
template <typename Keep, typename Indices>
struct has_none64<Keep, Indices,
                  std::void_t<decltype(std::declval<const Keep&>().none64(std::declval<const Indices&>(), std::size_t(0)))>>
    : std::true_type {};

/// Calls keep(index) for every index of `ids` (in order) and hands the kept ones, a block at a
/// time and still in order, to sink(std::uint32_t* kept, std::size_t count). Points are tested 16
/// at a time into a bit mask (by keep.mask16(ids, i) when the predicate has a vectorised form),
/// and only set bits are visited: the common "almost nothing passes" frame costs one mask test
/// per 16 points, and a frame where half passes costs no branch mispredictions per point.
template <typename Indices, typename Keep, typename Sink>
void select_blocks(const Indices& ids, const Keep& keep, Sink&& sink) {
  std::uint32_t buf[kSelectBlock];
  const std::size_t n = ids.size();
  for (std::size_t b = 0; b < n; b += kSelectBlock) {
    const std::size_t e = std::min(n, b + kSelectBlock);
    std::size_t k = 0;
    std::size_t i = b;
    const auto select16 = [&](std::size_t at) {
      std::uint32_t m;
      if constexpr (has_mask16<Keep>::value) m = keep.mask16(ids, at);
      else m = generic_mask16(ids, at, keep);
      if (m == 0xffffu) {  // all 16 kept (a range or box filter keeping most points)
        for (unsigned j = 0; j < 16; ++j) buf[k + j] = ids[at + j];
        k += 16;
        return;
      }
      while (m != 0) {
        buf[k++] = ids[at + lowest_bit(m)];
        m &= m - 1;
      }
    };
    if constexpr (has_none64<Keep, Indices>::value) {
      // A reflective filter keeps ≈ 1 point in 70, in runs: most 64-point groups keep nothing
      // and are passed over with one test instead of four masks.
      for (; i + 64 <= e; i += 64) {
        if (keep.none64(ids, i)) continue;
        select16(i);
        select16(i + 16);
        select16(i + 32);
        select16(i + 48);
      }
    }
    for (; i + 16 <= e; i += 16) select16(i);
    for (; i < e; ++i) {
      const std::uint32_t idx = ids[i];
      buf[k] = idx;
      k += keep(idx) ? 1u : 0u;
    }
    if (k != 0) sink(buf, k);
  }
}

/// Runs `fn(ids)` with the index source for "all points" or for the subset.
template <typename Fn>
decltype(auto) with_indices(std::size_t n, const IndexSpan* subset, Fn&& fn) {
  if (subset != nullptr) return fn(SubsetIndices{subset->data(), subset->size()});
  return fn(AllIndices{n});
}

/// x − x is 0 for a finite x and NaN for NaN/±inf: one subtraction per coordinate, no branch.
template <typename T>
inline bool finite3(T x, T y, T z) {
  return ((x - x) + (y - y) + (z - z)) == T(0);
}

/// Keeps, in place, the entries of idx[0, k) whose point has finite x, y, z; returns the new count.
inline std::size_t compact_finite(const PointView& v, std::uint32_t* idx, std::size_t k) {
  return visit_xyz(v, [&](const auto& acc) {
    std::size_t m = 0;
    for (std::size_t j = 0; j < k; ++j) {
      const auto p = acc.template operator[]<double>(idx[j]);
      idx[m] = idx[j];
      m += finite3(p.x(), p.y(), p.z()) ? 1u : 0u;
    }
    return m;
  });
}

/// Sink writing kept indices to a reused vector (cleared and reserved for `n` by the caller, so
/// the appends never reallocate once the vector has seen a frame of this size).
struct IndexSink {
  std::vector<std::uint32_t>* out;
  void operator()(const std::uint32_t* idx, std::size_t k) const { out->insert(out->end(), idx, idx + k); }
};

/// Sink adaptor that drops non-finite points from each block before passing it on.
template <typename Next>
struct FiniteOnlySink {
  const PointView* v;
  Next next;
  void operator()(std::uint32_t* idx, std::size_t k) const {
    const std::size_t m = compact_finite(*v, idx, k);
    if (m != 0) next(idx, m);
  }
};

}  // namespace lidarloc::detail

namespace lidarloc::detail {

/// Runs the selection: `with_keep(fn)` dispatches on the field types the filter reads and calls
/// fn(keep) with a typed predicate keep(index) → bool; kept indices go to `sink`.
template <typename WithKeep, typename Sink>
void run_selection(const PointView& v, const IndexSpan* subset, bool finite_only, WithKeep&& with_keep,
                   Sink sink) {
  with_indices(v.size(), subset, [&](const auto& ids) {
    with_keep([&](const auto& keep) {
      if (finite_only) select_blocks(ids, keep, FiniteOnlySink<Sink>{&v, sink});
      else select_blocks(ids, keep, sink);
    });
  });
}

/// Common front end of the filters writing indices: checks the subset, reuses `out`.
template <typename WithKeep>
FilterResult filter_to_indices(const PointView& v, const IndexSpan* subset, bool finite_only,
                               WithKeep&& with_keep, std::vector<std::uint32_t>& out) {
  out.clear();
  const std::size_t n = subset ? subset->size() : v.size();
  if (subset && !subset_in_range(*subset, v.size()))
    return FilterResult::failure(FilterStatus::index_out_of_range,
                                 "filter: the index subset names a point outside the view", n);
  out.reserve(n);
  run_selection(v, subset, finite_only, with_keep, IndexSink{&out});
  FilterResult r;
  r.input_count = n;
  r.kept_count = out.size();
  return r;
}

}  // namespace lidarloc::detail

namespace lidarloc::detail {

template <typename T>
inline T load_at(const unsigned char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

template <typename Acc>
struct is_typed_xyz : std::false_type {};
template <typename T>
struct is_typed_xyz<TypedXyz<T>> : std::true_type {};

/// Predicate pred(x, y, z) on the coordinates read through a visit_xyz accessor. For "all points"
/// over same-typed x, y, z the 16-point mask walks three pointers by their strides (no index
/// multiply, no per-point conversion dispatch).
template <typename Acc, typename Pred>
struct XyzPred {
  Acc acc;
  Pred pred;
  bool operator()(std::uint32_t i) const {
    const auto p = acc.template operator[]<double>(i);
    return pred(p.x(), p.y(), p.z());
  }
  template <typename Indices>
  std::uint32_t mask16(const Indices& ids, std::size_t i) const {
    if constexpr (std::is_same_v<Indices, AllIndices> && is_typed_xyz<Acc>::value) {
      using T = std::decay_t<decltype(acc.x[0])>;
      const std::size_t sx = acc.x.stride, sy = acc.y.stride, sz = acc.z.stride;
      const unsigned char* px = acc.x.data + i * sx;
      const unsigned char* py = acc.y.data + i * sy;
      const unsigned char* pz = acc.z.data + i * sz;
      std::uint32_t m = 0;
      for (unsigned j = 0; j < 16; ++j, px += sx, py += sy, pz += sz)
        m |= std::uint32_t(pred(double(load_at<T>(px)), double(load_at<T>(py)), double(load_at<T>(pz))) ? 1u : 0u)
             << j;
      return m;
    } else {
      return generic_mask16(ids, i, *this);
    }
  }
};

/// with_keep for predicates on the coordinates: pred(x, y, z) with doubles (the bounds are
/// doubles, so float and double clouds are filtered by the same rule).
template <typename Pred>
struct XyzKeep {
  const PointView* v;
  Pred pred;
  template <typename Fn>
  void operator()(Fn&& fn) const {
    visit_xyz(*v, [&](const auto& acc) {
      using Acc = std::decay_t<decltype(acc)>;
      fn(XyzPred<Acc, Pred>{acc, pred});
    });
  }
};

template <typename Pred>
XyzKeep<Pred> xyz_keep(const PointView& v, Pred pred) {
  return {&v, pred};
}

/// What every point filter object shares (CRTP: Derived::select(v, subset, out) runs its test):
/// the parameters, validated once; the two apply() overloads; the kept view indices, reused.
template <typename Derived, typename Params>
class PointFilterBase {
 public:
  /// Replaces and re-validates the parameters.
  void set_params(const Params& params) {
    params_ = params;
    invalid_ = params_.invalid_reason();
  }
  const Params& params() const { return params_; }

  /// Filters every point of `v`; the kept view indices (input order) are indices().
  FilterResult apply(const PointView& v) { return run(v, nullptr); }
  /// Filters the points `subset` of `v` (view indices; kept ones stay in subset order). An empty
  /// subset examines nothing.
  FilterResult apply(const PointView& v, IndexSpan subset) { return run(v, &subset); }

  /// The kept view indices of the last apply(), valid until the next one. The vector is cleared
  /// and reserved for the input size, so once it has seen a frame of a size it never
  /// reallocates for frames of that size.
  const std::vector<std::uint32_t>& indices() const { return indices_; }

 protected:
  explicit PointFilterBase(const Params& params) { set_params(params); }

  Params params_;

 private:
  FilterResult run(const PointView& v, const IndexSpan* subset) {
    if (invalid_) {
      indices_.clear();
      return FilterResult::failure(FilterStatus::invalid_params, invalid_, subset ? subset->size() : v.size());
    }
    return static_cast<Derived*>(this)->select(v, subset, indices_);
  }

  const char* invalid_ = nullptr;  // params_.invalid_reason()
  std::vector<std::uint32_t> indices_;
};

}  // namespace lidarloc::detail
