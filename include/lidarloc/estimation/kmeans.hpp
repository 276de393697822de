#pragma once
/// @file
/// K-means in 2D (Lloyd's iterations) with k-means++ seeding (Arthur & Vassilvitskii 2007) and
/// restarts, keeping the restart of least inertia J = Σ ‖p − μ_label(p)‖² (paper 003 §3.3.3,
/// eq. (19): k = 2 separates the left and right flange's circle centres; 10 restarts, at most
/// 200 iterations — the defaults here).
///
/// Degenerate input is reported, not asserted: no finite point → empty_input; fewer finite points
/// than k → too_few_points; fewer *distinct* points than k (e.g. all identical) →
/// too_few_distinct_points, with the distinct points as the centres found. An empty cluster
/// during the iterations is re-seeded with the point farthest from its centre. Non-finite points
/// are skipped and labelled KMeansResult::no_label.
///
/// Output order is canonical (when sort_centers): centres sorted by x, then y (the paper tells
/// left from right by the x of the centres); labels follow. Same input + seed → same output.
/// Heap: KMeans2 owns its buffers; after a call with the largest input no allocation.
/// Thread safety: one KMeans2 per thread.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/assert.hpp"
#include "lidarloc/core/enum.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/core/span.hpp"

namespace lidarloc {

struct KMeansParams {
  std::size_t k = 2;                  ///< clusters (≥ 1)
  std::uint32_t restarts = 10;        ///< independent k-means++ seedings (≥ 1)
  std::uint32_t max_iterations = 200; ///< Lloyd iterations per restart (≥ 1)
  bool sort_centers = true;           ///< canonical order: by x, then y
  std::uint64_t seed = 0x9E3779B97F4A7C15ULL;

  const char* invalid_reason() const {
    if (k < 1) return "KMeansParams.k must be >= 1";
    if (k > 4096) return "KMeansParams.k must be <= 4096";
    if (restarts < 1) return "KMeansParams.restarts must be >= 1";
    if (max_iterations < 1) return "KMeansParams.max_iterations must be >= 1";
    return nullptr;
  }
};

#define LIDARLOC_KMEANS_STATUS(X)                                                                    \
  X(ok)                                                                                              \
  X(invalid_params)          /* the reason names the field */                                        \
  X(empty_input)             /* no finite point */                                                   \
  X(too_few_points)          /* fewer finite points than k */                                        \
  X(too_few_distinct_points) /* fewer distinct points than k; centres = the distinct points */       \
  X(not_converged)           /* best restart hit max_iterations (result still usable) */
LIDARLOC_ENUM(KMeansStatus, std::uint8_t, LIDARLOC_KMEANS_STATUS)

/// The outcome of KMeans2::fit; the centres, labels and cluster sizes are accessors of the
/// object (valid until its next fit).
template <typename Scalar>
struct KMeansResult {
  static constexpr std::uint32_t no_label = std::numeric_limits<std::uint32_t>::max();

  KMeansStatus status = KMeansStatus::empty_input;
  const char* reason = "no points";
  std::size_t clusters = 0;            ///< centres found: k (fewer for too_few_distinct_points)
  Scalar inertia = 0;                  ///< J = Σ ‖p − μ‖² of the finite points
  std::uint32_t iterations = 0;        ///< Lloyd iterations of the kept restart
  std::uint32_t best_restart = 0;
  std::size_t n_used = 0;
  std::size_t n_skipped = 0;

  bool ok() const { return status == KMeansStatus::ok; }
};

/// K-means object owning its buffers (reuse it across frames to stop allocating).
template <typename Scalar>
class KMeans2 {
 public:
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;

  explicit KMeans2(const KMeansParams& params = {}) { set_params(params); }

  /// Replaces and re-validates the parameters.
  void set_params(const KMeansParams& params) {
    params_ = params;
    invalid_ = params_.invalid_reason();
  }
  const KMeansParams& params() const { return params_; }

