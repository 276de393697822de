#pragma once
// The beacon geometry options shared by beacon_locate and simulate_beacon: the 6 m VLP-16 design
// by default; --design-range recomputes w, h, s from eq. (1)-(3); explicit sizes override.
#include "common/cli.hpp"
#include "lidarloc/beacon/design.hpp"

namespace lidarloc::cli {

inline std::vector<OptionSpec> beacon_geometry_options() {
  return {{"--stripe-width", "W", "stripe width w (m; default from the 6 m design: 0.168)"},
          {"--stripe-height", "H", "stripe height h (m; default 0.419)"},
          {"--gap", "S", "gap s between the stripes' inside edges (m; default 0.629)"},
          {"--design-range", "R", "recompute w, h, s from the design equations for range R (m)"}};
}

/// Reads the geometry options; on a bad value records the error in `args` (check args.ok()).
inline BeaconGeometry beacon_geometry_from(Args& args) {
  BeaconGeometry g = default_beacon_geometry();
  if (args.has("--design-range")) {
    const double r = args.get_double("--design-range", 6.0);
    if (!(r > 0.0) || r > 1000.0) args.set_error("--design-range must be in (0, 1000] m");
    else g = design_beacon(r);
  }
  g.stripe_width_m = args.get_double("--stripe-width", g.stripe_width_m);
  g.stripe_height_m = args.get_double("--stripe-height", g.stripe_height_m);
  g.gap_m = args.get_double("--gap", g.gap_m);
  if (args.ok())
    if (const char* why = g.invalid_reason()) args.set_error(why);
  return g;
}

}  // namespace lidarloc::cli
