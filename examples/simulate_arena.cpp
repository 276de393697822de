// simulate_arena — a VLP-16 driven round an MBZIRC-like arena (sim/arena.hpp), with poses and truth.
//
//   simulate_arena --seed N --out DIR [--frames K] [--people N] [--slope-deg D] [--noise-sigma S]
//                  [--first K] [--last K] [--pile-gap G] [--images] [--image-size WxH]
//
// Writes DIR/frame_0000.pcd … (binary PCD: x y z intensity ring time, sensor frame),
// DIR/POSES.txt (one line per frame: `file x y z roll pitch yaw`, the sensor in the map frame —
// brick_detect's --poses input), DIR/truth.json (the pattern and wall poses, the pile centres,
// the arena bounds) and DIR/truth.jsonl (per frame: the file and the points that hit each class).
// With --images (off by default; the files above are then unchanged): per frame an RGB image of
// the camera mounted on the robot (sim/arena_camera.hpp: 320 x 240, 100 deg field of view,
// looking left (--camera-yaw-deg 90), 0.05 m out from and 0.08 m below the LiDAR) rendered by ray casting the same scene
// (sim/camera_renderer.hpp), DIR/frame_0000.ppm ..., DIR/camera.yaml (intrinsics and LiDAR ->
// camera extrinsics in flange_locate's calibration format, flange keys unused) and DIR/images.txt
// (one line per frame: `pcd_file image_file`, brick_detect's --images input).
#include <chrono>
#include <array>
#include <cstdio>
#include <string>
#include <sys/stat.h>

#include "common/cli.hpp"
#include "common/json_writer.hpp"
#include "lidarloc/flange/calibration.hpp"
#include "lidarloc/io/pcd.hpp"
#include "lidarloc/io/pnm.hpp"
#include "lidarloc/sim/arena_camera.hpp"
#include "lidarloc/sim/camera_renderer.hpp"
#include "lidarloc/sim/arena.hpp"
#include "lidarloc/sim/lidar_simulator.hpp"

using namespace lidarloc;

namespace {
std::string pose_json(const Pose2d& p) {
  cli::JsonLine j;
  j.add("x", p.x).add("y", p.y).add("phi", p.yaw);
  return j.str();
}
}  // namespace

