#pragma once
/// @file
/// RingSplitter — splits a spinning LiDAR's cloud into its rings (scan lines), each ring's points
/// ordered by azimuth: the input of per-ring line extraction (split-and-merge, paper 002 §2.2,
/// Algorithm 1: "the points are iterated in each layer one by one").
///
/// The ring of a point comes from the view's `ring` field, or — for clouds without one — from its
/// elevation angle, binned to the nearest of `ring_count` beams evenly spaced from
/// `lowest_elevation_rad` by `elevation_step_rad` (the VLP-16 default: −15°…+15° in 2° steps).
/// The elevation binning uses no trigonometry: the bin boundaries are precomputed as tangents and
/// compared with z / ρ.
///
/// Order within a ring: by default the input order (a spinning LiDAR and its drivers emit the
/// points of one ring in azimuth order, so a stable bucketing keeps it); `sort_by_azimuth` sorts
/// each ring by azimuth instead (for shuffled input), clockwise or counter-clockwise. Either way
/// a ring is cyclic: its last point neighbours its first (SplitMergeParams::closed_ring).
///
/// Non-finite points are skipped and counted; points whose ring is ≥ max_rings (or whose
/// elevation is outside the beams' span by more than half a step) are dropped and counted.
/// Output: one flat index array with per-ring offsets (CSR), view indices.
///
/// Heap: the splitter owns its buffers; after a frame of n points, frames of ≤ n points allocate
/// nothing. Thread safety: one splitter per thread.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/enum.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/span.hpp"

namespace lidarloc {

#define LIDARLOC_RING_SOURCE(X)                                                     \
  X(automatic)  /* the ring field when the view has one, else the elevation angle */ \
  X(ring_field) /* the view's ring field (missing_field when absent) */              \
  X(elevation)  /* the elevation angle, binned to the nearest beam */
LIDARLOC_ENUM(RingSource, std::uint8_t, LIDARLOC_RING_SOURCE)

struct RingSplitParams {
  RingSource source = RingSource::automatic;
  /// Rings 0 … max_rings − 1 are kept; points of higher rings are dropped (counted). ≥ 1, ≤ 4096.
  std::uint32_t max_rings = 128;
  /// Elevation binning (RingSource::elevation, or automatic without a ring field): ring r is the
  /// beam at lowest_elevation_rad + r · elevation_step_rad, r < ring_count (VLP-16 default).
  double lowest_elevation_rad = deg_to_rad(-15.0);
  double elevation_step_rad = deg_to_rad(2.0);  ///< > 0
  std::uint32_t ring_count = 16;                ///< ≥ 1, ≤ max_rings
  /// false: keep the input order within each ring (scan order); true: sort each ring by azimuth.
  bool sort_by_azimuth = false;
  /// With sort_by_azimuth: decreasing azimuth (a Velodyne head turns clockwise seen from above).
  bool clockwise = true;

  const char* invalid_reason() const {
    if (max_rings < 1 || max_rings > 4096) return "RingSplitParams.max_rings must be in [1, 4096]";
    if (!std::isfinite(lowest_elevation_rad) || std::abs(lowest_elevation_rad) >= pi_v<double> / 2)
      return "RingSplitParams.lowest_elevation_rad must be finite, within (-pi/2, pi/2)";
    if (!std::isfinite(elevation_step_rad) || !(elevation_step_rad > 0.0))
      return "RingSplitParams.elevation_step_rad must be finite and > 0";
    if (ring_count < 1 || ring_count > max_rings) return "RingSplitParams.ring_count must be in [1, max_rings]";
    if (lowest_elevation_rad + (double(ring_count) - 0.5) * elevation_step_rad >= pi_v<double> / 2)
      return "RingSplitParams: the highest beam (lowest_elevation_rad + (ring_count - 1) * elevation_step_rad) "
             "must be below pi/2";
    return nullptr;
  }
};

#define LIDARLOC_RING_SPLIT_STATUS(X)                                                 \
  X(ok)                                                                               \
  X(invalid_params) /* the reason names the field */                                  \
  X(missing_field)  /* RingSource::ring_field on a view without a ring field */       \
  X(empty_input)    /* no finite point kept */
LIDARLOC_ENUM(RingSplitStatus, std::uint8_t, LIDARLOC_RING_SPLIT_STATUS)

struct RingSplitResult {
  RingSplitStatus status = RingSplitStatus::empty_input;
  const char* reason = "no points";
  RingSource source_used = RingSource::ring_field;
  std::size_t rings = 0;          ///< number of rings (highest ring kept + 1; rings may be empty)
  std::size_t points = 0;         ///< points assigned to a ring
  std::size_t n_non_finite = 0;   ///< skipped
  std::size_t n_out_of_range = 0; ///< ring ≥ max_rings, or elevation outside the beams' span

