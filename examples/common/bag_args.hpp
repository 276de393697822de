#pragma once
// The `--bag BAG [--topic T]` options every data tool takes beside its files, and the opening of
// the bag's sensor stream (io/bag/sensor_stream.hpp) with the errors the tools print.
//
//   std::vector<cli::OptionSpec> opts = {...};
//   cli::add_bag_options(opts, "sensor_msgs/PointCloud2", cli::BagOdometry::unused);
//   cli::Args args(argc, argv, usage, opts);
//   cli::check_bag_args(args, !args.positional().empty());   // --topic needs --bag; not both inputs
//   BagSensorStream bag;
//   if (args.has("--bag") && !cli::open_bag("beacon_locate", args, {MessageKind::point_cloud2}, bag)) return 2;
//   while (bag.next()) { ... }
//   if (!cli::bag_finished("beacon_locate", bag)) return 2;
//
// A bag is a ROS 1 `.bag`, a ROS 2 bag folder (metadata.yaml + .db3 files) or a bare `.db3`, or an
// MCAP file. The sensor topic defaults to the only topic of the needed type; the odometry (when
// the tool uses it) to the moving edge of /tf above the sensor frame, else the only
// nav_msgs/Odometry topic — the defaults of BagStreamOptions. Errors name the bag and list its
// topics, so a user sees what to pass to --topic.
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "common/cli.hpp"
#include "common/json_writer.hpp"
#include "lidarloc/core/rigid3.hpp"
#include "lidarloc/io/bag/sensor_stream.hpp"

namespace lidarloc::cli {

/// A bag time (ns) as JSON seconds with all nine digits of the nanoseconds (a double's 10
/// significant digits would round an epoch stamp to the second).
inline std::string json_seconds(std::int64_t ns) {
  char buf[48];
  const bool neg = ns < 0;
  const std::uint64_t a = neg ? std::uint64_t(-(ns + 1)) + 1 : std::uint64_t(ns);
  std::snprintf(buf, sizeof buf, "%s%" PRIu64 ".%09" PRIu64, neg ? "-" : "", a / 1000000000u, a % 1000000000u);
  return buf;
}

/// Whether a tool reads poses from the bag (then --odom-topic, --odom-frame, --base-frame exist).
enum class BagOdometry { unused, used };

inline void add_bag_options(std::vector<OptionSpec>& specs, const std::string& topic_what, BagOdometry odometry) {
  specs.push_back({"--bag", "BAG", "read a recording: ROS 1 .bag, ROS 2 bag folder or .db3, or .mcap"});
  specs.push_back({"--topic", "T", "with --bag: the " + topic_what + " topic (default: the only one)"});
  if (odometry == BagOdometry::unused) return;
  specs.push_back({"--odom-topic", "T",
                   "with --bag: nav_msgs/Odometry topic for the poses (default: /tf, else the only one; none = no odometry)"});
  specs.push_back({"--odom-frame", "F", "with --bag: odometry frame (default: the parent of /tf's moving edge)"});
  specs.push_back({"--base-frame", "F", "with --bag: robot base frame (default: the child of /tf's moving edge)"});
}

/// Records an error in `args` when a bag option is given without --bag, or --bag together with
/// the tool's file input (`has_files`; `files_what` names it in the message).
inline void check_bag_args(Args& args, bool has_files, const std::string& files_what = "input files") {
  if (args.has("--bag")) {
    if (args.get_string("--bag").empty()) args.set_error("--bag needs a path");
    if (has_files) args.set_error("--bag and " + files_what + " exclude each other");
    return;
  }
  for (const char* o : {"--topic", "--odom-topic", "--odom-frame", "--base-frame"})
    if (args.has(o)) args.set_error(std::string(o) + " needs --bag");
}

inline BagStreamOptions bag_stream_options(const Args& args) {
  BagStreamOptions o;
  o.topic = args.get_string("--topic");
  o.odom_topic = args.get_string("--odom-topic");
  o.odom_frame = args.get_string("--odom-frame");
  o.base_frame = args.get_string("--base-frame");
  return o;
}

/// Opens --bag on a topic of the `accepted` kinds; false after printing `tool: why` on stderr
/// (a missing bag, no topic of the type, several to choose from, an unknown --topic).
inline bool open_bag(const char* tool, const Args& args, const std::vector<MessageKind>& accepted, BagSensorStream& s) {
  const Status st = s.open(args.get_string("--bag"), accepted, bag_stream_options(args));
  if (st.ok()) return true;
  std::fprintf(stderr, "%s: %s\n", tool, st.message().c_str());
  return false;
}

/// The keys that identify a bag message in a tool's line: "file" (the bag), "topic", "message"
/// (index from 0), "stamp" (s, the header stamp).
inline JsonLine& add_bag_message(JsonLine& j, const BagSensorStream& s) {
  return j.add("file", s.reader().path()).add("topic", s.topic().name).add("message", static_cast<unsigned long>(s.index()))
      .add_raw("stamp", json_seconds(s.stamp_ns()));
}

/// The planar poses a 2D tool needs at the current message: the odometry T_odom_base and the
/// sensor mount T_base_sensor (x, y, yaw of the 3D transforms), each when the bag has it there.
struct BagPlanarPoses {
  bool has_odom = false;
  Pose2d odom;
  bool has_mount = false;
  Pose2d mount;
};

inline BagPlanarPoses planar_poses(const BagSensorStream& s) {
  BagPlanarPoses p;
  const TfLookup odom = s.odom_pose(), mount = s.sensor_mount();
  p.has_odom = odom.ok();
  if (p.has_odom) p.odom = to_pose2(odom.transform);
  p.has_mount = mount.ok();
  if (p.has_mount) p.mount = to_pose2(mount.transform);
  return p;
}

/// After the `while (s.next())` loop: false after printing `tool: why` when the stream stopped on
/// an error (a truncated bag, a message that does not decode) rather than at its end.
inline bool bag_finished(const char* tool, const BagSensorStream& s) {
  if (s.status().ok()) return true;
  std::fflush(stdout);
  std::fprintf(stderr, "%s: %s\n", tool, s.status().message().c_str());
  return false;
}

}  // namespace lidarloc::cli
