#pragma once
/// @file
/// EuclideanCluster — region growing with a distance threshold and an optional pairwise
/// condition: step 3 of the reflective-beacon segmentation (paper 000, §III-A.3, "euclidean
/// clustering with intensity threshold"). Two points are linked when |p − q| ≤ the tolerance l
/// (eq. (4): l = max(h, w)) and, optionally, their intensities differ by at most i_d and a
/// user condition holds; the clusters are the connected components of that relation. Clusters
/// with fewer than min or more than max points are rejected — and counted, not silently lost.
///
/// Deterministic and backend-independent output: clusters in order of their first point in the
/// input, each listing its points (view indices) in input order — so every search backend gives
/// the same answer (the user condition must be symmetric, as linking is). Output is one flat
/// index array plus offsets (ClusterList), not a vector per cluster.
///
/// Search: any backend of neighbor_search.hpp, as a template parameter (no virtual call per
/// neighbour). With UniformGridSearch (the default, and the fastest at the beacon's distances:
/// docs/benchmarks.md) the growth uses consuming queries: an accepted point leaves the grid, so
/// a dense stripe costs about one distance test per point rather than one per neighbour pair.
/// Other backends (KdTreeSearch, BruteForceSearch) use ordinary radius queries and a visited
/// flag, as PCL does.
///
/// Heap: the object owns every buffer (and its search backend); its per-point buffers are sized
/// to the view (so cluster a subset of a huge view through a view of its own if memory matters).
/// With UniformGridSearch, after a frame of n points, frames of ≤ n points allocate nothing.
/// Subset indices should be distinct (a repeated index is clustered twice). Thread safety: one
/// object per thread.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/search/neighbor_search.hpp"
#include "lidarloc/search/uniform_grid_search.hpp"
#include "lidarloc/segmentation/detail/cluster_support.hpp"

namespace lidarloc {

struct EuclideanClusterParams {
  /// m, link distance l (> 0, finite). The beacon uses l = max(h, w) (eq. (4)), ≈ 0.42 m for
  /// the 6 m VLP-16 design.
  double cluster_tolerance_m = 0.42;
  std::uint32_t min_cluster_size = 3;     ///< smaller clusters are rejected (≥ 1); paper: 3
  std::uint32_t max_cluster_size = 1000;  ///< larger clusters are rejected (≥ min); paper: ~1000
  /// i_d: neighbours link only when their intensities differ by at most this (sensor units,
  /// ≥ 0). +inf (default) disables the condition; a finite value needs an intensity field. A
  /// point with NaN intensity then links to nothing.
  float max_intensity_diff = std::numeric_limits<float>::infinity();

  /// Static text naming the bad field, or nullptr when valid.
  const char* invalid_reason() const {
    if (!std::isfinite(cluster_tolerance_m) || !(cluster_tolerance_m > 0.0))
      return "EuclideanClusterParams::cluster_tolerance_m must be finite and > 0";
    if (min_cluster_size < 1) return "EuclideanClusterParams::min_cluster_size must be >= 1";
    if (max_cluster_size < min_cluster_size)
      return "EuclideanClusterParams::max_cluster_size must be >= min_cluster_size";
    if (std::isnan(max_intensity_diff) || max_intensity_diff < 0.f)
      return "EuclideanClusterParams::max_intensity_diff must be >= 0 (+inf disables it)";
    return nullptr;
  }
  bool uses_intensity() const { return std::isfinite(max_intensity_diff); }
};

enum class ClusterStatus {
  ok = 0,
  invalid_params,      ///< a parameter is out of range (the reason names the field)
  missing_field,       ///< the intensity condition is on but the view has no intensity
  index_out_of_range,  ///< the index subset names a point the view does not have
  search_failed,       ///< the search backend could not be built (its reason is passed on)
};

inline const char* to_string(ClusterStatus s) {
  switch (s) {
    case ClusterStatus::ok: return "ok";
    case ClusterStatus::invalid_params: return "invalid_params";
    case ClusterStatus::missing_field: return "missing_field";
    case ClusterStatus::index_out_of_range: return "index_out_of_range";
    case ClusterStatus::search_failed: return "search_failed";
  }
  return "unknown";
}

struct EuclideanClusterResult {
  ClusterStatus status = ClusterStatus::ok;
  const char* reason = "";                ///< static text; "" when ok
  std::size_t input_count = 0;            ///< points offered (view or subset size)
  std::size_t non_finite_count = 0;       ///< points skipped for a NaN/inf coordinate
  std::size_t cluster_count = 0;          ///< accepted clusters (in the ClusterList)
  std::size_t clustered_point_count = 0;  ///< points in accepted clusters
  std::size_t rejected_small_count = 0;   ///< clusters below min_cluster_size …
  std::size_t rejected_small_points = 0;  ///< … and their points
  std::size_t rejected_large_count = 0;   ///< clusters above max_cluster_size …
  std::size_t rejected_large_points = 0;  ///< … and their points

