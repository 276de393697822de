#pragma once
/// @file
/// Internal: the keys VoxelGrid uses to map a voxel's integer coordinates to its index in the
/// voxel array (through core/detail/id_table.hpp's table). Not part of the public API.
///
/// Two key kinds. Fast path (every frame in a sensor frame): each floor(p / leaf) lies in
/// [−2^20, 2^20), the three are packed into one 64-bit key and the table stores the key itself,
/// so a probe is one cache line. General path (any other finite extent): keys are the bit
/// patterns of floor(p / leaf) as doubles (+0.0 folded onto −0.0), so any finite quotient is a
/// key — no conversion to a fixed-width integer, hence no overflow for any extent (PCL packs the
/// coordinates into one int32 index and silently gives up when extent / leaf exceeds its range).

#include <cstdint>
#include <cstring>
#include <vector>

#include "lidarloc/core/detail/id_table.hpp"

namespace lidarloc::detail {

struct VoxelKey {
  std::uint64_t x = 0, y = 0, z = 0;
  bool operator==(const VoxelKey& o) const { return x == o.x && y == o.y && z == o.z; }
};

/// Key of the cell with integer-valued coordinates (qx, qy, qz) (doubles, finite).
inline VoxelKey voxel_key(double qx, double qy, double qz) {
  qx += 0.0;  // −0.0 + 0.0 = +0.0: one key per cell
  qy += 0.0;
  qz += 0.0;
  VoxelKey k;
  std::memcpy(&k.x, &qx, 8);
  std::memcpy(&k.y, &qy, 8);
  std::memcpy(&k.z, &qz, 8);
  return k;
}

inline std::uint64_t hash_voxel_key(const VoxelKey& k) {
  // Integer-valued doubles have all their entropy in the high mantissa bits; odd multipliers
  // spread it, and the table takes the product's top bits (Fibonacci hashing).
  std::uint64_t h = k.x * 0x9E3779B97F4A7C15ULL ^ k.y * 0xC2B2AE3D27D4EB4FULL ^ k.z * 0x165667B19E3779F9ULL;
  h ^= h >> 31;
  return h * 0xD6E8FEB86659FD93ULL;
}

/// The general-path table: VoxelKey → voxel id.
struct VoxelKeyHash {
  std::uint64_t operator()(const VoxelKey& k) const { return hash_voxel_key(k); }
};
using VoxelIdTable = IdTable<VoxelKey, VoxelKeyHash>;

/// Fast-path packing: each |floor(p / leaf)| < 2^20, offset to [0, 2^21), 21 bits per axis.
struct PackedVoxelKey {
  static constexpr int kBits = 21;
  static constexpr std::int64_t kHalf = std::int64_t(1) << (kBits - 1);  ///< |floor(p / leaf)| < kHalf
  static LIDARLOC_ALWAYS_INLINE std::uint64_t pack(std::int64_t ix, std::int64_t iy, std::int64_t iz) {
    return pack_cell(std::uint64_t(ix + kHalf), std::uint64_t(iy + kHalf), std::uint64_t(iz + kHalf));
  }
};

}  // namespace lidarloc::detail
