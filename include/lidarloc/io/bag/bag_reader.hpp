#pragma once
/// @file
/// BagReader — one reader over the three robot-recording containers, without a ROS installation:
///  - ROS 1 bag v2.0 (`.bag`): uncompressed, bz2 and lz4 chunks;
///  - ROS 2 sqlite3 (`metadata.yaml` + one or more `.db3`, or a bare `.db3`): every rosbag2 schema
///    version, split bags, per-message and per-file zstd;
///  - MCAP (`.mcap`, alone or as the files of a rosbag2 folder): chunked or not, lz4/zstd chunks,
///    with or without summary and indexes, `ros1` and `ros2` profiles.
///
/// What it gives: the topics (name, type, message count, serialization), the time range, and the
/// messages of chosen topics in time order (receive/log time, ns since the epoch; equal times keep
/// the file's order). A message's payload is a span into the memory-mapped file where the container
/// stores it uncompressed (ROS 1 and MCAP uncompressed chunks, sqlite blobs), otherwise into a
/// decompression buffer the reader reuses; it stays valid until the next call to `next()`.
/// Decoding payloads is `io/bag/messages.hpp`'s job.
///
/// Time order: chunks are visited by start time; chunks whose time ranges overlap are read
/// together and their messages sorted (bounded by BagOpenOptions::max_window_bytes, beyond which
/// the order is only per chunk). Split files are merged by time.
///
/// Errors: malformed input never crashes, hangs or allocates what a length field declares: it
/// returns a Status naming the file and the byte offset or record (`lgfloor.bag: chunk at byte
/// 4117: …`). Decompressed sizes are bounded (max_chunk_bytes), so a decompression bomb is an
/// error, not an out-of-memory. A ROS 1 file older than v2.0 is "unsupported bag version".
///
/// Heap: opening reads the container's index into small vectors; iterating reuses the reader's
/// buffers (after the largest chunk was seen, reading allocates nothing). Thread safety: one
/// reader per thread; distinct readers of the same file are independent.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "lidarloc/core/enum.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/span.hpp"

namespace lidarloc {

/// Container formats, spelled as bag_info prints them.
#define LIDARLOC_BAG_FORMAT(X) \
  X(ros1)         /* ROS 1 bag v2.0 */ \
  X(ros2_sqlite3) /* rosbag2 sqlite3 storage */ \
  X(mcap)         /* MCAP (ROS 2 default since Iron; ros1 profile too) */
LIDARLOC_ENUM(BagFormat, std::uint8_t, LIDARLOC_BAG_FORMAT)

/// How a topic's payloads are serialized.
#define LIDARLOC_MESSAGE_ENCODING(X) \
  X(ros1)    /* ROS 1 serialization: little-endian, packed, u32 length prefixes */ \
  X(cdr)     /* OMG CDR with a 4-byte encapsulation header (ROS 2) */ \
  X(unknown) /* anything else (json, protobuf, …): listed, never decoded */
LIDARLOC_ENUM(MessageEncoding, std::uint8_t, LIDARLOC_MESSAGE_ENCODING)

/// One topic of a bag (several ROS 1 connections or MCAP channels of the same name and type are
/// one topic).
struct BagTopic {
  std::string name;                  ///< e.g. "/base_scan"
  std::string type;                  ///< as stored: "sensor_msgs/LaserScan" or "sensor_msgs/msg/LaserScan"
  std::string serialization;         ///< as stored: "ros1", "cdr", …
  MessageEncoding encoding = MessageEncoding::unknown;
  std::uint64_t count = 0;           ///< messages in the bag
  std::string definition;            ///< message definition text when the container has it
};

/// One message handed out by BagReader::next(). `data` is valid until the next call to next().
struct BagMessage {
  std::uint32_t topic = 0;     ///< index into BagReader::topics()
  std::int64_t time_ns = 0;    ///< receive (ROS 1, sqlite) or log (MCAP) time, ns since the epoch
  Span<const std::uint8_t> data;
  double time() const { return double(time_ns) * 1e-9; }  ///< s
};

/// Limits that keep malformed or hostile files bounded. Defaults suit real recordings.
struct BagOpenOptions {
  /// Largest decompressed chunk, message or ROS 2 file (bytes); more is an error. Default 1 GiB.
  std::uint64_t max_chunk_bytes = std::uint64_t(1) << 30;
  /// Largest amount of decompressed chunk data held at once to sort overlapping chunks (bytes).
  /// Default 1 GiB.
  std::uint64_t max_window_bytes = std::uint64_t(1) << 30;
  /// Read a file cut short (a recording that was killed) up to its last complete record instead
  /// of failing. Default false: truncation is an error naming the offset.
  bool allow_truncated = false;

