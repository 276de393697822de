#pragma once
/// @file
/// Internal: an open-addressing table from packed 63-bit cell keys (three 21-bit cell
/// coordinates) to dense ids 0, 1, 2, … in order of first insertion. Used by VoxelGrid (voxel
/// keys) and UniformGridSearch (cell keys). Not part of the public API.
///
/// The key is stored in the slot, so a probe touches one 16-byte slot. Linear probing at a load
/// factor ≤ 1/2. An entry is empty unless its stamp equals the table's current generation, so
/// starting a new frame costs one increment, not a clear of the table. Heap: grows to 2× the
/// largest key count seen, never shrinks; no allocation at steady state.

#include <cstddef>
#include <cstdint>
#include <vector>

#if defined(__GNUC__) || defined(__clang__)
#define LIDARLOC_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define LIDARLOC_ALWAYS_INLINE inline
#endif

namespace lidarloc::detail {

/// Three coordinates in [0, 2^21) packed into one 63-bit key (x most significant).
LIDARLOC_ALWAYS_INLINE std::uint64_t pack_cell(std::uint64_t ix, std::uint64_t iy, std::uint64_t iz) {
  return (ix << 42) | (iy << 21) | iz;
}

/// Power-of-two capacity ≥ 2·max_keys (≥ 16) and its log2.
inline std::size_t table_capacity(std::size_t max_keys, unsigned& bits) {
  std::size_t cap = 16;
  bits = 4;
  while (cap < 2 * max_keys) {
    cap <<= 1;
    ++bits;
  }
  return cap;
}

class PackedKeyTable {
 public:
  static constexpr std::uint32_t kAbsent = 0xffffffffu;

  /// Prepares for up to `max_keys` insertions. Only the first 2·max_keys (rounded up) slots are
  /// used, even if an earlier, larger frame grew the table: a table sized to the frame stays in
  /// cache.
  void begin_frame(std::size_t max_keys) {
    unsigned bits;
    const std::size_t cap = table_capacity(max_keys, bits);
    if (cap > slots_.size()) {
      slots_.assign(cap, Slot{});
      gen_ = 0;
    }
    shift_ = 64u - bits;
    mask_ = cap - 1;
    if (++gen_ == 0) {  // stamps wrapped: clear once every 2^32 frames
      for (Slot& s : slots_) s.stamp = 0;
      gen_ = 1;
    }
  }

  /// Id of `key`, or `fresh` after storing it under the key (the caller then creates id `fresh`).
  LIDARLOC_ALWAYS_INLINE std::uint32_t find_or_insert(std::uint64_t key, std::uint32_t fresh) {
    std::size_t s = slot_of(key);
    for (;;) {
      Slot& e = slots_[s];
      if (e.stamp != gen_) {
        e.key = key;
        e.stamp = gen_;
        e.id = fresh;
        return fresh;
      }
      if (e.key == key) return e.id;
      s = (s + 1) & mask_;
    }
  }

  /// Id of `key`, or kAbsent.
  LIDARLOC_ALWAYS_INLINE std::uint32_t find(std::uint64_t key) const {
    std::size_t s = slot_of(key);
    for (;;) {
      const Slot& e = slots_[s];
      if (e.stamp != gen_) return kAbsent;
      if (e.key == key) return e.id;
      s = (s + 1) & mask_;
    }
  }

 private:
  struct Slot {
    std::uint64_t key = 0;
    std::uint32_t stamp = 0;
    std::uint32_t id = 0;
  };

  LIDARLOC_ALWAYS_INLINE std::size_t slot_of(std::uint64_t key) const {
    return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ULL) >> shift_);  // Fibonacci hashing
  }

  std::vector<Slot> slots_;
  std::uint32_t gen_ = 0;
  unsigned shift_ = 60;
  std::size_t mask_ = 15;
};

}  // namespace lidarloc::detail
