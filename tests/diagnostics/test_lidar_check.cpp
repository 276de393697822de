// The LiDAR pre-logging check (paper 004, §3.1.1) on the real VLP-16 packets of
// ../shared/data/nebula-vlp16/ (10 Hz, dual return) and on streams altered to show each fault:
// the 2×-rate (4π) fault, a driver expecting the wrong rate, dropped, duplicated, reordered and
// malformed packets.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include <lidarloc/diagnostics/lidar_check.hpp>
#include <lidarloc/io/velodyne.hpp>

#include "io/test_velodyne_data.hpp"
#include "support/test_data.hpp"

using namespace lidarloc;

namespace {

using Packets = std::vector<std::vector<std::uint8_t>>;

Packets split(const std::vector<std::uint8_t>& bytes) {
  Packets p;
  for (std::size_t off = 0; off + vlp16_packet_size <= bytes.size(); off += vlp16_packet_size)
    p.emplace_back(bytes.begin() + std::ptrdiff_t(off), bytes.begin() + std::ptrdiff_t(off + vlp16_packet_size));
  return p;
}

bool load_real(Packets& packets, std::vector<int>& scans) {
  const std::string bin = test::data_path("nebula-vlp16/vlp16_packets.bin");
  if (!test::file_exists(bin)) return false;
  packets = split(test::read_bytes(bin));
  scans = test::read_scan_index(test::data_path("nebula-vlp16/vlp16_packets.txt"));
  return true;
}

#define LIDARLOC_REQUIRE_PACKETS(packets, scans)                                   \
  Packets packets;                                                                 \
  std::vector<int> scans;                                                          \
  if (!load_real(packets, scans)) LIDARLOC_SKIP("nebula-vlp16/vlp16_packets.bin absent"); \
  REQUIRE(packets.size() == 603);                                                  \
  REQUIRE(scans.size() == 603);

LidarCheckResult check(const Packets& packets, double expected_hz, const std::vector<int>* scans = nullptr) {
  LidarCheckParams p;
  p.expected_hz = expected_hz;
  LidarCheck c(p);
  for (std::size_t k = 0; k < packets.size(); ++k)
    c.add_packet(packets[k].data(), packets[k].size(), scans ? (*scans)[k] : -1);
  return c.result();
}

std::uint32_t timestamp_of(const std::vector<std::uint8_t>& pkt) {
  return std::uint32_t(pkt[1200]) | std::uint32_t(pkt[1201]) << 8 | std::uint32_t(pkt[1202]) << 16 |
         std::uint32_t(pkt[1203]) << 24;
}
void set_timestamp(std::vector<std::uint8_t>& pkt, std::uint32_t ts) {
  for (int i = 0; i < 4; ++i) pkt[1200 + i] = std::uint8_t(ts >> (8 * i));
}

bool has_problem(const LidarCheckResult& r, LidarCheckVerdict v) {
  for (auto p : r.problems)
    if (p == v) return true;
  return false;
}

}  // namespace

TEST_CASE("pre-logging check: the real 10 Hz recording passes", "[diagnostics][lidar_check][data]") {
  LIDARLOC_REQUIRE_PACKETS(packets, scans);
  const LidarCheckResult r = check(packets, 10.0);
  INFO(r.reason);
  CHECK(r.ok());
  CHECK(r.verdict == LidarCheckVerdict::pass);
  CHECK(r.valid_packets == 603);
  CHECK(r.dual_return);
  CHECK(r.measured_hz == Approx(10.0).margin(0.05));
  CHECK(r.packet_rate_hz == Approx(1507.0).margin(3.0));  // dual return: 12 sequences per packet
  CHECK(r.azimuth_step_rad == Approx(2.4 * M_PI / 180.0).margin(0.05 * M_PI / 180.0));
  CHECK(r.gaps.empty());
  CHECK(r.missing_packets == 0);
  CHECK(r.duplicate_packets == 0);
  REQUIRE(r.revolution_hz.size() == 2);  // 0° is crossed 3 times (packets 0.66° … 358.65°)
  for (double hz : r.revolution_hz) CHECK(hz == Approx(10.0).margin(0.05));
  // The rate histogram: every packet step in the 10 Hz bin.
  REQUIRE(r.rate_histogram.size() == 1);
  CHECK(r.rate_histogram[0].hz == Approx(10.0));
  CHECK(r.rate_histogram[0].count == 602);
  REQUIRE(r.scans.size() == 3);  // three complete 0.1 s driver scans in 0.399 s
  CHECK(!r.scans_from_index);
  for (const auto& s : r.scans) {
    CHECK(s.sweep_rad == Approx(2 * M_PI).epsilon(0.01));
    CHECK(s.wraps == 1);
  }
}

