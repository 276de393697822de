#pragma once
/// @file
/// FitStatus — the outcome of the closed-form and iterative fits in lidarloc/geometry (PCA,
/// least-squares planes and lines, circle fits). Each `<Fit>Result` carries one, plus a static
/// `reason` string saying why in words (never allocated, safe without exceptions).
/// Heap: none. Thread safety: constexpr data and pure functions.

#include <cstdint>

#include "lidarloc/core/enum.hpp"

namespace lidarloc {

#define LIDARLOC_FIT_STATUS(X)                                                                \
  X(ok)                                                                                       \
  X(invalid_params) /* a parameter is out of range (the reason names the field) */           \
  X(empty_input)    /* no points at all (or no finite point) */                              \
  X(too_few_points) /* fewer finite points than the fit needs (e.g. n < 3 for a plane) */   \
  X(degenerate)     /* the points do not determine the model (coincident, collinear, ...) */ \
  X(not_converged)  /* an iterative fit hit its iteration limit; the answer is the last iterate */
LIDARLOC_ENUM(FitStatus, std::uint8_t, LIDARLOC_FIT_STATUS)

}  // namespace lidarloc
