#include <cmath>

#include <catch2/catch.hpp>

#include "lidarloc/beacon/design.hpp"

using namespace lidarloc;

TEST_CASE("design equations (1)-(3) give the paper's 6 m VLP-16 beacon", "[beacon][design]") {
  const BeaconGeometry g = default_beacon_geometry();
  CHECK(g.stripe_height_m == Approx(2 * 6.0 * std::tan(deg_to_rad(2.0))));        // (1)
  CHECK(g.stripe_width_m == Approx(2 * 6.0 * std::tan(deg_to_rad(0.8))));         // (2)
  CHECK(g.gap_m == Approx(1.5 * std::max(g.stripe_width_m, g.stripe_height_m)));  // (3)
  CHECK(g.stripe_width_m == Approx(0.168).margin(0.001));
  CHECK(g.stripe_height_m == Approx(0.419).margin(0.001));
  CHECK(g.gap_m == Approx(0.629).margin(0.001));
  CHECK(g.centre_separation_m() == Approx(g.gap_m + g.stripe_width_m));
  CHECK(g.invalid_reason() == nullptr);
}

TEST_CASE("the inverse recovers the design range", "[beacon][design]") {
  for (double r : {2.0, 6.0, 10.0, 25.0}) {
    const BeaconGeometry g = design_beacon(r);
    const BeaconRange range = beacon_design_range(g);
    CHECK(range.range_m == Approx(r).epsilon(1e-6));
    CHECK(range.vertical_limit_m == Approx(r).epsilon(1e-6));
    CHECK(range.horizontal_limit_m == Approx(r).epsilon(1e-6));
  }
  // A wider stripe is limited by the height; obliquity limits the width.
  BeaconGeometry g = default_beacon_geometry();
  g.stripe_width_m *= 2;
  CHECK(beacon_design_range(g).range_m == Approx(6.0).epsilon(1e-6));
  CHECK(beacon_design_range(default_beacon_geometry(), {}, 2, 4, deg_to_rad(45.0)).range_m < 6.0);
}

TEST_CASE("absurd geometry and resolution are rejected", "[beacon][design]") {
  BeaconGeometry g = default_beacon_geometry();
  g.stripe_width_m = -1;
  CHECK(g.invalid_reason() != nullptr);
  g = default_beacon_geometry();
  g.gap_m = std::nan("");
  CHECK(g.invalid_reason() != nullptr);
  ScannerResolution r;
  CHECK(r.invalid_reason() == nullptr);
  r.vertical_rad = 0;
  CHECK(r.invalid_reason() != nullptr);
}
