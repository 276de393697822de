// libFuzzer target for the MCAP reader (records, chunks, lz4/zstd, summary) and the message decoders behind it.
// Run: fuzz_bag_mcap [-runs=N] [-max_total_time=S] CORPUS_DIR   (seeds: the tests/bag/data fixtures)
#include "bag_fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::vector<std::uint8_t> image = lidarloc::fuzz::with_magic(data, size, "\x89MCAP0\r\n", 8);
  lidarloc::fuzz::drain_image(image.data(), image.size(), "fuzz.mcap");
  return 0;
}
