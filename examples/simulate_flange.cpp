// simulate_flange — synthetic frames of the paper-003 rig (two flanges on pipes, a bracket,
// background pipes, a wall, the ground, clutter) seen by a 16-line LiDAR and a pinhole camera
// with distortion, with the detector's circles and the truth (lidarloc/sim/flange_scenes.hpp).
//
//   simulate_flange --seed N --count K --out DIR [--noise-sigma S] [--min-depth M] [--max-depth M]
//                   [--min-angle-deg A] [--max-angle-deg A] [--center-sigma-px P] [--spurious N]
//                   [--stray-objects M] [--stray-artefacts M] [--image]
//
// Writes DIR/calib.yaml (flange_locate's CALIB), and per frame DIR/frame_0000.pcd (binary PCD,
// x y z intensity ring time, LiDAR frame), DIR/frame_0000.circles.json (JSON array of
// {"u", "v", "r", "score"}), and one line of DIR/truth.jsonl: {"file", "circles", "center"
// (right flange, camera frame), "center_lidar", "normal" (camera frame, toward the camera),
// "left_center", "depth", "yaw", "pitch", "points", "strays"}. --stray-objects / --stray-artefacts
// add stray circles of a flange circle's pixel radius (bolt heads and pipe ends at another depth,
// pure image artefacts; Poisson means per frame).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <sys/stat.h>
#include <vector>

#include "common/cli.hpp"
#include "common/json_writer.hpp"
#include "lidarloc/flange/calibration.hpp"
#include "lidarloc/io/pcd.hpp"
#include "lidarloc/sim/flange_scenes.hpp"
#include "lidarloc/sim/lidar_simulator.hpp"

namespace {

/// A grey 8-bit picture of the scene for an image front end (flange_locate --image): a diagonal
/// illumination ramp, each flange's outer image ellipse bright (200) with its hole dark (40),
/// Gaussian noise σ = 4 grey levels; binary PGM (P5). Only the flanges are drawn (the detector
/// sees no pipes or clutter): a test picture, not a renderer.
bool write_flange_pgm(const std::string& path, const lidarloc::sim::FlangeSceneTruth& t, int width, int height,
                      lidarloc::Rng& rng) {
  std::vector<unsigned char> px(std::size_t(width) * std::size_t(height));
  auto inside = [](const lidarloc::Ellipse2<double>& e, double u, double v) {
    const double c = std::cos(e.angle), s = std::sin(e.angle), du = u - e.center.x(), dv = v - e.center.y();
    const double x = c * du + s * dv, y = -s * du + c * dv;
    return e.a > 0 && e.b > 0 && (x * x) / (e.a * e.a) + (y * y) / (e.b * e.b) <= 1.0;
  };
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      double g = 120.0 + 30.0 * ((u + v) / double(width + height) * 2.0 - 1.0);
      for (const lidarloc::sim::FlangeTruth& f : t.flanges) {
        if (inside(f.outer_image, u, v)) g = inside(f.hole_image, u, v) ? 40.0 : 200.0;
      }
      g += 4.0 * rng.normal();
      px[std::size_t(v) * std::size_t(width) + std::size_t(u)] = static_cast<unsigned char>(std::min(255.0, std::max(0.0, g)));
    }
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return false;
  std::fprintf(f, "P5\n%d %d\n255\n", width, height);
  const bool ok = std::fwrite(px.data(), 1, px.size(), f) == px.size();
  return std::fclose(f) == 0 && ok;
}

}  // namespace

using namespace lidarloc;

namespace {
std::vector<double> vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

bool write_text(const std::string& path, const std::string& text) {
  FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return false;
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  return std::fclose(f) == 0 && ok;
}
}  // namespace

