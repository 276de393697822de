// beacon_locate — the sensor's 2D pose in the reflective beacon's frame, per PCD frame
// (docs/tools.md).
//
//   beacon_locate [--stripe-width W] [--stripe-height H] [--gap S] [--design-range R]
//                 [--min-intensity I] [--range-accuracy A] [--paper-pose] [--truth TRUTH.jsonl]
//                 [--diagnostics] [--table] (FILE.pcd... | --bag BAG [--topic T])
//
// Prints one JSON line per file: {"file", "found": true, "x", "y", "yaw", "ms", ...} or
// {"file", "found": false, "reason", "ms"}. Pose: the sensor in the beacon frame (origin at the
// beacon centre, x_b = face normal toward the viewer, z_b up, y_b = z_b × x_b), metres and
// radians; "ms" = pipeline time, file I/O excluded. Extra keys: "covariance" (x, y, yaw 3×3,
// row-major), stripe point counts, "pose_method" (the method that answered: "refined", or "paper"
// when asked for or when the refined pose could not be computed), and with --truth the truth and errors (the truth file is
// simulate_beacon's truth.jsonl, matched by file name). A file that cannot be read gives
// found=false with the reader's error as reason. --table prints an aligned human-readable table
// instead of JSON (the README demo). Exit code 0 unless the arguments are bad (2).
// A file whose intensities are all integers in [0, 255] (a VLP-16's reflectivity, the
// simulator's) is detected on the sensor's one-byte layout (Vlp16Frame: the same detections,
// a 4× smaller intensity stream); any other on the float cloud as read.
// --bag reads the frames from a recording instead: one line per message of a sensor_msgs/PointCloud2
// topic (the cloud as recorded) or of a velodyne_msgs/VelodyneScan topic (the message's packets
// decoded into one rotation, Vlp16FrameAssembler), with "file" = the bag and "topic", "message"
// (index from 0), "stamp" (s) added. A bag that cannot be read, or whose topic is missing or
// ambiguous, is bad input (exit 2).
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "common/bag_args.hpp"
#include "common/beacon_args.hpp"
#include "common/cli.hpp"
#include "common/json_writer.hpp"
#include "lidarloc/beacon/detector.hpp"
#include "lidarloc/io/pcd.hpp"
#include "lidarloc/io/vlp16_packet.hpp"
#include "lidarloc/io/vlp16_scan_assembler.hpp"
#include "lidarloc/io/vlp16_frame.hpp"

using namespace lidarloc;

namespace {

double steady_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string base_name(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

struct Truth {
  bool has_beacon = false;
  double x = 0, y = 0, yaw = 0;
};

bool load_truth(const std::string& path, std::map<std::string, Truth>& out, std::string& error) {
  std::ifstream in(path);
  if (!in) {
    error = "cannot open " + path;
    return false;
  }
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.empty()) continue;
    try {
      const auto j = nlohmann::json::parse(line);
      Truth t;
      t.has_beacon = j.at("has_beacon").get<bool>();
      t.x = j.at("x").get<double>();
      t.y = j.at("y").get<double>();
      t.yaw = j.at("yaw").get<double>();
      out[base_name(j.at("file").get<std::string>())] = t;
    } catch (const std::exception& e) {
      error = path + ":" + std::to_string(n) + ": " + e.what();
      return false;
    }
  }
  return true;
}

