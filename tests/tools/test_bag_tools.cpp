// bag_info and bag_export through their command-line contracts (docs/tools.md): the JSON shapes,
// the file names, the real recordings exported exactly as the extracted files, exit codes.
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <lidarloc/io/bag/bag_reader.hpp>
#include <lidarloc/io/pcd.hpp>

#include "bag/bag_fixture.hpp"
#include "support/run_tool.hpp"
#include "support/temp_dir.hpp"
#include "support/test_data.hpp"

using namespace lidarloc;

namespace {
std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
std::string q(const std::string& s) { return "'" + s + "'"; }
}  // namespace

TEST_CASE("bag_info: one JSON object with the format, time range, compressions and sorted topics", "[bag][tools]") {
  LIDARLOC_REQUIRE_TOOL("bag_info");
  if (!bag_features().zstd) LIDARLOC_SKIP_OPTIONAL("built without libzstd");
  const auto r = test::run_tool("bag_info", q(test::bag_fixture("mcap_ros2_zstd.mcap")));
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["format"] == "mcap");
  CHECK(j["start"].get<double>() == 100.0);
  CHECK(j["end"].get<double>() == 102.0);
  CHECK(j["duration"].get<double>() == 2.0);
  CHECK(j["messages"] == 29);
  CHECK(j["compression"] == nlohmann::json::array({"zstd"}));
  REQUIRE(j["topics"].size() == 7);
  for (std::size_t i = 1; i < j["topics"].size(); ++i)
    CHECK(j["topics"][i - 1]["name"].get<std::string>() < j["topics"][i]["name"].get<std::string>());
  CHECK(j["topics"][0]["name"] == "/cloud");
  CHECK(j["topics"][0]["type"] == "sensor_msgs/msg/PointCloud2");
  CHECK(j["topics"][0]["count"] == 4);
  CHECK(j["topics"][0]["serialization"] == "cdr");
  for (const char* key : {"file", "format", "start", "end", "duration", "messages", "compression", "topics"}) CHECK(j.contains(key));
  LIDARLOC_CHECK_CONTRACT_TEXT("bag_info", r.out);
  CHECK(test::run_tool("bag_info", "").exit_code == 2);
  CHECK(test::run_tool("bag_info", q(test::bag_fixture("ros1_v12.bag"))).exit_code == 1);
  const auto e = test::run_tool("bag_info", q(test::bag_fixture("ros1_v12.bag")), true);
  CHECK(e.out.find("unsupported bag version") != std::string::npos);
}

TEST_CASE("bag_export: lgfloor2.bag gives exactly scans.jsonl and odom.txt", "[bag][tools][data]") {
  LIDARLOC_REQUIRE_TOOL("bag_export");
  LIDARLOC_REQUIRE_DATA(bag, "socspioneer-lgfloor/lgfloor2.bag");
  LIDARLOC_REQUIRE_DATA(scans, "socspioneer-lgfloor/scans.jsonl");
  LIDARLOC_REQUIRE_DATA(odom, "socspioneer-lgfloor/odom.txt");
  test::TempDir dir("bag_export");
  REQUIRE(dir.ok());
  auto r = test::run_tool("bag_export", q(bag) + " --topic /base_scan --out " + q(dir.file("scan")));
  REQUIRE(r.exit_code == 0);
  CHECK(nlohmann::json::parse(r.out)["messages"] == 1640);
  CHECK(slurp(dir.file("scan/scans.jsonl")) == slurp(scans));  // byte for byte
  r = test::run_tool("bag_export", q(bag) + " --topic /tf --out " + q(dir.file("tf")));
  REQUIRE(r.exit_code == 0);
  const std::string mine = slurp(dir.file("tf/poses.txt")), theirs = slurp(odom);
  CHECK(mine.substr(mine.find('\n')) == theirs.substr(theirs.find('\n')));  // all but the comment line
  CHECK(test::run_tool("bag_export", q(bag) + " --topic /nope --out " + q(dir.file("x"))).exit_code == 2);
  CHECK(test::run_tool("bag_export", q(bag) + " --out " + q(dir.file("x"))).exit_code == 2);
}