int main(int argc, char** argv) {
  cli::Args args(argc, argv, "simulate_flange --seed N --count K --out DIR [options]",
                 {{"--seed", "N", "random seed (default 1)"},
                  {"--count", "K", "number of frames (default 10)"},
                  {"--out", "DIR", "output folder (created if absent)"},
                  {"--noise-sigma", "S", "LiDAR range noise sigma (m, default 0.02)"},
                  {"--min-depth", "M", "nearest camera depth of the right flange (m, default 1.0)"},
                  {"--max-depth", "M", "farthest (m, default 2.5)"},
                  {"--min-angle-deg", "A", "smallest |yaw| of the faces (deg, default 0)"},
                  {"--max-angle-deg", "A", "largest |yaw| of the faces (deg, default 45)"},
                  {"--center-sigma-px", "P", "detector centre noise sigma (px, default 1)"},
                  {"--spurious", "N", "mean number of spurious circles per image (default 1.5)"},
                  {"--stray-objects", "M", "mean number of bolt heads / pipe ends of a flange circle's pixel radius (default 0)"},
                  {"--stray-artefacts", "M", "mean number of image artefacts of a flange circle's pixel radius (default 0)"},
                  {"--image", "", "also render a grey camera image per frame (frame_NNNN.pgm)"}});
  if (!args.ok()) return args.fail();
  const long long seed = args.get_int("--seed", 1);
  const long long count = args.get_int("--count", 10);
  const std::string out = args.get_string("--out");
  const bool with_image = args.has("--image");
  sim::FlangeSceneParams sp;
  const double sigma = args.get_double("--noise-sigma", 0.02);
  sp.min_depth_m = args.get_double("--min-depth", sp.min_depth_m);
  sp.max_depth_m = args.get_double("--max-depth", sp.max_depth_m);
  sp.min_yaw_rad = deg_to_rad(args.get_double("--min-angle-deg", rad_to_deg(sp.min_yaw_rad)));
  sp.max_yaw_rad = deg_to_rad(args.get_double("--max-angle-deg", rad_to_deg(sp.max_yaw_rad)));
  sp.center_sigma_px = args.get_double("--center-sigma-px", sp.center_sigma_px);
  sp.spurious_mean = args.get_double("--spurious", sp.spurious_mean);
  sp.stray_object_mean = args.get_double("--stray-objects", sp.stray_object_mean);
  sp.stray_artefact_mean = args.get_double("--stray-artefacts", sp.stray_artefact_mean);
  if (!args.ok()) return args.fail();
  if (out.empty()) args.set_error("--out DIR is required");
  if (count < 1 || count > 100000) args.set_error("--count must be in [1, 100000]");
  if (!(sigma >= 0.0) || sigma > 1.0) args.set_error("--noise-sigma must be in [0, 1] m");
  if (Status s = sp.validate(); !s.ok()) args.set_error(s.message());
  if (!args.ok()) return args.fail();
  ::mkdir(out.c_str(), 0755);

  FlangeCalibration calib;
  calib.camera = sp.camera;
  calib.T_cam_lidar = sp.T_cam_lidar;
  calib.geometry = sp.geometry;
  if (!write_text(out + "/calib.yaml", "# simulate_flange: the simulated rig's camera and extrinsics\n" + format_flange_calibration(calib))) {
    std::fprintf(stderr, "simulate_flange: cannot write %s/calib.yaml\n", out.c_str());
    return 1;
  }
  const std::string truth_path = out + "/truth.jsonl";
  FILE* truth = std::fopen(truth_path.c_str(), "w");
  if (!truth) {
    std::fprintf(stderr, "simulate_flange: cannot write %s\n", truth_path.c_str());
    return 1;
  }
  sim::LidarSimulator lidar(sim::rs16_model(sigma));
  Rng rng(static_cast<std::uint64_t>(seed));
  sim::Scene scene;
  sim::LidarFrame<float> frame;
  std::vector<CircleCandidate> circles;
  for (long long k = 0; k < count; ++k) {
    const sim::FlangeSceneTruth t = sim::make_flange_scene(sp, rng, scene);
    if (!t.ok) {
      std::fprintf(stderr, "simulate_flange: no placement with both flanges in view (frame %lld)\n", k);
      std::fclose(truth);
      return 1;
    }
    lidar.simulate(scene, Rigid3d::Identity(), rng, frame);
    sim::simulate_flange_candidates(t, sp, rng, circles);
    char name[48];
    std::snprintf(name, sizeof name, "frame_%04lld", k);
    const std::string pcd = out + "/" + name + ".pcd", json = out + "/" + name + ".circles.json";
    if (Status s = write_pcd(pcd, frame.cloud.view(), PcdFormat::binary); !s.ok()) {
      std::fprintf(stderr, "simulate_flange: %s\n", s.message().c_str());
      std::fclose(truth);
      return 1;
    }
    std::string cj = "[";
    for (std::size_t i = 0; i < circles.size(); ++i) {
      cli::JsonLine c;
      c.add("u", circles[i].u).add("v", circles[i].v).add("r", circles[i].r).add("score", circles[i].score);
      cj += (i ? ", " : "") + c.str();
    }
    cj += "]\n";
    if (!write_text(json, cj)) {
      std::fprintf(stderr, "simulate_flange: cannot write %s\n", json.c_str());
      std::fclose(truth);
      return 1;
    }
    const std::string pgm = out + "/" + name + ".pgm";
    if (with_image) {
      Rng image_rng(static_cast<std::uint64_t>(seed) * 7919u + static_cast<std::uint64_t>(k));
      if (!write_flange_pgm(pgm, t, int(sp.camera.width), int(sp.camera.height), image_rng)) {
        std::fprintf(stderr, "simulate_flange: cannot write %s\n", pgm.c_str());
        std::fclose(truth);
        return 1;
      }
    }
    const sim::FlangeTruth& r = t.flanges[1];
    cli::JsonLine j;
    j.add("file", pcd)
        .add("circles", json)
        .add("center", vec(r.center_cam))
        .add("center_lidar", vec(r.center_lidar))
        .add("normal", vec(r.normal_cam))
        .add("left_center", vec(t.flanges[0].center_cam))
        .add("depth", r.center_cam.z())
        .add("yaw", t.yaw_rad)
        .add("pitch", t.pitch_rad)
        .add("points", static_cast<unsigned long>(frame.cloud.size()))
        .add("strays", static_cast<unsigned long>(t.strays.size()));
    if (with_image) j.add("image", pgm);
    std::fprintf(truth, "%s\n", j.str().c_str());
  }
  std::fclose(truth);
  std::fprintf(stderr, "simulate_flange: %lld frames, calib.yaml and truth.jsonl in %s\n", count, out.c_str());
  return 0;
}