  /// Clusters the points (indices into `points` are the labels' positions).
  KMeansResult<Scalar> fit(Span<const Vec2> points) {
    const KMeansParams& params = params_;
    KMeansResult<Scalar> r;
    out_.centers.clear();
    out_.sizes.clear();
    out_.labels.assign(points.size(), KMeansResult<Scalar>::no_label);
    if (invalid_) {
      r.status = KMeansStatus::invalid_params;
      r.reason = invalid_;
      return r;
    }
    // Scratch labels start unlabelled: positions of non-finite points must stay no_label even if
    // a previous call of the same size had a finite point there.
    labels_.assign(points.size(), KMeansResult<Scalar>::no_label);
    ids_.clear();
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (points[i].allFinite()) ids_.push_back(std::uint32_t(i));
      else ++r.n_skipped;
    }
    r.n_used = ids_.size();
    const std::size_t n = ids_.size();
    const std::size_t k = params.k;
    if (n == 0) {
      r.reason = r.n_skipped > 0 ? "every point is non-finite" : "no points";
      return r;
    }
    if (n < k) {
      r.status = KMeansStatus::too_few_points;
      r.reason = "fewer finite points than KMeansParams.k";
      return r;
    }
    // Distinct points, up to k (O(n k)): fewer than k cannot be split into k non-empty clusters.
    centers_.clear();
    for (std::size_t a = 0; a < n && centers_.size() < k; ++a) {
      const Vec2& p = points[ids_[a]];
      bool seen = false;
      for (const Vec2& c : centers_) seen = seen || c == p;
      if (!seen) centers_.push_back(p);
    }
    if (centers_.size() < k) {
      out_.centers = centers_;
      assign(points, out_.centers, out_.labels, out_.sizes, r.inertia);
      r.status = KMeansStatus::too_few_distinct_points;
      r.reason = "fewer distinct points than KMeansParams.k";
      r.clusters = out_.centers.size();
      sort_output(params);
      return r;
    }

    Rng rng(params.seed);
    bool have = false;
    bool best_converged = false;
    for (std::uint32_t restart = 0; restart < params.restarts; ++restart) {
      seed_plus_plus(points, k, rng);
      bool converged = false;
      std::uint32_t it = 0;
      Scalar inertia = 0;
      while (it < params.max_iterations) {
        ++it;
        const bool changed = assign(points, centers_, labels_, sizes_, inertia);
        if (!changed && it > 1) {
          converged = true;
          break;
        }
        update_centers(points);
      }
      if (!converged) assign(points, centers_, labels_, sizes_, inertia);
      if (!have || inertia < r.inertia) {
        have = true;
        r.inertia = inertia;
        out_.centers = centers_;
        out_.labels = labels_;
        out_.sizes = sizes_;
        r.iterations = it;
        r.best_restart = restart;
        best_converged = converged;
      }
    }
    r.status = best_converged ? KMeansStatus::ok : KMeansStatus::not_converged;
    r.reason = best_converged ? "" : "the best restart hit KMeansParams.max_iterations";
    r.clusters = out_.centers.size();
    sort_output(params);
    return r;
  }

  /// The centres of the last fit (KMeansResult::clusters of them; by x, then y, when
  /// sort_centers).
  const std::vector<Vec2>& centers() const { return out_.centers; }
  /// Per input point of the last fit: its cluster index, or KMeansResult::no_label.
  const std::vector<std::uint32_t>& labels() const { return out_.labels; }
  /// Points per cluster of the last fit.
  const std::vector<std::size_t>& sizes() const { return out_.sizes; }

 private:
  /// Labels every finite point with its nearest centre; returns whether any label changed.
  bool assign(Span<const Vec2> points, const std::vector<Vec2>& centers, std::vector<std::uint32_t>& labels,
              std::vector<std::size_t>& sizes, Scalar& inertia) const {
    if (labels.size() != points.size()) labels.assign(points.size(), KMeansResult<Scalar>::no_label);
    sizes.assign(centers.size(), 0);
    bool changed = false;
    inertia = 0;
    for (const std::uint32_t i : ids_) {
      const Vec2& p = points[i];
      std::uint32_t best = 0;
      Scalar best_d2 = std::numeric_limits<Scalar>::infinity();
      for (std::size_t c = 0; c < centers.size(); ++c) {
        const Scalar d2 = (p - centers[c]).squaredNorm();
        if (d2 < best_d2) {
          best_d2 = d2;
          best = std::uint32_t(c);
        }
      }
      changed = changed || labels[i] != best;
      labels[i] = best;
      ++sizes[best];
      inertia += best_d2;
    }
    return changed;
  }

