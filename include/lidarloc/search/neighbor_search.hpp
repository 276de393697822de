#pragma once
/// @file
/// The neighbour-search interface shared by lidarloc's search backends, and their build result.
///
/// A backend is a class template over Scalar (float/double: the precision of its point copy and
/// of every distance it computes) with this shape — a compile-time interface (no virtual call per
/// query or per neighbour), checked by `is_neighbor_search`:
///
/// ```
///   using Scalar = …;  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
///   SearchBuildResult build(const PointView& v);                  // index every point of v
///   SearchBuildResult build(const PointView& v, IndexSpan subset); // index only these points
///   std::size_t size() const;                                      // points indexed (finite ones)
///   // every indexed point with |p − q| ≤ radius: fn(std::uint32_t view_index, Scalar dist_sq)
///   template <class Fn> void for_each_in_radius(const Vector3& q, Scalar radius, Fn&& fn) const;
///   // the same, collected into `out` (cleared first); returns out.size()
///   std::size_t radius_search(const Vector3& q, Scalar radius, std::vector<std::uint32_t>& out) const;
///   // the k nearest, ascending by (dist_sq, view index); returns how many (≤ k) were written
///   std::size_t knn_search(const Vector3& q, std::size_t k, std::uint32_t* out_indices,
///                          Scalar* out_dist_sq) const;
/// ```
///
/// Conventions common to all backends:
///  - Indices are indices into the built view (also when built over a subset).
///  - Points with a NaN/inf coordinate are not indexed (counted in the build result).
///  - Radius queries are closed balls (distance ≤ radius); a negative or NaN radius finds nothing.
///    Their order is unspecified but deterministic (same build, same query → same order).
///  - The backend owns a copy of the coordinates (as Scalar), so the view need not outlive the
///    build; rebuilding reuses the buffers.
///  - Queries are const and may run concurrently; build() may not run concurrently with anything.
///    That is why, unlike the algorithm objects, a query writes its answer into storage the
///    caller owns (`out`, `out_indices`): a member buffer would make concurrent queries race
///    (docs/conventions.md, "Queries of a built structure").
///  - build() is the protocol's call: it returns a SearchBuildResult by value; parameters are
///    given at construction (invalid ones make build() return invalid_params naming the field).
///
/// Backends: UniformGridSearch (lidarloc's own hashed uniform grid: exception-free, allocation-free
/// after warm-up, fastest at fixed radii — the default), KdTreeSearch (nanoflann k-d tree; needs
/// exceptions, see kdtree_search.hpp), BruteForceSearch (linear scan; reference and tiny clouds).

#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/enum.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/span.hpp"

namespace lidarloc {

#define LIDARLOC_SEARCH_STATUS(X)                                                             \
  X(ok)                                                                                       \
  X(invalid_params)     /* a parameter is out of range (the reason names the field) */       \
  X(index_out_of_range) /* the index subset names a point the view does not have */          \
  X(too_many_points)    /* more points than 32-bit indices address */                        \
  X(build_failed)       /* the backend could not build its index (e.g. out of memory) */
LIDARLOC_ENUM(SearchStatus, std::uint8_t, LIDARLOC_SEARCH_STATUS)

struct SearchBuildResult {
  SearchStatus status = SearchStatus::ok;
  const char* reason = "";          ///< static text; "" when ok
  std::size_t input_count = 0;      ///< points offered (view or subset size)
  std::size_t indexed_count = 0;    ///< points indexed
  std::size_t non_finite_count = 0; ///< points skipped for a NaN/inf coordinate

  bool ok() const { return status == SearchStatus::ok; }
  explicit operator bool() const { return ok(); }

