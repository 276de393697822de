#pragma once
/// @file
/// Internals of io/vlp16_packet.hpp: the per-block azimuth models (where each firing points) and the
/// little-endian field readers. Not for direct use.

#include <cmath>
#include <cstddef>
#include <cstdint>

namespace lidarloc::detail {

inline std::uint16_t read_le16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
inline std::uint32_t read_le32(const std::uint8_t* p) {
  return std::uint32_t(p[0]) | (std::uint32_t(p[1]) << 8) | (std::uint32_t(p[2]) << 16) |
         (std::uint32_t(p[3]) << 24);
}

/// Where the firings of one data block point: firing (sequence f, laser s) has the azimuth
/// base_cdeg + gap_cdeg · (f·55.296 + s·2.304) / 110.592, in 0.01° (the encoder's unit), i.e. the
/// azimuth moves linearly in time from this block's encoder reading to the next block's.
struct BlockAzimuth {
  float base_cdeg = 0.f;
  float gap_cdeg = 0.f;
};

/// Signed encoder step a → b in 0.01°, wrapped to (−18000, 18000]: a slightly smaller next reading
/// (encoder jitter) is a small backward step, not a 359.99° jump forward.
inline float signed_step_cdeg(int a, int b) {
  int d = (b - a) % 36000;
  if (d > 18000) d -= 36000;
  if (d <= -18000) d += 36000;
  return static_cast<float>(d);
}

/// The VLP-16 manual's model. A "unit" is one firing time slot of 110.592 µs (two sequences):
/// one block in single-return mode, a pair of blocks (2u last return, 2u + 1 strongest) in dual.
/// Each unit interpolates toward the next unit's encoder reading; the last unit has no successor
/// in the packet and extrapolates with the previous unit's step (the rotation rate barely changes
/// within 1.3 ms).
inline void manual_block_azimuths(const std::uint16_t (&raw_cdeg)[12], bool dual, BlockAzimuth (&out)[12]) {
  const int per_unit = dual ? 2 : 1;
  const int units = 12 / per_unit;
  float gaps[12] = {};
  for (int u = 0; u + 1 < units; ++u)
    gaps[u] = signed_step_cdeg(raw_cdeg[u * per_unit], raw_cdeg[(u + 1) * per_unit]);
  gaps[units - 1] = gaps[units - 2];
  for (int b = 0; b < 12; ++b) {
    const int u = b / per_unit;
    out[b].base_cdeg = static_cast<float>(raw_cdeg[u * per_unit]);
    out[b].gap_cdeg = gaps[u];
  }
}

/// The tier4/nebula VLP-16 decoder's model (as of 2023–2024), reproduced so that clouds decoded by
/// nebula can be matched point for point. It walks the blocks with a running "next azimuth", which
/// in dual-return mode gives the odd (second-return) blocks 1, 3, …, 9 the *next* pair's encoder
/// reading without interpolation, gives blocks 10 and 11 no interpolation, and in single-return
/// mode leaves the last block uninterpolated. Gaps are taken modulo 36000 (never negative).
inline void nebula_block_azimuths(const std::uint16_t (&raw_cdeg)[12], bool dual, BlockAzimuth (&out)[12]) {
  const int stride = dual ? 2 : 1;
  int next = 0;
  float last_gap = 0.f;
  for (int b = 0; b < 12; ++b) {
    const int a = b == 0 ? raw_cdeg[0] : next;
    float gap;
    if (b < 12 - stride) {
      next = raw_cdeg[b + stride];
      gap = static_cast<float>((36000 + next - a) % 36000);
      last_gap = gap;
    } else {
      gap = b == 12 - stride ? 0.f : last_gap;
    }
    out[b].base_cdeg = static_cast<float>(a);
    out[b].gap_cdeg = gap;
  }
}

}  // namespace lidarloc::detail
