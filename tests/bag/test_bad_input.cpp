// Malformed bags: truncated at every length, lying length fields, unknown compression, a
// decompression bomb, a sqlite file that is not a bag, an MCAP cut before its summary. Each gives
// an error naming the file and the offset, or fewer messages — never a crash, a hang or an
// allocation of a declared size (the ASan stage runs these too).
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include <lidarloc/io/bag/bag.hpp>

#include "bag/bag_fixture.hpp"
#include "support/test_data.hpp"

using namespace lidarloc;

namespace {

/// Opens and iterates everything, decoding each known message; returns the messages seen.
std::size_t drain(const std::vector<std::uint8_t>& bytes, const std::string& name, Status& error,
                  const BagOpenOptions& options = {}) {
  auto b = BagReader::open_memory(bytes.data(), bytes.size(), name, options);
  if (!b.ok()) {
    error = b.status();
    return 0;
  }
  BagMessage m;
  std::size_t n = 0;
  LaserScanMsg scan;
  PointCloud2Msg cloud;
  TfMsg tf;
  while (b->next(m)) {
    const BagTopic& t = b->topics()[m.topic];
    switch (message_kind(t.type)) {
      case MessageKind::laser_scan: (void)decode_laser_scan(m.data, t.encoding, scan); break;
      case MessageKind::point_cloud2: {
        std::vector<std::uint8_t> scratch;
        if (decode_point_cloud2(m.data, t.encoding, cloud).ok()) (void)cloud.view(scratch);
        break;
      }
      case MessageKind::tf: (void)decode_tf(m.data, t.encoding, tf); break;
      default: break;
    }
    ++n;
  }
  error = b->status();
  return n;
}

}  // namespace

TEST_CASE("truncated bags: an error naming the file and byte, never a crash", "[bag][bad]") {
  for (const char* name : {"ros1_none.bag", "ros1_lz4.bag", "ros1_bz2.bag", "mcap_ros2_zstd.mcap", "mcap_ros2_unchunked.mcap",
                           "mcap_ros2_nosummary.mcap", "mcap_ros1.mcap"}) {
    const std::vector<std::uint8_t> full = test::read_file_bytes(test::bag_fixture(name));
    REQUIRE(full.size() > 1000);
    for (std::size_t cut = 1; cut < full.size(); cut += 97) {
      INFO(name << " cut at " << cut);
      std::vector<std::uint8_t> part(full.begin(), full.begin() + std::ptrdiff_t(cut));
      Status error;
      const std::size_t n = drain(part, name, error);
      if (!error.ok()) {
        CHECK(error.message().find(name) != std::string::npos);
      }
      CHECK(n <= 32);
    }
  }
  // Cut mid-record: the offset is named; with allow_truncated, the complete records are read.
  const std::vector<std::uint8_t> full = test::read_file_bytes(test::bag_fixture("mcap_ros2_unchunked.mcap"));
  std::vector<std::uint8_t> half(full.begin(), full.begin() + std::ptrdiff_t(full.size() / 2));
  Status error;
  CHECK(drain(half, "half.mcap", error) == 0);
  CHECK(error.message().find("half.mcap: truncated MCAP: record cut off at byte") != std::string::npos);
  BagOpenOptions lenient;
  lenient.allow_truncated = true;
  const std::size_t n = drain(half, "half.mcap", error, lenient);
  CHECK(error.ok());
  CHECK(n > 5);
  CHECK(n < 29);
}

TEST_CASE("lying record and chunk lengths", "[bag][bad]") {
  for (const char* name : {"ros1_none.bag", "mcap_ros2_unchunked.mcap", "mcap_ros2_nosummary.mcap", "mcap_ros2_zstd.mcap"}) {
    const std::vector<std::uint8_t> full = test::read_file_bytes(test::bag_fixture(name));
    // Overwrite 4 bytes with huge or small values at many places (length fields among them).
    for (std::size_t at = 8; at + 4 < full.size(); at += 53) {
      for (std::uint32_t v : {0xFFFFFFF0u, 0x7FFFFFFFu, 1u, 0u}) {
        std::vector<std::uint8_t> bad = full;
        std::memcpy(bad.data() + at, &v, 4);
        Status error;
        (void)drain(bad, name, error);
        if (!error.ok()) CHECK(error.message().find(name) != std::string::npos);
      }
    }
  }
}

TEST_CASE("unknown chunk compression is named with its offset", "[bag][bad]") {
  std::vector<std::uint8_t> b = test::read_file_bytes(test::bag_fixture("ros1_lz4.bag"));
  const std::string key = "compression=lz4";
  std::size_t replaced = 0;
  for (std::size_t i = 0; i + key.size() <= b.size(); ++i)
    if (std::memcmp(b.data() + i, key.data(), key.size()) == 0) {
      b[i + 12] = 'x';
      ++replaced;
    }
  REQUIRE(replaced > 0);
  Status error;
  CHECK(drain(b, "x.bag", error) == 0);
  CHECK(error.code() == ErrorCode::unsupported);
  CHECK(error.message().find("x.bag: chunk with unknown compression 'xz4' at byte") != std::string::npos);
  std::vector<std::uint8_t> m = test::read_file_bytes(test::bag_fixture("mcap_ros2_zstd.mcap"));
  for (std::size_t i = 0; i + 4 <= m.size(); ++i)
    if (std::memcmp(m.data() + i, "zstd", 4) == 0) m[i] = 'q';
  CHECK(drain(m, "q.mcap", error) == 0);
  CHECK(error.message().find("unknown compression 'qstd'") != std::string::npos);
}