  static SearchBuildResult failure(SearchStatus s, const char* why, std::size_t input) {
    SearchBuildResult r;
    r.status = s;
    r.reason = why;
    r.input_count = input;
    return r;
  }
};

namespace detail {
struct NullRadiusFn {
  template <typename S>
  void operator()(std::uint32_t, S) const {}
};
}  // namespace detail

/// True when Backend has the interface above.
template <typename Backend, typename = void>
struct is_neighbor_search : std::false_type {};
template <typename Backend>
struct is_neighbor_search<
    Backend,
    std::void_t<typename Backend::Scalar, typename Backend::Vector3,
                decltype(std::declval<Backend&>().build(std::declval<const PointView&>())),
                decltype(std::declval<Backend&>().build(std::declval<const PointView&>(), IndexSpan{})),
                decltype(std::declval<const Backend&>().size()),
                decltype(std::declval<const Backend&>().for_each_in_radius(
                    std::declval<const typename Backend::Vector3&>(), typename Backend::Scalar(1),
                    detail::NullRadiusFn{})),
                decltype(std::declval<const Backend&>().radius_search(
                    std::declval<const typename Backend::Vector3&>(), typename Backend::Scalar(1),
                    std::declval<std::vector<std::uint32_t>&>())),
                decltype(std::declval<const Backend&>().knn_search(
                    std::declval<const typename Backend::Vector3&>(), std::size_t(1),
                    static_cast<std::uint32_t*>(nullptr), static_cast<typename Backend::Scalar*>(nullptr)))>>
    : std::true_type {};

template <typename Backend>
inline constexpr bool is_neighbor_search_v = is_neighbor_search<Backend>::value;

namespace detail {

/// A point copied into a backend: coordinates as Scalar plus its view index.
template <typename Scalar>
struct IndexedPoint {
  Scalar x, y, z;
  std::uint32_t index;
};

/// Copies the finite points of `v` (all, or `subset`) into `out` (reused) and reports the counts
/// and failures common to every backend. Returns false (with `r` filled) on a bad subset.
template <typename Scalar>
bool gather_points(const PointView& v, const IndexSpan* subset, std::vector<IndexedPoint<Scalar>>& out,
                   SearchBuildResult& r) {
  const std::size_t n = subset ? subset->size() : v.size();
  r = SearchBuildResult{};
  r.input_count = n;
  if (v.size() > 0xffffffffu) {
    out.clear();
    r = SearchBuildResult::failure(SearchStatus::too_many_points, "search: more than 2^32 - 1 points", n);
    return false;
  }
  if (subset) {
    std::uint32_t m = 0;
    for (std::uint32_t i : *subset) m = i > m ? i : m;
    if (!subset->empty() && std::size_t(m) >= v.size()) {
      r = SearchBuildResult::failure(SearchStatus::index_out_of_range,
                                     "search: the index subset names a point outside the view", n);
      out.clear();
      return false;
    }
  }
  // resize (not clear + resize): only slots beyond the current size are value-initialised, so a
  // steady stream of frames touches each slot once, when it is written.
  out.resize(n);
  if (n == 0) return true;
  IndexedPoint<Scalar>* o = out.data();
  std::size_t m = 0;
  visit_xyz(v, [&](const auto& acc) {
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint32_t idx = subset ? (*subset)[k] : static_cast<std::uint32_t>(k);
      const auto p = acc.template operator[]<Scalar>(idx);
      o[m] = {p.x(), p.y(), p.z(), idx};
      // x − x is 0 only for a finite x: keep the slot only then (branch-free).
      m += (((p.x() - p.x()) + (p.y() - p.y()) + (p.z() - p.z())) == Scalar(0)) ? 1u : 0u;
    }
  });
  out.resize(m);
  r.indexed_count = out.size();
  r.non_finite_count = n - out.size();
  return true;
}

/// Squared distance, evaluated as ((dx² + dy²) + dz²) in Scalar by every backend (and by the
/// tests' brute-force oracle), so the backends agree on points at the boundary.
template <typename Scalar>
inline Scalar dist_sq(Scalar ax, Scalar ay, Scalar az, Scalar bx, Scalar by, Scalar bz) {
  const Scalar dx = ax - bx, dy = ay - by, dz = az - bz;
  return dx * dx + dy * dy + dz * dz;
}

/// The k best (dist_sq, index) pairs seen so far, kept sorted ascending in caller-provided
/// arrays (insertion sort: k is small in practice). Ties are broken by the smaller index, so the
/// result does not depend on the order the backend visits points in.
template <typename Scalar>
class KnnCollector {
 public:
  KnnCollector(std::size_t k, std::uint32_t* idx, Scalar* d2) : k_(k), idx_(idx), d2_(d2) {}
  std::size_t size() const { return n_; }
  bool full() const { return n_ == k_; }
  /// Largest dist_sq that could still enter (inclusive).
  Scalar worst() const { return full() ? d2_[n_ - 1] : std::numeric_limits<Scalar>::infinity(); }
  void add(std::uint32_t index, Scalar d) {
    if (k_ == 0) return;
    if (full() && !less(d, index, d2_[n_ - 1], idx_[n_ - 1])) return;
    std::size_t i = full() ? n_ - 1 : n_++;
    while (i > 0 && less(d, index, d2_[i - 1], idx_[i - 1])) {
      d2_[i] = d2_[i - 1];
      idx_[i] = idx_[i - 1];
      --i;
    }
    d2_[i] = d;
    idx_[i] = index;
  }

 private:
  static bool less(Scalar da, std::uint32_t ia, Scalar db, std::uint32_t ib) {
    return da < db || (da == db && ia < ib);
  }
  std::size_t k_;
  std::uint32_t* idx_;
  Scalar* d2_;
  std::size_t n_ = 0;
};

}  // namespace detail
}  // namespace lidarloc
