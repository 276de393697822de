// VLP-16 packet decoder: header validation, closed-form geometry and timing on synthetic packets,
// dual-return handling, filters, malformed and random input.
#include <cmath>
#include <cstdint>
#include <vector>

#include <catch2/catch.hpp>

#include <lidarloc/core/rng.hpp>
#include <lidarloc/io/vlp16_scan_assembler.hpp>

#include "support/test_data.hpp"
#include "test_velodyne_data.hpp"
#include "lidarloc/core/result.hpp"

using namespace lidarloc;
using lidarloc::test::PacketBuilder;

namespace {

constexpr double kDeg = M_PI / 180.0;
// The factory VLP-16 vertical angles in laser order (manual, Table 9-1), degrees.
constexpr int kVertDeg[16] = {-15, 1, -13, 3, -11, 5, -9, 7, -7, 9, -5, 11, -3, 13, -1, 15};

std::uint16_t ring_of(int laser) { return std::uint16_t(laser % 2 == 0 ? laser / 2 : 8 + laser / 2); }

void uniform_azimuths(std::uint16_t (&az)[12], int start_cdeg, int step_cdeg, bool dual) {
  for (int b = 0; b < 12; ++b) {
    const int unit = dual ? b / 2 : b;
    az[b] = std::uint16_t(((start_cdeg + unit * step_cdeg) % 36000 + 36000) % 36000);
  }
}

}  // namespace

TEST_CASE("parse_vlp16_header accepts a good packet and names what is wrong with a bad one", "[io][velodyne]") {
  std::uint16_t az[12];
  uniform_azimuths(az, 1234, 40, true);
  PacketBuilder good(Vlp16ReturnMode::dual, az, 123456789u, 1000, 7);
  const Vlp16PacketHeader h = parse_vlp16_header(good.data(), good.size());
  REQUIRE(h.ok());
  CHECK(h.dual());
  CHECK(h.timestamp_us == 123456789u);
  CHECK(h.product_id == 0x22);
  CHECK(h.azimuth_cdeg[0] == 1234);
  CHECK(h.azimuth_cdeg[11] == 1234 + 5 * 40);

  SECTION("size") {
    CHECK(parse_vlp16_header(good.data(), 1205).status == Vlp16PacketStatus::wrong_size);
    CHECK(parse_vlp16_header(good.data(), 1205).error_byte == 1205);
    std::vector<std::uint8_t> longer = good.bytes;
    longer.push_back(0);
    CHECK(parse_vlp16_header(longer.data(), longer.size()).status == Vlp16PacketStatus::wrong_size);
    CHECK(parse_vlp16_header(nullptr, 0).status == Vlp16PacketStatus::wrong_size);
    CHECK(parse_vlp16_header(nullptr, 1206).status == Vlp16PacketStatus::wrong_size);
  }
  SECTION("block flag") {
    PacketBuilder bad = good;
    bad.bytes[500] = 0xFE;
    auto r = parse_vlp16_header(bad.data(), bad.size());
    CHECK(r.status == Vlp16PacketStatus::bad_block_flag);
    CHECK(r.error_byte == 500);
    bad = good;
    bad.bytes[1101] = 0xDD;  // 0xFFDD is the HDL-32/64 lower bank, not a VLP-16 block
    r = parse_vlp16_header(bad.data(), bad.size());
    CHECK(r.status == Vlp16PacketStatus::bad_block_flag);
    CHECK(r.error_byte == 1101);
  }
  SECTION("azimuth") {
    PacketBuilder bad = good;
    bad.bytes[302] = 0x40;  // 36000 = 0x8CA0
    bad.bytes[303] = 0x9C;
    const auto r = parse_vlp16_header(bad.data(), bad.size());
    CHECK(r.status == Vlp16PacketStatus::bad_azimuth);
    CHECK(r.error_byte == 302);
  }
  SECTION("return mode and product id") {
    PacketBuilder bad = good;
    bad.bytes[1204] = 0x3A;
    CHECK(parse_vlp16_header(bad.data(), bad.size()).status == Vlp16PacketStatus::unknown_return_mode);
    CHECK(parse_vlp16_header(bad.data(), bad.size()).error_byte == 1204);
    bad = good;
    bad.bytes[1205] = 0x28;  // VLP-32C
    CHECK(parse_vlp16_header(bad.data(), bad.size()).status == Vlp16PacketStatus::wrong_product_id);
    CHECK(parse_vlp16_header(bad.data(), bad.size(), 0).ok());  // 0 = any product
  }
  SECTION("the decoder emits nothing for a malformed packet") {
    PacketBuilder bad = good;
    bad.bytes[0] = 0;
    const Vlp16Decoder dec;
    Vlp16PacketPoints pts;
    const auto sum = dec.decode(bad.data(), bad.size(), pts);
    CHECK(sum.status() == Vlp16PacketStatus::bad_block_flag);
    CHECK(pts.count == 0);
    CHECK(std::string(to_string(sum.status())) == "bad_block_flag");
  }
}

