// beacon_design — the beacon design equations (paper 000, eq. 1–3), their inverse, and the
// detection-range calculator of paper 002 (§2.1, eq. 2.1–2.3) for any viewing angle.
//
//   beacon_design --range R [--vres-deg PHI] [--hres-deg THETA]
//       → {"stripe_height": h, "stripe_width": w, "gap": s, "centre_separation": s+w, ...}
//   beacon_design --stripe-width W --stripe-height H [--vres-deg ..] [--hres-deg ..] [--view-angle-deg B]
//       → the range up to which ≥ 2 scanlines and ≥ 4 returns per scanline hit each stripe
//   beacon_design --size A --distance D [--res-deg ALPHA] [--view-angle-deg B]
//       → rays/layers that hit a target of size A at distance D (guaranteed, best case, eq. 2.3)
//   beacon_design --size A --min-rays N [--res-deg ALPHA] [--view-angle-deg B]
//       → the largest distance at which at least N rays are guaranteed to hit it
// One JSON line on stdout; errors on stderr with exit code 2.
#include <cstdio>

#include "common/cli.hpp"
#include "common/json_writer.hpp"
#include "lidarloc/beacon/design.hpp"
#include "lidarloc/sensor/coverage.hpp"

using namespace lidarloc;

int main(int argc, char** argv) {
  cli::Args args(argc, argv,
                 "beacon_design (--range R | --stripe-width W --stripe-height H | --size A "
                 "(--distance D | --min-rays N)) [options]",
                 {{"--range", "R", "design range (m): print h, w, s from eq. (1)-(3)"},
                  {"--vres-deg", "PHI", "vertical scanline separation (deg, default 2)"},
                  {"--hres-deg", "THETA", "horizontal resolution (deg, default 0.4)"},
                  {"--stripe-width", "W", "stripe width (m): print the range this beacon supports"},
                  {"--stripe-height", "H", "stripe height (m)"},
                  {"--min-scanlines", "N", "scanlines required per stripe (default 2)"},
                  {"--min-returns", "N", "returns required per scanline (default 4)"},
                  {"--size", "A", "target extent (m) for the detection-range calculator"},
                  {"--distance", "D", "target distance (m): print the rays that hit it"},
                  {"--min-rays", "N", "print the largest distance with at least N rays"},
                  {"--res-deg", "ALPHA", "angular resolution for --size (deg, default 0.2)"},
                  {"--view-angle-deg", "B", "angle between line of sight and target (deg, default 90)"}});
  if (!args.ok()) return args.fail();
  ScannerResolution res;
  res.vertical_rad = deg_to_rad(args.get_double("--vres-deg", 2.0));
  res.horizontal_rad = deg_to_rad(args.get_double("--hres-deg", 0.4));
  const double view = deg_to_rad(args.get_double("--view-angle-deg", 90.0));
  if (!args.ok()) return args.fail();
  if (!(view > 0.0) || view > deg_to_rad(90.0)) args.set_error("--view-angle-deg must be in (0, 90]");
  if (const char* why = res.invalid_reason()) args.set_error(why);
  if (!args.ok()) return args.fail();

  cli::JsonLine out;
  if (args.has("--range")) {
    const double r = args.get_double("--range", 0.0);
    if (!args.ok()) return args.fail();
    if (!(r > 0.0) || r > 1000.0) {
      args.set_error("--range must be in (0, 1000] m");
      return args.fail();
    }
    const BeaconGeometry g = design_beacon(r, res);
    out.add("design_range", r)
        .add("stripe_height", g.stripe_height_m)
        .add("stripe_width", g.stripe_width_m)
        .add("gap", g.gap_m)
        .add("centre_separation", g.centre_separation_m())
        .add("overall_width", g.overall_width_m());
  } else if (args.has("--stripe-width") || args.has("--stripe-height")) {
    BeaconGeometry g;
    g.stripe_width_m = args.get_double("--stripe-width", 0.0);
    g.stripe_height_m = args.get_double("--stripe-height", 0.0);
    g.gap_m = 1.5 * std::max(g.stripe_width_m, g.stripe_height_m);
    const long long lines = args.get_int("--min-scanlines", 2);
    const long long returns = args.get_int("--min-returns", 4);
    if (!args.ok()) return args.fail();
    if (const char* why = g.invalid_reason()) args.set_error(why);
    if (lines < 1 || lines > 1000 || returns < 1 || returns > 100000)
      args.set_error("--min-scanlines / --min-returns out of range");
    if (!args.ok()) return args.fail();
    const BeaconRange br = beacon_design_range(g, res, int(lines), int(returns), view);
    out.add("range", br.range_m)
        .add("vertical_limit", br.vertical_limit_m)
        .add("horizontal_limit", br.horizontal_limit_m)
        .add("min_gap", g.gap_m);
  } else if (args.has("--size")) {
    const double a = args.get_double("--size", 0.0);
    const double alpha = deg_to_rad(args.get_double("--res-deg", 0.2));
    if (!args.ok()) return args.fail();
    if (!(a > 0.0) || a > 1000.0) args.set_error("--size must be in (0, 1000] m");
    if (!(alpha > 0.0) || alpha >= M_PI / 2) args.set_error("--res-deg must be in (0, 90)");
    if (!args.ok()) return args.fail();
    out.add("size", a).add("resolution_deg", rad_to_deg(alpha)).add("view_angle_deg", rad_to_deg(view));
    if (args.has("--distance")) {
      const double d = args.get_double("--distance", 0.0);
      if (!args.ok()) return args.fail();
      if (!(d > 0.0)) {
        args.set_error("--distance must be > 0");
        return args.fail();
      }
      const RayCount c = rays_on_target(a, d, alpha, view);
      out.add("distance", d)
          .add("rays_guaranteed", c.guaranteed)
          .add("rays_best_case", c.best_case)
          .add("subtended_deg", rad_to_deg(c.subtended_rad))
          .add("thesis_eq_2_3", thesis_ray_count(a, d, alpha));
    } else if (args.has("--min-rays")) {
      const long long n = args.get_int("--min-rays", 1);
      if (!args.ok()) return args.fail();
      if (n < 1 || n > 1000000) {
        args.set_error("--min-rays must be in [1, 1e6]");
        return args.fail();
      }
      out.add("min_rays", n).add("max_distance", max_distance_for_guaranteed_rays(a, int(n), alpha, view));
    } else {
      args.set_error("--size needs --distance or --min-rays");
      return args.fail();
    }
  } else {
    args.set_error("one of --range, --stripe-width/--stripe-height or --size is required");
    return args.fail();
  }
  std::puts(out.str().c_str());
  return 0;
}
