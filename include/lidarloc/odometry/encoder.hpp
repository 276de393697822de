#pragma once
/// @file
/// Wheel encoders: counts per revolution (lines × quadrature × gear), x4 quadrature decoding of the
/// A/B channels, and signed count differences across the wrap-around of 16/32/64-bit counters.
///
/// A quadrature encoder with `lines_per_rev` lines produces 4 edges per line on its two channels;
/// a decoder counting every edge ("×4") sees 4·lines counts per encoder revolution — the factor 4
/// of the paper's eq. (3.10). Heap: none. Thread safety: value types; a decoder/counter per wheel.

#include <cstdint>

#include "lidarloc/core/result.hpp"

namespace lidarloc {

/// Geometry of one wheel encoder chain.
struct EncoderParams {
  double lines_per_rev = 2048.0;  ///< lines (cycles) per encoder revolution (the data sheet's CPR), > 0
  int quadrature = 4;             ///< edges counted per line: 1, 2 or 4 (×4 = both edges of A and B)
  double gear_ratio = 1.0;        ///< encoder revolutions per wheel revolution (motor-side encoders), > 0
  int counter_bits = 32;          ///< width of the hardware counter that wraps around: 8…64

  /// Counts the decoder reports per wheel revolution (the `ticks_per_rev` of DiffDriveParams).
  double counts_per_wheel_rev() const { return lines_per_rev * double(quadrature) * gear_ratio; }

  /// nullptr when every field is valid, else static text naming the first bad field.
  const char* invalid_reason() const {
    if (!(lines_per_rev > 0.0) || !(lines_per_rev < 1e12))
      return "EncoderParams.lines_per_rev must be in (0, 1e12)";
    if (quadrature != 1 && quadrature != 2 && quadrature != 4)
      return "EncoderParams.quadrature must be 1, 2 or 4";
    if (!(gear_ratio > 0.0) || !(gear_ratio < 1e9))
      return "EncoderParams.gear_ratio must be in (0, 1e9)";
    if (counter_bits < 8 || counter_bits > 64)
      return "EncoderParams.counter_bits must be in [8, 64]";
    return nullptr;
  }
};

/// Signed number of counts from `previous` to `current` of a free-running `counter_bits`-wide
/// counter (two's-complement wrap-around), i.e. (current − previous) mod 2^bits mapped to
/// [−2^(bits−1), 2^(bits−1)). Raw values may be given signed or unsigned: only their low `bits`
/// bits matter. Correct as long as the wheel moves less than half the counter range between reads.
inline std::int64_t tick_delta(std::int64_t previous, std::int64_t current, int counter_bits = 64) {
  LIDARLOC_ASSERT(counter_bits >= 1 && counter_bits <= 64, "tick_delta: counter_bits must be in [1, 64]");
  // Unsigned arithmetic: wrap-around is defined behaviour there, and it is exactly the counter's.
  const std::uint64_t diff = std::uint64_t(current) - std::uint64_t(previous);
  if (counter_bits == 64) return std::int64_t(diff);  // two's complement (guaranteed since C++20, universal before)
  const std::uint64_t mask = (std::uint64_t(1) << counter_bits) - 1u;
  const std::uint64_t d = diff & mask;
  const std::uint64_t half = std::uint64_t(1) << (counter_bits - 1);
  return d >= half ? -std::int64_t(mask - d) - 1 : std::int64_t(d);
}

/// Turns successive raw readings of a wrapping hardware counter into increments. The first reading
/// only sets the reference (increment 0).
class TickCounter {
 public:
  explicit TickCounter(int counter_bits = 64) : bits_(counter_bits) {
    LIDARLOC_ASSERT(counter_bits >= 1 && counter_bits <= 64, "TickCounter: counter_bits must be in [1, 64]");
  }

  void reset() { has_reference_ = false; total_ = 0; }
  bool has_reference() const { return has_reference_; }

  /// Increment since the previous reading.
  std::int64_t update(std::int64_t raw) {
    const std::int64_t d = has_reference_ ? tick_delta(last_, raw, bits_) : 0;
    last_ = raw;
    has_reference_ = true;
    total_ += d;
    return d;
  }

  /// Unwrapped count since the first reading.
  std::int64_t total() const { return total_; }

 private:
  int bits_;
  std::int64_t last_ = 0;
  std::int64_t total_ = 0;
  bool has_reference_ = false;
};

/// ×4 decoding of the A/B channels of a quadrature encoder: every edge of either channel is one
/// count; the phase order gives the direction (A leads B → +1). A sample in which both channels
/// changed means edges were missed (sampling too slow): it counts nothing and is reported.
class QuadratureDecoder {
 public:
  /// Sets the current channel levels without counting.
  void reset(bool a, bool b) {
    state_ = encode(a, b);
    count_ = 0;
    errors_ = 0;
  }

  /// Feeds the channel levels sampled now; returns −1, 0 or +1 (0 also for an illegal transition).
  int update(bool a, bool b) {
    const int next = encode(a, b);
    // State = 2·A + B. A leading B (forward) runs 00 → 10 → 11 → 01 → 00, i.e. 0 → 2 → 3 → 1 → 0;
    // the reverse order counts −1; 0 ↔ 3 and 1 ↔ 2 (both channels changed) are illegal (marked 2).
    // Indexed by (previous << 2) | next.
    static constexpr int kTable[16] = {0, -1, +1, 2, +1, 0, 2, -1, -1, 2, 0, +1, 2, +1, -1, 0};
    const int step = kTable[(state_ << 2) | next];
    state_ = next;
    if (step == 2) {
      ++errors_;
      return 0;
    }
    count_ += step;
    return step;
  }

  std::int64_t count() const { return count_; }
  /// Transitions where both channels changed between two samples (lost counts).
  std::int64_t errors() const { return errors_; }

 private:
  static int encode(bool a, bool b) { return (a ? 2 : 0) | (b ? 1 : 0); }
  int state_ = 0;
  std::int64_t count_ = 0;
  std::int64_t errors_ = 0;
};

}  // namespace lidarloc
