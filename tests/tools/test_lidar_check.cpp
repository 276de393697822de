// lidar_check (examples/lidar_check.cpp) on the real VLP-16 packets and on altered copies written
// to temporary files: the 2×-rate fault, a wrong --expected-hz, dropped, duplicated, malformed.
#include <cstdio>
#include <fstream>
#include <string>
#include <unistd.h>
#include <vector>

#include <catch2/catch.hpp>

#include "io/test_velodyne_data.hpp"
#include "support/run_tool.hpp"
#include "support/temp_dir.hpp"
#include "support/test_data.hpp"

using lidarloc::test::run_tool;

namespace {

const std::size_t kPacket = lidarloc::vlp16_packet_size;

struct TempFile {
  std::string path;
  explicit TempFile(const std::string& name, const std::vector<std::uint8_t>& bytes)
      : path(lidarloc::test::scratch_dir().file("lidar_check_" + name)) {
    std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  }
  ~TempFile() { std::remove(path.c_str()); }
};

std::string packets_path() { return lidarloc::test::data_path("nebula-vlp16/vlp16_packets.bin"); }

bool has(const std::string& out, const std::string& s) { return out.find(s) != std::string::npos; }

/// The output parses as one JSON object (when python3 is available).
bool valid_json(const std::string& out) {
  static const bool have_python = std::system("python3 --version >/dev/null 2>&1") == 0;
  if (!have_python) return true;
  const TempFile f("out.json", std::vector<std::uint8_t>(out.begin(), out.end()));
  const std::string cmd = "python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); "
                          "assert isinstance(d, dict) and d[\"verdict\"] and isinstance(d[\"scans\"], list)' '" +
                          f.path + "' 2>/dev/null";
  return std::system(cmd.c_str()) == 0;
}

}  // namespace

TEST_CASE("lidar_check passes the real 10 Hz packets", "[tools][lidar_check][data]") {
  LIDARLOC_REQUIRE_TOOL("lidar_check");
  LIDARLOC_REQUIRE_DATA(bin, "nebula-vlp16/vlp16_packets.bin");
  auto r = run_tool("lidar_check", "--packets '" + bin + "'");
  INFO(r.out);
  CHECK(r.exit_code == 0);
  CHECK(has(r.out, "\"verdict\": \"pass\""));
  CHECK(has(r.out, "\"ok\": true"));
  CHECK(has(r.out, "\"packets\": 603"));
  CHECK(has(r.out, "\"return_mode\": \"dual\""));
  CHECK((has(r.out, "\"measured_hz\": 9.99") || has(r.out, "\"measured_hz\": 10.0")));
  CHECK(has(r.out, "\"scan_source\": \"time_window\""));
  CHECK(has(r.out, "\"rate_histogram\": [{\"hz\": 10, \"count\": 602}]"));
  CHECK(valid_json(r.out));
  LIDARLOC_CHECK_CONTRACT_TEXT("lidar_check", r.out);

  const std::string txt = lidarloc::test::data_path("nebula-vlp16/vlp16_packets.txt");
  r = run_tool("lidar_check", "--packets '" + bin + "' --expected-hz 10 --scan-index '" + txt + "'");
  INFO(r.out);
  CHECK(r.exit_code == 0);
  CHECK(has(r.out, "\"scan_source\": \"scan_index\""));
  CHECK(has(r.out, "\"packets\": 151"));
  CHECK(valid_json(r.out));
}

TEST_CASE("lidar_check flags a driver set to 20 Hz on 10 Hz data", "[tools][lidar_check][data]") {
  LIDARLOC_REQUIRE_TOOL("lidar_check");
  LIDARLOC_REQUIRE_DATA(bin, "nebula-vlp16/vlp16_packets.bin");
  const auto r = run_tool("lidar_check", "--packets '" + bin + "' --expected-hz 20");
  INFO(r.out);
  CHECK(r.exit_code == 1);
  CHECK(has(r.out, "\"verdict\": \"sweep_mismatch\""));
  CHECK(has(r.out, "\"ok\": false"));
  CHECK(has(r.out, "assumes twice the firmware's rate"));
  CHECK(has(r.out, "\"turns\": 0.5"));
  CHECK(valid_json(r.out));
}

