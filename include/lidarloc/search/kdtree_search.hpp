#pragma once
/// @file
/// KdTreeSearch — the neighbour-search interface of neighbor_search.hpp over a nanoflann k-d tree
/// (the search structure the paper names for Euclidean clustering, §III-A.3).
///
/// Uses the nanoflann 1.4 API Debian ships (/usr/include/nanoflann.hpp, 1.4.3):
/// KDTreeSingleIndexAdaptor over L2_Simple_Adaptor, queried through findNeighbors with
/// lidarloc's own result sets (closed-ball radius test, k-NN ties broken by index, no
/// std::vector of pairs), so its answers match the other backends exactly.
///
/// Optional backend: needs <nanoflann.hpp> and C++ exceptions (nanoflann 1.4.3 contains `throw`
/// and does not compile with -fno-exceptions). The umbrella headers include it only when both
/// are available (LIDARLOC_HAS_KDTREE_SEARCH is then 1); including it explicitly without them
/// is an #error. Exception-free code uses UniformGridSearch.
///
/// Heap: owns a copy of the finite points (as Scalar) and the tree; nanoflann allocates its
/// node pool on every build (unlike UniformGridSearch, not allocation-free per frame). Queries
/// never allocate (radius_search only grows `out`). An allocation failure in build() is caught
/// and reported as SearchStatus::build_failed. Thread safety: const queries may run concurrently.

#if !defined(__cpp_exceptions)
#error "lidarloc/search/kdtree_search.hpp: the nanoflann backend needs C++ exceptions (nanoflann 1.4.3 throws); with -fno-exceptions use UniformGridSearch from lidarloc/search/uniform_grid_search.hpp"
#endif
#if defined(__has_include)
#if !__has_include(<nanoflann.hpp>)
#error "lidarloc/search/kdtree_search.hpp needs <nanoflann.hpp> (Debian: libnanoflann-dev); UniformGridSearch needs no dependency"
#endif
#endif

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <new>
#include <vector>

#include <Eigen/Core>
#include <nanoflann.hpp>

#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/search/neighbor_search.hpp"

namespace lidarloc {

struct KdTreeSearchParams {
  std::size_t leaf_max_size = 10;  ///< nanoflann's max points per leaf (≥ 1); 10 is its default

  /// nullptr when valid, else static text naming the bad field.
  const char* invalid_reason() const {
    return leaf_max_size < 1 ? "KdTreeSearchParams.leaf_max_size must be >= 1" : nullptr;
  }
};

template <typename ScalarT>
class KdTreeSearch {
 public:
  using Scalar = ScalarT;
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;

  explicit KdTreeSearch(const KdTreeSearchParams& params = {}) { set_params(params); }
  const KdTreeSearchParams& params() const { return params_; }
  /// Replaces and re-validates the parameters; takes effect at the next build().
  void set_params(const KdTreeSearchParams& params) {
    params_ = params;
    invalid_ = params_.invalid_reason();
  }
  KdTreeSearch(const KdTreeSearch&) = delete;  // the tree refers to this object's point copy
  KdTreeSearch& operator=(const KdTreeSearch&) = delete;
  KdTreeSearch(KdTreeSearch&&) noexcept = default;  // both live on the heap: moving keeps them valid
  KdTreeSearch& operator=(KdTreeSearch&&) noexcept = default;

  SearchBuildResult build(const PointView& v) { return build_impl(v, nullptr); }
  SearchBuildResult build(const PointView& v, IndexSpan subset) { return build_impl(v, &subset); }

  std::size_t size() const { return cloud_ ? cloud_->pts.size() : 0; }

  template <typename Fn>
  void for_each_in_radius(const Vector3& q, Scalar radius, Fn&& fn) const {
    if (!(radius >= Scalar(0)) || size() == 0 || !tree_) return;
    const Scalar r2 = radius * radius;
    RadiusSet<std::remove_reference_t<Fn>> set{r2, std::nextafter(r2, std::numeric_limits<Scalar>::infinity()),
                                               &fn, cloud_->pts.data()};
    const Scalar qv[3] = {q.x(), q.y(), q.z()};
    tree_->findNeighbors(set, qv, nanoflann::SearchParams(32, 0.f, false));
  }

