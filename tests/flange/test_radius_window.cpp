// The Hough radius window of a flange's circles: f·R/Z over the depth window, ±20 %, ≥ 1 px.
#include <catch2/catch.hpp>

#include "lidarloc/flange/radius_window.hpp"

using namespace lidarloc;

TEST_CASE("flange_radius_window brackets f R / Z over the depth window", "[flange][radius_window]") {
  const FlangeGeometry g;  // the paper's flange
  const double f = 1000.0, z0 = 1.0, z1 = 2.5;
  const FlangeRadiusWindow w = flange_radius_window(g, f, z0, z1);
  CHECK(w.outer.min_px == Approx(0.8 * f * g.outer_radius_m() / z1));
  CHECK(w.outer.max_px == Approx(1.2 * f * g.outer_radius_m() / z0));
  REQUIRE(g.hole_radius_m() > 0.0);
  CHECK(w.hole.min_px == Approx(0.8 * f * g.hole_radius_m() / z1));
  CHECK(w.hole.max_px == Approx(1.2 * f * g.hole_radius_m() / z0));
  // Every radius the rig can show lies inside (sampled over the window).
  for (double z = z0; z <= z1; z += 0.1) {
    CHECK(f * g.outer_radius_m() / z >= w.outer.min_px);
    CHECK(f * g.outer_radius_m() / z <= w.outer.max_px);
  }
  // Far away: never below one pixel.
  const FlangeRadiusWindow far = flange_radius_window(g, 10.0, 1.0, 1e6);
  CHECK(far.outer.min_px == 1.0);
  // No hole: the hole pass is empty.
  FlangeGeometry solid = g;
  solid.hole_diameter_m = 0.0;
  CHECK(flange_radius_window(solid, f, z0, z1).hole.max_px == 0.0);
}
