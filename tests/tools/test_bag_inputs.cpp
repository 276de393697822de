// The data tools on `--bag BAG [--topic T]` (issue 19), through their command-line contracts: on
// a recording they answer as on the files extracted from it (lidar_check on the real nebula
// VLP-16 bag; beacon_locate and brick_detect on bags written here from simulated frames;
// scan_match on a bag written from an Intel log excerpt; relocalize --track on the start of the
// real lgfloor2.bag, copied message by message),
// and a missing bag, a bag without a topic of the needed type, an ambiguous topic choice, or a
// bag option without --bag are bad input (exit 2) with a message that says what to do.
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <lidarloc/core/rigid3.hpp>
#include <lidarloc/io/bag/bag_reader.hpp>
#include <lidarloc/io/carmen.hpp>
#include <lidarloc/io/pcd.hpp>

#include "support/ros1_bag_writer.hpp"
#include "support/run_tool.hpp"
#include "support/temp_dir.hpp"
#include "support/test_data.hpp"

using namespace lidarloc;
using test::run_tool;

namespace {

std::string q(const std::string& s) { return "'" + s + "'"; }
std::string fixture(const std::string& name) { return test::source_dir() + "/tests/bag/data/" + name; }

/// The keys that name the input (and the time), which differ between a bag and its files.
void erase_input_keys(nlohmann::json& j) {
  for (const char* k : {"file", "ms", "topic", "message", "stamp"}) j.erase(k);
}

/// Equal JSON values, numbers within `tol` (relative to max(1, |a|)).
bool json_near(const nlohmann::json& a, const nlohmann::json& b, double tol) {
  if (a.is_number() && b.is_number())
    return std::abs(a.get<double>() - b.get<double>()) <= tol * std::max(1.0, std::abs(a.get<double>()));
  if (a.type() != b.type() || a.size() != b.size()) return false;
  if (a.is_object()) {
    for (auto it = a.begin(); it != a.end(); ++it)
      if (!b.contains(it.key()) || !json_near(it.value(), b[it.key()], tol)) return false;
    return true;
  }
  if (a.is_array()) {
    for (std::size_t i = 0; i < a.size(); ++i)
      if (!json_near(a[i], b[i], tol)) return false;
    return true;
  }
  return a == b;
}

std::vector<nlohmann::json> json_lines(const std::string& out) {
  std::vector<nlohmann::json> v;
  for (const std::string& l : test::lines_of(out)) v.push_back(nlohmann::json::parse(l));
  return v;
}

std::string frame_name(int k) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%04d.pcd", k);
  return name;
}

constexpr std::int64_t kT0 = 1700000000LL * 1000000000LL;  // an epoch stamp: the 9 decimals matter
std::int64_t stamp_of(int k) { return kT0 + std::int64_t(k) * 100000000; }

}  // namespace

TEST_CASE("lidar_check --bag on the nebula VLP-16 bag equals lidar_check --packets on the extracted packets",
          "[tools][bag][data]") {
  LIDARLOC_REQUIRE_TOOL("lidar_check");
  LIDARLOC_REQUIRE_DATA(meta, "nebula-vlp16/1673400471837873222/metadata.yaml");
  LIDARLOC_REQUIRE_DATA(bin, "nebula-vlp16/vlp16_packets.bin");
  LIDARLOC_REQUIRE_DATA(txt, "nebula-vlp16/vlp16_packets.txt");
  if (!bag_features().sqlite3) {
    WARN("skipped: built without sqlite3");
    return;
  }
  const std::string bag = meta.substr(0, meta.rfind('/'));
  for (const char* extra : {"", " --expected-hz 20"}) {
    const auto from_bag = run_tool("lidar_check", "--bag " + q(bag) + extra);
    const auto from_files = run_tool("lidar_check", "--packets " + q(bin) + " --scan-index " + q(txt) + extra);
    CHECK(from_bag.exit_code == from_files.exit_code);
    auto a = nlohmann::json::parse(from_bag.out), b = nlohmann::json::parse(from_files.out);
    CHECK(a["file"] == bag);
    CHECK(a["topic"] == "/velodyne_packets");
    CHECK(a["scan_source"] == "scan_index");
    for (auto* j : {&a, &b})
      for (const char* k : {"file", "topic"}) j->erase(k);
    CHECK(a == b);
    CHECK(a["packets"] == 603);
  }
  // The same through the bare .db3 and with the topic named.
  const auto db3 = run_tool("lidar_check", "--bag " + q(bag + "/1673400471837873222_0.db3") + " --topic /velodyne_packets");
  CHECK(db3.exit_code == 0);
  CHECK(nlohmann::json::parse(db3.out)["verdict"] == "pass");
}