TEST_CASE("single-return packet: geometry, azimuth interpolation, timing and rings in closed form", "[io][velodyne]") {
  const int start = GENERATE(1000, 35700);  // the second packet crosses 0°
  std::uint16_t az[12];
  uniform_azimuths(az, start, 40, false);
  PacketBuilder pkt(Vlp16ReturnMode::strongest, az, 5000000u, 5000, 50);  // 10 m everywhere
  pkt.set(3, 17, 2500, 200);  // block 3, sequence 1, laser 1: 5 m, retro-reflective
  const Vlp16Decoder dec;
  Vlp16PacketPoints pts;
  const auto sum = dec.decode(pkt.data(), pkt.size(), pts);
  REQUIRE(sum.ok());
  REQUIRE(pts.count == 384);
  CHECK(sum.points == 384);
  double prev_t = -1;
  for (std::size_t i = 0; i < pts.count; ++i) {
    const Vlp16Point& p = pts.points[i];
    const int b = p.block, f = p.sequence, s = p.laser;
    // Azimuth: block reading + 40 cdeg per 110.592 µs; block 11 extrapolates with the same step.
    const double alpha_cdeg = std::fmod(start + 40.0 * b + 40.0 * (f * 55.296 + s * 2.304) / 110.592, 36000.0);
    const double alpha = alpha_cdeg * M_PI / 18000.0;
    const double omega = kVertDeg[s] * kDeg;
    const double d = (b == 3 && f == 1 && s == 1) ? 5.0 : 10.0;
    INFO("block " << b << " seq " << f << " laser " << s);
    CHECK(p.azimuth_rad == Approx(alpha).margin(2e-6));
    CHECK(p.x == Approx(d * std::cos(omega) * std::cos(alpha)).margin(2e-5));
    CHECK(p.y == Approx(-d * std::cos(omega) * std::sin(alpha)).margin(2e-5));
    CHECK(p.z == Approx(d * std::sin(omega)).margin(2e-5));
    CHECK(p.distance_m == Approx(d).margin(1e-6));
    CHECK(p.ring == ring_of(s));
    CHECK(p.intensity == ((b == 3 && f == 1 && s == 1) ? 200 : 50));
    CHECK(p.kind == Vlp16Return::strongest);
    const double t = ((2 * b + f) * 55.296 + s * 2.304) * 1e-6;  // the VLP-16 timing table
    CHECK(p.time_offset_s == Approx(t).margin(1e-9));
    CHECK(double(p.time_offset_s) > prev_t);  // emitted in firing order
    prev_t = p.time_offset_s;
  }
  CHECK(sum.first_azimuth_rad == Approx(start * M_PI / 18000.0).margin(2e-6));
  CHECK(sum.last_azimuth_rad ==
        Approx(std::fmod(start + 40.0 * 11 + 40.0 * 39.0 / 48.0, 36000.0) * M_PI / 18000.0).margin(2e-6));
}

TEST_CASE("last-return packet and encoder jitter", "[io][velodyne]") {
  std::uint16_t az[12];
  uniform_azimuths(az, 20000, 40, false);
  az[6] = az[5];  // the encoder repeated a reading: block 5 does not move, block 6 catches up
  az[7] = std::uint16_t(az[6] - 2);  // and a reading slightly behind: a tiny backward step, not +359.98°
  PacketBuilder pkt(Vlp16ReturnMode::last, az, 0u, 1000, 1);
  Vlp16PacketPoints pts;
  REQUIRE(Vlp16Decoder().decode(pkt.data(), pkt.size(), pts).ok());
  REQUIRE(pts.count == 384);
  for (const auto& p : pts) {
    CHECK(p.kind == Vlp16Return::last);
    if (p.block == 5) CHECK(p.azimuth_rad == Approx(az[5] * M_PI / 18000.0).margin(2e-6));
    if (p.block == 6 && p.sequence == 1 && p.laser == 15)
      CHECK(p.azimuth_rad == Approx((az[6] - 2.0 * 39.0 / 48.0) * M_PI / 18000.0).margin(2e-6));
  }
}

