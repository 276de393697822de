#pragma once
// Runs a point filter object and copies what it kept into the test's own container, so the tests
// compare index lists and clouds with their oracles in one line.
#include <cstdint>
#include <vector>

#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/filters/filter_result.hpp"

namespace lidarloc_test {

template <typename Filter>
lidarloc::FilterResult apply_to(Filter&& filter, const lidarloc::PointView& v, std::vector<std::uint32_t>& out) {
  const lidarloc::FilterResult r = filter.apply(v);
  out = filter.indices();
  return r;
}

template <typename Filter>
lidarloc::FilterResult apply_to(Filter&& filter, const lidarloc::PointView& v, lidarloc::IndexSpan subset,
                                std::vector<std::uint32_t>& out) {
  const lidarloc::FilterResult r = filter.apply(v, subset);
  out = filter.indices();
  return r;
}

/// The kept points as an owning cloud (copy_to_cloud of the kept indices).
template <typename Filter, typename Scalar>
lidarloc::FilterResult apply_to(Filter&& filter, const lidarloc::PointView& v, lidarloc::PointCloud<Scalar>& out) {
  const lidarloc::FilterResult r = filter.apply(v);
  lidarloc::copy_to_cloud(v, lidarloc::IndexSpan(filter.indices()), out);
  return r;
}

template <typename Filter, typename Scalar>
lidarloc::FilterResult apply_to(Filter&& filter, const lidarloc::PointView& v, lidarloc::IndexSpan subset,
                                lidarloc::PointCloud<Scalar>& out) {
  const lidarloc::FilterResult r = filter.apply(v, subset);
  lidarloc::copy_to_cloud(v, lidarloc::IndexSpan(filter.indices()), out);
  return r;
}

}  // namespace lidarloc_test