  bool ok() const { return status == ClusterStatus::ok; }
  explicit operator bool() const { return ok(); }
};

/// Clusters as one flat array of view indices, cluster after cluster, delimited by offsets
/// (size() + 1 of them). Reused between frames (clear() keeps the capacity).
struct ClusterList {
  std::vector<std::uint32_t> indices;
  std::vector<std::uint32_t> offsets = {0u};

  std::size_t size() const { return offsets.size() - 1; }
  bool empty() const { return size() == 0; }
  /// View indices of cluster k.
  IndexSpan operator[](std::size_t k) const {
    LIDARLOC_ASSERT(k + 1 < offsets.size(), "cluster index out of range");
    return {indices.data() + offsets[k], offsets[k + 1] - offsets[k]};
  }
  std::size_t cluster_size(std::size_t k) const { return offsets[k + 1] - offsets[k]; }
  void clear() {
    indices.clear();
    offsets.assign(1, 0u);
  }
};

/// Pairwise condition that always links (the default).
struct AlwaysLink {
  bool operator()(std::uint32_t, std::uint32_t) const { return true; }
};

template <typename Scalar = float, typename Search = UniformGridSearch<Scalar>>
class EuclideanCluster {
  static_assert(is_neighbor_search_v<Search>, "EuclideanCluster: Search must implement the neighbor_search.hpp interface");
  static_assert(std::is_same_v<typename Search::Scalar, Scalar>, "EuclideanCluster: Search must use the same Scalar");

 public:
  EuclideanCluster() = default;
  explicit EuclideanCluster(const EuclideanClusterParams& params) : params_(params) {}

  const EuclideanClusterParams& params() const { return params_; }
  void set_params(const EuclideanClusterParams& params) { params_ = params; }

  /// The backend (e.g. to tune UniformGridSearchParams::cell_size_factor; its radius is set to
  /// the cluster tolerance at every extract).
  Search& search() { return search_; }

  /// Clusters every point of `v`.
  EuclideanClusterResult extract(const PointView& v) { return run(v, nullptr, AlwaysLink{}); }
  /// Clusters the points `subset` of `v` (view indices).
  EuclideanClusterResult extract(const PointView& v, IndexSpan subset) { return run(v, &subset, AlwaysLink{}); }
  /// As extract, with an extra pairwise condition link(view_index_a, view_index_b) → bool
  /// (symmetric), evaluated only for pairs within the tolerance that pass the intensity test.
  template <typename Link>
  EuclideanClusterResult extract_if(const PointView& v, Link&& link) {
    return run(v, nullptr, link);
  }
  template <typename Link>
  EuclideanClusterResult extract_if(const PointView& v, IndexSpan subset, Link&& link) {
    return run(v, &subset, link);
  }

  /// The accepted clusters of the last extract.
  const ClusterList& clusters() const { return clusters_; }