TEST_CASE("a decompression bomb stops at max_chunk_bytes", "[bag][bad]") {
  if (!bag_features().zstd) return;
  // Chunks expand past the limit: decompression stops there instead of growing without bound.
  const std::vector<std::uint8_t> src = test::read_file_bytes(test::bag_fixture("mcap_ros2_zstd.mcap"));
  BagOpenOptions o;
  o.max_chunk_bytes = 1 << 20;
  Status error;
  const std::size_t n = drain(src, "bomb.mcap", error, o);  // a normal file within the limit reads fine
  CHECK(error.ok());
  CHECK(n == 29);
  o.max_chunk_bytes = 64;  // smaller than every chunk: each decompression must stop there
  CHECK(drain(src, "bomb.mcap", error, o) == 0);
  CHECK(error.code() == ErrorCode::out_of_range);
  CHECK(error.message().find("max_chunk_bytes") != std::string::npos);
}

TEST_CASE("sqlite files that are not bags, and files that are nothing", "[bag][bad]") {
  if (bag_features().sqlite3) {
    auto b = BagReader::open(test::bag_fixture("not_a_bag.db3"));
    REQUIRE_FALSE(b.ok());
    CHECK(b.error_message().find("not_a_bag.db3: not a rosbag2 database") != std::string::npos);
    std::vector<std::uint8_t> garbage = test::read_file_bytes(test::bag_fixture("ros2_humble.db3"));
    for (std::size_t i = 100; i < garbage.size(); i += 7) garbage[i] ^= 0x5a;
    Status error;
    (void)drain(garbage, "garbage.db3", error);
    CHECK_FALSE(error.ok());
  }
  auto none = BagReader::open(test::bag_fixture("does_not_exist.bag"));
  CHECK_FALSE(none.ok());
  const std::vector<std::uint8_t> text = {'h', 'e', 'l', 'l', 'o'};
  Status error;
  CHECK(drain(text, "hello.txt", error) == 0);
  CHECK(error.message() == "hello.txt: not a bag (neither ROS 1 bag, MCAP nor sqlite3)");
  CHECK(BagOpenOptions{0, 1, false}.invalid_reason() != nullptr);
}

TEST_CASE("decoders refuse cut and lying payloads", "[bag][bad]") {
  // A CDR LaserScan whose ranges count claims 2^30 floats.
  std::vector<std::uint8_t> p = {0, 1, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0};
  for (int i = 0; i < 7; ++i) p.insert(p.end(), {0, 0, 0x80, 0x3f});
  p.insert(p.end(), {0, 0, 0, 0x40});
  LaserScanMsg s;
  const Status st = decode_laser_scan(Span<const std::uint8_t>(p.data(), p.size()), MessageEncoding::cdr, s);
  CHECK_FALSE(st.ok());
  CHECK(st.message().find("sensor_msgs/LaserScan: an array count exceeds the payload at byte") != std::string::npos);
  CHECK(s.scan.ranges.capacity() < 1000);
  std::vector<std::uint8_t> pl = {0, 2, 0, 0};  // parameter-list CDR
  CHECK_FALSE(decode_laser_scan(Span<const std::uint8_t>(pl.data(), pl.size()), MessageEncoding::cdr, s).ok());
  CHECK_FALSE(decode_tf(Span<const std::uint8_t>(), MessageEncoding::ros1, *std::make_unique<TfMsg>()).ok());
  CHECK_FALSE(decode_odometry(Span<const std::uint8_t>(p.data(), 9), MessageEncoding::unknown, *std::make_unique<OdometryMsg>()).ok());
}

TEST_CASE("MCAP with a summary opens from its index; a corrupt chunk fails when it is read", "[bag][bad][mcap]") {
  if (!bag_features().zstd) return;
  std::vector<std::uint8_t> b = test::read_file_bytes(test::bag_fixture("mcap_ros2_zstd.mcap"));
  std::uint64_t header_len;
  std::memcpy(&header_len, b.data() + 9, 8);
  const std::size_t chunk = 8 + 9 + std::size_t(header_len);
  REQUIRE(b[chunk] == 0x06);
  for (std::size_t i = chunk + 53; i < chunk + 53 + 16; ++i) b[i] ^= 0xA5;  // inside the zstd frame
  auto r = BagReader::open_memory(b.data(), b.size(), "corrupt.mcap");
  REQUIRE(r.ok());  // the summary's statistics and chunk indexes: no chunk was decompressed
  CHECK(r->message_count() == 29);
  BagMessage m;
  while (r->next(m)) {
  }
  CHECK_FALSE(r->status().ok());
  CHECK(r->status().message().find("corrupt.mcap: zstd chunk: ") != std::string::npos);
  CHECK(r->status().message().find("at byte " + std::to_string(chunk)) != std::string::npos);
}
