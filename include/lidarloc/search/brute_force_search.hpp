#pragma once
/// @file
/// BruteForceSearch — the neighbour-search interface of neighbor_search.hpp by linear scan.
/// O(n) per query, no index to build beyond a copy: the reference backend, and the fastest one
/// for clouds of a few dozen points. Heap: the copy only (reused across builds). No exceptions.
/// Thread safety: const queries may run concurrently.

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/search/neighbor_search.hpp"

namespace lidarloc {

template <typename ScalarT>
class BruteForceSearch {
 public:
  using Scalar = ScalarT;
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;

  SearchBuildResult build(const PointView& v) { return build_impl(v, nullptr); }
  SearchBuildResult build(const PointView& v, IndexSpan subset) { return build_impl(v, &subset); }

  std::size_t size() const { return pts_.size(); }

  template <typename Fn>
  void for_each_in_radius(const Vector3& q, Scalar radius, Fn&& fn) const {
    if (!(radius >= Scalar(0))) return;
    const Scalar r2 = radius * radius;
    for (const auto& p : pts_) {
      const Scalar d2 = detail::dist_sq(p.x, p.y, p.z, q.x(), q.y(), q.z());
      if (d2 <= r2) fn(p.index, d2);
    }
  }

  std::size_t radius_search(const Vector3& q, Scalar radius, std::vector<std::uint32_t>& out) const {
    out.clear();
    for_each_in_radius(q, radius, [&out](std::uint32_t i, Scalar) { out.push_back(i); });
    return out.size();
  }

  std::size_t knn_search(const Vector3& q, std::size_t k, std::uint32_t* out_indices, Scalar* out_dist_sq) const {
    detail::KnnCollector<Scalar> best(k, out_indices, out_dist_sq);
    if (!q.allFinite()) return 0;
    for (const auto& p : pts_) best.add(p.index, detail::dist_sq(p.x, p.y, p.z, q.x(), q.y(), q.z()));
    return best.size();
  }

 private:
  SearchBuildResult build_impl(const PointView& v, const IndexSpan* subset) {
    SearchBuildResult r;
    if (!detail::gather_points(v, subset, pts_, r)) pts_.clear();
    return r;
  }

  std::vector<detail::IndexedPoint<Scalar>> pts_;
};

using BruteForceSearchf = BruteForceSearch<float>;
using BruteForceSearchd = BruteForceSearch<double>;

}  // namespace lidarloc
