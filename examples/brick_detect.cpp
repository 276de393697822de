// brick_detect — the brick pipeline (bricks/pipeline.hpp) over a sequence of LiDAR frames.
//
//   brick_detect --poses POSES.txt [--arena MINX,MAXX,MINY,MAXY] [--sensor-height H] [--pile-gap G]
//                [--no-ransac] [--no-em] [--camera CAMERA_FILE --images IMAGES.txt] FILE.pcd...
//   brick_detect --bag BAG [--topic T] [--odom-topic T] [--odom-frame F] [--base-frame F] [options]
//
// --pile-gap G: the gap between neighbouring piles' ends that the pattern model assumes (m,
// default 0.5: k_pile of Table 4.1; simulate_arena --pile-gap writes its own into truth.json).
//
// POSES.txt: one line per frame, `file x y z roll pitch yaw` (the sensor in the map frame; m,
// rad); a frame is matched by its path as given, else by its file name. Blank lines and lines
// starting with # are skipped. Frames are processed in the order given (the symbolic map
// accumulates). Prints one JSON line per frame:
//   {"file", "frame", "ms" (pipeline, excluding file I/O), "points", "ground_points",
//    "segments": {"red": [[x1, y1, z1, x2, y2, z2], …], "green", "blue", "orange", "wall"} (map frame),
//    "piles": [{"colour", "x", "y", "members"}],
//    "pattern": {"x", "y", "phi", "confidence", "source": "ransac"|"em"} or null,
//    "pattern_em": … or null, "wall": {"x", "y", "phi", "confidence", "source": "em"} or null
//    (the UAV wall's pattern, wall_segments_pattern_frame()), "ransac": status, "map_objects"}
// A frame that cannot be read or has no pose: {"file", "error"}; the exit code is then 1.
//
// Colour (paper 002 §3.6; bricks/colour_segments.hpp), only with both --camera and --images:
// CAMERA_FILE is flange_locate's calibration format (flange/calibration.hpp: fx fy cx cy width
// height k1 k2 p1 p2 [k3] R t, flange_* keys present but unused; simulate_arena --images writes
// one), IMAGES.txt one line per frame `pcd_file image_file` (PGM/PPM; a relative image path is
// relative to IMAGES.txt's folder; the frame matched like POSES.txt; blank and # lines skipped).
// Each frame's line then also has "colour": true when the colour path ran, else false with
// "colour_reason" (no image listed, the image cannot be read, another size than the camera's) —
// the frame is then processed LiDAR-only; "coloured_points". Without the two flags the output is
// exactly the LiDAR-only contract above.
//
// --bag reads the frames from a recording instead of the PCD files and POSES.txt: the messages
// of a sensor_msgs/PointCloud2 topic in time order, each with the sensor pose T_odom_base ·
// T_base_sensor at its stamp (odometry from /tf or a nav_msgs/Odometry topic, the mount from the
// transforms; the odometry frame is the map frame). Lines get "file" = the bag and "topic",
// "message" (index from 0), "stamp" (s); a message without a pose gives {"file", "topic",
// "message", "stamp", "error"} and exit code 1. A bag that cannot be read, or whose topic is
// missing or ambiguous, stops the tool (exit 2). Colour needs files (images are matched by name).
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "common/bag_args.hpp"
#include "common/cli.hpp"
#include "common/data_lines.hpp"
#include "common/json_writer.hpp"
#include "lidarloc/bricks/pipeline.hpp"
#include "lidarloc/flange/calibration.hpp"
#include "lidarloc/io/pcd.hpp"
#include "lidarloc/io/pnm.hpp"

using namespace lidarloc;

