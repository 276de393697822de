#pragma once
/// @file
/// RangeFilter — keeps the points whose Euclidean distance from a centre (default: the sensor
/// origin) lies in [min_range_m, max_range_m]: ‖p − c‖² ∈ [min², max²]. Typical uses: drop
/// returns from the robot's own body (min) and far, sparse returns (max). Frame: the view's
/// frame; the centre is given in it. Units: metres.
///
/// Same shape as IntensityFilter: `apply(view[, subset])` → FilterResult, kept view indices in
/// `indices()`. Non-finite points are always dropped. Compares squared distances (no sqrt), in
/// double. Heap: only the index vector's growth. Thread safety: one object per thread.

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/filters/detail/select.hpp"
#include "lidarloc/filters/filter_result.hpp"

namespace lidarloc {

struct RangeFilterParams {
  double min_range_m = 0.0;                                       ///< m, ≥ 0, inclusive
  double max_range_m = std::numeric_limits<double>::infinity();  ///< m, ≥ min, inclusive; +inf = no limit
  Eigen::Vector3d centre_m = Eigen::Vector3d::Zero();            ///< m, in the view's frame

  /// nullptr when every field is valid, else static text naming the first bad field.
  const char* invalid_reason() const {
    if (!std::isfinite(min_range_m) || min_range_m < 0.0)
      return "RangeFilterParams.min_range_m must be finite and >= 0";
    if (std::isnan(max_range_m) || max_range_m < min_range_m)
      return "RangeFilterParams.max_range_m must be >= min_range_m (may be +inf)";
    if (!centre_m.allFinite()) return "RangeFilterParams.centre_m must be finite";
    return nullptr;
  }
};

namespace detail {
struct RangePred {
  double cx, cy, cz, min2, max2;
  bool operator()(double x, double y, double z) const {
    const double dx = x - cx, dy = y - cy, dz = z - cz;
    const double d2 = dx * dx + dy * dy + dz * dz;
    // Integer & rather than &&: no data-dependent branch per point (NaN fails every comparison).
    return (int(finite3(x, y, z)) & int(d2 >= min2) & int(d2 <= max2)) != 0;
  }
};

}  // namespace detail

class RangeFilter : public detail::PointFilterBase<RangeFilter, RangeFilterParams> {
 public:
  explicit RangeFilter(const RangeFilterParams& params = {}) : PointFilterBase(params) {}

 private:
  friend class detail::PointFilterBase<RangeFilter, RangeFilterParams>;
  FilterResult select(const PointView& v, const IndexSpan* subset, std::vector<std::uint32_t>& out) const {
    const RangeFilterParams& p = params_;
    const detail::RangePred pred{p.centre_m.x(), p.centre_m.y(), p.centre_m.z(), p.min_range_m * p.min_range_m,
                                 p.max_range_m * p.max_range_m};
    return detail::filter_to_indices(v, subset, false, detail::xyz_keep(v, pred), out);
  }
};

}  // namespace lidarloc