TEST_CASE("pre-logging check: the bag's own scans each sweep 2π", "[diagnostics][lidar_check][data]") {
  LIDARLOC_REQUIRE_PACKETS(packets, scans);
  const LidarCheckResult r = check(packets, 10.0, &scans);
  INFO(r.reason);
  CHECK(r.ok());
  CHECK(r.scans_from_index);
  REQUIRE(r.scans.size() == 4);
  const std::size_t sizes[4] = {151, 151, 151, 150};
  for (std::size_t k = 0; k < 4; ++k) {
    CHECK(r.scans[k].scan_id == int(k));
    CHECK(r.scans[k].packets == sizes[k]);
    CHECK(r.scans[k].sweep_rad == Approx(2 * M_PI).epsilon(0.01));
    CHECK(r.scans[k].wraps == 1);
    CHECK(r.scans[k].duration_s == Approx(0.1).epsilon(0.01));
  }
}

TEST_CASE("pre-logging check: firmware at twice the driver's rate sweeps 4π per scan", "[diagnostics][lidar_check][data]") {
  LIDARLOC_REQUIRE_PACKETS(packets, scans);
  // The paper's fault: the sensor turns at 20 Hz while the driver publishes at 10 Hz. Packets still
  // arrive every 663 µs, but each covers twice the azimuth. Simulate it from the real data by
  // keeping every other packet and giving it the timestamp of the next packet in sequence.
  Packets fast;
  for (std::size_t k = 0; 2 * k < packets.size(); ++k) {
    fast.push_back(packets[2 * k]);
    set_timestamp(fast.back(), timestamp_of(packets[k]));
  }
  const LidarCheckResult r = check(fast, 10.0);
  INFO(r.reason);
  CHECK(!r.ok());
  CHECK(r.verdict == LidarCheckVerdict::sweep_mismatch);
  CHECK(has_problem(r, LidarCheckVerdict::rate_mismatch));
  CHECK(!has_problem(r, LidarCheckVerdict::packet_loss));  // uniform: no gap
  CHECK(r.measured_hz == Approx(20.0).margin(0.1));
  REQUIRE(!r.scans.empty());
  for (const auto& s : r.scans) {
    CHECK(s.sweep_rad == Approx(4 * M_PI).epsilon(0.01));
    CHECK(s.wraps == 2);
  }
  CHECK(r.reason.find("twice the rate the driver assumes") != std::string::npos);
  for (double hz : r.revolution_hz) CHECK(hz == Approx(20.0).margin(0.1));

  // The same fault seen through the driver's own scans (151 packets each).
  std::vector<int> driver_scans(fast.size());
  for (std::size_t k = 0; k < fast.size(); ++k) driver_scans[k] = int(k / 151);
  const LidarCheckResult r2 = check(fast, 10.0, &driver_scans);
  CHECK(r2.verdict == LidarCheckVerdict::sweep_mismatch);
  CHECK(r2.scans[0].sweep_rad == Approx(4 * M_PI).epsilon(0.01));

  // And relabelled azimuths (each reading doubled) instead of decimated packets.
  Packets doubled = packets;
  for (auto& p : doubled)
    for (int b = 0; b < 12; ++b) {
      const int az = (2 * (p[100 * b + 2] | p[100 * b + 3] << 8)) % 36000;
      p[100 * b + 2] = std::uint8_t(az & 0xFF);
      p[100 * b + 3] = std::uint8_t(az >> 8);
    }
  const LidarCheckResult r3 = check(doubled, 10.0);
  CHECK(r3.verdict == LidarCheckVerdict::sweep_mismatch);
  CHECK(r3.measured_hz == Approx(20.0).margin(0.1));
}

