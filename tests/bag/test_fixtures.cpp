// Every container and decoder against fixtures made by the real writers (tests/bag/data, made by
// scripts/bag_fixtures/make_fixtures.sh: python3-rosbag, Fast CDR + sqlite3, @mcap/core with
// Foxglove's serializers). The content follows closed formulas (make_ros1.py's docstring), so each
// decoded value is checked exactly.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include <lidarloc/io/bag/bag.hpp>

#include "bag/bag_fixture.hpp"
#include "support/test_data.hpp"

using namespace lidarloc;

namespace {

std::int64_t ns(double s) { return std::llround(s * 1e9); }

/// Checks one decoded message against the fixture formulas; counts per topic.
void check_message(const BagReader& bag, const BagMessage& m, std::map<std::string, int>& seen) {
  const BagTopic& t = bag.topics()[m.topic];
  const int k = seen[t.name]++;
  INFO(bag.path() << " " << t.name << " #" << k);
  switch (message_kind(t.type)) {
    case MessageKind::laser_scan: {
      LaserScanMsg s;
      REQUIRE(decode_laser_scan(m.data, t.encoding, s).ok());
      // Two MCAP channels carry /scan (even, odd k): the merged order is still k.
      CHECK(std::llabs(s.header.stamp_ns - ns(100 + k / 10.0)) <= 1);  // rospy truncates to ns
      CHECK(s.header.frame_id == std::string("abcdefg").substr(0, std::size_t(k % 8)));
      CHECK(s.scan.angle_min == -1.f);
      CHECK(s.scan.angle_increment == 0.5f);
      CHECK(s.scan.range_max == 30.f);
      REQUIRE(s.scan.ranges.size() == std::size_t(5 + k));
      for (std::size_t i = 0; i < s.scan.ranges.size(); ++i) CHECK(s.scan.ranges[i] == float(k + i / 4.0));
      if (k % 2) {
        CHECK(s.scan.intensities.empty());
      } else {
        REQUIRE(s.scan.intensities.size() == s.scan.ranges.size());
        CHECK(s.scan.intensities.back() == 2 * s.scan.ranges.back());
      }
      CHECK(s.scan.validate().ok());
      break;
    }
    case MessageKind::point_cloud2: {
      PointCloud2Msg c;
      REQUIRE(decode_point_cloud2(m.data, t.encoding, c).ok());
      std::vector<std::uint8_t> scratch;
      auto v = c.view(scratch);
      if (t.name == "/depth") {  // no x/y/z: a clear error, not a crash
        CHECK(c.fields.size() == 1);
        CHECK_FALSE(v.ok());
        break;
      }
      REQUIRE(v.ok());
      CHECK(c.is_bigendian == (k == 3));
      CHECK(c.view_in_place().ok() == (k != 3));
      const PointView& pv = v.value();
      if (k % 2 == 0) {
        REQUIRE(pv.size() == 4);
        CHECK(c.point_step == 15);
        CHECK(pv.has_ring());
        CHECK(pv.has_intensity());
        for (std::size_t i = 0; i < 4; ++i) {
          CHECK(pv.point<double>(i).x() == double(i + k));
          CHECK(pv.point<double>(i).y() == -double(i));
          CHECK(pv.point<double>(i).z() == 0.5 * i);
          CHECK(pv.ring_at(i) == i);
          CHECK(pv.intensity_at(i) == float(10 * i));
        }
      } else {
        REQUIRE(pv.size() == 6);
        CHECK(c.height == 2);
        for (std::size_t i = 0; i < 6; ++i) {
          const std::size_t r = i / 3, col = i % 3;
          if ((r + col) % 3 == 0) {
            CHECK_FALSE(pv.is_finite(i));
          } else {
            CHECK(pv.point<double>(i).x() == double(i + k));
            CHECK(pv.point<double>(i).z() == 0.5 * i);
          }
        }
      }
      // The PCD export keeps every field and reads back.
      std::string pcd;
      REQUIRE(cloud2_to_pcd(c, pcd).ok());
      CHECK(pcd.find(k % 2 == 0 ? "FIELDS x y z ring intensity\nSIZE 4 4 4 2 1\nTYPE F F F U U" : "FIELDS x y z\nSIZE 8 8 8") !=
            std::string::npos);
      break;
    }
    case MessageKind::odometry: {
      OdometryMsg o;
      REQUIRE(decode_odometry(m.data, t.encoding, o).ok());
      CHECK(TfBuffer::normalise(o.header.frame_id) == "odom");
      CHECK(o.child_frame_id == "base_link");
      CHECK(o.position.x() == double(k));
      CHECK(o.position.y() == 2.0 * k);
      CHECK(yaw_of(o.orientation) == Approx(0.1 * k).margin(1e-12));
      CHECK(o.pose_covariance[35] == 35.0);
      CHECK(o.linear_velocity.x() == 0.5);
      break;
    }
    case MessageKind::imu: {
      ImuMsg u;
      REQUIRE(decode_imu(m.data, t.encoding, u).ok());
      CHECK(u.angular_velocity.z() == double(k));
      CHECK(u.orientation.w() == 1.0);
      CHECK(u.header.frame_id == "imu");
      break;
    }
    case MessageKind::tf: {
      TfMsg f;
      REQUIRE(decode_tf(m.data, t.encoding, f).ok());
      if (t.name == "/tf_old") {
        REQUIRE(f.count == 1);
        CHECK(f.transforms[0].child_frame_id == "/odom");
        break;
      }
      REQUIRE(f.count == 2);
      CHECK(f.transforms[0].translation.y() == 2.0 * k);
      CHECK(f.transforms[1].child_frame_id == "laser");
      CHECK(f.transforms[1].translation.z() == 0.2);
      break;
    }
    case MessageKind::velodyne_scan: {
      VelodyneScanMsg v;
      REQUIRE(decode_velodyne_scan(m.data, t.encoding, v).ok());
      REQUIRE(v.packets.size() == 3);
      for (std::size_t p = 0; p < 3; ++p) {
        CHECK(std::llabs(v.packets[p].stamp_ns - ns(100 + k / 10.0 + p / 1000.0)) <= 1);
        bool same = true;
        for (std::size_t j = 0; j < velodyne_packet_bytes; ++j) same = same && v.packets[p].data[j] == (j + p) % 256;
        CHECK(same);
      }
      break;
    }
    case MessageKind::unknown: break;  // listed, never decoded
  }
}

void check_fixture(const std::string& name, std::size_t expected_messages) {
  INFO(name);
  auto opened = BagReader::open(test::bag_fixture(name));
  REQUIRE(opened.ok());
  BagReader& bag = opened.value();
  CHECK(bag.message_count() == expected_messages);
  CHECK(bag.start_ns() == ns(100.0));
  CHECK(bag.end_ns() == ns(102.0));
  std::map<std::string, std::uint64_t> counts;
  for (const BagTopic& t : bag.topics()) counts[t.name] += t.count;
  CHECK(counts["/scan"] == 10);
  CHECK(counts["/cloud"] == 4);
  CHECK(counts["/odom"] == 5);
  CHECK(counts["/tf"] == 5);
  CHECK(counts["/velodyne"] == 2);
  std::map<std::string, int> seen;
  BagMessage m;
  std::int64_t last = 0;
  std::size_t n = 0;
  REQUIRE(bag.begin().ok());
  while (bag.next(m)) {
    CHECK(m.time_ns >= last);
    last = m.time_ns;
    check_message(bag, m, seen);
    ++n;
  }
  REQUIRE(bag.status().ok());
  CHECK(n == expected_messages);
  CHECK(seen["/scan"] == 10);
  // Iterating one topic, twice, gives the same messages.
  const int scan = bag.find_topic("/scan");
  REQUIRE(scan >= 0);
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<std::uint32_t> sel;
    for (std::uint32_t t = 0; t < bag.topics().size(); ++t)
      if (bag.topics()[t].name == "/scan") sel.push_back(t);
    REQUIRE(bag.begin(sel).ok());
    std::size_t scans = 0;
    while (bag.next(m)) ++scans;
    CHECK(scans == 10);
  }
}

}  // namespace