 private:
  // Per-point state in label_ (indexed by view index): a cluster id, or one of these.
  static constexpr std::uint32_t kUnvisited = 0xffffffffu;
  static constexpr std::uint32_t kSkipped = 0xfffffffeu;   // NaN/inf: not indexed
  static constexpr std::uint32_t kPending = 0xfffffffdu;   // in the cluster being grown
  static constexpr std::uint32_t kRejected = 0xfffffffcu;  // in a rejected cluster

  template <typename Link>
  EuclideanClusterResult run(const PointView& v, const IndexSpan* subset, const Link& link) {
    EuclideanClusterResult r;
    const std::size_t n = subset ? subset->size() : v.size();
    r.input_count = n;
    clusters_.clear();
    if (const char* why = params_.invalid_reason()) return fail(r, ClusterStatus::invalid_params, why);
    const bool use_intensity = params_.uses_intensity();
    if (use_intensity && !v.empty() && !v.has_intensity())
      return fail(r, ClusterStatus::missing_field,
                  "euclidean cluster: max_intensity_diff is set but the view has no intensity field");
    if (subset && !detail::cluster_subset_in_range(*subset, v.size()))
      return fail(r, ClusterStatus::index_out_of_range, "euclidean cluster: the index subset names a point outside the view");
    if (n == 0) return r;

    r.non_finite_count = prepare(v, subset, use_intensity);
    if (r.non_finite_count == n) return r;
    detail::configure_for_radius(search_, params_.cluster_tolerance_m);
    const SearchBuildResult built = subset ? search_.build(v, *subset) : search_.build(v);
    if (!built.ok()) return fail(r, ClusterStatus::search_failed, built.reason);

    detail::with_cluster_indices(v.size(), subset, [&](const auto& ids) {
      grow(ids, r, link, use_intensity);
      emit(ids, r);
    });
    return r;
  }

  static EuclideanClusterResult& fail(EuclideanClusterResult& r, ClusterStatus s, const char* why) {
    r.status = s;
    r.reason = why;
    return r;
  }

  /// One pass over the input: labels (unvisited / skipped for NaN/inf), intensities and — for
  /// backends without point access — coordinates, all indexed by view index. Buffers are sized
  /// to the view and only grow; only the input's entries are written. Returns the NaN/inf count.
  std::size_t prepare(const PointView& v, const IndexSpan* subset, bool use_intensity) {
    if (label_.size() < v.size()) label_.resize(v.size());
    if (use_intensity && intensity_.size() < v.size()) intensity_.resize(v.size());
    constexpr bool kNeedXyz = !detail::has_consuming_search_v<Search>;
    if (kNeedXyz && xyz_.size() < v.size()) xyz_.resize(v.size());
    std::size_t bad = 0;
    detail::with_cluster_indices(v.size(), subset, [&](const auto& ids) {
      visit_xyz(v, [&](const auto& acc) {
        for (std::size_t k = 0; k < ids.size(); ++k) {
          const std::uint32_t idx = ids[k];
          const auto p = acc.template operator[]<Scalar>(idx);
          const bool finite = ((p.x() - p.x()) + (p.y() - p.y()) + (p.z() - p.z())) == Scalar(0);
          label_[idx] = finite ? kUnvisited : kSkipped;
          bad += finite ? 0u : 1u;
          if constexpr (kNeedXyz) xyz_[idx] = p;
        }
      });
      if (use_intensity) {
        visit_field(v.intensity, [&](const auto& f) {
          for (std::size_t k = 0; k < ids.size(); ++k) intensity_[ids[k]] = static_cast<float>(f[ids[k]]);
        });
      }
    });
    return bad;
  }

