// Vlp16ScanAssembler on synthetic streams: rotations cut exactly at the azimuth, nothing lost or
// duplicated across cuts, per-point time, the top-of-hour wrap, malformed packets, buffer reuse.
#include <cmath>
#include <cstdint>
#include <set>
#include <vector>

#include <catch2/catch.hpp>

#include <lidarloc/io/vlp16_scan_assembler.hpp>

#include "test_velodyne_data.hpp"

using namespace lidarloc;
using lidarloc::test::StreamSpec;

namespace {

/// Velodyne azimuth of a REP-103 point (clockwise from x), [0, 2π).
double velodyne_azimuth(float x, float y) {
  double a = std::atan2(-double(y), double(x));
  return a < 0 ? a + 2 * M_PI : a;
}

double phase_from(double azimuth, double cut) {
  double a = std::fmod(azimuth - cut, 2 * M_PI);
  return a < 0 ? a + 2 * M_PI : a;
}

struct Assembled {
  std::vector<PointCloud<float>> scans;
  std::vector<Vlp16ScanInfo> infos;
  std::size_t pending = 0;
  std::size_t decoded = 0;  // points a plain per-packet decode gives
};

Assembled run(const std::vector<std::uint8_t>& stream, const Vlp16ScanParams& sp) {
  Assembled a;
  Vlp16ScanAssembler as(sp);
  const Vlp16Decoder dec(sp.decoder);
  Vlp16PacketPoints buf;
  PointCloud<float> out;
  for (std::size_t off = 0; off + vlp16_packet_size <= stream.size(); off += vlp16_packet_size) {
    a.decoded += dec.decode(stream.data() + off, vlp16_packet_size, buf).points;
    if (as.add_packet(stream.data() + off, vlp16_packet_size, out).scan_completed) {
      a.scans.push_back(out);
      a.infos.push_back(as.last_scan());
    }
  }
  a.pending = as.pending_points();
  return a;
}

}  // namespace

TEST_CASE("rotations are cut exactly at the azimuth, with nothing lost or duplicated", "[io][velodyne]") {
  const auto mode = GENERATE(Vlp16ReturnMode::strongest, Vlp16ReturnMode::dual);
  const float cut_deg = GENERATE(0.f, 90.f, 359.5f);
  StreamSpec spec;
  spec.mode = mode;
  spec.seconds = 0.36;
  const auto stream = test::synthetic_stream(spec);
  Vlp16ScanParams sp;
  sp.cut_azimuth_deg = cut_deg;
  const Assembled a = run(stream, sp);
  INFO("mode " << to_string(mode) << ", cut " << cut_deg << "°");
  REQUIRE(a.scans.size() >= 3);  // 3.6 rotations: a partial one, then full ones

  std::size_t total = a.pending;
  for (const auto& s : a.scans) total += s.size();
  CHECK(total == a.decoded);

  const double cut = double(cut_deg) * M_PI / 180.0;
  // A full rotation at 10 Hz: one point per laser every 55.296 µs·2 (dual: two echoes on odd lasers).
  const double per_rotation = 0.1e6 / 55.296 * 16 * (mode == Vlp16ReturnMode::dual ? 1.5 : 1.0);
  for (std::size_t k = 0; k < a.scans.size(); ++k) {
    const PointCloud<float>& s = a.scans[k];
    const Vlp16ScanInfo& info = a.infos[k];
    REQUIRE(s.has_intensity);
    REQUIRE(s.has_ring);
    REQUIRE(s.has_time);
    CHECK(info.points == s.size());
    CHECK(info.full_rotation == (k > 0));
    double first_phase = 10, last_phase = -1, prev_t = -1;
    bool sorted = true;
    for (std::size_t i = 0; i < s.size(); ++i) {
      const double ph = phase_from(velodyne_azimuth(s.x[i], s.y[i]), cut);
      if (i == 0) first_phase = ph;
      last_phase = ph;
      if (s.time[i] < prev_t - 1e-12) sorted = false;
      prev_t = s.time[i];
    }
    CHECK(sorted);
    CHECK(s.time.front() >= 0.0);
    CHECK(s.time.back() <= info.duration_s + 1e-9);
    if (!info.full_rotation) continue;
    // Starts just after the cut and ends just before it: one 0.2° firing step at 10 Hz.
    CHECK(first_phase < 0.25 * M_PI / 180.0);
    CHECK(last_phase > 2 * M_PI - 0.25 * M_PI / 180.0);
    CHECK(double(s.size()) == Approx(per_rotation).epsilon(0.003));
    CHECK(s.time.back() == Approx(0.1).margin(0.0015));
  }
}

