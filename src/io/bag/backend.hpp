#pragma once
// Private parts shared by the bag containers: the backend interface, a read-only memory map, the
// bounded decompressors, little-endian field reads, and the time-ordered chunk merger that the
// ROS 1 and MCAP readers share. Not installed.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "lidarloc/io/bag/bag_reader.hpp"

namespace lidarloc::bag_detail {

/// A container reader. open() (format-specific, a free function) fills the public fields.
class Backend {
 public:
  virtual ~Backend() = default;
  /// Restarts iteration over the topics with selected[topic] != 0 (one entry per topic).
  virtual Status begin(const std::vector<char>& selected) = 0;
  /// The next message in time order; false at the end (error stays ok) or on an error.
  virtual bool next(BagMessage& out, Status& error) = 0;

  BagFormat format = BagFormat::ros1;
  std::vector<BagTopic> topics;
  std::vector<std::string> compression;  ///< sorted, unique
  std::int64_t start_ns = 0, end_ns = 0;
};

/// Read-only view of a whole file: mmap'd when it is a regular file, or borrowed memory.
class MappedFile {
 public:
  MappedFile() = default;
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  Status open(const std::string& path);
  void borrow(const void* data, std::size_t size) {
    data_ = static_cast<const std::uint8_t*>(data);
    size_ = size;
  }
  const std::uint8_t* data() const { return data_; }
  std::size_t size() const { return size_; }

 private:
  const std::uint8_t* data_ = nullptr;
  std::size_t size_ = 0;
  void* map_ = nullptr;
  std::size_t map_size_ = 0;
};

/// A growable byte buffer that never zero-fills (decompressors write every byte they report).
class ByteBuffer {
 public:
  std::uint8_t* data() { return data_.get(); }
  const std::uint8_t* data() const { return data_.get(); }
  std::size_t size() const { return size_; }
  std::size_t capacity() const { return capacity_; }
  void clear() { size_ = 0; }
  /// Makes room for `n` bytes in total (keeps the first size() bytes).
  void reserve(std::size_t n);
  void resize(std::size_t n) {
    reserve(n);
    size_ = n;
  }

 private:
  std::unique_ptr<std::uint8_t[]> data_;
  std::size_t size_ = 0, capacity_ = 0;
};

/// Chunk compressions.
enum class Compression : std::uint8_t { none, bz2, lz4, zstd };
const char* compression_name(Compression c);

/// Bounded decompression with reused library contexts (one per reader; not thread-safe).
class Decompressor {
 public:
  Decompressor() = default;
  ~Decompressor();
  Decompressor(const Decompressor&) = delete;
  Decompressor& operator=(const Decompressor&) = delete;
  /// Decompresses `in` into `out` (replacing its content). The output grows as data actually
  /// comes out, up to `max_out` bytes: a stream that would produce more is an error, so a bomb
  /// costs at most max_out bytes. `expected` (0 = unknown) is only a first reservation hint,
  /// capped by what the input could plausibly expand to. The message says what went wrong; the
  /// caller adds file and offset.
  Status run(Compression c, const std::uint8_t* in, std::size_t in_size, std::uint64_t expected,
             std::uint64_t max_out, ByteBuffer& out);