TEST_CASE("lidar_check --bag: bad input is exit 2 with the reason", "[tools][bag]") {
  LIDARLOC_REQUIRE_TOOL("lidar_check");
  test::TempDir dir("bag_lidar_check");
  REQUIRE(dir.ok());
  // Two VelodyneScan topics (the choice is ambiguous) and a bag with none.
  const std::string packets(2 * 1206, '\0');
  test::Ros1BagWriter two, none;
  two.add("/front/packets", "velodyne_msgs/VelodyneScan", stamp_of(0), test::ros1_velodyne_scan(stamp_of(0), "front", packets));
  two.add("/rear/packets", "velodyne_msgs/VelodyneScan", stamp_of(1), test::ros1_velodyne_scan(stamp_of(1), "rear", packets));
  none.add("/tf", "tf2_msgs/TFMessage", stamp_of(0), test::ros1_tf(stamp_of(0), "odom", "base_link", Eigen::Isometry3d::Identity()));
  REQUIRE(two.write(dir.file("two.bag")));
  REQUIRE(none.write(dir.file("none.bag")));

  auto r = run_tool("lidar_check", "--bag " + q(dir.file("two.bag")), true);
  CHECK(r.exit_code == 2);
  CHECK(r.out.find("several velodyne_scan topics (/front/packets, /rear/packets): choose one with --topic") != std::string::npos);
  r = run_tool("lidar_check", "--bag " + q(dir.file("none.bag")), true);
  CHECK(r.exit_code == 2);
  CHECK(r.out.find("no velodyne_scan topic (topics: /tf (tf2_msgs/TFMessage))") != std::string::npos);
  r = run_tool("lidar_check", "--bag " + q(dir.file("missing.bag")), true);
  CHECK(r.exit_code == 2);
  CHECK(r.out.find("missing.bag") != std::string::npos);
  r = run_tool("lidar_check", "--bag " + q(fixture("ros1_none.bag")) + " --topic /scan", true);
  CHECK(r.exit_code == 2);
  CHECK(r.out.find("topic /scan is sensor_msgs/LaserScan, not velodyne_scan") != std::string::npos);
  r = run_tool("lidar_check", "--bag " + q(fixture("ros1_v12.bag")), true);
  CHECK(r.exit_code == 2);
  CHECK(r.out.find("unsupported bag version") != std::string::npos);
  CHECK(run_tool("lidar_check", "--bag " + q(dir.file("two.bag")) + " --packets x.bin").exit_code == 2);
  CHECK(run_tool("lidar_check", "--packets x.bin --topic /a").exit_code == 2);
  CHECK(run_tool("lidar_check", "").exit_code == 2);

  // A chosen topic whose packets are all zeros: the check runs and fails, naming the message.
  r = run_tool("lidar_check", "--bag " + q(dir.file("two.bag")) + " --topic /rear/packets", true);
  INFO(r.out);
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("/rear/packets message 0: packet 0") != std::string::npos);
  CHECK(r.out.find("\"malformed_packets\": 2") != std::string::npos);
}