  /// Region growing from seeds in input order. queue_ holds the cluster being grown.
  template <typename Ids, typename Link>
  void grow(const Ids& ids, EuclideanClusterResult& r, const Link& link, bool use_intensity) {
    if (queue_.size() < ids.size()) queue_.resize(ids.size());
    std::uint32_t* const queue = queue_.data();
    std::uint32_t* const label = label_.data();
    const float* const in = intensity_.data();
    const float max_di = params_.max_intensity_diff;
    const auto tol = static_cast<Scalar>(params_.cluster_tolerance_m);
    const std::uint32_t min_size = params_.min_cluster_size, max_size = params_.max_cluster_size;
    std::uint32_t next_id = 0;

    for (std::size_t k = 0; k < ids.size(); ++k) {
      const std::uint32_t seed = ids[k];
      if (label[seed] != kUnvisited) continue;
      std::size_t qlen = 0;
      queue[qlen++] = seed;
      label[seed] = kPending;
      if constexpr (detail::has_consuming_search_v<Search>) search_.consume(seed);
      for (std::size_t head = 0; head < qlen; ++head) {
        const std::uint32_t p = queue[head];
        const float ip = use_intensity ? in[p] : 0.f;
        // The link test beyond distance: intensity similarity (i_d), then the user's condition.
        const auto links = [&](std::uint32_t j) {
          return (!use_intensity || std::abs(in[j] - ip) <= max_di) && link(p, j);
        };
        if constexpr (detail::has_consuming_search_v<Search>) {
          // Live points are exactly the unvisited ones: no label test needed.
          search_.consume_near(p, tol, [&](std::uint32_t j, Scalar) {
            if (!links(j)) return false;
            label[j] = kPending;
            queue[qlen++] = j;
            return true;
          });
        } else {
          search_.for_each_in_radius(xyz_[p], tol, [&](std::uint32_t j, Scalar) {
            if (label[j] != kUnvisited || !links(j)) return;
            label[j] = kPending;
            queue[qlen++] = j;
          });
        }
      }
      std::uint32_t verdict = kRejected;
      if (qlen < min_size) {
        ++r.rejected_small_count;
        r.rejected_small_points += qlen;
      } else if (qlen > max_size) {
        ++r.rejected_large_count;
        r.rejected_large_points += qlen;
      } else {
        verdict = next_id++;
      }
      for (std::size_t i = 0; i < qlen; ++i) label[queue[i]] = verdict;
    }
    r.cluster_count = next_id;
  }

  /// Counting sort by label over the input in order: each cluster lists its points in input
  /// order, independent of the order the search visited them in.
  template <typename Ids>
  void emit(const Ids& ids, EuclideanClusterResult& r) {
    const std::size_t nc = r.cluster_count;
    const std::uint32_t* const label = label_.data();
    clusters_.offsets.assign(nc + 1, 0u);
    std::uint32_t* const off = clusters_.offsets.data();
    for (std::size_t k = 0; k < ids.size(); ++k) {
      const std::uint32_t l = label[ids[k]];
      if (l < kRejected) ++off[l + 1];
    }
    for (std::size_t c = 0; c < nc; ++c) off[c + 1] += off[c];
    clusters_.indices.resize(off[nc]);
    cursor_.assign(clusters_.offsets.begin(), clusters_.offsets.end() - 1);
    std::uint32_t* const out = clusters_.indices.data();
    for (std::size_t k = 0; k < ids.size(); ++k) {
      const std::uint32_t idx = ids[k];
      const std::uint32_t l = label[idx];
      if (l < kRejected) out[cursor_[l]++] = idx;
    }
    r.clustered_point_count = off[nc];
  }

  EuclideanClusterParams params_;
  Search search_;
  ClusterList clusters_;
  std::vector<std::uint32_t> label_;                     // by view index
  std::vector<float> intensity_;                         // by view index (intensity condition)
  std::vector<Eigen::Matrix<Scalar, 3, 1>> xyz_;         // by view index (non-consuming backends)
  std::vector<std::uint32_t> queue_;
  std::vector<std::uint32_t> cursor_;
};

}  // namespace lidarloc
