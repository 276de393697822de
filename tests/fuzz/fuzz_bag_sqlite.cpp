// libFuzzer target for the ROS 2 sqlite3 reader (a database image opened read-only in memory) and the message decoders behind it.
// Run: fuzz_bag_sqlite [-runs=N] [-max_total_time=S] CORPUS_DIR   (seeds: the tests/bag/data fixtures)
#include "bag_fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::vector<std::uint8_t> image = lidarloc::fuzz::with_magic(data, size, "SQLite format 3", 16);
  lidarloc::fuzz::drain_image(image.data(), image.size(), "fuzz.sqlite");
  return 0;
}