  /// Means of the clusters; an empty cluster takes the point farthest from its own centre.
  void update_centers(Span<const Vec2> points) {
    sums_.assign(centers_.size(), Vec2::Zero());
    for (const std::uint32_t i : ids_) sums_[labels_[i]] += points[i] - centers_[labels_[i]];
    for (std::size_t c = 0; c < centers_.size(); ++c) {
      // Mean as an offset from the old centre: small numbers even far from the origin.
      if (sizes_[c] > 0) centers_[c] += sums_[c] / Scalar(sizes_[c]);
    }
    for (std::size_t c = 0; c < centers_.size(); ++c) {
      if (sizes_[c] > 0) continue;
      std::uint32_t far = ids_.front();
      Scalar far_d2 = -1;
      for (const std::uint32_t i : ids_) {
        if (sizes_[labels_[i]] <= 1) continue;  // never empty another cluster
        const Scalar d2 = (points[i] - centers_[labels_[i]]).squaredNorm();
        if (d2 > far_d2) {
          far_d2 = d2;
          far = i;
        }
      }
      if (far_d2 < 0) continue;
      --sizes_[labels_[far]];
      labels_[far] = std::uint32_t(c);
      sizes_[c] = 1;
      centers_[c] = points[far];
    }
  }

  /// k-means++: the first centre uniformly, each next with probability ∝ D², the squared
  /// distance to the nearest centre chosen so far.
  void seed_plus_plus(Span<const Vec2> points, std::size_t k, Rng& rng) {
    const std::size_t n = ids_.size();
    centers_.clear();
    centers_.push_back(points[ids_[rng.uniform_index(std::uint32_t(n))]]);
    d2_.assign(n, std::numeric_limits<Scalar>::infinity());
    while (centers_.size() < k) {
      double total = 0;
      for (std::size_t a = 0; a < n; ++a) {
        const Scalar d2 = (points[ids_[a]] - centers_.back()).squaredNorm();
        d2_[a] = std::min(d2_[a], d2);
        total += double(d2_[a]);
      }
      std::size_t pick = n;
      if (total > 0.0) {
        const double target = rng.uniform01() * total;
        double acc = 0;
        for (std::size_t a = 0; a < n; ++a) {
          acc += double(d2_[a]);
          if (d2_[a] > Scalar(0) && acc > target) {
            pick = a;
            break;
          }
        }
        if (pick == n) {  // rounding at the end of the sum: the last point with D² > 0
          for (std::size_t a = n; a-- > 0;) {
            if (d2_[a] > Scalar(0)) {
              pick = a;
              break;
            }
          }
        }
      }
      LIDARLOC_ASSERT(pick < n, "k-means++ found no new distinct point (checked before)");
      centers_.push_back(points[ids_[pick]]);
    }
  }

  void sort_output(const KMeansParams& params) {
    if (!params.sort_centers) return;
    Output& r = out_;
    const std::size_t k = r.centers.size();
    order_.resize(k);
    for (std::size_t c = 0; c < k; ++c) order_[c] = std::uint32_t(c);
    std::sort(order_.begin(), order_.end(), [&](std::uint32_t a, std::uint32_t b) {
      const Vec2& pa = r.centers[a];
      const Vec2& pb = r.centers[b];
      return pa.x() < pb.x() || (pa.x() == pb.x() && (pa.y() < pb.y() || (pa.y() == pb.y() && a < b)));
    });
    rank_.resize(k);
    for (std::size_t c = 0; c < k; ++c) rank_[order_[c]] = std::uint32_t(c);
    centers_.resize(k);
    sizes_.resize(k);
    for (std::size_t c = 0; c < k; ++c) {
      centers_[c] = r.centers[order_[c]];
      sizes_[c] = r.sizes[order_[c]];
    }
    r.centers.swap(centers_);
    r.sizes.swap(sizes_);
    for (std::uint32_t& l : r.labels)
      if (l != KMeansResult<Scalar>::no_label) l = rank_[l];
  }

  /// The kept restart's centres, labels and sizes.
  struct Output {
    std::vector<Vec2> centers;
    std::vector<std::uint32_t> labels;
    std::vector<std::size_t> sizes;
  };

  KMeansParams params_{};
  const char* invalid_ = nullptr;  ///< params_.invalid_reason(), or nullptr
  Output out_;
  std::vector<std::uint32_t> ids_;     // finite points
  std::vector<Vec2> centers_, sums_;
  std::vector<std::uint32_t> labels_;
  std::vector<std::size_t> sizes_;
  std::vector<Scalar> d2_;
  std::vector<std::uint32_t> order_, rank_;
};

}  // namespace lidarloc
