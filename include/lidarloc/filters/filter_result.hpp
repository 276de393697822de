#pragma once
/// @file
/// FilterStatus / FilterResult — the outcome of one `apply` of a point filter in lidarloc/filters
/// (IntensityFilter, FiniteFilter, RangeFilter, BoxFilter). A failed filter leaves its output empty
/// and says why in a static `reason` string (never allocated, safe without exceptions).
///
/// Heap: none. Thread safety: value types.

#include <cstddef>
#include <cstdint>

#include "lidarloc/core/enum.hpp"

namespace lidarloc {

#define LIDARLOC_FILTER_STATUS(X)                                                             \
  X(ok)                                                                                       \
  X(invalid_params)     /* a parameter is out of range (the reason names the field) */       \
  X(missing_field)      /* the view lacks a field the filter reads (e.g. intensity) */       \
  X(index_out_of_range) /* the index subset names a point the view does not have */
LIDARLOC_ENUM(FilterStatus, std::uint8_t, LIDARLOC_FILTER_STATUS)

struct FilterResult {
  FilterStatus status = FilterStatus::ok;
  const char* reason = "";        ///< static text; "" when ok
  std::size_t input_count = 0;    ///< points examined (view size, or subset size)
  std::size_t kept_count = 0;     ///< points kept (the size of the filter's indices())

  bool ok() const { return status == FilterStatus::ok; }

  static FilterResult failure(FilterStatus s, const char* why, std::size_t input = 0) {
    FilterResult r;
    r.status = s;
    r.reason = why;
    r.input_count = input;
    return r;
  }
};

}  // namespace lidarloc