TEST_CASE("beacon_locate --bag on a bag of simulated frames gives the answers it gives on the frames", "[tools][bag][beacon]") {
  LIDARLOC_REQUIRE_TOOL("simulate_beacon");
  LIDARLOC_REQUIRE_TOOL("beacon_locate");
  test::TempDir dir("bag_beacon");
  REQUIRE(dir.ok());
  REQUIRE(run_tool("simulate_beacon", "--seed 5 --count 6 --max-range 6 --out " + q(dir.path())).exit_code == 0);
  test::Ros1BagWriter bag;
  std::string files;
  for (int k = 0; k < 6; ++k) {
    const auto cloud = read_pcd(dir.file(frame_name(k)));
    REQUIRE(cloud.ok());
    bag.add("/velodyne_points", "sensor_msgs/PointCloud2", stamp_of(k) + 5000, test::ros1_point_cloud2(stamp_of(k), "velodyne", *cloud));
    files += " " + q(dir.file(frame_name(k)));
  }
  REQUIRE(bag.write(dir.file("beacon.bag")));
  const auto from_bag = run_tool("beacon_locate", "--diagnostics --bag " + q(dir.file("beacon.bag")));
  const auto from_files = run_tool("beacon_locate", "--diagnostics" + files);
  REQUIRE(from_bag.exit_code == 0);
  REQUIRE(from_files.exit_code == 0);
  auto a = json_lines(from_bag.out), b = json_lines(from_files.out);
  REQUIRE(a.size() == 6);
  REQUIRE(b.size() == 6);
  int found = 0;
  for (int k = 0; k < 6; ++k) {
    CHECK(a[k]["file"] == dir.file("beacon.bag"));
    CHECK(a[k]["topic"] == "/velodyne_points");
    CHECK(a[k]["message"] == k);
    CHECK(a[k]["stamp"].get<double>() == Approx(double(stamp_of(k)) * 1e-9).epsilon(1e-15));
    found += a[k]["found"].get<bool>() ? 1 : 0;
    erase_input_keys(a[k]);
    erase_input_keys(b[k]);
    CHECK(a[k] == b[k]);  // the same cloud, bit for bit: the same answer
  }
  CHECK(found >= 3);
  // The stamp keeps every nanosecond (a double printed with 10 digits would not).
  CHECK(from_bag.out.find("\"stamp\": 1700000000.100000000") != std::string::npos);
  // --table works on a bag too.
  CHECK(run_tool("beacon_locate", "--table --bag " + q(dir.file("beacon.bag"))).exit_code == 0);
}

TEST_CASE("beacon_locate --bag on the nebula VelodyneScan bag: one rotation per message, as nebula's reference cloud",
          "[tools][bag][beacon][data]") {
  LIDARLOC_REQUIRE_TOOL("beacon_locate");
  LIDARLOC_REQUIRE_DATA(meta, "nebula-vlp16/1673400471837873222/metadata.yaml");
  LIDARLOC_REQUIRE_DATA(pcd, "nebula-vlp16/1673400472138016708.pcd");
  if (!bag_features().sqlite3) return;
  const auto from_bag = run_tool("beacon_locate", "--diagnostics --bag " + q(meta.substr(0, meta.rfind('/'))));
  const auto reference = run_tool("beacon_locate", "--diagnostics " + q(pcd));
  REQUIRE(from_bag.exit_code == 0);
  const auto a = json_lines(from_bag.out), b = json_lines(reference.out);
  REQUIRE(a.size() == 4);
  REQUIRE(b.size() == 1);
  // The reference is the last rotation (decoded by nebula with its own azimuth rounding).
  CHECK(a[3]["found"] == b[0]["found"]);
  CHECK(a[3]["reason"] == b[0]["reason"]);
  CHECK(a[3]["reflective"] == b[0]["reflective"]);
  CHECK(std::abs(a[3]["points"].get<double>() - b[0]["points"].get<double>()) < 0.01 * b[0]["points"].get<double>());
  for (const auto& j : a) CHECK(j["found"] == false);  // no beacon in this room
}