  std::size_t radius_search(const Vector3& q, Scalar radius, std::vector<std::uint32_t>& out) const {
    out.clear();
    for_each_in_radius(q, radius, [&out](std::uint32_t i, Scalar) { out.push_back(i); });
    return out.size();
  }

  std::size_t knn_search(const Vector3& q, std::size_t k, std::uint32_t* out_indices, Scalar* out_dist_sq) const {
    detail::KnnCollector<Scalar> best(k, out_indices, out_dist_sq);
    if (k == 0 || size() == 0 || !tree_ || !q.allFinite()) return 0;
    KnnSet set{&best, cloud_->pts.data()};
    const Scalar qv[3] = {q.x(), q.y(), q.z()};
    tree_->findNeighbors(set, qv, nanoflann::SearchParams());
    return best.size();
  }

 private:
  using Rec = detail::IndexedPoint<Scalar>;

  /// nanoflann's dataset adaptor over the copied points.
  struct Cloud {
    std::vector<Rec> pts;
    std::size_t kdtree_get_point_count() const { return pts.size(); }
    Scalar kdtree_get_pt(std::uint32_t i, std::size_t dim) const {
      const Rec& p = pts[i];
      return dim == 0 ? p.x : (dim == 1 ? p.y : p.z);
    }
    template <typename Bbox>
    bool kdtree_get_bbox(Bbox&) const {
      return false;
    }
  };
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<Scalar, Cloud, Scalar, std::uint32_t>,
                                                   Cloud, 3, std::uint32_t>;

  /// Result set calling fn for every point in the closed ball. worstDist is the next value above
  /// r² because nanoflann's leaf test is strict (dist < worstDist).
  template <typename Fn>
  struct RadiusSet {
    Scalar r2, worst;
    Fn* fn;
    const Rec* pts;
    std::size_t n = 0;
    std::size_t size() const { return n; }
    bool full() const { return true; }
    Scalar worstDist() const { return worst; }
    bool addPoint(Scalar d2, std::uint32_t i) {
      if (d2 <= r2) {
        (*fn)(pts[i].index, d2);
        ++n;
      }
      return true;
    }
  };

  /// Result set feeding the shared k-best collector (ties by index). Inclusive worstDist so a
  /// tie at the k-th distance is still offered.
  struct KnnSet {
    detail::KnnCollector<Scalar>* best;
    const Rec* pts;
    std::size_t size() const { return best->size(); }
    bool full() const { return best->full(); }
    Scalar worstDist() const {
      return best->full() ? std::nextafter(best->worst(), std::numeric_limits<Scalar>::infinity())
                          : std::numeric_limits<Scalar>::max();
    }
    bool addPoint(Scalar d2, std::uint32_t i) {
      best->add(pts[i].index, d2);
      return true;
    }
  };

  SearchBuildResult build_impl(const PointView& v, const IndexSpan* subset) {
    if (invalid_) return SearchBuildResult::failure(SearchStatus::invalid_params, invalid_, subset ? subset->size() : v.size());
    SearchBuildResult r;
    try {
      if (!cloud_) cloud_ = std::make_unique<Cloud>();
      if (!detail::gather_points(v, subset, cloud_->pts, r)) {
        cloud_->pts.clear();
        tree_.reset();
        return r;
      }
      if (!tree_ || tree_leaf_size_ != params_.leaf_max_size) {
        tree_ = std::make_unique<Tree>(3, *cloud_,
                                       nanoflann::KDTreeSingleIndexAdaptorParams(
                                           params_.leaf_max_size, nanoflann::KDTreeSingleIndexAdaptorFlags::SkipInitialBuildIndex));
        tree_leaf_size_ = params_.leaf_max_size;
      }
      tree_->buildIndex();
    } catch (const std::bad_alloc&) {
      tree_.reset();
      if (cloud_) cloud_->pts.clear();
      return SearchBuildResult::failure(SearchStatus::build_failed, "k-d tree: out of memory while building", r.input_count);
    }
    return r;
  }

  KdTreeSearchParams params_;
  const char* invalid_ = nullptr;  // params_.invalid_reason()
  std::unique_ptr<Cloud> cloud_;
  std::unique_ptr<Tree> tree_;
  std::size_t tree_leaf_size_ = 0;
};

using KdTreeSearchf = KdTreeSearch<float>;
using KdTreeSearchd = KdTreeSearch<double>;

}  // namespace lidarloc
