// flange_holes — circular holes of a planar target (calibration board, flange face) in LiDAR
// frames, LiDAR only: plane → rim points → free-radius circles (lidarloc/flange/planar_holes.hpp).
//
//   flange_holes --cloud CLOUD.pcd [MORE.pcd ...] [--box XMIN,XMAX,YMIN,YMAX,ZMIN,ZMAX]
//                [--ring-step N] [--ring-offset K] [--hole-radius R] [--plane-threshold T]
//                [--min-chord C] [--seed S]
//
// The box (sensor frame, metres) is the region of interest round the target: the dominant plane
// inside it is taken as the target. --ring-step N keeps every N-th ring (e.g. 4: a 64-line cloud
// as a 16-line one) starting at --ring-offset K; without --ring-offset every offset 0..N-1 is run.
// Prints one JSON line per hole and ring subset: {"file", "ring_step", "ring_offset", "hole",
// "found", "status", "center" (sensor frame, m), "center_plane" ([s, t]: s right, t up on the
// plane seen from the sensor), "radius", "sigma" ([s, t, r] predicted from the scan pattern),
// "rms", "rim_points", "outliers", "rings", "gaps", "max_chord", "location" (mean rim point),
// "normal", "plane_inliers", "plane_rms", "ms"}; a subset with no plane / no hole gives one line
// with "found": false, "hole": null and "reason". Exit 0 when the input was read, 1 on an
// unreadable input, 2 on a usage error.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "common/cli.hpp"
#include "common/json_writer.hpp"
#include "lidarloc/filters/box_filter.hpp"
#include "lidarloc/flange/planar_holes.hpp"
#include "lidarloc/io/pcd.hpp"

using namespace lidarloc;

namespace {

std::vector<double> vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
std::vector<double> vec(const Eigen::Vector2d& v) { return {v.x(), v.y()}; }

/// "a,b,c,d,e,f" → six finite numbers with min ≤ max per axis.
bool parse_box(const std::string& text, BoxFilterParams& box) {
  double v[6];
  const char* p = text.c_str();
  for (int k = 0; k < 6; ++k) {
    char* end = nullptr;
    v[k] = std::strtod(p, &end);
    if (end == p || !std::isfinite(v[k])) return false;
    p = end;
    if (k < 5) {
      if (*p != ',') return false;
      ++p;
    }
  }
  if (*p != '\0') return false;
  box.min_m = Eigen::Vector3d(v[0], v[2], v[4]);
  box.max_m = Eigen::Vector3d(v[1], v[3], v[5]);
  return box.invalid_reason() == nullptr;
}

}  // namespace

