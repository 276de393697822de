#include <cstdint>

#include <catch2/catch.hpp>

#include "lidarloc/odometry/encoder.hpp"

using namespace lidarloc;

TEST_CASE("EncoderParams: counts per wheel revolution and validation", "[odometry][encoder]") {
  EncoderParams e;  // the paper's 2048-line encoder, x4 decoding
  CHECK(e.invalid_reason() == nullptr);
  CHECK(e.counts_per_wheel_rev() == 8192.0);
  e.lines_per_rev = 64;
  e.gear_ratio = 43.7;  // OptiOdom's motor-side encoder
  e.quadrature = 1;
  CHECK(e.counts_per_wheel_rev() == Approx(2796.8));
  e.quadrature = 3;
  CHECK(e.invalid_reason() != nullptr);
  CHECK(validate(e).message().find("quadrature") != std::string::npos);
  e.quadrature = 4;
  e.counter_bits = 4;
  CHECK(validate(e).message().find("counter_bits") != std::string::npos);
  e.counter_bits = 16;
  e.gear_ratio = 0;
  CHECK(validate(e).message().find("gear_ratio") != std::string::npos);
}

TEST_CASE("tick_delta handles the wrap-around of 16-, 32- and 64-bit counters", "[odometry][encoder]") {
  // 16-bit: 65530 → 4 is +10 forward; 4 → 65530 is −10.
  CHECK(tick_delta(65530, 4, 16) == 10);
  CHECK(tick_delta(4, 65530, 16) == -10);
  // The same readings as signed int16 (−6 → 4).
  CHECK(tick_delta(-6, 4, 16) == 10);
  CHECK(tick_delta(100, 100, 16) == 0);
  // Half the range is ambiguous: it resolves to the negative end.
  CHECK(tick_delta(0, 32768, 16) == -32768);
  CHECK(tick_delta(0, 32767, 16) == 32767);
  // 32-bit counters read as uint32 and as int32.
  CHECK(tick_delta(4294967290LL, 5, 32) == 11);
  CHECK(tick_delta(2147483647LL, -2147483648LL, 32) == 1);
  CHECK(tick_delta(5, 4294967290LL, 32) == -11);
  // High garbage bits above the counter width are ignored.
  CHECK(tick_delta(0x10000 + 65530, 0x70000 + 4, 16) == 10);
  // 64-bit: plain difference, including across INT64 overflow.
  CHECK(tick_delta(-5, 7) == 12);
  CHECK(tick_delta(INT64_MAX, INT64_MIN) == 1);
  CHECK(tick_delta(1000000, -1000000) == -2000000);
}

TEST_CASE("TickCounter unwraps a simulated 16-bit counter over many revolutions", "[odometry][encoder]") {
  TickCounter c(16);
  CHECK(c.update(65000) == 0);  // the first reading is the reference
  CHECK(c.has_reference());
  std::int64_t truth = 0;
  std::uint16_t raw = 65000;
  for (int k = 0; k < 2000; ++k) {
    const int step = (k % 7) * 300 - 600;  // forward and backward, < half range per read
    truth += step;
    raw = std::uint16_t(raw + step);
    c.update(raw);
  }
  CHECK(c.total() == truth);
  c.reset();
  CHECK_FALSE(c.has_reference());
  CHECK(c.total() == 0);
}

TEST_CASE("QuadratureDecoder counts x4 and detects lost edges", "[odometry][encoder]") {
  QuadratureDecoder q;
  q.reset(false, false);
  // One full line forward (A leads B): 00 → 10 → 11 → 01 → 00 is 4 counts.
  const bool fwd[4][2] = {{true, false}, {true, true}, {false, true}, {false, false}};
  for (int line = 0; line < 10; ++line)
    for (const auto& s : fwd) CHECK(q.update(s[0], s[1]) == 1);
  CHECK(q.count() == 40);
  // Backwards (reverse order) for 3 lines.
  for (int line = 0; line < 3; ++line)
    for (int k = 3; k >= 0; --k) q.update(fwd[(k + 3) % 4][0], fwd[(k + 3) % 4][1]);
  CHECK(q.count() == 28);
  // Unchanged levels count nothing; a jump over a state (both channels changed) is an error.
  CHECK(q.update(false, false) == 0);
  CHECK(q.update(true, true) == 0);
  CHECK(q.errors() == 1);
  CHECK(q.count() == 28);
}