TEST_CASE("ROS 1 bags from python3-rosbag: uncompressed, bz2 and lz4 chunks", "[bag][ros1]") {
  check_fixture("ros1_none.bag", 32);
  if (bag_features().bz2) check_fixture("ros1_bz2.bag", 32);
  if (bag_features().lz4) check_fixture("ros1_lz4.bag", 32);
  auto b = BagReader::open(test::bag_fixture("ros1_none.bag"));
  REQUIRE(b.ok());
  // Two connections (callerids /a and /b) on /tf are one topic.
  int tf_topics = 0;
  for (const BagTopic& t : b->topics()) tf_topics += t.name == "/tf";
  CHECK(tf_topics == 1);
  CHECK(b->topics()[std::size_t(b->find_topic("/custom"))].type == "my_msgs/Unknown");
  CHECK(message_kind("my_msgs/Unknown") == MessageKind::unknown);
  CHECK(b->compression() == std::vector<std::string>{"none"});
}

TEST_CASE("ROS 1 bag version 1.2 is refused by name", "[bag][ros1]") {
  auto b = BagReader::open(test::bag_fixture("ros1_v12.bag"));
  REQUIRE_FALSE(b.ok());
  CHECK(b.status().code() == ErrorCode::unsupported);
  CHECK(b.error_message().find("unsupported bag version '#ROSRECORD V1.2'") != std::string::npos);
}