TEST_CASE("beacon_locate --bag: bad input is exit 2 with the reason", "[tools][bag][beacon]") {
  LIDARLOC_REQUIRE_TOOL("beacon_locate");
  // /cloud and /depth are both PointCloud2; the MCAP fixture has a PointCloud2 and a VelodyneScan.
  auto r = run_tool("beacon_locate", "--bag " + q(fixture("ros1_none.bag")), true);
  CHECK(r.exit_code == 2);
  CHECK(r.out.find("several point_cloud2 or velodyne_scan topics (/cloud, /depth): choose one with --topic") != std::string::npos);
  if (bag_features().zstd) {
    r = run_tool("beacon_locate", "--bag " + q(fixture("mcap_ros2_zstd.mcap")), true);
    CHECK(r.exit_code == 2);
    CHECK(r.out.find("several point_cloud2 or velodyne_scan topics (") != std::string::npos);
    CHECK(r.out.find("): choose one with --topic") != std::string::npos);
    // Named, each works: clouds without a beacon, and packets that are not VLP-16 packets.
    r = run_tool("beacon_locate", "--bag " + q(fixture("mcap_ros2_zstd.mcap")) + " --topic /cloud");
    CHECK(r.exit_code == 0);
    CHECK(test::lines_of(r.out).size() == 4);
    r = run_tool("beacon_locate", "--bag " + q(fixture("mcap_ros2_zstd.mcap")) + " --topic /velodyne");
    CHECK(r.exit_code == 0);
    CHECK(r.out.find("no points in the message's 3 packets") != std::string::npos);
  }
  r = run_tool("beacon_locate", "--bag " + q(fixture("ros1_none.bag")) + " --topic /odom", true);
  CHECK(r.exit_code == 2);
  CHECK(r.out.find("topic /odom is nav_msgs/Odometry") != std::string::npos);
  r = run_tool("beacon_locate", "--bag " + q(fixture("ros1_none.bag")) + " --topic /nope", true);
  CHECK(r.exit_code == 2);
  CHECK(r.out.find("no topic /nope (topics: ") != std::string::npos);
  CHECK(r.out.find("/cloud (sensor_msgs/PointCloud2)") != std::string::npos);
  r = run_tool("beacon_locate", "--bag /nonexistent/x.bag", true);
  CHECK(r.exit_code == 2);
  CHECK(r.out.find("/nonexistent/x.bag") != std::string::npos);
  CHECK(run_tool("beacon_locate", "--bag " + q(fixture("not_a_bag.db3"))).exit_code == 2);
  CHECK(run_tool("beacon_locate", "--bag " + q(fixture("ros1_none.bag")) + " --topic /cloud x.pcd").exit_code == 2);
  CHECK(run_tool("beacon_locate", "--bag " + q(fixture("ros1_none.bag")) + " --topic /cloud --truth t.jsonl").exit_code == 2);
  CHECK(run_tool("beacon_locate", "--topic /cloud x.pcd").exit_code == 2);
}

