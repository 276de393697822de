// floor_index / ceil_index: exact inside the bounds, saturated outside (no undefined
// double → int conversion: the sanitizer stage of CI aborts on one), NaN at the lower bound.
#include <cstdint>
#include <limits>

#include <catch2/catch.hpp>

#include "lidarloc/core/grid_index.hpp"

using lidarloc::ceil_index;
using lidarloc::floor_index;
using lidarloc::grid_index_bound;

TEMPLATE_TEST_CASE("floor_index / ceil_index: exact inside, saturated outside, NaN low", "[core][grid_index]", int,
                   std::int64_t) {
  using Int = TestType;
  constexpr Int B = grid_index_bound<Int>();
  STATIC_REQUIRE(B == std::numeric_limits<Int>::max() / 4 + 1);
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  CHECK(floor_index<Int>(2.5) == 2);
  CHECK(floor_index<Int>(-2.5) == -3);
  CHECK(floor_index<Int>(-0.0) == 0);
  CHECK(floor_index<Int>(7.0) == 7);
  CHECK(ceil_index<Int>(2.5) == 3);
  CHECK(ceil_index<Int>(-2.5) == -2);
  CHECK(ceil_index<Int>(7.0) == 7);
  CHECK(floor_index<Int>(-1e-300) == -1);
  CHECK(ceil_index<Int>(1e-300) == 1);
  // Inside the bound, right next to it: still exact.
  if (std::is_same_v<Int, int>) {
    CHECK(floor_index<Int>(double(B) - 0.5) == B - 1);
    CHECK(ceil_index<Int>(-double(B) + 0.5) == -B + 1);
  } else {
    CHECK(floor_index<Int>(double(B) - 1024.0) == B - 1024);
  }
  for (const double big : {1e20, 1e300, inf, double(B) * 2.0}) {
    CHECK(floor_index<Int>(big) == B);
    CHECK(ceil_index<Int>(big) == B);
    CHECK(floor_index<Int>(-big) == -B);
    CHECK(ceil_index<Int>(-big) == -B);
  }
  CHECK(floor_index<Int>(nan) == -B);
  CHECK(ceil_index<Int>(nan) == -B);
  // Headroom: two saturated indices add up without overflow.
  CHECK(floor_index<Int>(inf) + floor_index<Int>(inf) == 2 * B);
}
