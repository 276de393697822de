// The VLP-16 decoder against the real recording and the driver's own decoded cloud
// (../shared/data/nebula-vlp16/, SOURCE.md): 603 dual-return packets, 4 rotations; the reference
// PCD is tier4/nebula's decoding of rotation 3 (min_range 0.3 m, max_range 300 m, cloud angle
// 0–359°). Each test states its match rate and fails when it drops below the figure measured when
// it was written.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include <catch2/catch.hpp>

#include <lidarloc/io/velodyne.hpp>

#include "support/test_data.hpp"
#include "test_velodyne_data.hpp"

using namespace lidarloc;
using lidarloc::test::NebulaRefPoint;

namespace {

struct Recording {
  std::vector<std::uint8_t> bytes;
  std::vector<int> scan_of_packet;
  std::vector<NebulaRefPoint> ref;
  std::size_t packets() const { return bytes.size() / vlp16_packet_size; }
  const std::uint8_t* packet(std::size_t k) const { return bytes.data() + k * vlp16_packet_size; }
};

bool load(Recording& r) {
  const std::string dir = test::data_path("nebula-vlp16/");
  if (!test::file_exists(dir + "vlp16_packets.bin") || !test::file_exists(dir + "1673400472138016708.pcd"))
    return false;
  r.bytes = test::read_bytes(dir + "vlp16_packets.bin");
  r.scan_of_packet = test::read_scan_index(dir + "vlp16_packets.txt");
  r.ref = test::read_nebula_reference(dir + "1673400472138016708.pcd");
  return true;
}

#define LIDARLOC_REQUIRE_RECORDING(rec)                                                       \
  Recording rec;                                                                              \
  if (!load(rec)) LIDARLOC_SKIP("nebula-vlp16 dataset absent (set LIDARLOC_DATA_DIR)");     \
  REQUIRE(rec.bytes.size() == 603 * vlp16_packet_size);                                       \
  REQUIRE(rec.ref.size() == 14831);

/// The decoding settings nebula used for the reference.
Vlp16DecoderParams reference_params(Vlp16AzimuthModel model) {
  Vlp16DecoderParams p;
  p.min_range_m = 0.3f;
  p.max_range_m = 300.f;
  p.min_azimuth_deg = 0.f;
  p.max_azimuth_deg = 359.f;
  p.azimuth_model = model;
  return p;
}

struct Candidate {
  float x, y, z;
  std::uint8_t intensity;
  std::uint16_t ring;
};

/// One-to-one greedy matching of every reference point to the nearest unused candidate of the same
/// ring (an intensity mismatch costs 1 m). Returns, per reference point, the candidate index and the
/// xyz distance.
std::vector<std::pair<std::size_t, double>> match(const std::vector<NebulaRefPoint>& ref,
                                                  const std::vector<Candidate>& mine) {
  std::vector<std::vector<std::size_t>> by_ring(16);
  for (std::size_t i = 0; i < mine.size(); ++i)
    if (mine[i].ring < 16) by_ring[mine[i].ring].push_back(i);
  std::vector<char> used(mine.size(), 0);
  std::vector<std::pair<std::size_t, double>> out(ref.size(), {SIZE_MAX, 1e9});
  for (std::size_t k = 0; k < ref.size(); ++k) {
    const NebulaRefPoint& r = ref[k];
    if (r.channel >= 16) continue;
    double best = 1e18;
    for (std::size_t i : by_ring[r.channel]) {
      if (used[i]) continue;
      const double dx = mine[i].x - r.x, dy = mine[i].y - r.y, dz = mine[i].z - r.z;
      const double cost = std::sqrt(dx * dx + dy * dy + dz * dz) + (mine[i].intensity != r.intensity ? 1.0 : 0.0);
      if (cost < best) {
        best = cost;
        out[k] = {i, std::sqrt(dx * dx + dy * dy + dz * dz)};
      }
    }
    if (out[k].first != SIZE_MAX) used[out[k].first] = 1;
  }
  return out;
}

std::vector<Candidate> candidates_of(const PointCloud<float>& c) {
  std::vector<Candidate> v(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) v[i] = {c.x[i], c.y[i], c.z[i], std::uint8_t(c.intensity[i]), c.ring[i]};
  return v;
}

/// Rotations cut at 0° from all 603 packets; the reference is the 4th (index 3).
std::vector<PointCloud<float>> assemble(const Recording& rec, const Vlp16DecoderParams& prm,
                                        std::vector<Vlp16ScanInfo>* infos = nullptr) {
  Vlp16ScanParams sp;
  sp.decoder = prm;
  Vlp16ScanAssembler as(sp);
  std::vector<PointCloud<float>> scans;
  PointCloud<float> out;
  for (std::size_t k = 0; k < rec.packets(); ++k) {
    const auto r = as.add_packet(rec.packet(k), vlp16_packet_size, out);
    REQUIRE(r.packet.ok());
    if (r.scan_completed) {
      scans.push_back(out);
      if (infos) infos->push_back(as.last_scan());
    }
  }
  return scans;
}

double rate(std::size_t n, std::size_t of) { return of ? double(n) / double(of) : 0.0; }

}  // namespace