TEST_CASE("pre-logging check: a driver expecting 20 Hz on 10 Hz data", "[diagnostics][lidar_check][data]") {
  LIDARLOC_REQUIRE_PACKETS(packets, scans);
  const LidarCheckResult r = check(packets, 20.0);
  INFO(r.reason);
  CHECK(r.verdict == LidarCheckVerdict::sweep_mismatch);
  CHECK(has_problem(r, LidarCheckVerdict::rate_mismatch));
  CHECK(r.measured_hz == Approx(10.0).margin(0.05));
  for (const auto& s : r.scans) CHECK(s.sweep_rad == Approx(M_PI).epsilon(0.01));
  CHECK(r.reason.find("assumes twice the firmware's rate") != std::string::npos);
}

TEST_CASE("pre-logging check: dropped packets are azimuth/time gaps", "[diagnostics][lidar_check][data]") {
  LIDARLOC_REQUIRE_PACKETS(packets, scans);
  Packets lossy;
  for (std::size_t k = 0; k < packets.size(); ++k)
    if (!(k >= 100 && k < 105) && k != 300) lossy.push_back(packets[k]);
  const LidarCheckResult r = check(lossy, 10.0);
  INFO(r.reason);
  CHECK(r.verdict == LidarCheckVerdict::packet_loss);
  REQUIRE(r.gaps.size() == 2);
  CHECK(r.gaps[0].packet == 100);  // arrival index of the packet after the gap
  CHECK(r.gaps[0].missing == 5);
  CHECK(r.gaps[0].azimuth_step_rad == Approx(6 * 2.39 * M_PI / 180.0).epsilon(0.02));
  CHECK(r.gaps[1].missing == 1);
  CHECK(r.missing_packets == 6);
  CHECK(r.measured_hz == Approx(10.0).margin(0.05));  // the rate is unaffected
  CHECK(!has_problem(r, LidarCheckVerdict::sweep_mismatch));

  // A drop longer than a turn (200 packets ≈ 1.3 turns): the time step says how many turns passed.
  Packets long_drop;
  for (std::size_t k = 0; k < packets.size(); ++k)
    if (k < 150 || k >= 350) long_drop.push_back(packets[k]);
  const LidarCheckResult r2 = check(long_drop, 10.0);
  CHECK(r2.verdict == LidarCheckVerdict::packet_loss);
  REQUIRE(r2.gaps.size() == 1);
  CHECK(r2.gaps[0].missing == 200);
  CHECK(r2.measured_hz == Approx(10.0).margin(0.05));
}

TEST_CASE("pre-logging check: duplicated and reordered packets", "[diagnostics][lidar_check][data]") {
  LIDARLOC_REQUIRE_PACKETS(packets, scans);
  Packets dup;
  for (std::size_t k = 0; k < packets.size(); ++k) {
    dup.push_back(packets[k]);
    if (k == 50) dup.push_back(packets[50]);   // immediate repeat
    if (k == 403) dup.push_back(packets[400]);  // a repeat three packets late
  }
  const LidarCheckResult r = check(dup, 10.0);
  INFO(r.reason);
  CHECK(r.verdict == LidarCheckVerdict::duplicate_packets);
  CHECK(r.duplicate_packets == 2);
  CHECK(r.first_duplicate_packet == 51);
  CHECK(r.gaps.empty());
  CHECK(r.measured_hz == Approx(10.0).margin(0.05));

  Packets swapped = packets;
  std::swap(swapped[10], swapped[11]);
  const LidarCheckResult r2 = check(swapped, 10.0);
  CHECK(r2.out_of_order_packets == 1);
  CHECK(has_problem(r2, LidarCheckVerdict::out_of_order));
  CHECK(has_problem(r2, LidarCheckVerdict::packet_loss));  // the late packet is dropped, leaving a gap
}

