#pragma once
/// @file
/// FlangeGeometry — the physical size of the flange face (paper 003 §3.3: outer diameter 140 mm,
/// central hole 45 mm): an annulus between the hole radius and the outer radius. Metres.

#include <cmath>

#include "lidarloc/core/result.hpp"

namespace lidarloc {

struct FlangeGeometry {
  double outer_diameter_m = 0.140;  ///< outer edge of the face
  double hole_diameter_m = 0.045;   ///< central hole (bore)

  double outer_radius_m() const { return 0.5 * outer_diameter_m; }
  double hole_radius_m() const { return 0.5 * hole_diameter_m; }

  const char* invalid_reason() const {
    if (!(outer_diameter_m > 0.0) || !std::isfinite(outer_diameter_m))
      return "FlangeGeometry::outer_diameter_m must be > 0 and finite";
    if (!(hole_diameter_m >= 0.0) || !(hole_diameter_m < outer_diameter_m))
      return "FlangeGeometry::hole_diameter_m must be in [0, outer_diameter_m)";
    return nullptr;
  }
};

}  // namespace lidarloc
