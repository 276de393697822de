// UniformGridSearch::consume_near answers "nothing" without walking the neighbour cells once a
// query cell's neighbourhood is empty; that shortcut must end at restore() and at build(), and
// must not hide points that are merely out of reach or that accept() declined.
#include <cstdint>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/search/uniform_grid_search.hpp"

namespace {
lidarloc::PointCloudf consume_near_test_cloud() {
  // Two tight groups 0.3 m apart in x (neighbouring cells of edge ≈ 0.42 m) and one 3 m away.
  lidarloc::PointCloudf c;
  const float xs[] = {0.05f, 0.06f, 0.07f, 0.08f, 0.35f, 0.36f, 0.37f, 3.0f, 3.01f};
  for (const float x : xs) c.push_back(x, 0.1f, 0.1f);
  return c;
}
}  // namespace

TEST_CASE("uniform grid consume_near: emptied neighbourhoods, declined points, restore and rebuild",
          "[search][grid]") {
  using namespace lidarloc;
  const PointCloudf c = consume_near_test_cloud();
  UniformGridSearch<float> g(UniformGridSearchParams{0.42, 1.0001});
  REQUIRE(g.build(c.view()).ok());
  const auto take_all = [](std::uint32_t, float) { return true; };
  // 0.1 m: only the first group; the second stays live (out of reach), so a later, larger
  // query from the same cell must still find it.
  CHECK(g.consume_near(0, 0.1f, take_all) == 4);
  CHECK(g.consume_near(1, 0.1f, take_all) == 0);
  CHECK(g.consume_near(1, 0.4f, take_all) == 3);
  // Now the neighbourhood is empty: repeated queries from it find nothing.
  CHECK(g.consume_near(2, 0.4f, take_all) == 0);
  CHECK(g.consume_near(0, 0.4f, take_all) == 0);
  // The far group is in another neighbourhood and untouched.
  CHECK(g.consume_near(7, 0.4f, take_all) == 2);
  // Declined points stay live and are offered again.
  g.restore();
  int offered = 0;
  CHECK(g.consume_near(0, 0.4f, [&](std::uint32_t, float) { return ++offered, false; }) == 0);
  CHECK(offered == 7);
  CHECK(g.consume_near(0, 0.4f, take_all) == 7);
  CHECK(g.consume_near(0, 0.4f, take_all) == 0);
  // restore() and build() both make the emptied neighbourhood live again.
  g.restore();
  CHECK(g.consume_near(3, 0.4f, take_all) == 7);
  REQUIRE(g.build(c.view()).ok());
  CHECK(g.consume_near(4, 0.4f, take_all) == 7);
}