std::string covariance_json(const Eigen::Matrix3d& c) {
  std::string s = "[";
  for (int i = 0; i < 9; ++i) {
    if (i) s += ", ";
    cli::append_json_number(s, c(i / 3, i % 3));
  }
  return s + "]";
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<cli::OptionSpec> opts = cli::beacon_geometry_options();
  opts.push_back({"--min-intensity", "I", "keep returns with intensity >= I (default 101)"});
  opts.push_back({"--range-accuracy", "A", "sensor range accuracy (m, default 0.03)"});
  opts.push_back({"--paper-pose", "", "use the paper's pose equations (11)-(19) instead of the refined pose"});
  opts.push_back({"--truth", "FILE", "simulate_beacon truth.jsonl: add truth and errors to each line"});
  opts.push_back({"--diagnostics", "", "add per-stage counts and the rejecting test to each line"});
  opts.push_back({"--table", "", "print a human-readable table instead of JSON Lines"});
  cli::add_bag_options(opts, "sensor_msgs/PointCloud2 or velodyne_msgs/VelodyneScan", cli::BagOdometry::unused);
  cli::Args args(argc, argv, "beacon_locate [options] (FILE.pcd... | --bag BAG [--topic T])", opts);
  if (!args.ok()) return args.fail();
  BeaconDetectorParams p;
  p.geometry = cli::beacon_geometry_from(args);
  p.min_intensity = float(args.get_double("--min-intensity", 101.0));
  p.range_accuracy_m = args.get_double("--range-accuracy", p.range_accuracy_m);
  if (args.has("--paper-pose")) p.pose_method = BeaconPoseMethod::paper;
  if (!args.ok()) return args.fail();
  const bool from_bag = args.has("--bag");
  cli::check_bag_args(args, !args.positional().empty());
  if (!from_bag && args.positional().empty()) args.set_error("no input files");
  if (from_bag && args.has("--truth")) args.set_error("--truth matches files by name: not with --bag");
  if (const char* why = p.invalid_reason()) args.set_error(why);
  std::map<std::string, Truth> truth;
  std::string truth_error;
  if (args.has("--truth") && !load_truth(args.get_string("--truth"), truth, truth_error)) args.set_error(truth_error);
  if (!args.ok()) return args.fail();
  const bool diagnostics = args.has("--diagnostics");
  const bool table = args.has("--table");
  if (table)
    std::printf("%-16s %-5s %8s %8s %8s | %8s %8s %8s | %8s %8s %7s\n", "file", "found", "x [m]", "y [m]",
                "yaw[deg]", "true x", "true y", "true yaw", "err [m]", "err[deg]", "ms");

  BeaconDetector detector(p);
  PcdReader reader;
  PointCloudf cloud;
  Vlp16Frame frame;  // the one-byte reflectivity layout, when the file's intensities fit it
  int found = 0, with_truth = 0, with_beacon = 0, false_positives = 0;
  double err_sum = 0;
  // Detects on one frame and prints its line (`j` holds the frame's identification keys).
  auto locate = [&](cli::JsonLine& j, const PointView& view, const std::string& name) {
    const double t0 = steady_seconds();
    const BeaconDetection d = detector.detect(view);
    const double ms = (steady_seconds() - t0) * 1e3;
    j.add("found", d.ok());
    if (d.ok()) {
      ++found;
      j.add("x", d.pose.x).add("y", d.pose.y).add("yaw", d.pose.yaw).add("ms", ms);
      j.add_raw("covariance", covariance_json(d.covariance));
      j.add("left_points", static_cast<unsigned>(d.left.raw_point_count ? d.left.raw_point_count : d.left.voxel_count));
      j.add("right_points", static_cast<unsigned>(d.right.raw_point_count ? d.right.raw_point_count : d.right.voxel_count));
      j.add("pose_method", to_string(d.pose_method_used));
    } else {
      std::string reason = std::string(to_string(d.status)) + ": " + d.reason;
      if (d.status == BeaconStatus::pair_rejected)
        reason += std::string(" (best pair failed the ") + to_string(d.pair.failed_test) + " test)";
      j.add("reason", reason).add("ms", ms);
    }
    if (diagnostics) {
      j.add("points", static_cast<unsigned long>(d.input_points))
          .add("reflective", static_cast<unsigned long>(d.reflective_points))
          .add("voxels", static_cast<unsigned long>(d.voxels))
          .add("clusters", static_cast<unsigned long>(d.clusters))
          .add("stripe_clusters", static_cast<unsigned long>(d.stripe_clusters))
          .add("pairs_tested", static_cast<unsigned long>(d.pairs_tested))
          .add("pairs_passed", static_cast<unsigned long>(d.pairs_passed));
    }
    const auto it = truth.find(name);
    if (it != truth.end()) {
      ++with_truth;
      const Truth& t = it->second;
      j.add("truth_has_beacon", t.has_beacon);
      if (t.has_beacon) {
        ++with_beacon;
        j.add("truth_x", t.x).add("truth_y", t.y).add("truth_yaw", t.yaw);
        if (d.ok()) {
          const double e = std::hypot(d.pose.x - t.x, d.pose.y - t.y);
          err_sum += e;
          j.add("error_m", e).add("error_yaw_deg", rad_to_deg(angle_diff(d.pose.yaw, t.yaw)));
        }
      } else if (d.ok()) {
        ++false_positives;
      }
    }
    if (!table) {
      std::puts(j.str().c_str());
      return;
    }
    std::printf("%-16s %-5s ", name.c_str(), d.ok() ? "yes" : "no");
    if (d.ok()) std::printf("%8.3f %8.3f %8.2f | ", d.pose.x, d.pose.y, rad_to_deg(d.pose.yaw));
    else std::printf("%8s %8s %8s | ", "-", "-", "-");
    if (it != truth.end() && it->second.has_beacon)
      std::printf("%8.3f %8.3f %8.2f | ", it->second.x, it->second.y, rad_to_deg(it->second.yaw));
    else std::printf("%8s %8s %8s | ", it != truth.end() ? "(none)" : "-", "-", "-");
    if (d.ok() && it != truth.end() && it->second.has_beacon)
      std::printf("%8.3f %8.2f %7.3f\n", std::hypot(d.pose.x - it->second.x, d.pose.y - it->second.y),
                  rad_to_deg(angle_diff(d.pose.yaw, it->second.yaw)), ms);
    else
      std::printf("%8s %8s %7.3f  %s\n", "-", "-", ms, d.ok() ? "" : to_string(d.status));
  };

  if (from_bag) {
    BagSensorStream bag;
    if (!cli::open_bag("beacon_locate", args, {MessageKind::point_cloud2, MessageKind::velodyne_scan}, bag)) return 2;
    Vlp16ScanParams vp;
    vp.cut = Vlp16ScanCut::manual;  // one message = one driver scan
    Vlp16FrameAssembler assembler(vp);
    while (bag.next()) {
      cli::JsonLine j;
      cli::add_bag_message(j, bag);
      const std::string name = bag.topic().name + "#" + std::to_string(bag.index());
      if (bag.kind() == MessageKind::velodyne_scan) {
        const auto& packets = bag.velodyne_scan().packets;
        for (const VelodynePacketRef& pk : packets) assembler.add_packet(pk.data, velodyne_packet_bytes, frame);
        if (!assembler.finish_scan(frame)) {
          assembler.reset();
          j.add("found", false).add("reason", "no points in the message's " + std::to_string(packets.size()) + " packets").add("ms", 0.0);
          std::puts(j.str().c_str());
          continue;
        }
        locate(j, frame.view(), name);
        continue;
      }
      const Result<PointView> view = bag.cloud_view();
      if (!view.ok()) {
        j.add("found", false).add("reason", "cannot read the message: " + view.status().message()).add("ms", 0.0);
        std::puts(j.str().c_str());
        continue;
      }
      // (as for files: the layout conversion is part of loading, outside the timed pipeline)
      locate(j, frame.assign(view.value()).ok() ? frame.view() : view.value(), name);
    }
    if (!cli::bag_finished("beacon_locate", bag)) return 2;
  }
  for (const std::string& file : args.positional()) {
    cli::JsonLine j;
    j.add("file", file);
    const Status read = reader.read(file, cloud);
    if (!read.ok()) {
      j.add("found", false).add("reason", "cannot read the file: " + read.message()).add("ms", 0.0);
      std::puts(j.str().c_str());
      continue;
    }
    // (the layout conversion is part of loading, outside the timed pipeline)
    locate(j, frame.assign(cloud.view()).ok() ? frame.view() : cloud.view(), base_name(file));
  }
  std::fflush(stdout);
  if (with_truth > 0) {
    const int true_found = found - false_positives;
    std::fprintf(stderr,
                 "beacon_locate: %d frames with truth, %d with a beacon: found %d (%.1f %%), mean error %.4f m, "
                 "%d false positives\n",
                 with_truth, with_beacon, true_found, with_beacon ? 100.0 * true_found / with_beacon : 0.0,
                 true_found ? err_sum / true_found : 0.0, false_positives);
  }
  return 0;
}