  bool ok() const { return status == RingSplitStatus::ok; }
};

template <typename Scalar = float>
class RingSplitter {
 public:
  explicit RingSplitter(const RingSplitParams& params = {}) { set_params(params); }

  /// Replaces and re-validates the parameters.
  void set_params(const RingSplitParams& params) {
    params_ = params;
    invalid_ = params_.invalid_reason();
    if (!invalid_) prepare_elevation_bins(params_);
  }
  const RingSplitParams& params() const { return params_; }

  /// Splits all points of the view.
  RingSplitResult split(const PointView& view) { return run(view, nullptr, view.size()); }
  /// Splits the points `subset` of the view (indices in the output are view indices).
  RingSplitResult split(const PointView& view, IndexSpan subset) { return run(view, subset.data(), subset.size()); }

  /// Number of rings of the last split (0 after a failure).
  std::size_t ring_count() const { return offsets_.empty() ? 0 : offsets_.size() - 1; }
  /// View indices of ring r, in azimuth (scan) order.
  IndexSpan ring(std::size_t r) const {
    LIDARLOC_ASSERT(r < ring_count(), "ring index out of range");
    return IndexSpan(indices_.data() + offsets_[r], offsets_[r + 1] - offsets_[r]);
  }
  /// All kept indices, ring after ring.
  IndexSpan indices() const { return IndexSpan(indices_.data(), indices_.size()); }

 private:
  RingSplitResult run(const PointView& view, const std::uint32_t* subset, std::size_t n) {
    const RingSplitParams& params = params_;
    RingSplitResult res;
    offsets_.clear();
    indices_.clear();
    if (invalid_) {
      res.status = RingSplitStatus::invalid_params;
      res.reason = invalid_;
      return res;
    }
    const bool use_field = params.source == RingSource::ring_field ||
                           (params.source == RingSource::automatic && view.has_ring());
    if (use_field && !view.has_ring()) {
      res.status = RingSplitStatus::missing_field;
      res.reason = "RingSource::ring_field needs a view with a ring field";
      return res;
    }
    res.source_used = use_field ? RingSource::ring_field : RingSource::elevation;
    // Pass 1: ring of every candidate point (kNone = skipped), and the counts per ring.
    ring_of_.resize(n);
    counts_.assign(params.max_rings, 0u);
    std::uint32_t highest = 0;
    bool any = false;
    visit_xyz(view, [&](const auto& xyz) {
      for (std::size_t k = 0; k < n; ++k) {
        const std::uint32_t i = subset ? subset[k] : std::uint32_t(k);
        LIDARLOC_ASSERT(i < view.size(), "point index out of range");
        const Eigen::Matrix<Scalar, 3, 1> p = xyz.template operator[]<Scalar>(i);
        std::uint32_t r = kNone;
        if (!p.allFinite()) {
          ++res.n_non_finite;
        } else {
          r = use_field ? view.ring_at(i) : elevation_ring(p);
          if (r >= params.max_rings) {
            ++res.n_out_of_range;
            r = kNone;
          }
        }
        ring_of_[k] = r;
        if (r != kNone) {
          ++counts_[r];
          highest = std::max(highest, r);
          any = true;
        }
      }
    });
    if (!any) {
      res.reason = n == 0 ? "no points" : "no finite point with a ring in range";
      return res;
    }
    // Pass 2: stable counting sort by ring (keeps the scan order within a ring).
    const std::size_t rings = std::size_t(highest) + 1;
    offsets_.assign(rings + 1, 0u);
    for (std::size_t r = 0; r < rings; ++r) offsets_[r + 1] = offsets_[r] + counts_[r];
    indices_.resize(offsets_[rings]);
    fill_.assign(offsets_.begin(), offsets_.end() - 1);
    for (std::size_t k = 0; k < n; ++k)
      if (ring_of_[k] != kNone) indices_[fill_[ring_of_[k]]++] = subset ? subset[k] : std::uint32_t(k);
    if (params.sort_by_azimuth) sort_rings(view, params.clockwise);
    res.rings = rings;
    res.points = indices_.size();
    res.status = RingSplitStatus::ok;
    res.reason = "";
    return res;
  }