int main(int argc, char** argv) {
  cli::Args args(argc, argv, "simulate_arena --seed N --out DIR [options]",
                 {{"--seed", "N", "random seed (default 1)"},
                  {"--out", "DIR", "output folder (created if absent)"},
                  {"--frames", "K", "number of frames along the path (default 200)"},
                  {"--people", "N", "people walking in the arena (default 6)"},
                  {"--slope-deg", "D", "ramp slope of the ridge (deg, default 8)"},
                  {"--noise-sigma", "S", "range noise sigma (m, default 0.015)"},
                  {"--pile-gap", "G", "gap between neighbouring piles' ends (m, default 0.5: k_pile of Table 4.1; 0.1-0.6: adjacent piles 1.5-2 m apart)"},
                  {"--first", "K", "first frame written (default 0)"},
                  {"--last", "K", "last frame written (default frames - 1)"},
                  {"--images", "", "also render a camera image per frame (PPM), camera.yaml and images.txt"},
                  {"--camera-yaw-deg", "D", "camera azimuth on the robot (deg, default 90: looking left, where the path keeps the piles)"},
                  {"--image-size", "WxH", "image size in pixels (default 320x240; the field of view stays 100 deg)"}});
  if (!args.ok()) return args.fail();
  sim::ArenaParams p;
  p.seed = static_cast<std::uint64_t>(args.get_int("--seed", 1));
  p.frames = static_cast<std::uint32_t>(args.get_int("--frames", 200));
  p.people = static_cast<int>(args.get_int("--people", 6));
  p.slope_rad = deg_to_rad(args.get_double("--slope-deg", 8.0));
  p.pile_gap_m = args.get_double("--pile-gap", p.pile_gap_m);
  const double sigma = args.get_double("--noise-sigma", 0.015);
  const std::string out = args.get_string("--out");
  if (!args.ok()) return args.fail();
  if (out.empty()) args.set_error("--out DIR is required");
  if (args.get_int("--frames", 200) < 1 || args.get_int("--frames", 200) > 100000) args.set_error("--frames must be in [1, 100000]");
  if (!(sigma >= 0.0) || sigma > 1.0) args.set_error("--noise-sigma must be in [0, 1] m");
  if (Status s = p.validate(); !s.ok()) args.set_error(s.message());
  const long long first = args.get_int("--first", 0), last = args.get_int("--last", static_cast<long long>(p.frames) - 1);
  if (first < 0 || last < first || last >= static_cast<long long>(p.frames)) args.set_error("need 0 <= --first <= --last < --frames");
  const bool images = args.has("--images");
  unsigned image_w = 320, image_h = 240;
  if (args.has("--image-size")) {
    char tail = 0;
    if (std::sscanf(args.get_string("--image-size").c_str(), "%ux%u%c", &image_w, &image_h, &tail) != 2 || image_w < 8 ||
        image_h < 8 || image_w > 8192 || image_h > 8192)
      args.set_error("--image-size needs WxH with 8 <= W, H <= 8192");
  }
  const double camera_yaw_deg = args.get_double("--camera-yaw-deg", 90.0);
  if (!(std::abs(camera_yaw_deg) <= 360.0)) args.set_error("--camera-yaw-deg must be in [-360, 360]");
  if (!args.ok()) return args.fail();

  ::mkdir(out.c_str(), 0755);
  sim::MbzircArena arena;
  if (Status s = arena.build(p); !s.ok()) {
    std::fprintf(stderr, "simulate_arena: %s\n", s.message().c_str());
    return 2;
  }
  const std::string poses_path = out + "/POSES.txt", truth_path = out + "/truth.json", frames_path = out + "/truth.jsonl";
  FILE* poses = std::fopen(poses_path.c_str(), "w");
  FILE* truth = std::fopen(truth_path.c_str(), "w");
  FILE* per_frame = std::fopen(frames_path.c_str(), "w");
  if (!poses || !truth || !per_frame) {
    std::fprintf(stderr, "simulate_arena: cannot write into %s\n", out.c_str());
    if (poses) std::fclose(poses);
    if (truth) std::fclose(truth);
    if (per_frame) std::fclose(per_frame);
    return 1;
  }
  // Global truth.
  std::string piles = "[";
  for (std::size_t c = 0; c < kBrickColourCount; ++c) {
    const Eigen::Vector2d q = arena.pile_center(BrickClass(c));
    cli::JsonLine j;
    j.add("colour", to_string(BrickClass(c))).add("x", q.x()).add("y", q.y());
    piles += (c ? ", " : "") + j.str();
  }
  piles += "]";
  cli::JsonLine t;
  t.add("seed", static_cast<unsigned long long>(p.seed))
      .add("frames", static_cast<unsigned long>(arena.frame_count()))
      .add_raw("pattern", pose_json(arena.T_map_pattern()))
      .add_raw("wall", pose_json(arena.T_map_wall()))
      .add_raw("piles", piles)
      .add("min_x", -p.half_length_x_m)
      .add("max_x", p.half_length_x_m)
      .add("min_y", -p.half_width_y_m)
      .add("max_y", p.half_width_y_m)
      .add("slope_rad", p.slope_rad)
      .add("pile_gap", p.pile_gap_m);
  std::fprintf(truth, "%s\n", t.str().c_str());
  std::fclose(truth);

  // The camera: its own random stream, so the LiDAR frames are the same with or without --images.
  const PinholeCamera<double> camera = sim::arena_camera(image_w, image_h);
  const Rigid3d T_cam_lidar = sim::arena_T_cam_lidar(deg_to_rad(camera_yaw_deg)), T_lidar_cam = T_cam_lidar.inverse();
  const std::vector<Rgb8> albedo = images ? sim::arena_albedo(arena) : std::vector<Rgb8>{};
  sim::CameraRenderer renderer;
  const sim::CameraRenderParams render_params;
  Rng image_rng(p.seed ^ 0x63616d657261ULL);
  Image image;
  FILE* image_list = nullptr;
  double render_s = 0.0, render_tests = 0.0, render_pixels = 0.0;
  if (images) {
    FlangeCalibration calib;
    calib.camera = camera;
    calib.T_cam_lidar = T_cam_lidar;
    const std::string text = "# simulate_arena camera (sim/arena_camera.hpp); flange_* keys unused\n" + format_flange_calibration(calib);
    FILE* cf = std::fopen((out + "/camera.yaml").c_str(), "w");
    image_list = std::fopen((out + "/images.txt").c_str(), "w");
    if (!cf || !image_list || std::fputs(text.c_str(), cf) < 0) {
      std::fprintf(stderr, "simulate_arena: cannot write camera.yaml / images.txt into %s\n", out.c_str());
      if (cf) std::fclose(cf);
      if (image_list) std::fclose(image_list);
      std::fclose(poses);
      std::fclose(per_frame);
      return 1;
    }
    std::fclose(cf);
  }
  sim::LidarModel model = sim::LidarModel::vlp16();
  model.range_noise_sigma_m = sigma;
  sim::LidarSimulator lidar(model);
  Rng rng(p.seed ^ 0x6c69646172ULL);
  sim::LidarFrame<float> frame;
  int rc = 0;
  for (std::size_t k = std::size_t(first); k <= std::size_t(last); ++k) {
    arena.set_frame(k);
    const Rigid3d& T = arena.sensor_pose(k);
    lidar.simulate(arena.scene(), T, rng, frame);
    char name[32];
    std::snprintf(name, sizeof name, "frame_%04zu.pcd", k);
    const std::string path = out + "/" + name;
    if (Status s = write_pcd(path, frame.cloud.view(), PcdFormat::binary); !s.ok()) {
      std::fprintf(stderr, "simulate_arena: %s\n", s.message().c_str());
      rc = 1;
      break;
    }
    if (images) {
      char image_name[32];
      std::snprintf(image_name, sizeof image_name, "frame_%04zu.ppm", k);
      const auto t0 = std::chrono::steady_clock::now();
      sim::CameraRenderStats rst;
      const Status rs = renderer.render(arena.scene(), Span<const Rgb8>(albedo.data(), albedo.size()), camera, T * T_lidar_cam,
                                        render_params, image_rng, image, &rst);
      render_tests += double(rst.intersection_tests);
      render_pixels += double(rst.pixels);
      render_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const Status ws = rs.ok() ? write_pnm(out + "/" + image_name, image) : rs;
      if (!ws.ok()) {
        std::fprintf(stderr, "simulate_arena: %s\n", ws.message().c_str());
        rc = 1;
        break;
      }
      std::fprintf(image_list, "%s %s\n", name, image_name);
    }
    const Eigen::Vector3d rpy = rpy_from_rotation<double>(T.linear());
    std::fprintf(poses, "%s %.6f %.6f %.6f %.8f %.8f %.8f\n", name, T.translation().x(), T.translation().y(),
                 T.translation().z(), rpy.x(), rpy.y(), rpy.z());
    std::array<unsigned long, kBrickClassCount> hits{};
    unsigned long people = 0, trees = 0;
    for (const sim::PrimitiveId id : frame.label) {
      const sim::ArenaPrimitiveTruth pt = arena.truth(id);
      if (pt.cls != BrickClass::none) ++hits[index_of(pt.cls)];
      people += pt.kind == sim::ArenaPrimitiveTruth::person;
      trees += pt.kind == sim::ArenaPrimitiveTruth::tree;
    }
    cli::JsonLine j;
    j.add("file", std::string(name)).add("points", static_cast<unsigned long>(frame.size()));
    for (std::size_t c = 0; c < kBrickClassCount; ++c) j.add(std::string(to_string(BrickClass(c))) + "_points", hits[c]);
    j.add("person_points", people).add("tree_points", trees);
    std::fprintf(per_frame, "%s\n", j.str().c_str());
  }
  std::fclose(poses);
  std::fclose(per_frame);
  if (image_list) std::fclose(image_list);
  if (rc == 0 && images)
    std::fprintf(stderr, "simulate_arena: %u x %u images, %.2f ms per image (rendering, %.1f ray-primitive tests per pixel), camera.yaml and images.txt\n",
                 image_w, image_h, render_s * 1e3 / double(last - first + 1), render_tests / std::max(1.0, render_pixels));
  if (rc == 0)
    std::fprintf(stderr, "simulate_arena: %lld of %zu frames, POSES.txt, truth.json and truth.jsonl in %s\n", last - first + 1, arena.frame_count(),
                 out.c_str());
  return rc;
}