TEST_CASE("dual-return packet: identical echoes once, distinct echoes twice, policies", "[io][velodyne]") {
  std::uint16_t az[12];
  uniform_azimuths(az, 9000, 40, true);
  PacketBuilder pkt(Vlp16ReturnMode::dual, az, 1000u, 0, 0);  // no returns except the ones set below
  // Pair 0 (blocks 0 = last, 1 = strongest), sequence 0:
  pkt.set(0, 0, 1000, 10), pkt.set(1, 0, 1000, 10);   // laser 0: one echo (identical)
  pkt.set(0, 1, 2000, 20), pkt.set(1, 1, 1500, 80);   // laser 1: strongest before the last
  pkt.set(0, 2, 2000, 90), pkt.set(1, 2, 1500, 30);   // laser 2: the last is the strongest
  pkt.set(0, 3, 0, 0), pkt.set(1, 3, 1500, 30);       // laser 3: one echo, in the odd block only
  // Pair 5 (blocks 10, 11), sequence 1, laser 15: identical; timing and extrapolation of the last pair.
  pkt.set(10, 31, 3000, 5), pkt.set(11, 31, 3000, 5);

  auto decode = [&](Vlp16DualReturns policy) {
    Vlp16DecoderParams prm;
    prm.dual_returns = policy;
    Vlp16PacketPoints pts;
    const auto sum = Vlp16Decoder(prm).decode(pkt.data(), pkt.size(), pts);
    REQUIRE(sum.ok());
    return std::vector<Vlp16Point>(pts.begin(), pts.end());
  };

  const auto both = decode(Vlp16DualReturns::both);
  REQUIRE(both.size() == 7);
  CHECK((both[0].laser == 0 && both[0].block == 0 && both[0].kind == Vlp16Return::dual_identical));
  CHECK((both[1].laser == 1 && both[1].block == 0 && both[1].kind == Vlp16Return::dual_last));
  CHECK((both[2].laser == 1 && both[2].block == 1 && both[2].kind == Vlp16Return::dual_strongest));
  CHECK((both[3].laser == 2 && both[3].block == 0 && both[3].kind == Vlp16Return::dual_last));
  CHECK((both[4].laser == 2 && both[4].block == 1 && both[4].kind == Vlp16Return::dual_second_strongest));
  CHECK((both[5].laser == 3 && both[5].block == 1 && both[5].kind == Vlp16Return::dual_identical));
  CHECK((both[6].laser == 15 && both[6].block == 10 && both[6].kind == Vlp16Return::dual_identical));
  // The two echoes of one firing share its direction and time.
  CHECK(both[1].azimuth_rad == both[2].azimuth_rad);
  CHECK(both[1].time_offset_s == both[2].time_offset_s);
  CHECK(both[1].distance_m == Approx(4.0f));
  CHECK(both[2].distance_m == Approx(3.0f));
  CHECK(both[2].x / both[1].x == Approx(0.75f));
  // Dual timing: a pair fires once, so pair 5 sequence 1 laser 15 is at (2·5 + 1)·55.296 + 15·2.304 µs.
  CHECK(both[6].time_offset_s == Approx((11 * 55.296 + 15 * 2.304) * 1e-6).margin(1e-9));
  // Pair 5 extrapolates pair 4's step of 40 cdeg.
  CHECK(both[6].azimuth_rad == Approx((9000 + 5 * 40 + 40.0 * 39.0 / 48.0) * M_PI / 18000.0).margin(2e-6));

  const auto last = decode(Vlp16DualReturns::last);
  REQUIRE(last.size() == 4);
  for (const auto& p : last) CHECK(p.block % 2 == 0);

  const auto strongest = decode(Vlp16DualReturns::strongest);
  REQUIRE(strongest.size() == 5);
  CHECK((strongest[0].laser == 0 && strongest[0].block == 0));
  CHECK((strongest[1].laser == 1 && strongest[1].block == 1));  // 80 > 20
  CHECK((strongest[2].laser == 2 && strongest[2].block == 0));  // 90 > 30
  CHECK((strongest[3].laser == 3 && strongest[3].block == 1));  // the only echo
  CHECK((strongest[4].laser == 15 && strongest[4].block == 10));
}

