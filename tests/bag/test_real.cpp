// The bag reader on the real recordings in ../shared/data: the ROS 1 Pioneer bag (LaserScan + tf)
// against the scans and odometry that python3-rosbag extracted, and the ROS 2 sqlite3 VLP-16 bag
// against the raw packets extracted from it (which the VLP-16 decoder tests match to the
// driver's reference cloud).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <lidarloc/io/bag/bag.hpp>

#include "support/test_data.hpp"

using namespace lidarloc;

TEST_CASE("lgfloor2.bag: every /base_scan equals scans.jsonl", "[bag][data]") {
  LIDARLOC_REQUIRE_DATA(bag_path, "socspioneer-lgfloor/lgfloor2.bag");
  LIDARLOC_REQUIRE_DATA(jsonl, "socspioneer-lgfloor/scans.jsonl");
  BagSensorStream s;
  REQUIRE(s.open(bag_path, {MessageKind::laser_scan}).ok());
  CHECK(s.topic().name == "/base_scan");
  CHECK(s.odom_frame() == "odom");
  CHECK(s.base_frame() == "base_link");
  std::ifstream in(jsonl);
  std::string line;
  std::size_t n = 0, mismatches = 0;
  while (s.next()) {
    REQUIRE(std::getline(in, line));
    const auto j = nlohmann::json::parse(line);
    const LaserScan& scan = s.laser_scan().scan;
    bool same = j["frame_id"] == s.frame_id() && std::abs(j["stamp"].get<double>() - scan.stamp) < 1e-6 &&
                float(j["angle_min"].get<double>()) == scan.angle_min &&
                float(j["angle_increment"].get<double>()) == scan.angle_increment &&
                float(j["range_max"].get<double>()) == scan.range_max && j["ranges"].size() == scan.ranges.size();
    for (std::size_t i = 0; same && i < scan.ranges.size(); ++i)
      same = j["ranges"][i].is_null() ? !std::isfinite(scan.ranges[i]) : float(j["ranges"][i].get<double>()) == scan.ranges[i];
    mismatches += same ? 0 : 1;
    if (n == 0) {
      const auto mount = s.sensor_mount();
      REQUIRE(mount.ok());  // the laser mount, published on /tf (never changing)
      CHECK(mount.transform.translation().x() == Approx(0.135));
      CHECK(mount.transform.translation().z() == Approx(0.202));
    }
    ++n;
  }
  REQUIRE(s.status().ok());
  CHECK(n == 1640);
  CHECK(mismatches == 0);
  CHECK_FALSE(std::getline(in, line));
}

TEST_CASE("lgfloor2.bag: odom -> base_link at the odometry stamps equals odom.txt", "[bag][data]") {
  LIDARLOC_REQUIRE_DATA(bag_path, "socspioneer-lgfloor/lgfloor2.bag");
  LIDARLOC_REQUIRE_DATA(odom_path, "socspioneer-lgfloor/odom.txt");
  BagSensorStream s;
  REQUIRE(s.open(bag_path, {MessageKind::laser_scan}).ok());
  std::ifstream in(odom_path);
  std::string line;
  std::size_t n = 0, bad = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    double t, x, y, yaw;
    std::istringstream(line) >> t >> x >> y >> yaw;
    const auto p = s.odom_pose(std::llround(t * 1e9));
    if (!p.ok() || std::abs(p.transform.translation().x() - x) > 2e-6 || std::abs(p.transform.translation().y() - y) > 2e-6 ||
        std::abs(std::remainder(rpy_from_rotation<double>(p.transform.linear()).z() - yaw, 2 * M_PI)) > 2e-6)
      ++bad;
    ++n;
  }
  CHECK(n == 1631);
  CHECK(bad == 0);
}

TEST_CASE("nebula VLP-16 ROS 2 bag: the VelodyneScan packets are vlp16_packets.bin", "[bag][data]") {
  LIDARLOC_REQUIRE_DATA(dir, "nebula-vlp16/1673400471837873222/metadata.yaml");
  LIDARLOC_REQUIRE_DATA(bin, "nebula-vlp16/vlp16_packets.bin");
  LIDARLOC_REQUIRE_DATA(txt, "nebula-vlp16/vlp16_packets.txt");
  if (!bag_features().sqlite3) return;
  std::ifstream fb(bin, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(fb)), std::istreambuf_iterator<char>());
  std::vector<std::vector<long long>> stamps;
  std::ifstream ft(txt);
  std::string line;
  while (std::getline(ft, line))
    if (!line.empty() && line[0] != '#') {
      long long a, b, c, d;
      std::istringstream(line) >> a >> b >> c >> d;
      stamps.push_back({a, b, c, d});
    }
  BagSensorStream s;
  REQUIRE(s.open(dir, {MessageKind::velodyne_scan}).ok());
  std::size_t k = 0;
  bool same = true;
  while (s.next()) {
    CHECK(s.frame_id() == "velodyne");
    for (std::size_t p = 0; p < s.velodyne_scan().packets.size(); ++p, ++k) {
      const VelodynePacketRef& pk = s.velodyne_scan().packets[p];
      REQUIRE(k < stamps.size());
      same = same && std::memcmp(pk.data, bytes.data() + k * velodyne_packet_bytes, velodyne_packet_bytes) == 0;
      same = same && stamps[k][0] == (long long)s.index() && stamps[k][1] == (long long)p &&
             stamps[k][2] * 1000000000 + stamps[k][3] == pk.stamp_ns;
    }
  }
  REQUIRE(s.status().ok());
  CHECK(k == 603);
  CHECK(k * velodyne_packet_bytes == bytes.size());
  CHECK(same);
}
