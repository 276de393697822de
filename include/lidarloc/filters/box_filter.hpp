#pragma once
/// @file
/// BoxFilter — axis-aligned box crop: keeps the points inside [min_m, max_m] (bounds inclusive),
/// or with keep_inside = false the points outside it (e.g. to cut out the robot's own body).
/// Frame: the view's frame; the box is given in it. Units: metres.
///
/// Same shape as IntensityFilter: `apply(view[, subset])` → FilterResult, kept view indices in
/// `indices()`. Non-finite points are always dropped (in either mode). Heap: only the index
/// vector's growth. Thread safety: one object per thread.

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

struct BoxFilterParams {
  /// m, lower corner (may be −inf on an axis: no lower limit there).
  Eigen::Vector3d min_m = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
  /// m, upper corner (≥ min_m on every axis; may be +inf).
  Eigen::Vector3d max_m = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  bool keep_inside = true;  ///< false: keep the points outside the box instead

  /// nullptr when every field is valid, else static text naming the first bad field.
  const char* invalid_reason() const {
    if (min_m.hasNaN()) return "BoxFilterParams.min_m must not contain NaN";
    if (max_m.hasNaN()) return "BoxFilterParams.max_m must not contain NaN";
    if ((max_m.array() < min_m.array()).any()) return "BoxFilterParams.max_m must be >= min_m on every axis";
    return nullptr;
  }
};

namespace detail {
struct BoxPred {
  double x0, y0, z0, x1, y1, z1;
  bool inside_wanted;
  bool operator()(double x, double y, double z) const {
    // Integer & rather than &&: no data-dependent branch per point.
    const int inside = int(x >= x0) & int(x <= x1) & int(y >= y0) & int(y <= y1) & int(z >= z0) & int(z <= z1);
    return (int(finite3(x, y, z)) & int(inside == int(inside_wanted))) != 0;
  }
};

}  // namespace detail

class BoxFilter : public detail::PointFilterBase<BoxFilter, BoxFilterParams> {
 public:
  explicit BoxFilter(const BoxFilterParams& params = {}) : PointFilterBase(params) {}

 private:
  friend class detail::PointFilterBase<BoxFilter, BoxFilterParams>;
  FilterResult select(const PointView& v, const IndexSpan* subset, std::vector<std::uint32_t>& out) const {
    const BoxFilterParams& p = params_;
    const detail::BoxPred pred{p.min_m.x(), p.min_m.y(), p.min_m.z(), p.max_m.x(), p.max_m.y(), p.max_m.z(),
                               p.keep_inside};
    return detail::filter_to_indices(v, subset, false, detail::xyz_keep(v, pred), out);
  }
};

}  // namespace lidarloc