TEST_CASE("VLP-16 reference: the nebula-compatible model reproduces the driver's cloud point for point",
          "[io][velodyne][data]") {
  LIDARLOC_REQUIRE_RECORDING(rec);
  std::vector<Vlp16ScanInfo> infos;
  const auto scans = assemble(rec, reference_params(Vlp16AzimuthModel::nebula), &infos);
  // Four rotations end inside the recording (the first is partial: it starts at 0.66°).
  REQUIRE(scans.size() == 4);
  CHECK(!infos[0].full_rotation);
  CHECK(infos[3].full_rotation);
  const PointCloud<float>& mine = scans[3];
  CHECK(infos[3].packets == 151);  // the 150 packets of scan 3 + the cut packet before it
  CHECK(infos[3].duration_s == Approx(0.1).margin(0.002));

  const auto m = match(rec.ref, candidates_of(mine));
  std::size_t xyz_ok = 0, intensity_ok = 0;
  double worst = 0;
  for (std::size_t k = 0; k < rec.ref.size(); ++k) {
    if (m[k].first == SIZE_MAX) continue;
    worst = std::max(worst, m[k].second);
    if (m[k].second <= 1e-3) ++xyz_ok;
    if (std::uint8_t(mine.intensity[m[k].first]) == rec.ref[k].intensity) ++intensity_ok;
  }
  const double r_xyz = rate(xyz_ok, rec.ref.size());
  WARN("nebula model vs reference: " << mine.size() << " points (reference " << rec.ref.size()
                                     << "); xyz within 1 mm: " << 100.0 * r_xyz << " % (worst "
                                     << worst * 1e3 << " mm); intensity and ring equal: "
                                     << 100.0 * rate(intensity_ok, rec.ref.size()) << " %");
  CHECK(mine.size() == rec.ref.size());
  CHECK(r_xyz == 1.0);  // measured: 100 %, worst 0.000 mm
  CHECK(intensity_ok == rec.ref.size());
  CHECK(worst < 1e-5);
}