TEST_CASE("brick_detect --bag: clouds with the sensor pose from /tf answer as the frames with POSES.txt", "[tools][bag][bricks]") {
  LIDARLOC_REQUIRE_TOOL("simulate_arena");
  LIDARLOC_REQUIRE_TOOL("brick_detect");
  test::TempDir dir("bag_bricks");
  REQUIRE(dir.ok());
  const int first = 14, last = 22;
  REQUIRE(run_tool("simulate_arena", "--seed 1 --frames 200 --first " + std::to_string(first) + " --last " +
                                         std::to_string(last) + " --out " + q(dir.path())).exit_code == 0);
  // The recording: odom -> base_link on /tf at each cloud's stamp, base_link -> velodyne on
  // /tf_static (a mount that is not the identity, so the tool must compose the two).
  const Eigen::Isometry3d mount = rigid_from_xyz_rpy<double>(0.12, -0.03, 0.31, 0.01, -0.02, 0.05);
  test::Ros1BagWriter bag;
  bag.add("/tf_static", "tf2_msgs/TFMessage", stamp_of(0), test::ros1_tf(stamp_of(0), "base_link", "velodyne", mount));
  std::ifstream poses(dir.file("POSES.txt"));
  std::string line, files;
  int k = 0;
  while (std::getline(poses, line)) {
    std::istringstream ss(line);
    std::string file;
    double v[6];
    ss >> file >> v[0] >> v[1] >> v[2] >> v[3] >> v[4] >> v[5];
    REQUIRE(ss);
    const Eigen::Isometry3d T_map_sensor = rigid_from_xyz_rpy<double>(v[0], v[1], v[2], v[3], v[4], v[5]);
    const auto cloud = read_pcd(dir.file(file));
    REQUIRE(cloud.ok());
    bag.add("/tf", "tf2_msgs/TFMessage", stamp_of(k), test::ros1_tf(stamp_of(k), "odom", "base_link", T_map_sensor * mount.inverse()));
    bag.add("/velodyne_points", "sensor_msgs/PointCloud2", stamp_of(k) + 1000, test::ros1_point_cloud2(stamp_of(k), "velodyne", *cloud));
    files += " " + q(dir.file(file));
    ++k;
  }
  REQUIRE(k == last - first + 1);
  REQUIRE(bag.write(dir.file("arena.bag")));
  const auto from_bag = run_tool("brick_detect", "--bag " + q(dir.file("arena.bag")));
  const auto named = run_tool("brick_detect", "--bag " + q(dir.file("arena.bag")) +
                                                  " --topic /velodyne_points --odom-frame odom --base-frame base_link");
  const auto from_files = run_tool("brick_detect", "--poses " + q(dir.file("POSES.txt")) + files);
  REQUIRE(from_bag.exit_code == 0);
  REQUIRE(from_files.exit_code == 0);
  auto a = json_lines(from_bag.out), b = json_lines(from_files.out), c = json_lines(named.out);
  REQUIRE(a.size() == b.size());
  REQUIRE(c.size() == a.size());
  bool pattern = false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    CHECK(a[i]["message"] == i);
    for (auto* j : {&a[i], &b[i], &c[i]}) erase_input_keys(*j);
    CHECK(c[i] == a[i]);  // the frames named as the defaults chose them
    // The pose went through a quaternion and a composition: equal to rounding.
    INFO("frame " << i << "\nbag:   " << a[i].dump() << "\nfiles: " << b[i].dump());
    CHECK(json_near(a[i], b[i], 1e-6));
    pattern = pattern || !b[i]["pattern"].is_null() || !b[i]["piles"].empty();
  }
  CHECK(pattern);  // the comparison covers detections, not only empty frames
}

TEST_CASE("brick_detect --bag: bad input and frames without a pose", "[tools][bag][bricks]") {
  LIDARLOC_REQUIRE_TOOL("brick_detect");
  auto r = run_tool("brick_detect", "--bag " + q(fixture("ros1_none.bag")), true);
  CHECK(r.exit_code == 2);
  CHECK(r.out.find("several point_cloud2 topics (/cloud, /depth): choose one with --topic") != std::string::npos);
  // The fixture's clouds are in frame "lidar", which /tf does not connect to base_link: each
  // frame is an error line naming the missing transform, exit 1 (as a frame without a pose).
  r = run_tool("brick_detect", "--bag " + q(fixture("ros1_none.bag")) + " --topic /cloud");
  CHECK(r.exit_code == 1);
  const auto lines = json_lines(r.out);
  REQUIRE(lines.size() == 4);
  CHECK(lines[0]["error"].get<std::string>().find("no transform base_link -> lidar") != std::string::npos);
  r = run_tool("brick_detect", "--bag " + q(fixture("ros1_none.bag")) + " --topic /cloud --odom-topic /nope", true);
  CHECK(r.exit_code == 2);
  CHECK(r.out.find("no nav_msgs/Odometry topic /nope") != std::string::npos);
  CHECK(run_tool("brick_detect", "--bag /nonexistent/x.bag").exit_code == 2);
  CHECK(run_tool("brick_detect", "--bag " + q(fixture("ros1_none.bag")) + " --topic /cloud --poses p.txt").exit_code == 2);
  CHECK(run_tool("brick_detect", "--bag " + q(fixture("ros1_none.bag")) + " --topic /cloud --camera c --images i").exit_code == 2);
  CHECK(run_tool("brick_detect", "--odom-frame odom --poses p.txt x.pcd").exit_code == 2);
}

