// libFuzzer target for the message decoders alone: byte 0 picks the message kind and the
// encoding (ROS 1 or CDR), the rest is the payload.
// Run: fuzz_bag_messages [-runs=N] [-max_total_time=S] CORPUS_DIR
#include "bag_fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  using namespace lidarloc;
  const auto kind = static_cast<MessageKind>(1 + data[0] % 6);
  const MessageEncoding enc = (data[0] / 6) % 2 ? MessageEncoding::cdr : MessageEncoding::ros1;
  fuzz::decode_any(kind, enc, Span<const std::uint8_t>(data + 1, size - 1));
  return 0;
}