  /// Static text naming the bad field, or nullptr when valid.
  const char* invalid_reason() const {
    if (max_chunk_bytes == 0) return "BagOpenOptions::max_chunk_bytes must be > 0";
    if (max_window_bytes == 0) return "BagOpenOptions::max_window_bytes must be > 0";
    return nullptr;
  }
};

/// Which optional decompressors this build has (the ROS 1 uncompressed and MCAP uncompressed
/// paths need none; sqlite3 is needed for ROS 2 sqlite bags).
struct BagFeatures {
  bool lz4 = false;
  bool bz2 = false;
  bool zstd = false;
  bool sqlite3 = false;
};
BagFeatures bag_features();

namespace bag_detail {
class Backend;
}

/// The reader. Move-only. Open with BagReader::open, then select topics with begin() and call
/// next() until it returns false; status() says whether the end was reached or an error stopped it.
class BagReader {
 public:
  BagReader();
  ~BagReader();
  BagReader(BagReader&&) noexcept;
  BagReader& operator=(BagReader&&) noexcept;
  BagReader(const BagReader&) = delete;
  BagReader& operator=(const BagReader&) = delete;

  /// Opens a `.bag`, `.db3`, `.db3.zstd`, `.mcap`, a rosbag2 folder or its `metadata.yaml`.
  static Result<BagReader> open(const std::string& path, const BagOpenOptions& options = {});
  /// Opens a ROS 1 bag, MCAP or sqlite3 image held in memory (not copied: `data` must outlive the
  /// reader). `name` is used in error messages. For fuzzing and embedded use.
  static Result<BagReader> open_memory(const void* data, std::size_t size, const std::string& name,
                                       const BagOpenOptions& options = {});

  bool is_open() const { return backend_ != nullptr; }
  BagFormat format() const { return format_; }
  const std::string& path() const { return path_; }
  const std::vector<BagTopic>& topics() const { return topics_; }
  /// Index of the topic named `name`, or −1.
  int find_topic(std::string_view name) const;
  std::int64_t start_ns() const { return start_ns_; }  ///< earliest message time (0 when empty)
  std::int64_t end_ns() const { return end_ns_; }      ///< latest message time (0 when empty)
  std::uint64_t message_count() const { return message_count_; }
  /// The compressions in use, sorted: "none", "bz2", "lz4", "zstd".
  const std::vector<std::string>& compression() const { return compression_; }

  /// Starts (or restarts) iteration over the given topic indices in time order; empty = all.
  Status begin(const std::vector<std::uint32_t>& topics = {});
  /// The next message; false at the end or on an error (then status() is not ok). Without a
  /// begin() call, iterates over all topics.
  bool next(BagMessage& out);
  /// ok after a clean end; the error that stopped iteration otherwise.
  const Status& status() const { return status_; }

 private:
  std::unique_ptr<bag_detail::Backend> backend_;
  BagFormat format_ = BagFormat::ros1;
  std::string path_;
  std::vector<BagTopic> topics_;
  std::int64_t start_ns_ = 0, end_ns_ = 0;
  std::uint64_t message_count_ = 0;
  std::vector<std::string> compression_;
  Status status_;
  bool iterating_ = false;
  bool ended_ = false;

  void adopt(std::unique_ptr<bag_detail::Backend> backend, const std::string& path);
};

}  // namespace lidarloc
