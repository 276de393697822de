#pragma once
/// @file
/// FiniteFilter — keeps the points whose x, y and z are all finite (organised clouds and
/// PointCloud2 buffers mark missing returns with NaN; some drivers use ±inf).
///
/// `apply(view)` or `apply(view, subset)` → FilterResult; the kept view indices, in input order,
/// are `indices()` until the next call (copy_to_cloud(view, filter.indices(), cloud) makes an
/// owning cloud of them). Branch-free per point. Heap: only the index vector's growth (none once
/// it has seen a frame of the size). Thread safety: one object per thread.

#include <cstdint>
#include <vector>

#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/filters/detail/select.hpp"
#include "lidarloc/filters/filter_result.hpp"

namespace lidarloc {

namespace detail {
struct FinitePred {
  bool operator()(double x, double y, double z) const { return finite3(x, y, z); }
};
}  // namespace detail

class FiniteFilter {
 public:
  FilterResult apply(const PointView& v) { return detail::filter_to_indices(v, nullptr, false, keep(v), indices_); }
  FilterResult apply(const PointView& v, IndexSpan subset) {
    return detail::filter_to_indices(v, &subset, false, keep(v), indices_);
  }
  /// The kept view indices of the last apply(), valid until the next one.
  const std::vector<std::uint32_t>& indices() const { return indices_; }

 private:
  static detail::XyzKeep<detail::FinitePred> keep(const PointView& v) {
    return detail::xyz_keep(v, detail::FinitePred{});
  }
  std::vector<std::uint32_t> indices_;
};

}  // namespace lidarloc