TEST_CASE("bag_export: the nebula VelodyneScan bag gives vlp16_packets.bin and its index", "[bag][tools][data]") {
  LIDARLOC_REQUIRE_TOOL("bag_export");
  LIDARLOC_REQUIRE_DATA(meta, "nebula-vlp16/1673400471837873222/metadata.yaml");
  LIDARLOC_REQUIRE_DATA(bin, "nebula-vlp16/vlp16_packets.bin");
  LIDARLOC_REQUIRE_DATA(txt, "nebula-vlp16/vlp16_packets.txt");
  if (!bag_features().sqlite3) return;
  test::TempDir dir("bag_export_vlp");
  const std::string folder = meta.substr(0, meta.rfind('/'));
  const auto r = test::run_tool("bag_export", q(folder) + " --topic /velodyne_packets --out " + q(dir.path()));
  REQUIRE(r.exit_code == 0);
  CHECK(slurp(dir.file("packets.bin")) == slurp(bin));
  const std::string mine = slurp(dir.file("packets.txt")), theirs = slurp(txt);
  CHECK(mine.substr(mine.find('\n')) == theirs.substr(theirs.find('\n')));
}

TEST_CASE("bag_export: PointCloud2 to binary PCD with every field, and stamps.txt", "[bag][tools]") {
  LIDARLOC_REQUIRE_TOOL("bag_export");
  test::TempDir dir("bag_export_pcd");
  const auto r = test::run_tool("bag_export", q(test::bag_fixture("ros1_none.bag")) + " --topic /cloud --out " + q(dir.path()));
  REQUIRE(r.exit_code == 0);
  for (int k = 0; k < 4; ++k) {
    const std::string f = dir.file("00000" + std::to_string(k) + ".pcd");
    auto cloud = read_pcd(f);
    REQUIRE(cloud.ok());
    CHECK(cloud->size() == (k % 2 == 0 ? 4u : 6u));
    const std::string text = slurp(f);
    if (k % 2 == 0) {
      CHECK(text.find("FIELDS x y z ring intensity\n") != std::string::npos);
      CHECK(cloud->x[1] == float(1 + k));  // big-endian clouds are swapped (k = 3 is odd: doubles)
    } else {
      CHECK(text.find("HEIGHT 2\n") != std::string::npos);
      CHECK(cloud->x[1] == float(1 + k));
    }
  }
  std::istringstream stamps(slurp(dir.file("stamps.txt")));
  std::size_t idx;
  double t;
  std::size_t n = 0;
  while (stamps >> idx >> t) {
    CHECK(idx == n);
    CHECK(t == Approx(100.05 + n / 10.0).margin(1e-6));
    ++n;
  }
  CHECK(n == 4);
  // A topic of a type bag_export does not convert: exit 2, nothing written.
  CHECK(test::run_tool("bag_export", q(test::bag_fixture("ros1_none.bag")) + " --topic /custom --out " + q(dir.file("c"))).exit_code == 2);
}

TEST_CASE("lidar_check on bag_export's packets equals lidar_check on the extracted packets", "[bag][tools][data]") {
  LIDARLOC_REQUIRE_TOOL("bag_export");
  LIDARLOC_REQUIRE_TOOL("lidar_check");
  LIDARLOC_REQUIRE_DATA(meta, "nebula-vlp16/1673400471837873222/metadata.yaml");
  LIDARLOC_REQUIRE_DATA(bin, "nebula-vlp16/vlp16_packets.bin");
  LIDARLOC_REQUIRE_DATA(txt, "nebula-vlp16/vlp16_packets.txt");
  if (!bag_features().sqlite3) return;
  test::TempDir dir("bag_lidar_check");
  const std::string folder = meta.substr(0, meta.rfind('/'));
  REQUIRE(test::run_tool("bag_export", q(folder) + " --topic /velodyne_packets --out " + q(dir.path())).exit_code == 0);
  const auto from_bag = test::run_tool("lidar_check", "--packets " + q(dir.file("packets.bin")) + " --scan-index " + q(dir.file("packets.txt")));
  const auto from_files = test::run_tool("lidar_check", "--packets " + q(bin) + " --scan-index " + q(txt));
  CHECK(from_bag.exit_code == from_files.exit_code);
  auto a = nlohmann::json::parse(from_bag.out), b = nlohmann::json::parse(from_files.out);
  for (auto* j : {&a, &b})
    for (const char* k : {"file", "ms"}) j->erase(k);
  CHECK(a == b);
  CHECK(a["packets"] == 603);
}
