#pragma once
// Test-only helpers for the VLP-16 decoder tests: the real packets of
// ../shared/data/nebula-vlp16/ (see its SOURCE.md), a reader for the reference PCD's fixed binary
// layout, a tiny reader for the VLP16.yaml calibration values, and a synthetic packet builder.

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include <lidarloc/io/vlp16_scan_assembler.hpp>

namespace lidarloc::test {

inline std::vector<std::uint8_t> read_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<std::uint8_t>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

/// scan_index of each packet, from vlp16_packets.txt (`scan_index packet_index sec nsec` lines).
inline std::vector<int> read_scan_index(const std::string& path) {
  std::vector<int> scans;
  std::ifstream f(path);
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    int s = -1;
    if (ss >> s) scans.push_back(s);
  }
  return scans;
}

/// One point of nebula's reference cloud: PCD binary, 32 bytes per point,
/// x y z (F4) intensity return_type (U1) channel (U2) azimuth elevation distance (F4) time_stamp (U4).
struct NebulaRefPoint {
  float x, y, z;
  std::uint8_t intensity, return_type;
  std::uint16_t channel;
  float azimuth, elevation, distance;
  std::uint32_t time_stamp_ns;
};

/// Parses the reference PCD (the layout is fixed, SOURCE.md); empty on any surprise.
inline std::vector<NebulaRefPoint> read_nebula_reference(const std::string& path) {
  const std::vector<std::uint8_t> bytes = read_bytes(path);
  const std::string text(bytes.begin(), bytes.end());
  const std::string marker = "DATA binary\n";
  const std::size_t at = text.find(marker);
  std::vector<NebulaRefPoint> pts;
  if (at == std::string::npos || text.find("FIELDS x y z intensity return_type channel azimuth elevation "
                                           "distance time_stamp") == std::string::npos)
    return pts;
  const std::size_t body = at + marker.size();
  const std::size_t n = (bytes.size() - body) / 32;
  pts.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint8_t* p = bytes.data() + body + 32 * k;
    NebulaRefPoint& r = pts[k];
    std::memcpy(&r.x, p, 4);
    std::memcpy(&r.y, p + 4, 4);
    std::memcpy(&r.z, p + 8, 4);
    r.intensity = p[12];
    r.return_type = p[13];
    std::memcpy(&r.channel, p + 14, 2);
    std::memcpy(&r.azimuth, p + 16, 4);
    std::memcpy(&r.elevation, p + 20, 4);
    std::memcpy(&r.distance, p + 24, 4);
    std::memcpy(&r.time_stamp_ns, p + 28, 4);
  }
  return pts;
}

/// Reads the per-laser values of a VLP16.yaml-style calibration (`laser_id`, `vert_correction`,
/// `rot_correction`, `dist_correction`, `vert_offset_correction` lines) into a Vlp16Calibration.
/// Returns false when a laser is missing. Enough for the drivers' files; not a YAML parser.
inline bool read_vlp16_yaml(const std::string& path, Vlp16Calibration& cal) {
  std::ifstream f(path);
  std::string line;
  int laser = -1;
  double vert[16] = {}, rot[16] = {}, dist[16] = {}, voff[16] = {};
  bool seen[16] = {};
  auto value_of = [](const std::string& l, const char* key, double& v) {
    const std::size_t k = l.find(key);
    if (k == std::string::npos) return false;
    const std::size_t colon = l.find(':', k);
    if (colon == std::string::npos) return false;
    v = std::strtod(l.c_str() + colon + 1, nullptr);
    return true;
  };
  // The fields of one laser come between "- {" and "}" in any order: collect, then assign.
  double v = 0;
  double cur_vert = 0, cur_rot = 0, cur_dist = 0, cur_voff = 0;
  while (std::getline(f, line)) {
    if (line.find('}') != std::string::npos) {
      if (laser >= 0 && laser < 16) {
        vert[laser] = cur_vert;
        rot[laser] = cur_rot;
        dist[laser] = cur_dist;
        voff[laser] = cur_voff;
        seen[laser] = true;
      }
      laser = -1;
      cur_vert = cur_rot = cur_dist = cur_voff = 0;
      continue;
    }
    if (value_of(line, "laser_id", v)) laser = int(v);
    else if (value_of(line, "vert_offset_correction", v)) cur_voff = v;
    else if (value_of(line, "vert_correction", v)) cur_vert = v;
    else if (value_of(line, "rot_correction", v)) cur_rot = v;
    else if (line.find("dist_correction_") == std::string::npos && value_of(line, "dist_correction", v)) cur_dist = v;
  }
  for (int i = 0; i < 16; ++i) {
    if (!seen[i]) return false;
    cal.vertical_angle_rad[i] = float(vert[i]);
    cal.azimuth_offset_rad[i] = float(rot[i]);
    cal.distance_offset_m[i] = float(dist[i]);
    cal.vertical_offset_m[i] = float(voff[i]);
  }
  return true;
}