TEST_CASE("range and azimuth-window filters", "[io][velodyne]") {
  std::uint16_t az[12];
  uniform_azimuths(az, 0, 3000, false);  // blocks at 0°, 30°, …, 330°
  PacketBuilder pkt(Vlp16ReturnMode::strongest, az, 0u, 0, 0);
  pkt.set(0, 0, 150, 1);   // 0.300 m: at min_range, dropped (exclusive like the drivers)
  pkt.set(0, 1, 151, 1);   // 0.302 m: kept
  pkt.set(1, 0, 5000, 1);  // 10 m
  pkt.set(2, 0, 4000, 1);   // 8 m at 60°
  pkt.set(11, 0, 4000, 1);  // 8 m at 330°
  Vlp16DecoderParams prm;
  prm.max_range_m = 10.f;  // 10 m: dropped
  Vlp16PacketPoints pts;
  REQUIRE(Vlp16Decoder(prm).decode(pkt.data(), pkt.size(), pts).ok());
  REQUIRE(pts.count == 3);
  CHECK(pts.points[0].distance_m == Approx(0.302f));

  prm.max_range_m = 300.f;
  prm.min_azimuth_deg = 20.f;
  prm.max_azimuth_deg = 70.f;
  REQUIRE(Vlp16Decoder(prm).decode(pkt.data(), pkt.size(), pts).ok());
  REQUIRE(pts.count == 2);
  CHECK(pts.points[0].block == 1);
  CHECK(pts.points[1].block == 2);
  prm.min_azimuth_deg = 300.f;  // across 0°: [300°, 360°) ∪ [0°, 10°]
  prm.max_azimuth_deg = 10.f;
  REQUIRE(Vlp16Decoder(prm).decode(pkt.data(), pkt.size(), pts).ok());
  REQUIRE(pts.count == 2);
  CHECK(pts.points[0].block == 0);  // laser 1 fires 2.304 µs in: 0.625°
  CHECK(pts.points[1].block == 11);
}

TEST_CASE("decoder parameters validate and name the bad field", "[io][velodyne]") {
  CHECK(Vlp16DecoderParams{}.invalid_reason() == nullptr);
  Vlp16DecoderParams p;
  p.min_range_m = -1.f;
  CHECK(validate(p).message().find("min_range_m") != std::string::npos);
  p = {};
  p.max_range_m = 0.1f;
  CHECK(validate(p).message().find("max_range_m") != std::string::npos);
  p = {};
  p.max_azimuth_deg = 400.f;
  CHECK(validate(p).message().find("max_azimuth_deg") != std::string::npos);
  p = {};
  p.calibration.vertical_angle_rad[3] = std::nanf("");
  CHECK(validate(p).message().find("vertical_angle_rad") != std::string::npos);
  Vlp16ScanParams sp;
  sp.cut_azimuth_deg = 360.f;
  CHECK(validate(sp).message().find("cut_azimuth_deg") != std::string::npos);

  // Invalid parameters reach every call as invalid_params with the field's name (no assert).
  std::uint16_t az[12];
  uniform_azimuths(az, 1234, 40, false);
  const PacketBuilder pkt(Vlp16ReturnMode::strongest, az, 1000u, 1000, 7);
  const Vlp16Decoder decoder(p);
  REQUIRE(decoder.invalid_reason() != nullptr);
  Vlp16PacketPoints pts;
  const Vlp16PacketSummary sum = decoder.decode(pkt.data(), pkt.size(), pts);
  CHECK(sum.status() == Vlp16PacketStatus::invalid_params);
  CHECK(std::string(sum.reason()).find("vertical_angle_rad") != std::string::npos);
  CHECK(pts.count == 0);
  Vlp16ScanAssembler assembler(sp);
  PointCloudf scan;
  const Vlp16AddResult added = assembler.add_packet(pkt.data(), pkt.size(), scan);
  CHECK(added.packet.status() == Vlp16PacketStatus::invalid_params);
  CHECK(std::string(added.packet.reason()).find("cut_azimuth_deg") != std::string::npos);
  CHECK_FALSE(added.scan_completed);
  CHECK_FALSE(assembler.finish_scan(scan));
  // A good packet's summary has an empty reason; a bad one a static reason.
  const Vlp16PacketSummary good = Vlp16Decoder().decode(pkt.data(), pkt.size(), pts);
  CHECK(good.ok());
  CHECK(std::string(good.reason()).empty());
  CHECK(std::string(parse_vlp16_header(pkt.data(), 100).reason).find("1206") != std::string::npos);
}