TEST_CASE("VLP-16 reference: firing identity, timing and return types per packet", "[io][velodyne][data]") {
  LIDARLOC_REQUIRE_RECORDING(rec);
  // Rotation 3 = the tail of packet 452 (after the 0° cut) + packets 453..602 (up to the cut).
  const Vlp16Decoder nebula(reference_params(Vlp16AzimuthModel::nebula));
  const Vlp16Decoder manual(reference_params(Vlp16AzimuthModel::manual));
  struct Tagged {
    Vlp16Point p;
    std::size_t packet;
  };
  std::vector<Tagged> neb;
  std::map<std::tuple<std::size_t, int, int, int>, Vlp16Point> man;  // (packet, block, seq, laser)
  Vlp16PacketPoints buf;
  for (std::size_t k = 452; k < rec.packets(); ++k) {
    REQUIRE(nebula.decode(rec.packet(k), vlp16_packet_size, buf).ok());
    for (const auto& p : buf) neb.push_back({p, k});
    REQUIRE(manual.decode(rec.packet(k), vlp16_packet_size, buf).ok());
    for (const auto& p : buf) man[{k, p.block, p.sequence, p.laser}] = p;
  }
  std::vector<Candidate> cand(neb.size());
  for (std::size_t i = 0; i < neb.size(); ++i)
    cand[i] = {neb[i].p.x, neb[i].p.y, neb[i].p.z, neb[i].p.intensity, neb[i].p.ring};
  const auto m = match(rec.ref, cand);

  std::size_t exact = 0, time_ok = 0, kind_ok = 0, same_firing = 0, agree_n = 0, agree_ok = 0, other_n = 0,
              other_ok = 0;
  for (std::size_t k = 0; k < rec.ref.size(); ++k) {
    if (m[k].first == SIZE_MAX || m[k].second > 1e-5) continue;
    ++exact;
    const NebulaRefPoint& r = rec.ref[k];
    const Vlp16Point& p = neb[m[k].first].p;
    // nebula's time_stamp is the offset from the packet stamp from the *single-return* timing table
    // (block b at 2b·55.296 µs) although the packets are dual; we use the dual table (a pair fires
    // once). The same firing identity explains both (±150 ns: nebula subtracts two ~1.7e9 s doubles).
    const double nebula_table_ns = (2 * p.block + p.sequence) * 55296.0 + p.laser * 2304.0;
    if (std::abs(double(r.time_stamp_ns) - nebula_table_ns) <= 150.0) ++time_ok;
    const double dual_table_s = ((2 * (p.block / 2) + p.sequence) * 55.296 + p.laser * 2.304) * 1e-6;
    if (std::abs(double(p.time_offset_s) - dual_table_s) < 1e-9) ++same_firing;
    // Return types: nebula's IDENTICAL (6) — both blocks agree, or one is empty — is our
    // dual_identical; its FIRST/LAST × WEAK/STRONGEST codes are our two distinct echoes.
    if ((r.return_type == 6) == (p.kind == Vlp16Return::dual_identical)) ++kind_ok;
    // The manual model agrees with nebula wherever nebula follows the manual (dual even blocks
    // 0–8); elsewhere nebula skips the interpolation (block 10) or takes the next pair's azimuth
    // (odd blocks), at most one pair step (0.4° at 10 Hz) away.
    const auto it = man.find({neb[m[k].first].packet, p.block, p.sequence, p.laser});
    if (it == man.end()) continue;
    const double dx = it->second.x - r.x, dy = it->second.y - r.y, dz = it->second.z - r.z;
    const double err = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double quantum = double(r.distance) * (0.005 * M_PI / 180.0);  // nebula rounds to 0.01°
    if (p.block % 2 == 0 && p.block < 10) {
      ++agree_n;
      if (err <= 1e-3 + quantum) ++agree_ok;
    } else {
      ++other_n;
      if (err <= 1e-3 + double(r.distance) * (0.41 * M_PI / 180.0)) ++other_ok;
    }
  }
  WARN("per packet: " << exact << "/" << rec.ref.size() << " reference points reproduced exactly; time = "
                      << "nebula's table for the decoded firing: " << 100.0 * rate(time_ok, exact)
                      << " %; return type agrees: " << 100.0 * rate(kind_ok, exact)
                      << " %; manual model within 1 mm (+0.005° rounding) on blocks 0,2,..,8: "
                      << 100.0 * rate(agree_ok, agree_n) << " % of " << agree_n
                      << "; within one pair step on blocks 10 and odd: " << 100.0 * rate(other_ok, other_n)
                      << " % of " << other_n);
  CHECK(exact == rec.ref.size());
  CHECK(time_ok == exact);
  CHECK(same_firing == exact);
  CHECK(kind_ok == exact);
  CHECK(agree_ok == agree_n);
  CHECK(agree_n > 12000);
  CHECK(other_ok == other_n);
}

