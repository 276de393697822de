// After warm-up the detector allocates nothing per frame (docs/conventions.md), on frames with and
// without a beacon, with distractors.
#define LIDARLOC_DEFINE_ALLOCATION_COUNTER
#include "support/allocation_counter.hpp"

#include <catch2/catch.hpp>

#include "beacon_test_support.hpp"
#include "lidarloc/io/vlp16_frame.hpp"

using namespace lidarloc;
using namespace lidarloc::test;

TEST_CASE("the detector allocates nothing per frame after warm-up", "[beacon][detector][allocation]") {
  sim::BeaconSceneParams sp;
  sp.max_range_m = 6.0;
  sp.distractor_probability = 0.7;
  sp.beacon_probability = 0.7;
  Rng rng(31);
  std::vector<BeaconFrame> frames;
  for (int k = 0; k < 12; ++k) frames.push_back(simulate_beacon_frame(sp, rng));
  BeaconDetector det;
  int found = 0;
  for (const BeaconFrame& f : frames) found += det.detect(f.frame.cloud.view()).found() ? 1 : 0;  // warm-up
  REQUIRE(found > 0);
  const std::size_t n = count_allocations([&] {
    for (const BeaconFrame& f : frames) (void)det.detect(f.frame.cloud.view());
  });
  CHECK(n == 0);
}

TEST_CASE("the detector allocates nothing per uint8 frame (Vlp16Frame) after warm-up",
          "[beacon][detector][allocation][u8]") {
  sim::BeaconSceneParams sp;
  sp.max_range_m = 6.0;
  sp.distractor_probability = 0.7;
  sp.beacon_probability = 0.7;
  Rng rng(32);
  std::vector<Vlp16Frame> frames(10);
  for (Vlp16Frame& f : frames) REQUIRE(f.assign(simulate_beacon_frame(sp, rng).frame.cloud.view()).ok());
  BeaconDetector det;
  int found = 0;
  for (const Vlp16Frame& f : frames) found += det.detect(f.view()).found() ? 1 : 0;  // warm-up
  REQUIRE(found > 0);
  const std::size_t n = count_allocations([&] {
    for (const Vlp16Frame& f : frames) (void)det.detect(f.view());
  });
  CHECK(n == 0);
}
