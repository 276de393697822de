#pragma once
/// @file
/// Internal: lidarloc's one open-addressing hash table — keys to dense ids 0, 1, 2, … in order of
/// first insertion, for grids keyed by cell coordinates (VoxelGrid's voxels, UniformGridSearch's
/// cells). Not part of the public API.
///
/// Each slot holds its key, its id and a generation stamp; an entry is empty unless its stamp
/// equals the table's current generation, so starting a new frame costs one increment, not a
/// clear of the table. Linear probing at a load factor ≤ 1/2 (capacity a power of two ≥ 2× the
/// keys a frame may insert), slot = top bits of Hash(key) (Fibonacci hashing).
///
/// Heap: grows to 2× the largest key count seen, never shrinks; no allocation at steady state.
/// Thread safety: find() is const and may run concurrently; begin_frame / find_or_insert need
/// exclusive access.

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

/// The hash of a packed 64-bit key: the key times 2^64/φ (its top bits pick the slot).
struct FibonacciHash {
  LIDARLOC_ALWAYS_INLINE std::uint64_t operator()(std::uint64_t key) const { return key * 0x9E3779B97F4A7C15ULL; }
};

/// Key → dense id. `Key` needs operator==; `Hash` maps a key to 64 well-mixed bits.
template <typename Key, typename Hash>
class IdTable {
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
  LIDARLOC_ALWAYS_INLINE std::uint32_t find_or_insert(const Key& key, std::uint32_t fresh) {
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
  LIDARLOC_ALWAYS_INLINE std::uint32_t find(const Key& key) const {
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
    Key key{};
    std::uint32_t stamp = 0;
    std::uint32_t id = 0;
  };

  LIDARLOC_ALWAYS_INLINE std::size_t slot_of(const Key& key) const {
    return static_cast<std::size_t>(Hash{}(key) >> shift_);
  }

  std::vector<Slot> slots_;
  std::uint32_t gen_ = 0;
  unsigned shift_ = 60;
  std::size_t mask_ = 15;
};

/// The table of packed 63-bit cell keys (pack_cell): one 16-byte slot per probe.
using PackedKeyTable = IdTable<std::uint64_t, FibonacciHash>;

}  // namespace lidarloc::detail