namespace {

double steady_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
std::string base_name(const std::string& path) {
  const auto s = path.find_last_of('/');
  return s == std::string::npos ? path : path.substr(s + 1);
}

/// Reads POSES.txt; false with "file:line: cause" on the first malformed line.
bool load_poses(const std::string& path, std::map<std::string, Rigid3d>& out, std::string& error) {
  return cli::read_data_lines(path, "poses", error, [&](const std::string& line, std::string& cause) {
    std::istringstream ss(line);
    std::string file;
    double v[6];
    ss >> file;
    for (double& x : v) ss >> x;
    if (ss.fail()) {
      cause = "expected `file x y z roll pitch yaw`";
      return false;
    }
    bool finite = true;
    for (const double x : v) finite = finite && std::isfinite(x);
    if (!finite) {
      cause = "non-finite pose";
      return false;
    }
    const Rigid3d T = rigid_from_xyz_rpy<double>(v[0], v[1], v[2], v[3], v[4], v[5]);
    out[file] = T;
    out.emplace(base_name(file), T);
    return true;
  });
}

/// Reads IMAGES.txt (`pcd_file image_file` per line); false with "file:line: cause".
bool load_images(const std::string& path, std::map<std::string, std::string>& out, std::string& error) {
  const auto slash = path.find_last_of('/');
  const std::string folder = slash == std::string::npos ? "" : path.substr(0, slash + 1);
  return cli::read_data_lines(path, "images", error, [&](const std::string& line, std::string& cause) {
    std::istringstream ss(line);
    std::string pcd, image, extra;
    ss >> pcd >> image >> extra;
    if (image.empty() || !extra.empty()) {
      cause = "expected `pcd_file image_file`";
      return false;
    }
    const std::string full = image[0] == '/' ? image : folder + image;
    out[pcd] = full;
    out.emplace(base_name(pcd), full);
    return true;
  });
}

std::string pattern_json(const BrickPatternEstimate& e) {
  if (!e.valid()) return "null";
  cli::JsonLine j;
  j.add("x", e.T_map_pattern.x)
      .add("y", e.T_map_pattern.y)
      .add("phi", e.T_map_pattern.yaw)
      .add("confidence", e.confidence)
      .add("source", to_string(e.source))
      .add("frame", static_cast<unsigned>(e.frame));
  return j.str();
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<cli::OptionSpec> opts = {
      {"--poses", "POSES.txt", "per frame: file x y z roll pitch yaw (sensor in the map frame)"},
      {"--arena", "MINX,MAXX,MINY,MAXY", "arena bounds in the map frame (m, default -30,30,-20,20)"},
      {"--sensor-height", "H", "sensor above the ground under the robot (m, default 0.45)"},
      {"--pile-gap", "G", "gap between neighbouring piles' ends in the pattern model (m, default 0.5: k_pile of Table 4.1)"},
      {"--no-ransac", "", "skip the RANSAC brick fit"},
      {"--no-em", "", "skip the EM pattern fit"},
      {"--camera", "CAMERA_FILE", "camera intrinsics + LiDAR->camera extrinsics (flange_locate's calibration format)"},
      {"--images", "IMAGES.txt", "per frame: pcd_file image_file (PGM/PPM); with --camera: the colour path"}};
  cli::add_bag_options(opts, "sensor_msgs/PointCloud2", cli::BagOdometry::used);
  cli::Args args(argc, argv, "brick_detect (--poses POSES.txt FILE.pcd... | --bag BAG [--topic T]) [options]", opts);
  if (!args.ok()) return args.fail();
  const bool from_bag = args.has("--bag");
  double bounds[4] = {-30, 30, -20, 20};
  if (args.has("--arena")) {
    const std::string a = args.get_string("--arena");
    if (std::sscanf(a.c_str(), "%lf,%lf,%lf,%lf", &bounds[0], &bounds[1], &bounds[2], &bounds[3]) != 4)
      args.set_error("--arena needs MINX,MAXX,MINY,MAXY");
  }
  BrickPipelineParams p = BrickPipelineParams::with_arena(bounds[0], bounds[1], bounds[2], bounds[3]);
  p.ground.sensor_height_m = args.get_double("--sensor-height", p.ground.sensor_height_m);
  p.pile_gap_m = args.get_double("--pile-gap", p.pile_gap_m);
  p.run_ransac = !args.has("--no-ransac");
  p.run_pattern_em = !args.has("--no-em");
  cli::check_bag_args(args, args.has("--poses") || !args.positional().empty(), "--poses/FILE.pcd");
  if (from_bag && (args.has("--camera") || args.has("--images")))
    args.set_error("--camera/--images match images to files by name: not with --bag");
  if (!from_bag && !args.has("--poses")) args.set_error("--poses POSES.txt is required (or --bag BAG)");
  if (!from_bag && args.positional().empty()) args.set_error("no input files");
  if (Status s = validate(p); !s.ok()) args.set_error(s.message());
  std::map<std::string, Rigid3d> poses;
  std::string pose_error;
  if (args.ok() && !from_bag && !load_poses(args.get_string("--poses"), poses, pose_error)) args.set_error(pose_error);
  const bool colour = args.has("--camera") || args.has("--images");
  std::map<std::string, std::string> images;
  FlangeCalibration calib;
  if (args.ok() && colour) {
    if (!args.has("--camera") || !args.has("--images")) {
      args.set_error("--camera and --images go together");
    } else {
      const Result<FlangeCalibration> c = read_flange_calibration(args.get_string("--camera"));
      std::string image_error;
      if (!c.ok())
        args.set_error(c.status().message());
      else
        calib = c.value();
      if (args.ok() && !load_images(args.get_string("--images"), images, image_error)) args.set_error(image_error);
    }
  }
  if (!args.ok()) return args.fail();

  BrickPipeline<float> pipe(p);
  if (colour) {
    if (Status s = pipe.set_camera(calib.camera, calib.T_cam_lidar); !s.ok()) {
      std::fprintf(stderr, "brick_detect: %s: %s\n", args.get_string("--camera").c_str(), s.message().c_str());
      return 2;
    }
  }
  Image image;
  std::string colour_reason;
  PcdReader reader;
  PointCloudf cloud;
  int rc = 0;
  // Runs the pipeline on one frame and prints its line (`j` holds the frame's identification keys).
  auto process = [&](cli::JsonLine& j, const PointView& view, const Rigid3d& T_map_sensor, const Image* frame_image) {
    const double t0 = steady_seconds();
    const BrickFrameResult r = pipe.process(view, T_map_sensor, frame_image);
    const double ms = (steady_seconds() - t0) * 1e3;
    j.add("frame", static_cast<unsigned>(r.frame)).add("ms", ms);
    j.add("points", static_cast<unsigned long>(r.points)).add("ground_points", static_cast<unsigned long>(r.ground_points));
    if (!r.ok()) j.add("status", to_string(r.status)).add("reason", r.reason);
    std::string segs = "{";
    for (std::size_t c = 0; c < kBrickClassCount; ++c) {
      segs += (c ? ", \"" : "\"") + std::string(to_string(BrickClass(c))) + "\": [";
      bool first = true;
      for (const BrickSegment& s : pipe.segments()) {
        if (index_of(s.cls) != c) continue;
        segs += first ? "[" : ", [";
        first = false;
        const double v[6] = {s.a.x(), s.a.y(), s.a.z(), s.b.x(), s.b.y(), s.b.z()};
        for (int k = 0; k < 6; ++k) {
          if (k) segs += ", ";
          cli::append_json_number(segs, v[k]);
        }
        segs += "]";
      }
      segs += "]";
    }
    segs += "}";
    j.add_raw("segments", segs);
    std::string piles = "[";
    for (std::size_t k = 0; k < pipe.piles().size(); ++k) {
      const BrickPile& q = pipe.piles()[k];
      cli::JsonLine pj;
      pj.add("colour", to_string(q.colour)).add("x", q.center.x()).add("y", q.center.y()).add("members", q.members);
      piles += (k ? ", " : "") + pj.str();
    }
    piles += "]";
    j.add_raw("piles", piles);
    j.add_raw("pattern", pattern_json(r.pattern));
    j.add_raw("pattern_em", pattern_json(r.pattern_em));
    j.add_raw("wall", pattern_json(r.wall));
    j.add("ransac", r.ransac == PatternRansacStatus::ok ? "found" : to_string(r.ransac));  // the contract's word
    j.add("map_objects", static_cast<unsigned long>(r.map_objects));
    if (colour) {
      j.add("colour", r.colour_used);
      if (!r.colour_used) j.add("colour_reason", frame_image ? std::string(r.colour_reason) : colour_reason);
      j.add("coloured_points", static_cast<unsigned long>(r.coloured_points));
    }
    std::puts(j.str().c_str());
  };

  if (from_bag) {
    BagSensorStream bag;
    if (!cli::open_bag("brick_detect", args, {MessageKind::point_cloud2}, bag)) return 2;
    while (bag.next()) {
      cli::JsonLine j;
      cli::add_bag_message(j, bag);
      const TfLookup odom = bag.odom_pose(), mount = bag.sensor_mount();
      std::string error;
      if (!bag.has_odometry()) error = "no odometry in the bag (name it with --odom-topic or --odom-frame/--base-frame)";
      else if (!odom.ok()) error = "no pose " + bag.odom_frame() + " -> " + bag.base_frame() + " at this stamp: " + odom.reason();
      else if (!mount.ok()) error = "no transform " + bag.base_frame() + " -> " + bag.frame_id() + " at this stamp: " + mount.reason();
      if (error.empty()) {
        const Result<PointView> view = bag.cloud_view();
        if (view.ok()) {
          process(j, view.value(), odom.transform * mount.transform, nullptr);
          continue;
        }
        error = "cannot read the message: " + view.status().message();
      }
      j.add("error", error);
      std::puts(j.str().c_str());
      rc = 1;
    }
    if (!cli::bag_finished("brick_detect", bag)) return 2;
  }
  for (const std::string& file : args.positional()) {
    cli::JsonLine j;
    j.add("file", file);
    auto it = poses.find(file);
    if (it == poses.end()) it = poses.find(base_name(file));
    if (it == poses.end()) {
      j.add("error", "no pose for this file in " + args.get_string("--poses"));
      std::puts(j.str().c_str());
      rc = 1;
      continue;
    }
    const Status read = reader.read(file, cloud);
    if (!read.ok()) {
      j.add("error", "cannot read the file: " + read.message());
      std::puts(j.str().c_str());
      rc = 1;
      continue;
    }
    const Image* frame_image = nullptr;
    if (colour) {
      auto im = images.find(file);
      if (im == images.end()) im = images.find(base_name(file));
      if (im == images.end()) {
        colour_reason = "no image listed for this file in " + args.get_string("--images");
      } else if (const Status s = read_pnm(im->second, image); !s.ok()) {
        colour_reason = "cannot read the image: " + s.message();
      } else {
        frame_image = &image;
      }
    }
    process(j, cloud.view(), it->second, frame_image);
  }
  return rc;
}