namespace {

/// The first `lines` lines of a file (a log excerpt; the dataset itself is never modified).
void head_lines(const std::string& from, const std::string& to, int lines) {
  std::ifstream in(from);
  std::ofstream out(to);
  std::string line;
  for (int k = 0; k < lines && std::getline(in, line); ++k) out << line << '\n';
}

std::int64_t to_ns(double t) {
  const double sec = std::floor(t);
  return std::int64_t(sec) * 1000000000 + std::llround((t - sec) * 1e9);
}

/// `t x y yaw` lines (a trajectory, or bag_export's poses.txt after its # line).
std::vector<std::array<double, 4>> read_rows(const std::string& path) {
  std::vector<std::array<double, 4>> rows;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    std::array<double, 4> r{};
    if (ss >> r[0] >> r[1] >> r[2] >> r[3]) rows.push_back(r);
  }
  return rows;
}

}  // namespace

TEST_CASE("scan_match --bag: a CARMEN log's scans with the odometry on /tf and the mount on /tf_static give the log's trajectory",
          "[tools][bag][scan_match][data]") {
  LIDARLOC_REQUIRE_TOOL("scan_match");
  LIDARLOC_REQUIRE_DATA(clf, "intel-lab/intel.clf");
  test::TempDir dir("bag_scan_match");
  REQUIRE(dir.ok());
  head_lines(clf, dir.file("intel_head.clf"), 900);  // about 300 scans
  const auto log = read_carmen_log(dir.file("intel_head.clf"));
  REQUIRE(log.ok());
  // The laser 0.1 m ahead of the base (the log has no mount: --laser-offset 0.1 on the log).
  const Pose2d mount(0.1, 0.0, 0.0);
  test::Ros1BagWriter bag;
  std::size_t scans = 0;
  std::int64_t received = 0;
  for (const CarmenLaser& l : log->lasers) {
    if (l.kind == CarmenLaserKind::rlaser) continue;
    // Header stamps are the log's ipc_timestamp; the recorder's receive times keep the log's
    // order (its timestamps step back 13 times in these 300 scans, and a bag plays by receive time).
    const std::int64_t t = to_ns(l.ipc_timestamp);
    if (scans == 0) received = t;
    received += 1000000;
    if (scans == 0) bag.add("/tf_static", "tf2_msgs/TFMessage", received, test::ros1_tf(t, "base_link", "laser", to_rigid3(mount)));
    bag.add("/tf", "tf2_msgs/TFMessage", received, test::ros1_tf(t, "odom", "base_link", to_rigid3(l.robot_pose)));
    bag.add("/scan", "sensor_msgs/LaserScan", received, test::ros1_laser_scan(t, "laser", l.scan));
    ++scans;
  }
  REQUIRE(scans > 250);
  REQUIRE(bag.write(dir.file("intel.bag")));
  REQUIRE(run_tool("scan_match", "--quiet --laser-offset 0.1 --log " + q(dir.file("intel_head.clf")) + " > " + q(dir.file("log.txt"))).exit_code == 0);
  REQUIRE(run_tool("scan_match", "--quiet --bag " + q(dir.file("intel.bag")) + " > " + q(dir.file("bag.txt"))).exit_code == 0);
  REQUIRE(run_tool("scan_match", "--quiet --bag " + q(dir.file("intel.bag")) + " --laser-offset 0 > " + q(dir.file("bag0.txt"))).exit_code == 0);
  const auto a = read_rows(dir.file("bag.txt")), b = read_rows(dir.file("log.txt")), c = read_rows(dir.file("bag0.txt"));
  REQUIRE(a.size() == scans);
  REQUIRE(b.size() == scans);
  REQUIRE(c.size() == scans);
  double worst = 0, moved = 0;
  for (std::size_t k = 0; k < scans; ++k)
    for (int i = 0; i < 4; ++i) {
      worst = std::max(worst, std::abs(a[k][i] - b[k][i]));
      moved = std::max(moved, std::abs(c[k][i] - b[k][i]));
    }
  CHECK(worst <= 2e-6);  // printed with 6 decimals; the stamps went through nanoseconds
  CHECK(moved > 1e-3);   // the mount matters: with --laser-offset 0 the trajectory differs
}