TEST_CASE("VLP-16 reference: the manual model against the driver's cloud", "[io][velodyne][data]") {
  LIDARLOC_REQUIRE_RECORDING(rec);
  const auto scans = assemble(rec, reference_params(Vlp16AzimuthModel::manual));
  REQUIRE(scans.size() == 4);
  const PointCloud<float>& mine = scans[3];
  const auto m = match(rec.ref, candidates_of(mine));
  std::size_t within_1mm = 0, within_step = 0;
  for (std::size_t k = 0; k < rec.ref.size(); ++k) {
    if (m[k].first == SIZE_MAX) continue;
    const double d = rec.ref[k].distance;
    if (m[k].second <= 1e-3 + d * (0.005 * M_PI / 180.0)) ++within_1mm;
    if (m[k].second <= 1e-3 + d * (0.41 * M_PI / 180.0)) ++within_step;
  }
  const double r1 = rate(within_1mm, rec.ref.size()), r2 = rate(within_step, rec.ref.size());
  WARN("manual model vs reference: " << mine.size() << " points (reference " << rec.ref.size()
                                     << "); within 1 mm (+0.005° rounding): " << 100.0 * r1
                                     << " %; within one pair step (0.41°): " << 100.0 * r2 << " %");
  // Measured when written: 14841 points, 85.0 % within 1 mm (the reference's block-10 and odd-block
  // points are the rest, see the per-packet test), 99.98 % within one pair step (cut edges).
  CHECK(std::abs(double(mine.size()) - double(rec.ref.size())) <= 0.002 * double(rec.ref.size()));
  CHECK(r1 >= 0.84);
  CHECK(r2 >= 0.999);
  // Times run from the rotation's first packet over one rotation (≈ 0.1 s at 10 Hz).
  double tmin = 1e9, tmax = -1e9;
  for (double t : mine.time) tmin = std::min(tmin, t), tmax = std::max(tmax, t);
  CHECK(tmin >= 0.0);
  CHECK(tmax == Approx(0.1).margin(0.002));
}

TEST_CASE("VLP-16 reference: rotations cut by the recorded scan index", "[io][velodyne][data]") {
  LIDARLOC_REQUIRE_RECORDING(rec);
  REQUIRE(rec.scan_of_packet.size() == rec.packets());
  Vlp16ScanParams sp;
  sp.cut = Vlp16ScanCut::manual;
  Vlp16ScanAssembler as(sp);
  const Vlp16Decoder dec(sp.decoder);
  PointCloud<float> out;
  std::vector<std::size_t> sizes;
  std::size_t expected = 0;
  Vlp16PacketPoints buf;
  for (std::size_t k = 0; k < rec.packets(); ++k) {
    if (k > 0 && rec.scan_of_packet[k] != rec.scan_of_packet[k - 1]) {
      REQUIRE(as.finish_scan(out));
      sizes.push_back(out.size());
      CHECK(out.size() == expected);
      expected = 0;
    }
    CHECK(!as.add_packet(rec.packet(k), vlp16_packet_size, out).scan_completed);  // never by azimuth
    expected += dec.decode(rec.packet(k), vlp16_packet_size, buf).points;
  }
  REQUIRE(as.finish_scan(out));
  CHECK(out.size() == expected);
  CHECK(as.last_scan().packets == 150);  // scan 3 of the bag holds 150 packets
  sizes.push_back(out.size());
  CHECK(sizes.size() == 4);
  CHECK(!as.finish_scan(out));  // nothing left
}