 private:
  [[maybe_unused]] void* lz4_ = nullptr;   // LZ4F_dctx* (unused in a build without liblz4)
  [[maybe_unused]] void* zstd_ = nullptr;  // ZSTD_DCtx*
};

inline std::uint16_t le16(const std::uint8_t* p) { return std::uint16_t(p[0] | (p[1] << 8)); }
inline std::uint32_t le32(const std::uint8_t* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;  // lidarloc's bag readers run on little-endian hosts (checked in bag_reader.cpp)
}
inline std::uint64_t le64(const std::uint8_t* p) {
  std::uint64_t v;
  std::memcpy(&v, p, 8);
  return v;
}

/// "FILE: " + what + " at byte N".
std::string at_byte(const std::string& file, std::uint64_t offset, const std::string& what);

/// One message found inside a block.
struct BlockMessage {
  std::uint32_t topic = 0;
  std::int64_t time_ns = 0;
  const std::uint8_t* data = nullptr;
  std::uint32_t size = 0;
  std::uint32_t order = 0;  ///< position in the window, keeps equal times in file order
};

/// A run of messages stored together: a ROS 1 chunk, an MCAP chunk, or a run of MCAP messages
/// outside chunks. Times are known before the block is read.
struct Block {
  std::uint64_t offset = 0;       ///< file offset of the stored (possibly compressed) records
  std::uint64_t size = 0;         ///< stored bytes
  std::uint64_t uncompressed = 0; ///< declared uncompressed size (a hint only)
  std::uint64_t record = 0;       ///< file offset of the block's record, for messages
  Compression compression = Compression::none;
  std::int64_t start_ns = 0, end_ns = 0;
  std::vector<std::uint32_t> topics;  ///< topics with messages in the block; empty = unknown
};

/// Parses the records of one (decompressed) block, appending the messages of selected topics.
/// `base` is the file offset of the block's record for error messages.
class BlockParser {
 public:
  virtual ~BlockParser() = default;
  virtual Status parse(const std::uint8_t* data, std::size_t size, const Block& block,
                       const std::vector<char>& selected, std::vector<BlockMessage>& out) = 0;
};

/// Hands out the messages of a list of blocks in time order: blocks sorted by start time; blocks
/// whose ranges overlap are decompressed together and their messages sorted.
class BlockMerger {
 public:
  void reset(const std::string* file, const MappedFile* map, std::vector<Block> blocks, BlockParser* parser,
             const BagOpenOptions& options);
  void begin(const std::vector<char>& selected);
  bool next(BagMessage& out, Status& error);
  const std::vector<Block>& blocks() const { return blocks_; }

 private:
  bool fill_window(Status& error);

  const std::string* file_ = nullptr;
  const MappedFile* map_ = nullptr;
  BlockParser* parser_ = nullptr;
  std::vector<Block> blocks_;
  BagOpenOptions options_;
  std::vector<char> selected_;
  std::size_t next_block_ = 0;
  std::vector<BlockMessage> window_;
  std::size_t window_pos_ = 0;
  std::vector<ByteBuffer> buffers_;  ///< one per compressed block of the current window
  Decompressor decompressor_;
};

/// The bytes of a block: in the mapped file when stored uncompressed, else decompressed into
/// `buf`. Errors name the file and the block's record offset.
Status block_bytes(const std::string& file, const MappedFile& map, const Block& b, Decompressor& dec,
                   std::uint64_t max_out, ByteBuffer& buf, const std::uint8_t*& data, std::size_t& size);

/// What the ROS 1 and MCAP readers share: the file, the limits and the merger over their blocks.
class ChunkedBackend : public Backend, public BlockParser {
 public:
  ChunkedBackend(BagFormat f, std::string name, std::unique_ptr<MappedFile> map, const BagOpenOptions& options)
      : name_(std::move(name)), map_(std::move(map)), options_(options) {
    format = f;
  }
  Status begin(const std::vector<char>& selected) override {
    merger_.begin(selected);
    return {};
  }
  bool next(BagMessage& out, Status& error) override { return merger_.next(out, error); }

 protected:
  /// A block's bytes while opening (for files whose index does not say enough).
  Status read_block_at_open(const Block& b, const std::uint8_t*& data, std::size_t& size) {
    return block_bytes(name_, *map_, b, open_decompressor_, options_.max_chunk_bytes, open_buffer_, data, size);
  }

  std::string name_;
  std::unique_ptr<MappedFile> map_;
  BagOpenOptions options_;
  BlockMerger merger_;

 private:
  Decompressor open_decompressor_;
  ByteBuffer open_buffer_;
};

std::unique_ptr<Backend> open_ros1(const std::string& name, std::unique_ptr<MappedFile> map,
                                   const BagOpenOptions& options, Status& error);
std::unique_ptr<Backend> open_mcap(const std::string& name, std::unique_ptr<MappedFile> map,
                                   const BagOpenOptions& options, Status& error);
/// One sqlite3 database (`path` a file, or `memory` an image); `compression`: "" or "zstd";
/// `mode`: "", "message" or "file" (from metadata.yaml).
std::unique_ptr<Backend> open_sqlite(const std::string& path, const void* memory, std::size_t memory_size,
                                     const std::string& compression, const std::string& mode,
                                     const BagOpenOptions& options, Status& error);
/// Merges several opened files (split bags) by time; topics are matched by name and type.
std::unique_ptr<Backend> merge_backends(std::vector<std::unique_ptr<Backend>> parts);

}  // namespace lidarloc::bag_detail
