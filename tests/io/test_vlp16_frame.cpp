// Vlp16Frame (x, y, z float + the reflectivity byte + ring + time) and Vlp16FrameAssembler:
// rotations assembled into the byte layout hold exactly the points of the PointCloud<float>
// assembler (the general path, which tests/io compares with the nebula reference cloud) — on
// the real recording (both azimuth models, both dual-return selections) and on a synthetic
// stream; the frame's view has a uint8 intensity; assign() converts float clouds losslessly or
// says which point it cannot; a reused assembler allocates nothing once it has seen a rotation.
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include <lidarloc/io/vlp16_scan_assembler.hpp>
#include <lidarloc/io/vlp16_frame.hpp>

#include "support/allocation_counter.hpp"
#include "support/test_data.hpp"
#include "test_velodyne_data.hpp"

namespace {

struct Vlp16FramePair {
  std::vector<lidarloc::PointCloud<float>> clouds;
  std::vector<lidarloc::Vlp16Frame> frames;
  std::vector<lidarloc::Vlp16ScanInfo> cloud_infos, frame_infos;
};

/// Feeds the same packets to both assemblers.
Vlp16FramePair vlp16_frame_assemble_both(const std::vector<std::uint8_t>& stream, const lidarloc::Vlp16ScanParams& sp) {
  using namespace lidarloc;
  Vlp16FramePair out;
  Vlp16ScanAssembler ac(sp);
  Vlp16FrameAssembler af(sp);
  PointCloud<float> cloud;
  Vlp16Frame frame;
  for (std::size_t off = 0; off + vlp16_packet_size <= stream.size(); off += vlp16_packet_size) {
    const Vlp16AddResult rc = ac.add_packet(stream.data() + off, vlp16_packet_size, cloud);
    const Vlp16AddResult rf = af.add_packet(stream.data() + off, vlp16_packet_size, frame);
    REQUIRE(rc.packet.status() == rf.packet.status());
    REQUIRE(rc.packet.points == rf.packet.points);
    REQUIRE(rc.scan_completed == rf.scan_completed);
    if (rc.scan_completed) {
      out.clouds.push_back(cloud);
      out.frames.push_back(frame);
      out.cloud_infos.push_back(ac.last_scan());
      out.frame_infos.push_back(af.last_scan());
    }
  }
  if (ac.finish_scan(cloud)) out.clouds.push_back(cloud);
  if (af.finish_scan(frame)) out.frames.push_back(frame);
  return out;
}

/// Point by point: the same coordinates, the byte equal to the float intensity, ring and time.
/// Both come from the same decoder, so the coordinates agree to the bit; the margin only keeps
/// the test independent of how a compiler contracts the two instantiations.
void vlp16_frame_check_same(const lidarloc::PointCloud<float>& c, const lidarloc::Vlp16Frame& f) {
  REQUIRE(c.size() == f.size());
  REQUIRE(f.has_ring);
  REQUIRE(f.has_time);
  REQUIRE(f.intensity.size() == f.size());
  std::size_t bad = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const bool same = std::abs(c.x[i] - f.x[i]) <= 1e-6f && std::abs(c.y[i] - f.y[i]) <= 1e-6f &&
                      std::abs(c.z[i] - f.z[i]) <= 1e-6f && c.intensity[i] == float(f.intensity[i]) &&
                      c.ring[i] == f.ring[i] && std::abs(c.time[i] - f.time[i]) <= 1e-12;
    bad += same ? 0 : 1;
  }
  CHECK(bad == 0);
  const lidarloc::PointView v = f.view();
  REQUIRE(v.size() == f.size());
  CHECK(v.intensity.type == lidarloc::DataType::uint8);
  CHECK(v.intensity.stride == 1);
  CHECK(v.has_ring());
  CHECK(v.has_time());
}

}  // namespace

TEST_CASE("Vlp16FrameAssembler on the real packets: the same points as the float assembler",
          "[io][velodyne][vlp16_frame][data]") {
  using namespace lidarloc;
  LIDARLOC_REQUIRE_DATA(path, "nebula-vlp16/vlp16_packets.bin");
  const std::vector<std::uint8_t> bytes = test::read_bytes(path);
  REQUIRE(bytes.size() == 603 * vlp16_packet_size);
  for (const Vlp16AzimuthModel model : {Vlp16AzimuthModel::manual, Vlp16AzimuthModel::nebula}) {
    for (const Vlp16DualReturns dual : {Vlp16DualReturns::both, Vlp16DualReturns::strongest}) {
      Vlp16ScanParams sp;
      sp.decoder.azimuth_model = model;
      sp.decoder.dual_returns = dual;
      const Vlp16FramePair p = vlp16_frame_assemble_both(bytes, sp);
      REQUIRE(p.clouds.size() == p.frames.size());
      REQUIRE(p.clouds.size() >= 4);
      for (std::size_t k = 0; k < p.clouds.size(); ++k) {
        INFO("rotation " << k);
        vlp16_frame_check_same(p.clouds[k], p.frames[k]);
      }
      for (std::size_t k = 0; k < p.cloud_infos.size(); ++k) {
        CHECK(p.cloud_infos[k].points == p.frame_infos[k].points);
        CHECK(p.cloud_infos[k].packets == p.frame_infos[k].packets);
        CHECK(p.cloud_infos[k].start_timestamp_us == p.frame_infos[k].start_timestamp_us);
        CHECK(p.cloud_infos[k].duration_s == Approx(p.frame_infos[k].duration_s).margin(1e-12));
      }
      // Reflective returns exist in this indoor scene (≈ 2,200 at ≥ 100): the bytes are real.
      std::size_t bright = 0;
      for (const std::uint8_t b : p.frames[1].intensity) bright += b >= 100 ? 1 : 0;
      CHECK(bright > 500);
    }
  }
}