TEST_CASE("ROS 2 sqlite3 bags: every schema, split, zstd per message and per file, big-endian CDR", "[bag][ros2]") {
  if (!bag_features().sqlite3) LIDARLOC_SKIP_OPTIONAL("built without sqlite3");
  check_fixture("ros2_split", 29);
  check_fixture("ros2_split/metadata.yaml", 29);
  check_fixture("ros2_humble.db3", 29);
  check_fixture("ros2_iron_be.db3", 29);
  if (bag_features().zstd) {
    check_fixture("ros2_zmsg", 29);
    check_fixture("ros2_zfile", 29);
  }
  auto b = BagReader::open(test::bag_fixture("ros2_iron_be.db3"));
  REQUIRE(b.ok());
  const int e = b->find_topic("/empty");
  REQUIRE(e >= 0);  // a topic without messages is listed with count 0
  CHECK(b->topics()[std::size_t(e)].count == 0);
  CHECK(b->topics()[std::size_t(b->find_topic("/scan"))].definition.find("angle_min") != std::string::npos);
}

TEST_CASE("MCAP: zstd, lz4, unchunked, without summary, ros1 profile", "[bag][mcap]") {
  if (bag_features().zstd) check_fixture("mcap_ros2_zstd.mcap", 29);
  if (bag_features().lz4) {
    check_fixture("mcap_ros2_lz4.mcap", 29);
    check_fixture("mcap_ros1.mcap", 29);
  }
  check_fixture("mcap_ros2_unchunked.mcap", 29);
  check_fixture("mcap_ros2_nosummary.mcap", 29);
  // A channel without messages is only in the summary (the writer puts channels into the chunk of
  // their first message).
  auto b = BagReader::open(test::bag_fixture("mcap_ros2_zstd.mcap"));
  REQUIRE(b.ok());
  REQUIRE(b->find_topic("/empty") >= 0);
  CHECK(b->topics()[std::size_t(b->find_topic("/empty"))].count == 0);
  CHECK(b->topics()[std::size_t(b->find_topic("/scan"))].serialization == "cdr");
  auto nosummary = BagReader::open(test::bag_fixture("mcap_ros2_nosummary.mcap"));
  REQUIRE(nosummary.ok());
  CHECK(nosummary->find_topic("/empty") < 0);
}