TEST_CASE("lidar_check on altered packet streams", "[tools][lidar_check][data]") {
  LIDARLOC_REQUIRE_TOOL("lidar_check");
  LIDARLOC_REQUIRE_DATA(bin, "nebula-vlp16/vlp16_packets.bin");
  const std::vector<std::uint8_t> real = lidarloc::test::read_bytes(bin);
  REQUIRE(real.size() == 603 * kPacket);
  auto packet = [&](std::size_t k) { return std::vector<std::uint8_t>(real.begin() + std::ptrdiff_t(k * kPacket), real.begin() + std::ptrdiff_t((k + 1) * kPacket)); };
  auto append = [](std::vector<std::uint8_t>& out, const std::vector<std::uint8_t>& p) { out.insert(out.end(), p.begin(), p.end()); };

  SECTION("firmware at 20 Hz, driver at 10 Hz: every other packet, timestamps of consecutive ones") {
    std::vector<std::uint8_t> fast;
    for (std::size_t k = 0; 2 * k < 603; ++k) {
      auto p = packet(2 * k);
      for (int i = 0; i < 4; ++i) p[1200 + i] = real[k * kPacket + 1200 + i];
      append(fast, p);
    }
    const TempFile f("fast.bin", fast);
    const auto r = run_tool("lidar_check", "--packets '" + f.path + "' --expected-hz 10");
    INFO(r.out);
    CHECK(r.exit_code == 1);
    CHECK(has(r.out, "\"verdict\": \"sweep_mismatch\""));
    CHECK((has(r.out, "\"turns\": 2.00") || has(r.out, "\"turns\": 1.99")));
    CHECK(has(r.out, "\"wraps\": 2"));
    CHECK(has(r.out, "twice the rate the driver assumes"));
    CHECK((has(r.out, "\"measured_hz\": 19.9") || has(r.out, "\"measured_hz\": 20.0")));
    // Told the truth, the same stream passes.
    CHECK(run_tool("lidar_check", "--packets '" + f.path + "' --expected-hz 20").exit_code == 0);
  }
  SECTION("dropped packets") {
    std::vector<std::uint8_t> lossy;
    for (std::size_t k = 0; k < 603; ++k)
      if (k < 200 || k >= 210) append(lossy, packet(k));
    const TempFile f("lossy.bin", lossy);
    const auto r = run_tool("lidar_check", "--packets '" + f.path + "'");
    INFO(r.out);
    CHECK(r.exit_code == 1);
    CHECK(has(r.out, "\"verdict\": \"packet_loss\""));
    CHECK(has(r.out, "\"missing_packets\": 10"));
    CHECK(has(r.out, "\"gaps\": [{\"packet\": 200, "));
    CHECK(valid_json(r.out));
  }
  SECTION("duplicated packets") {
    std::vector<std::uint8_t> dup;
    for (std::size_t k = 0; k < 603; ++k) {
      append(dup, packet(k));
      if (k % 100 == 0) append(dup, packet(k));
    }
    const TempFile f("dup.bin", dup);
    const auto r = run_tool("lidar_check", "--packets '" + f.path + "'");
    INFO(r.out);
    CHECK(r.exit_code == 1);
    CHECK(has(r.out, "\"verdict\": \"duplicate_packets\""));
    CHECK(has(r.out, "\"duplicate_packets\": 7"));
  }
  SECTION("a corrupt packet and a truncated tail") {
    std::vector<std::uint8_t> bad = real;
    bad[5 * kPacket + 700] = 0x00;  // block 7's flag
    bad.resize(bad.size() - 6);
    const TempFile f("bad.bin", bad);
    const auto r = run_tool("lidar_check", "--packets '" + f.path + "'", true);
    INFO(r.out);
    CHECK(r.exit_code == 1);
    CHECK(has(r.out, "\"verdict\": \"malformed_packets\""));
    CHECK(has(r.out, "\"malformed_packets\": 2"));
    CHECK(has(r.out, "byte 6730: packet 5 is malformed (bad_block_flag)"));  // stderr: file offset
    CHECK(has(r.out, "the last 1200 bytes are not a whole 1206-byte packet"));
  }
}

TEST_CASE("lidar_check rejects bad arguments and unreadable input", "[tools][lidar_check]") {
  LIDARLOC_REQUIRE_TOOL("lidar_check");
  CHECK(run_tool("lidar_check", "").exit_code == 2);
  CHECK(run_tool("lidar_check", "--packets /nonexistent/x.bin").exit_code == 2);
  CHECK(run_tool("lidar_check", "--packets x.bin --expected-hz 0").exit_code == 2);
  CHECK(run_tool("lidar_check", "--packets x.bin --expected-hz abc").exit_code == 2);
  CHECK(run_tool("lidar_check", "--bogus").exit_code == 2);
  CHECK(run_tool("lidar_check", "--help").exit_code == 0);
  const TempFile empty("empty.bin", {});
  const auto r = run_tool("lidar_check", "--packets '" + empty.path + "'");
  CHECK(r.exit_code == 1);
  CHECK(has(r.out, "\"verdict\": \"insufficient_data\""));
  const TempFile idx("idx.txt", std::vector<std::uint8_t>{'0', '\n', 'x', '\n'});
  if (lidarloc::test::file_exists(packets_path()))
    CHECK(run_tool("lidar_check", "--packets '" + packets_path() + "' --scan-index '" + idx.path + "'").exit_code == 2);
}