TEST_CASE("the drivers' VLP16.yaml holds the default vertical-angle table", "[io][velodyne][data]") {
  LIDARLOC_REQUIRE_DATA(yaml, "nebula-vlp16/VLP16.yaml");
  Vlp16Calibration cal;
  cal.vertical_angle_rad.fill(0.f);
  REQUIRE(test::read_vlp16_yaml(yaml, cal));
  const Vlp16Calibration def;
  for (int i = 0; i < 16; ++i) {
    CHECK(cal.vertical_angle_rad[i] == Approx(def.vertical_angle_rad[i]).margin(1e-7));
    CHECK(cal.vertical_angle_rad[i] == Approx(kVertDeg[i] * kDeg).margin(1e-7));
    CHECK(cal.azimuth_offset_rad[i] == 0.f);
    CHECK(cal.distance_offset_m[i] == 0.f);
  }
  Vlp16DecoderParams prm;
  prm.calibration = cal;
  const Vlp16Decoder dec(prm);
  for (int i = 0; i < 16; ++i) CHECK(dec.ring_of_laser(i) == ring_of(i));
}

TEST_CASE("per-laser calibration offsets are applied", "[io][velodyne]") {
  std::uint16_t az[12];
  uniform_azimuths(az, 4500, 0, false);  // 45°, not moving
  PacketBuilder pkt(Vlp16ReturnMode::strongest, az, 0u, 0, 0);
  pkt.set(0, 4, 2000, 1);  // laser 4, 4 m
  Vlp16DecoderParams prm;
  prm.calibration.vertical_angle_rad[4] = 0.f;
  prm.calibration.azimuth_offset_rad[4] = float(5 * kDeg);
  prm.calibration.distance_offset_m[4] = 0.5f;
  prm.calibration.vertical_offset_m[4] = 0.01f;
  Vlp16PacketPoints pts;
  REQUIRE(Vlp16Decoder(prm).decode(pkt.data(), pkt.size(), pts).ok());
  REQUIRE(pts.count == 1);
  const Vlp16Point& p = pts.points[0];
  CHECK(p.distance_m == Approx(4.5f));
  CHECK(p.azimuth_rad == Approx(40 * kDeg).margin(1e-6));
  CHECK(p.x == Approx(4.5 * std::cos(40 * kDeg)).margin(1e-5));
  CHECK(p.y == Approx(-4.5 * std::sin(40 * kDeg)).margin(1e-5));
  CHECK(p.z == Approx(0.01f).margin(1e-6));
}

TEST_CASE("random and corrupted packets never crash the decoder", "[io][velodyne]") {
  Rng rng(20240611);
  const Vlp16Decoder dec;
  Vlp16PacketPoints pts;
  std::vector<std::uint8_t> buf;
  std::size_t ok = 0;
  for (int i = 0; i < 300; ++i) {  // random sizes and bytes
    buf.resize(rng.uniform_index(1400));
    for (auto& b : buf) b = std::uint8_t(rng.next_u32());
    const auto sum = dec.decode(buf.data(), buf.size(), pts);
    CHECK(!sum.ok());
    CHECK(pts.count == 0);
  }
  std::uint16_t az[12];
  uniform_azimuths(az, 100, 40, true);
  const PacketBuilder base(Vlp16ReturnMode::dual, az, 42u, 3000, 30);
  for (int i = 0; i < 2000; ++i) {  // a good packet with 1–8 random bytes changed
    buf = base.bytes;
    const int n = 1 + int(rng.uniform_index(8));
    for (int k = 0; k < n; ++k) buf[rng.uniform_index(std::uint32_t(buf.size()))] = std::uint8_t(rng.next_u32());
    const auto sum = dec.decode(buf.data(), buf.size(), pts);
    REQUIRE(pts.count <= vlp16_max_points_per_packet);
    if (!sum.ok()) {
      CHECK(pts.count == 0);
      continue;
    }
    ++ok;
    for (const auto& p : pts) {
      REQUIRE(std::isfinite(p.x));
      REQUIRE(std::isfinite(p.y));
      REQUIRE(std::isfinite(p.z));
      REQUIRE(p.azimuth_rad >= 0.f);
      REQUIRE(p.azimuth_rad < float(2 * M_PI));
      REQUIRE(p.distance_m < 300.f);
    }
  }
  CHECK(ok > 1000);  // most single-byte changes hit distances, which stay valid
}