/// Builds a well-formed packet: block b gets azimuth az_cdeg[b], every channel distance `raw`
/// (2 mm units) and reflectivity `refl`; the caller edits the bytes afterwards.
struct PacketBuilder {
  std::vector<std::uint8_t> bytes = std::vector<std::uint8_t>(vlp16_packet_size, 0);

  PacketBuilder(Vlp16ReturnMode mode, const std::uint16_t (&az_cdeg)[12], std::uint32_t timestamp_us,
                std::uint16_t raw = 0, std::uint8_t refl = 0) {
    for (int b = 0; b < 12; ++b) {
      bytes[100 * b] = 0xFF;
      bytes[100 * b + 1] = 0xEE;
      bytes[100 * b + 2] = std::uint8_t(az_cdeg[b] & 0xFF);
      bytes[100 * b + 3] = std::uint8_t(az_cdeg[b] >> 8);
      for (int c = 0; c < 32; ++c) set(b, c, raw, refl);
    }
    for (int i = 0; i < 4; ++i) bytes[1200 + i] = std::uint8_t(timestamp_us >> (8 * i));
    bytes[1204] = std::uint8_t(mode);
    bytes[1205] = vlp16_product_id;
  }
  void set(int block, int channel, std::uint16_t raw, std::uint8_t refl) {
    std::uint8_t* p = bytes.data() + 100 * block + 4 + 3 * channel;
    p[0] = std::uint8_t(raw & 0xFF);
    p[1] = std::uint8_t(raw >> 8);
    p[2] = refl;
  }
  const std::uint8_t* data() const { return bytes.data(); }
  std::size_t size() const { return bytes.size(); }
};

/// A synthetic, perfectly regular VLP-16 stream: the sensor turns at `rotation_hz`, blocks fire
/// on the manual's schedule (110.592 µs per block, or per block pair in dual mode), encoder
/// readings are the true azimuth at each block's first firing rounded to 0.01°. Every laser
/// returns (5 m + 1 cm per laser id, reflectivity 10 × laser id; in dual mode the strongest echo is
/// 1 m nearer for odd laser ids, identical otherwise).
struct StreamSpec {
  double rotation_hz = 10.0;
  Vlp16ReturnMode mode = Vlp16ReturnMode::dual;
  double seconds = 0.35;
  std::uint32_t start_us = 1000000u;  ///< first packet's timestamp (µs since the top of the hour)
  double start_azimuth_deg = 10.0;
};

inline double packet_period_us(Vlp16ReturnMode mode) {
  return (mode == Vlp16ReturnMode::dual ? 12 : 24) * vlp16_sequence_period_us;
}

/// The stream's packets, concatenated (1206 bytes each).
inline std::vector<std::uint8_t> synthetic_stream(const StreamSpec& spec) {
  const bool dual = spec.mode == Vlp16ReturnMode::dual;
  const double period = packet_period_us(spec.mode);
  const std::size_t n = static_cast<std::size_t>(spec.seconds * 1e6 / period);
  std::vector<std::uint8_t> out;
  out.reserve(n * vlp16_packet_size);
  for (std::size_t k = 0; k < n; ++k) {
    const double t0_us = double(k) * period;
    std::uint16_t az[12];
    for (int b = 0; b < 12; ++b) {
      const int unit = dual ? b / 2 : b;
      const double t = (t0_us + unit * 2 * vlp16_sequence_period_us) * 1e-6;
      const double deg = std::fmod(spec.start_azimuth_deg + 360.0 * spec.rotation_hz * t, 360.0);
      az[b] = std::uint16_t(std::lround(deg * 100.0) % 36000);
    }
    const std::uint32_t ts = std::uint32_t((std::uint64_t(spec.start_us) + std::uint64_t(std::llround(t0_us))) %
                                           std::uint64_t(vlp16_hour_us));
    PacketBuilder pkt(spec.mode, az, ts);
    for (int b = 0; b < 12; ++b)
      for (int c = 0; c < 32; ++c) {
        const int laser = c % 16;
        const bool nearer = dual && (b % 2 == 1) && (laser % 2 == 1);
        pkt.set(b, c, std::uint16_t(2500 + 5 * laser - (nearer ? 500 : 0)), std::uint8_t(10 * laser));
      }
    out.insert(out.end(), pkt.bytes.begin(), pkt.bytes.end());
  }
  return out;
}

}  // namespace lidarloc::test
