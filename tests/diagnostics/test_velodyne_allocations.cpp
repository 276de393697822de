// Heap use of the VLP-16 decoder and assembler. This TU defines test_diagnostics' allocation
// counter (tests/support/allocation_counter.hpp).

#include <catch2/catch.hpp>

#include <lidarloc/io/vlp16_scan_assembler.hpp>

#include "io/test_velodyne_data.hpp"
#define LIDARLOC_DEFINE_ALLOCATION_COUNTER
#include "support/allocation_counter.hpp"

using Counting = lidarloc::test::AllocationScope;

using namespace lidarloc;

TEST_CASE("VLP-16: decoding a packet allocates nothing", "[diagnostics][velodyne][alloc]") {
  test::StreamSpec spec;
  spec.seconds = 0.02;
  const auto stream = test::synthetic_stream(spec);
  const Vlp16Decoder dec;
  static Vlp16PacketPoints pts;
  std::size_t points = 0, allocations = 0;
  float sum = 0.f;
  bool bad_ok = true;
  {  // no Catch2 assertion inside the counted scope (they allocate)
    Counting c;
    for (std::size_t off = 0; off + vlp16_packet_size <= stream.size(); off += vlp16_packet_size)
      points += dec.decode(stream.data() + off, vlp16_packet_size, pts).points;
    dec.decode(stream.data(), vlp16_packet_size, [&sum](const Vlp16Point& p) { sum += p.x; });  // callback form
    bad_ok = dec.decode(stream.data(), 17, pts).ok();  // a malformed packet: no message, no heap
    allocations = c.allocations();
  }
  CHECK(!bad_ok);
  CHECK(sum != 0.f);
  CHECK(points > 0);
  CHECK(allocations == 0);
}

TEST_CASE("VLP-16: after warm-up, assembling rotations of the same size allocates nothing", "[diagnostics][velodyne][alloc]") {
  test::StreamSpec spec;
  spec.seconds = 1.0;  // ten rotations
  const auto stream = test::synthetic_stream(spec);
  Vlp16ScanAssembler as;
  PointCloud<float> out;
  std::size_t completed = 0, warm_end = 0;
  // Warm-up: the first four rotations let all three buffers reach full size.
  for (std::size_t off = 0; off + vlp16_packet_size <= stream.size(); off += vlp16_packet_size) {
    if (as.add_packet(stream.data() + off, vlp16_packet_size, out).scan_completed && ++completed == 4) {
      warm_end = off + vlp16_packet_size;
      break;
    }
  }
  REQUIRE(warm_end > 0);
  std::size_t later = 0, allocations = 0;
  {
    Counting c;
    for (std::size_t off = warm_end; off + vlp16_packet_size <= stream.size(); off += vlp16_packet_size)
      if (as.add_packet(stream.data() + off, vlp16_packet_size, out).scan_completed) ++later;
    allocations = c.allocations();
  }
  CHECK(later >= 5);
  CHECK(allocations == 0);

  // With reserve_points the assembler is allocation-free from the first rotation on.
  Vlp16ScanParams sp;
  sp.reserve_points = 45000;
  Vlp16ScanAssembler reserved(sp);
  PointCloud<float> out2;
  out2.has_intensity = out2.has_ring = out2.has_time = true;
  out2.reserve(45000);
  std::size_t allocations2 = 0, completed2 = 0;
  {
    Counting c;
    for (std::size_t off = 0; off + vlp16_packet_size <= stream.size(); off += vlp16_packet_size)
      if (reserved.add_packet(stream.data() + off, vlp16_packet_size, out2).scan_completed) ++completed2;
    allocations2 = c.allocations();
  }
  CHECK(completed2 >= 9);
  CHECK(allocations2 == 0);
}