TEST_CASE("a WAL-mode database is read without leaving -wal or -shm files", "[bag][ros2]") {
  if (!bag_features().sqlite3) return;
  const std::string src = test::bag_fixture("ros2_humble.db3");
  std::ifstream in(src, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  REQUIRE(bytes.size() > 100);
  CHECK(int(bytes[18]) == 2);  // file format: WAL
  std::string copy = std::string(std::getenv("TMPDIR") ? std::getenv("TMPDIR") : "/tmp") + "/lidarloc_wal_test.db3";
  std::remove((copy + "-wal").c_str());
  std::remove((copy + "-shm").c_str());
  std::ofstream(copy, std::ios::binary) << bytes;
  {
    auto b = BagReader::open(copy);
    REQUIRE(b.ok());
    BagMessage m;
    std::size_t n = 0;
    while (b->next(m)) ++n;
    CHECK(n == 29);
    CHECK_FALSE(test::file_exists(copy + "-wal"));
    CHECK_FALSE(test::file_exists(copy + "-shm"));
  }
  CHECK_FALSE(test::file_exists(copy + "-wal"));
  CHECK_FALSE(test::file_exists(copy + "-shm"));
  std::remove(copy.c_str());
}

TEST_CASE("TfBuffer: static, constant and interpolated edges; lookups through the tree", "[bag][tf]") {
  TfBuffer tf;
  const Eigen::Quaterniond id = Eigen::Quaterniond::Identity();
  tf.add("/odom", "/base_link", ns(1.0), Eigen::Vector3d(0, 0, 0), id, false);
  tf.add("odom", "base_link", ns(2.0), Eigen::Vector3d(2, 0, 0),
         Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ())), false);
  tf.add("base_link", "laser", ns(5.0), Eigen::Vector3d(0.1, 0, 0.2), id, false);  // only one sample: constant
  tf.add("map", "odom", 0, Eigen::Vector3d(10, 0, 0), id, true);
  auto r = tf.lookup("odom", "base_link", ns(1.5));
  REQUIRE(r.ok());
  CHECK(r.transform.translation().x() == Approx(1.0));
  CHECK(rpy_from_rotation<double>(r.transform.linear()).z() == Approx(0.5));
  r = tf.lookup("map", "laser", ns(2.0));
  REQUIRE(r.ok());
  // T_map_laser = T_map_odom · T_odom_base(2 s) · T_base_laser.
  CHECK(r.transform.translation().x() == Approx(10 + 2 + 0.1 * std::cos(1.0)));
  CHECK(r.transform.translation().z() == Approx(0.2));
  const auto inv = tf.lookup("laser", "map", ns(2.0));
  REQUIRE(inv.ok());
  CHECK((inv.transform * r.transform).translation().norm() == Approx(0).margin(1e-12));
  CHECK(tf.lookup("odom", "base_link", ns(3.0)).status == TfStatus::extrapolation);
  CHECK(tf.lookup("odom", "nowhere", ns(1.5)).status == TfStatus::unknown_frame);
  tf.add("world", "other", 0, Eigen::Vector3d::Zero(), id, true);
  CHECK(tf.lookup("map", "other", 0).status == TfStatus::not_connected);
  TfBuffer lenient(TfBufferParams{1.5});
  lenient.add("odom", "base_link", ns(1.0), Eigen::Vector3d(1, 0, 0), id, false);
  lenient.add("odom", "base_link", ns(2.0), Eigen::Vector3d(2, 0, 0), id, false);
  CHECK(lenient.lookup("odom", "base_link", ns(3.0)).ok());
  CHECK(TfBufferParams{-1}.invalid_reason() != nullptr);
}

TEST_CASE("BagSensorStream: scans with odometry from /tf and from an Odometry topic", "[bag][stream]") {
  for (const char* name : {"ros1_none.bag", "mcap_ros2_unchunked.mcap"}) {
    INFO(name);
    BagSensorStream s;
    REQUIRE(s.open(test::bag_fixture(name), {MessageKind::laser_scan}).ok());
    CHECK(s.topic().name == "/scan");
    CHECK(s.odom_frame() == "odom");
    CHECK(s.base_frame() == "base_link");
    std::size_t n = 0;
    while (s.next()) {
      CHECK(s.index() == n);
      const std::int64_t t = s.stamp_ns();
      const auto odom = s.odom_pose();
      if (s.frame_id().empty()) {
        CHECK_FALSE(s.sensor_mount().ok());  // frame_id "" is no frame
      }
      if (t >= ns(100.0) && t <= ns(101.0)) {
        REQUIRE(odom.ok());
        // odom → base_link moves x = 4 (t − 100), y = 8 (t − 100) (samples every 0.25 s, linear).
        CHECK(odom.transform.translation().x() == Approx(4 * (t * 1e-9 - 100)).margin(1e-6));
      }
      ++n;
    }
    CHECK(s.status().ok());
    CHECK(n == 10);
  }
  // Choosing among several PointCloud2 topics needs --topic.
  BagSensorStream c;
  const Status many = c.open(test::bag_fixture("ros1_none.bag"), {MessageKind::point_cloud2});
  CHECK_FALSE(many.ok());
  CHECK(many.message().find("several") != std::string::npos);
  BagStreamOptions o;
  o.topic = "/cloud";
  o.odom_topic = "/odom";
  REQUIRE(c.open(test::bag_fixture("ros1_none.bag"), {MessageKind::point_cloud2, MessageKind::velodyne_scan}, o).ok());
  std::size_t clouds = 0;
  while (c.next()) {
    auto v = c.cloud_view();
    CHECK(v.ok());
    ++clouds;
  }
  CHECK(clouds == 4);
  CHECK(c.odom_frame() == "odom");
}