TEST_CASE("pre-logging check: malformed packets and too little data", "[diagnostics][lidar_check]") {
  test::StreamSpec spec;
  spec.seconds = 0.25;
  Packets packets = split(test::synthetic_stream(spec));
  packets[7][300] = 0x00;
  packets.push_back(std::vector<std::uint8_t>(100, 0xFF));  // a truncated tail
  const LidarCheckResult r = check(packets, 10.0);
  INFO(r.reason);
  CHECK(r.verdict == LidarCheckVerdict::malformed_packets);
  CHECK(r.malformed_packets == 2);
  CHECK(r.first_malformed_packet == 7);
  CHECK(r.first_malformed_status == Vlp16PacketStatus::bad_block_flag);
  CHECK(r.first_malformed_byte == 300);
  CHECK(r.reason.find("bad_block_flag at byte 300") != std::string::npos);

  LidarCheck empty;
  CHECK(empty.result().verdict == LidarCheckVerdict::insufficient_data);
  const Packets few(packets.begin(), packets.begin() + 2);
  CHECK(check(few, 10.0).verdict == LidarCheckVerdict::insufficient_data);
  const Packets short_run(packets.begin() + 10, packets.begin() + 100);  // 60 ms < one 0.1 s scan
  const LidarCheckResult r2 = check(short_run, 10.0);
  CHECK(r2.verdict == LidarCheckVerdict::insufficient_data);
  CHECK(r2.reason.find("less than one driver scan") != std::string::npos);
}

TEST_CASE("pre-logging check: synthetic streams at their own rate pass", "[diagnostics][lidar_check]") {
  const double hz = GENERATE(5.0, 10.0, 20.0);
  const auto mode = GENERATE(Vlp16ReturnMode::strongest, Vlp16ReturnMode::dual);
  test::StreamSpec spec;
  spec.rotation_hz = hz;
  spec.mode = mode;
  spec.seconds = 0.45;
  spec.start_us = vlp16_hour_us - 200000u;  // across the top of the hour
  const LidarCheckResult r = check(split(test::synthetic_stream(spec)), hz);
  INFO(hz << " Hz " << to_string(mode) << ": " << r.reason);
  CHECK(r.ok());
  CHECK(r.measured_hz == Approx(hz).epsilon(0.001));
  CHECK(r.packet_rate_hz == Approx(mode == Vlp16ReturnMode::dual ? 1507.1 : 753.5).epsilon(0.002));
  for (const auto& s : r.scans) CHECK(s.sweep_rad == Approx(2 * M_PI).epsilon(0.002));
}

TEST_CASE("pre-logging check on a decoded cloud with per-point time", "[diagnostics][lidar_check]") {
  // One rotation at 10 Hz → 2π; two rotations published as one 0.1 s scan (20 Hz firmware) → 4π.
  for (double hz : {10.0, 20.0}) {
    test::StreamSpec spec;
    spec.rotation_hz = hz;
    spec.seconds = 0.1;
    const auto stream = test::synthetic_stream(spec);
    Vlp16ScanParams sp;
    sp.cut = Vlp16ScanCut::manual;  // the driver's 0.1 s scan
    Vlp16ScanAssembler as(sp);
    PointCloud<float> cloud;
    for (std::size_t off = 0; off + vlp16_packet_size <= stream.size(); off += vlp16_packet_size)
      as.add_packet(stream.data() + off, vlp16_packet_size, cloud);
    REQUIRE(as.finish_scan(cloud));
    LidarCheckParams p;
    p.expected_hz = 10.0;
    const LidarCheckResult r = check_cloud_rotation(cloud.view(), p);
    INFO(hz << " Hz: " << r.reason);
    REQUIRE(r.scans.size() == 1);
    CHECK(r.scans[0].sweep_rad == Approx(2 * M_PI * hz / 10.0).epsilon(0.01));
    CHECK(r.measured_hz == Approx(hz).epsilon(0.01));
    CHECK(r.verdict == (hz == 10.0 ? LidarCheckVerdict::pass : LidarCheckVerdict::sweep_mismatch));
  }
  PointCloud<float> no_time;
  no_time.push_back(1.f, 0.f, 0.f);
  const LidarCheckResult r = check_cloud_rotation(no_time.view(), LidarCheckParams{});
  CHECK(r.verdict == LidarCheckVerdict::insufficient_data);
  CHECK(r.reason.find("time") != std::string::npos);
}

TEST_CASE("pre-logging check parameters validate", "[diagnostics][lidar_check]") {
  CHECK(LidarCheckParams{}.validate().ok());
  LidarCheckParams p;
  p.expected_hz = 0.0;
  CHECK(p.validate().message().find("expected_hz") != std::string::npos);
  p = {};
  p.rate_tolerance = 2.0;
  CHECK(p.validate().message().find("rate_tolerance") != std::string::npos);
  p = {};
  p.gap_factor = 1.0;
  CHECK(p.validate().message().find("gap_factor") != std::string::npos);
}