TEST_CASE("point times run on across the top-of-hour wrap", "[io][velodyne]") {
  StreamSpec spec;
  spec.start_us = vlp16_hour_us - 150000u;  // 0.15 s before the wrap
  spec.seconds = 0.36;
  const Assembled a = run(test::synthetic_stream(spec), Vlp16ScanParams{});
  REQUIRE(a.scans.size() >= 3);
  bool crossed = false;
  for (std::size_t k = 1; k < a.scans.size(); ++k) {
    const auto& s = a.scans[k];
    CHECK(s.time.front() >= 0.0);
    CHECK(s.time.back() == Approx(0.1).margin(0.0015));
    if (a.infos[k].start_timestamp_us < a.infos[k - 1].start_timestamp_us) crossed = true;
  }
  CHECK(crossed);
  CHECK(vlp16_time_delta_s(vlp16_hour_us - 1000u, 500u) == Approx(0.0015));
  CHECK(vlp16_time_delta_s(500u, vlp16_hour_us - 1000u) == Approx(-0.0015));
}

TEST_CASE("malformed packets in a stream are counted and skipped", "[io][velodyne]") {
  StreamSpec spec;
  spec.seconds = 0.25;
  auto stream = test::synthetic_stream(spec);
  const std::size_t victim = 200;  // inside the second rotation
  stream[victim * vlp16_packet_size + 300] = 0x00;  // block 3's flag
  Vlp16ScanAssembler as;
  PointCloud<float> out;
  std::size_t bad = 0, completed = 0;
  for (std::size_t k = 0; k * vlp16_packet_size < stream.size(); ++k) {
    const auto r = as.add_packet(stream.data() + k * vlp16_packet_size, vlp16_packet_size, out);
    if (!r.packet.ok()) {
      ++bad;
      CHECK(r.packet.status() == Vlp16PacketStatus::bad_block_flag);
      CHECK(r.packet.header.error_byte == 300);
    }
    if (r.scan_completed && ++completed == 2) CHECK(as.last_scan().malformed_packets == 1);
  }
  CHECK(bad == 1);
  CHECK(completed == 2);
  // A short read is malformed too, never a crash.
  CHECK(as.add_packet(stream.data(), 100, out).packet.status() == Vlp16PacketStatus::wrong_size);
  CHECK(as.add_packet(nullptr, 0, out).packet.status() == Vlp16PacketStatus::wrong_size);
  as.reset();
  CHECK(as.pending_points() == 0);
  CHECK(!as.finish_scan(out));
}

TEST_CASE("the assembler recycles the caller's cloud: no buffer grows after warm-up", "[io][velodyne]") {
  StreamSpec spec;
  spec.seconds = 1.05;  // ten rotations
  const auto stream = test::synthetic_stream(spec);
  Vlp16ScanParams sp;
  Vlp16ScanAssembler as(sp);
  PointCloud<float> out;
  std::set<const float*> warm, later;
  std::size_t completed = 0, cap_warm = 0;
  bool grew = false;
  for (std::size_t off = 0; off + vlp16_packet_size <= stream.size(); off += vlp16_packet_size) {
    if (!as.add_packet(stream.data() + off, vlp16_packet_size, out).scan_completed) continue;
    ++completed;
    if (completed <= 4) {
      warm.insert(out.x.data());
      cap_warm = std::max(cap_warm, out.x.capacity());
    } else {
      later.insert(out.x.data());
      if (out.x.capacity() > cap_warm) grew = true;
    }
  }
  REQUIRE(completed >= 9);
  CHECK(!grew);
  for (const float* p : later) CHECK(warm.count(p) == 1);  // the same three buffers take turns
  CHECK(warm.size() <= 3);
}