int main(int argc, char** argv) {
  cli::Args args(argc, argv, "flange_holes --cloud CLOUD.pcd [MORE.pcd ...] [options]",
                 {{"--cloud", "FILE", "LiDAR frame (PCD with a ring field for --ring-step > 1)"},
                  {"--box", "X0,X1,Y0,Y1,Z0,Z1", "region of interest, sensor frame, m (default: everything)"},
                  {"--ring-step", "N", "keep every N-th ring (default 1: all)"},
                  {"--ring-offset", "K", "first ring kept, 0..N-1 (default: every offset in turn)"},
                  {"--hole-radius", "R", "known hole radius, m (default 0: free radius)"},
                  {"--plane-threshold", "T", "RANSAC plane threshold, m (default 0.02)"},
                  {"--min-chord", "C", "gaps shorter than C m are dropouts (default 0.03)"},
                  {"--seed", "S", "RANSAC seed (default 1)"}});
  if (!args.ok()) return args.fail();
  std::vector<std::string> files;
  if (args.has("--cloud")) files.push_back(args.get_string("--cloud"));
  for (const std::string& f : args.positional()) files.push_back(f);
  if (files.empty()) args.set_error("--cloud FILE is required");
  BoxFilterParams box;
  const bool use_box = args.has("--box");
  if (use_box && !parse_box(args.get_string("--box"), box))
    args.set_error("--box needs six numbers X0,X1,Y0,Y1,Z0,Z1 with X0 <= X1, Y0 <= Y1, Z0 <= Z1");
  const long long step = args.get_int("--ring-step", 1);
  const long long offset = args.get_int("--ring-offset", -1);
  if (step < 1 || step > 1024) args.set_error("--ring-step must be in [1, 1024]");
  if (args.has("--ring-offset") && (offset < 0 || offset >= step)) args.set_error("--ring-offset must be in [0, ring-step)");
  PlanarHolesParams p;
  p.hole_radius_m = args.get_double("--hole-radius", 0.0);
  p.plane.ransac.threshold = args.get_double("--plane-threshold", p.plane.ransac.threshold);
  p.min_chord_m = args.get_double("--min-chord", p.min_chord_m);
  const long long seed = args.get_int("--seed", 1);
  if (!args.ok()) return args.fail();
  if (Status s = validate(p); !s.ok()) {
    std::fprintf(stderr, "flange_holes: %s\n", s.message().c_str());
    return 2;
  }

  PlanarHoleFinder<double> finder;
  BoxFilter crop(box);
  std::vector<std::uint32_t> roi, subset;
  for (const std::string& path : files) {
    Result<PointCloudf> cloud = read_pcd(path);
    if (!cloud.ok()) {
      std::fprintf(stderr, "flange_holes: %s\n", cloud.error_message().c_str());
      return 1;
    }
    const PointView view = cloud.value().view();
    if (step > 1 && !view.has_ring()) {
      std::fprintf(stderr, "flange_holes: %s: --ring-step needs a ring field, the cloud has none\n", path.c_str());
      return 1;
    }
    if (use_box) {
      crop.apply(view);
      roi = crop.indices();
    } else {
      roi.resize(view.size());
      for (std::size_t i = 0; i < roi.size(); ++i) roi[i] = std::uint32_t(i);
    }
    const long long first = offset >= 0 ? offset : 0, last = offset >= 0 ? offset : step - 1;
    for (long long k = first; k <= last; ++k) {
      if (step > 1) select_rings(view, IndexSpan(roi.data(), roi.size()), std::uint32_t(step), std::uint32_t(k), subset);
      else subset = roi;
      Rng rng{static_cast<std::uint64_t>(seed)};
      const auto t0 = std::chrono::steady_clock::now();
      const PlanarHolesResult<double>& r = finder.find(view, IndexSpan(subset.data(), subset.size()), p, rng);
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      auto head = [&](cli::JsonLine& j) {
        j.add("file", path).add("ring_step", step).add("ring_offset", k);
      };
      if (r.holes.empty()) {
        cli::JsonLine j;
        head(j);
        j.add_null("hole").add("found", false).add("reason", std::string(to_string(r.status)) + ": " + r.reason);
        j.add("plane_inliers", static_cast<unsigned long>(r.plane_inliers)).add("ms", ms);
        std::printf("%s\n", j.str().c_str());
        continue;
      }
      for (std::size_t h = 0; h < r.holes.size(); ++h) {
        const PlanarHole<double>& hole = r.holes[h];
        cli::JsonLine j;
        head(j);
        j.add("hole", static_cast<unsigned long>(h)).add("found", hole.ok()).add("status", to_string(hole.status));
        if (hole.ok()) {
          j.add("center", vec(hole.center)).add("center_plane", vec(hole.center_plane)).add("radius", hole.radius);
          j.add("sigma", vec(hole.sigma)).add("rms", hole.rms);
        } else {
          j.add_null("center").add_null("center_plane").add_null("radius").add_null("sigma").add_null("rms");
          j.add("reason", hole.reason);
        }
        j.add("rim_points", static_cast<unsigned long>(hole.rim_points)).add("outliers", static_cast<unsigned long>(hole.outliers));
        j.add("rings", static_cast<unsigned long>(hole.rings)).add("gaps", static_cast<unsigned long>(hole.gaps));
        j.add("max_chord", hole.max_chord).add("location", vec(hole.location));
        j.add("normal", vec(r.plane.normal)).add("plane_inliers", static_cast<unsigned long>(r.plane_inliers));
        j.add("plane_rms", r.plane_rms).add("ms", ms);
        std::printf("%s\n", j.str().c_str());
      }
    }
  }
  return 0;
}
