#pragma once
// Maps shared by the reloc tests of the drive scenario and the tracker.
#include "lidarloc/core/occupancy_grid.hpp"
#include "lidarloc/sim/grid_worlds.hpp"

namespace lidarloc::test {

/// The generated 20 m × 20 m office (seed 7), built once.
inline const OccupancyGrid& office20() {
  static const OccupancyGrid g = [] {
    sim::OfficeMapParams p;
    p.width_m = p.height_m = 20.0;
    p.seed = 7;
    return sim::make_office_map(p);
  }();
  return g;
}

}  // namespace lidarloc::test
