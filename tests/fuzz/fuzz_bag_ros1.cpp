// libFuzzer target for the ROS 1 bag v2.0 reader (records, chunks, bz2/lz4) and the message decoders behind it.
// Run: fuzz_bag_ros1 [-runs=N] [-max_total_time=S] CORPUS_DIR   (seeds: the tests/bag/data fixtures)
#include "bag_fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::vector<std::uint8_t> image = lidarloc::fuzz::with_magic(data, size, "#ROSBAG V2.0\n", 13);
  lidarloc::fuzz::drain_image(image.data(), image.size(), "fuzz.ros1");
  return 0;
}