TEST_CASE("scan_match --bag: bad input", "[tools][bag][scan_match]") {
  LIDARLOC_REQUIRE_TOOL("scan_match");
  // Unreadable input is exit 1 in scan_match's contract; wrong arguments 2.
  auto r = run_tool("scan_match", "--bag " + q(fixture("mcap_ros2_zstd.mcap")) + " --topic /cloud", true);
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("topic /cloud is sensor_msgs/msg/PointCloud2, not laser_scan") != std::string::npos);
  r = run_tool("scan_match", "--bag /nonexistent/x.bag", true);
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("/nonexistent/x.bag") != std::string::npos);
  CHECK(run_tool("scan_match", "--bag " + q(fixture("ros1_none.bag")) + " --log x.clf").exit_code == 2);
  CHECK(run_tool("scan_match", "--bag " + q(fixture("ros1_none.bag")) + " --max-range 5").exit_code == 2);
  CHECK(run_tool("scan_match", "--log x.clf --odom-topic /odom").exit_code == 2);
  // The fixture's ten scans with /tf odometry: one line per scan.
  r = run_tool("scan_match", "--quiet --bag " + q(fixture("ros1_none.bag")));
  CHECK(r.exit_code == 0);
  CHECK(test::lines_of(r.out).size() == 10);
}