  /// tan of the boundaries between neighbouring beams (and of the outer limits, half a step out).
  void prepare_elevation_bins(const RingSplitParams& p) {
    bounds_.resize(std::size_t(p.ring_count) + 1);
    for (std::uint32_t b = 0; b <= p.ring_count; ++b) {
      const double e = p.lowest_elevation_rad + (double(b) - 0.5) * p.elevation_step_rad;
      bounds_[b] = Scalar(std::tan(std::max(-pi_v<double> / 2 + 1e-9, std::min(pi_v<double> / 2 - 1e-9, e))));
    }
  }

  std::uint32_t elevation_ring(const Eigen::Matrix<Scalar, 3, 1>& p) const {
    const Scalar rho = std::sqrt(p.x() * p.x() + p.y() * p.y());
    if (!(rho > Scalar(0))) return kNone;
    const Scalar t = p.z() / rho;  // tan(elevation), monotone in the elevation
    if (t < bounds_.front() || t >= bounds_.back()) return std::numeric_limits<std::uint32_t>::max() - 1;
    const auto it = std::upper_bound(bounds_.begin(), bounds_.end(), t);
    return std::uint32_t(it - bounds_.begin()) - 1;
  }

  void sort_rings(const PointView& view, bool clockwise) {
    azimuth_.resize(view.size() > 0 ? indices_.size() : 0);
    for (std::size_t k = 0; k < indices_.size(); ++k) {
      const std::uint32_t i = indices_[k];
      azimuth_[k] = std::atan2(view.y.get<double>(i), view.x.get<double>(i));
    }
    order_.resize(indices_.size());
    for (std::size_t r = 0; r + 1 < offsets_.size(); ++r) {
      const std::uint32_t b = offsets_[r], e = offsets_[r + 1];
      for (std::uint32_t k = b; k < e; ++k) order_[k] = k;
      std::sort(order_.begin() + b, order_.begin() + e, [&](std::uint32_t a, std::uint32_t c) {
        return clockwise ? azimuth_[a] > azimuth_[c] : azimuth_[a] < azimuth_[c];
      });
    }
    sorted_.resize(indices_.size());
    for (std::size_t k = 0; k < indices_.size(); ++k) sorted_[k] = indices_[order_[k]];
    indices_.swap(sorted_);
  }

  static constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

  RingSplitParams params_{};
  const char* invalid_ = nullptr;  ///< params_.invalid_reason(), or nullptr
  std::vector<std::uint32_t> offsets_, indices_, ring_of_, counts_, fill_, order_, sorted_;
  std::vector<Scalar> bounds_;
  std::vector<double> azimuth_;
};

}  // namespace lidarloc