TEST_CASE("Vlp16FrameAssembler on a synthetic stream, single and dual return", "[io][velodyne][vlp16_frame]") {
  using namespace lidarloc;
  for (const Vlp16ReturnMode mode : {Vlp16ReturnMode::strongest, Vlp16ReturnMode::dual}) {
    test::StreamSpec spec;
    spec.mode = mode;
    spec.seconds = 0.25;
    const std::vector<std::uint8_t> stream = test::synthetic_stream(spec);
    const Vlp16FramePair p = vlp16_frame_assemble_both(stream, Vlp16ScanParams{});
    REQUIRE(p.frames.size() >= 2);
    REQUIRE(p.clouds.size() == p.frames.size());
    for (std::size_t k = 0; k < p.frames.size(); ++k) vlp16_frame_check_same(p.clouds[k], p.frames[k]);
    // Reflectivity 10 × laser id, stored as the byte.
    for (std::size_t i = 0; i < p.frames[0].size(); i += 97) CHECK(p.frames[0].intensity[i] % 10 == 0);
  }
}

TEST_CASE("a reused Vlp16FrameAssembler allocates nothing once it has seen a rotation",
          "[io][velodyne][vlp16_frame][alloc]") {
  using namespace lidarloc;
  test::StreamSpec spec;
  spec.mode = Vlp16ReturnMode::dual;
  spec.seconds = 0.75;
  const std::vector<std::uint8_t> stream = test::synthetic_stream(spec);
  Vlp16ScanParams sp;
  sp.reserve_points = 40000;
  Vlp16FrameAssembler as(sp);
  Vlp16Frame out;
  std::size_t off = 0;
  int completed = 0;
  for (; off + vlp16_packet_size <= stream.size() && completed < 3; off += vlp16_packet_size)
    if (as.add_packet(stream.data() + off, vlp16_packet_size, out).scan_completed) ++completed;
  REQUIRE(completed == 3);
  int later = 0;
  const std::size_t n = test::count_allocations([&] {
    for (; off + vlp16_packet_size <= stream.size(); off += vlp16_packet_size)
      if (as.add_packet(stream.data() + off, vlp16_packet_size, out).scan_completed) ++later;
  });
  CHECK(later >= 2);
  CHECK(n == 0);
}

TEST_CASE("Vlp16Frame::assign: lossless from integer intensities, refused otherwise", "[io][vlp16_frame]") {
  using namespace lidarloc;
  PointCloudf c;
  c.has_intensity = c.has_ring = true;
  for (int k = 0; k < 300; ++k)
    c.push_back(float(k) * 0.01f, -float(k) * 0.02f, 0.5f, float(k % 256), std::uint16_t(k % 16));
  c.x[7] = std::numeric_limits<float>::quiet_NaN();
  Vlp16Frame f;
  REQUIRE(f.assign(c.view()).ok());
  REQUIRE(f.size() == c.size());
  CHECK(f.has_ring);
  CHECK_FALSE(f.has_time);
  CHECK(f.time.empty());
  CHECK(std::isnan(f.x[7]));
  for (std::size_t i = 0; i < c.size(); ++i) {
    CHECK(float(f.intensity[i]) == c.intensity[i]);
    CHECK(f.ring[i] == c.ring[i]);
  }
  const PointView v = f.view();
  CHECK(v.intensity.type == DataType::uint8);
  CHECK_FALSE(v.has_time());
  CHECK(v.intensity_at(255) == 255.f);

  for (const float bad : {100.5f, -1.f, 256.f, std::numeric_limits<float>::quiet_NaN()}) {
    PointCloudf d = c;
    d.intensity[42] = bad;
    const Status s = f.assign(d.view());
    CHECK_FALSE(s.ok());
    CHECK(s.message().find("point 42") != std::string::npos);
    CHECK(f.empty());
  }
  PointCloudf no_intensity = c;
  no_intensity.has_intensity = false;
  no_intensity.intensity.clear();
  CHECK(f.assign(no_intensity.view()).code() == ErrorCode::invalid_argument);
  CHECK(f.assign(PointView{}).ok());
  CHECK(f.empty());
  CHECK(f.view().empty());
}