TEST_CASE("relocalize --track --bag on the start of lgfloor2.bag answers as --requests built from bag_export's files",
          "[tools][bag][relocalize][data]") {
  LIDARLOC_REQUIRE_TOOL("relocalize");
  LIDARLOC_REQUIRE_TOOL("bag_export");
  LIDARLOC_REQUIRE_DATA(bagfile, "socspioneer-lgfloor/lgfloor2.bag");
  LIDARLOC_REQUIRE_DATA(map, "socspioneer-lgfloor/lgfloor.yaml");
  test::TempDir dir("bag_relocalize");
  REQUIRE(dir.ok());
  // The recording's first 154 scans (tracking, then two suspect scans and an ambiguous one) and
  // its /tf up to 0.5 s beyond, copied byte for byte into a bag of their own (the whole bag is
  // compared by scripts/bag_relocalize_check.py: 25 s).
  const std::size_t kScans = 154;
  {
    auto in = BagReader::open(bagfile);
    REQUIRE(in.ok());
    REQUIRE(in->begin().ok());
    test::Ros1BagWriter out;
    BagMessage m;
    std::size_t scans = 0;
    std::int64_t end_ns = 0;
    while (in->next(m)) {
      const BagTopic& t = in->topics()[m.topic];
      const bool scan = t.name == "/base_scan";
      if (scans == kScans && m.time_ns > end_ns) break;
      if (scan && scans == kScans) continue;
      if (scan && ++scans == kScans) end_ns = m.time_ns + 500000000;
      out.add(t.name, t.type, m.time_ns, std::string(reinterpret_cast<const char*>(m.data.data()), m.data.size()));
    }
    REQUIRE(scans == kScans);
    REQUIRE(out.write(dir.file("start.bag")));
  }
  REQUIRE(run_tool("bag_export", q(dir.file("start.bag")) + " --topic /base_scan --out " + q(dir.file("scan"))).exit_code == 0);
  REQUIRE(run_tool("bag_export", q(dir.file("start.bag")) + " --topic /tf --out " + q(dir.file("tf"))).exit_code == 0);
  // The requests: each scan line with the bag's laser mount (base_link -> laser at (0.135, 0,
  // 0.202)) and the odometry interpolated at its stamp between the poses.txt samples around it
  // (none outside them), as the transform buffer's lookup does.
  const auto odom = read_rows(dir.file("tf/poses.txt"));
  REQUIRE(odom.size() > 100);
  std::ifstream scans(dir.file("scan/scans.jsonl"));
  std::ofstream req(dir.file("requests.jsonl"));
  std::string line;
  std::size_t n = 0, with_odom = 0, i = 0;
  while (std::getline(scans, line)) {
    const double t = nlohmann::json::parse(line)["stamp"].get<double>();
    while (i + 1 < odom.size() && odom[i + 1][0] <= t) ++i;
    std::string o;
    if (t >= odom.front()[0] && t <= odom.back()[0]) {
      const auto& a = odom[i];
      const auto& b = odom[std::min(i + 1, odom.size() - 1)];
      const double s = b[0] > a[0] ? (t - a[0]) / (b[0] - a[0]) : 0.0;
      const double yaw = std::remainder(a[3] + s * std::remainder(b[3] - a[3], 2 * M_PI), 2 * M_PI);
      char buf[160];
      std::snprintf(buf, sizeof buf, ", \"odom\": [%.9f, %.9f, %.9f]", a[1] + s * (b[1] - a[1]), a[2] + s * (b[2] - a[2]), yaw);
      o = buf;
      ++with_odom;
    }
    req << "{\"scan\": " << line << ", \"laser_pose\": [0.135, 0, 0]" << o << "}\n";
    ++n;
  }
  req.close();
  REQUIRE(n == kScans);
  CHECK(with_odom >= kScans - 1);  // the first scan comes before the first odometry sample
  const auto from_files = run_tool("relocalize", "--map " + q(map) + " --track --requests " + q(dir.file("requests.jsonl")));
  const auto from_bag = run_tool("relocalize", "--map " + q(map) + " --track --bag " + q(dir.file("start.bag")));
  REQUIRE(from_files.exit_code == 0);
  REQUIRE(from_bag.exit_code == 0);
  const auto a = json_lines(from_bag.out), b = json_lines(from_files.out);
  REQUIRE(a.size() == n);
  REQUIRE(b.size() == n);
  std::size_t found = 0, ambiguous = 0;
  for (std::size_t k = 0; k < n; ++k) {
    INFO("scan " << k << "\nbag:   " << a[k].dump() << "\nfiles: " << b[k].dump());
    CHECK(a[k]["message"] == k);
    // The same answers: status, stage, pose; the candidates while lost. poses.txt rounds the
    // odometry to 1e-6 m, which moves the fused poses by ~1e-5 m.
    for (const char* key : {"found", "tracker", "reason", "stage"}) CHECK(a[k].value(key, nlohmann::json()) == b[k].value(key, nlohmann::json()));
    for (const char* key : {"x", "y", "yaw"})
      if (b[k].contains(key)) CHECK(std::abs(a[k][key].get<double>() - b[k][key].get<double>()) < 1e-4);
    if (b[k].contains("candidates")) CHECK(json_near(a[k]["candidates"], b[k]["candidates"], 1e-4));
    found += a[k]["found"].get<bool>() ? 1 : 0;
    ambiguous += a[k].value("reason", "") == "ambiguous" ? 1 : 0;
  }
  CHECK(found >= 150);  // 151 tracked, then suspect, suspect, ambiguous
  CHECK(ambiguous >= 1);
}

TEST_CASE("relocalize --bag: bad input", "[tools][bag][relocalize]") {
  LIDARLOC_REQUIRE_TOOL("relocalize");
  LIDARLOC_REQUIRE_DATA(map, "socspioneer-lgfloor/lgfloor.yaml");
  auto r = run_tool("relocalize", "--map " + q(map) + " --track --bag " + q(fixture("ros1_none.bag")) + " --topic /cloud", true);
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("topic /cloud is sensor_msgs/PointCloud2, not laser_scan") != std::string::npos);
  r = run_tool("relocalize", "--map " + q(map) + " --track --bag /nonexistent/x.bag", true);
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("/nonexistent/x.bag") != std::string::npos);
  CHECK(run_tool("relocalize", "--map " + q(map) + " --bag " + q(fixture("ros1_none.bag")) + " --requests r.jsonl").exit_code == 2);
  CHECK(run_tool("relocalize", "--map " + q(map) + " --requests r.jsonl --topic /scan").exit_code == 2);
  CHECK(run_tool("relocalize", "--bag " + q(fixture("ros1_none.bag"))).exit_code == 2);  // no --map
}
