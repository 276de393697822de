// MCAP (mcap.dev/spec, format version 0): magic "\x89MCAP0\r\n", records of <u8 opcode><u64
// length><content>, little-endian; strings u32 length + bytes, byte arrays u32 length, maps u32 byte
// length. Header 0x01, Footer 0x02 (summary_start, summary_offset_start, crc), Schema 0x03 (id,
// name, encoding, data), Channel 0x04 (id, schema_id, topic, message_encoding, metadata), Message
// 0x05 (channel_id, sequence, log_time, publish_time, data), Chunk 0x06 (start, end,
// uncompressed_size, crc, compression, records), MessageIndex 0x07, ChunkIndex 0x08, Statistics
// 0x0B, DataEnd 0x0F; the others are stepped over.
//
// The data section is always walked at the top level (chunk contents skipped by their length), so
// blocks and their time ranges come from the chunk records themselves and unchunked messages form
// blocks of their own. The summary (when the footer points to one) supplies the channels, the
// message counts (Statistics) and which channels each chunk holds (ChunkIndex); without it, or
// when it is incomplete, every chunk is decompressed once at open to find channels and counts.
#include <algorithm>
#include <cstring>
#include <limits>

#include "backend.hpp"

namespace lidarloc::bag_detail {
namespace {

constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

/// Bounds-checked reads of one record's content.
struct Cursor {
  const std::uint8_t* p;
  std::uint64_t n;
  std::uint64_t i = 0;
  bool ok = true;
  bool need(std::uint64_t k) {
    if (!ok || n - i < k) ok = false;
    return ok;
  }
  std::uint16_t u16() { return need(2) ? (i += 2, le16(p + i - 2)) : 0; }
  std::uint32_t u32() { return need(4) ? (i += 4, le32(p + i - 4)) : 0; }
  std::uint64_t u64() { return need(8) ? (i += 8, le64(p + i - 8)) : 0; }
  std::string str() {
    const std::uint32_t k = u32();
    if (!need(k)) return {};
    std::string s(reinterpret_cast<const char*>(p + i), k);
    i += k;
    return s;
  }
  void skip_prefixed32() {
    const std::uint32_t k = u32();
    if (need(k)) i += k;
  }
};

std::int64_t to_ns(std::uint64_t t) {
  return t > std::uint64_t(std::numeric_limits<std::int64_t>::max()) ? std::numeric_limits<std::int64_t>::max()
                                                                      : std::int64_t(t);
}

class McapBackend final : public ChunkedBackend {
 public:
  McapBackend(std::string name, std::unique_ptr<MappedFile> map, const BagOpenOptions& options)
      : ChunkedBackend(BagFormat::mcap, std::move(name), std::move(map), options) {}
  Status open();

  Status parse(const std::uint8_t* data, std::size_t size, const Block& block, const std::vector<char>& selected,
               std::vector<BlockMessage>& out) override {
    std::uint64_t pos = 0;
    while (pos < size) {
      if (size - pos < 9 || le64(data + pos + 1) > size - pos - 9)
        return {ErrorCode::parse_error, at_byte(name_, block.record, chunk_what(block) + " record cut off (block byte " +
                                                                         std::to_string(pos) + ")")};
      const std::uint8_t op = data[pos];
      const std::uint64_t len = le64(data + pos + 1);
      const std::uint8_t* c = data + pos + 9;
      if (op == 0x05) {
        if (len < 22 || len - 22 > std::numeric_limits<std::uint32_t>::max())
          return {ErrorCode::parse_error, at_byte(name_, block.record, chunk_what(block) + " message record of " +
                                                                           std::to_string(len) + " bytes (block byte " +
                                                                           std::to_string(pos) + ")")};
        const std::uint16_t ch = le16(c);
        const int topic = topic_of(ch);
        if (topic >= 0 && selected[std::size_t(topic)]) {
          BlockMessage m;
          m.topic = std::uint32_t(topic);
          m.time_ns = to_ns(le64(c + 6));
          m.data = c + 22;
          m.size = static_cast<std::uint32_t>(len - 22);
          out.push_back(m);
        }
      }
      pos += 9 + len;
    }
    return {};
  }

 private:
  static std::string chunk_what(const Block& b) { return b.compression == Compression::none && b.uncompressed == 0 ? "messages:" : "chunk:"; }
  Status read_schema(Cursor& c, std::uint64_t pos);
  Status read_channel(Cursor& c, std::uint64_t pos);
  /// Decompresses a chunk at open: channels, counts per channel, topics of the block.
  Status scan_block(Block& b, std::vector<std::uint64_t>& counts);
  void count_message(std::uint16_t ch, std::vector<std::uint64_t>& counts, Block& b) {
    if (counts.size() <= ch) counts.resize(std::size_t(ch) + 1, 0);
    ++counts[ch];
    const int t = topic_of(ch);
    if (t >= 0 && std::find(b.topics.begin(), b.topics.end(), std::uint32_t(t)) == b.topics.end())
      b.topics.push_back(std::uint32_t(t));
  }

  struct Schema {
    std::uint16_t id;
    std::string name, encoding, data;
  };
  std::vector<Schema> schemas_;
  std::vector<int> channel_topic_;  ///< by channel id (grown to the largest id seen), −1 = unknown
  int topic_of(std::uint16_t ch) const { return ch < channel_topic_.size() ? channel_topic_[ch] : -1; }
  std::vector<std::pair<std::uint16_t, std::uint16_t>> pending_channels_;  // channel, schema not yet seen
};

Status McapBackend::read_schema(Cursor& c, std::uint64_t pos) {
  Schema s;
  s.id = c.u16();
  s.name = c.str();
  s.encoding = c.str();
  s.data = c.str();
  if (!c.ok) return {ErrorCode::parse_error, at_byte(name_, pos, "schema record cut off")};
  for (const Schema& e : schemas_)
    if (e.id == s.id) return {};
  schemas_.push_back(std::move(s));
  return {};
}

Status McapBackend::read_channel(Cursor& c, std::uint64_t pos) {
  const std::uint16_t id = c.u16();
  const std::uint16_t schema_id = c.u16();
  const std::string topic = c.str();
  const std::string encoding = c.str();
  c.skip_prefixed32();  // metadata
  if (!c.ok) return {ErrorCode::parse_error, at_byte(name_, pos, "channel record cut off")};
  if (topic_of(id) >= 0) return {};
  std::string type, definition;
  for (const Schema& s : schemas_)
    if (schema_id != 0 && s.id == schema_id) {
      type = s.name;
      definition = s.data;
    }
  std::size_t t = 0;
  while (t < topics.size() && !(topics[t].name == topic && topics[t].type == type &&
                                topics[t].serialization == encoding))
    ++t;
  if (t == topics.size()) {
    BagTopic bt;
    bt.name = topic;
    bt.type = type;
    bt.serialization = encoding;
    bt.encoding = encoding == "ros1" ? MessageEncoding::ros1 : encoding == "cdr" ? MessageEncoding::cdr : MessageEncoding::unknown;
    bt.definition = definition;
    topics.push_back(std::move(bt));
  }
  if (channel_topic_.size() <= id) channel_topic_.resize(std::size_t(id) + 1, -1);
  channel_topic_[id] = int(t);
  return {};
}

Status McapBackend::scan_block(Block& b, std::vector<std::uint64_t>& counts) {
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
  if (Status s = read_block_at_open(b, data, size); !s.ok()) return s;
  std::uint64_t pos = 0;
  while (pos < size) {
    if (size - pos < 9 || le64(data + pos + 1) > size - pos - 9)
      return {ErrorCode::parse_error, at_byte(name_, b.record, "chunk: record cut off (chunk byte " + std::to_string(pos) + ")")};
    const std::uint8_t op = data[pos];
    Cursor c{data + pos + 9, le64(data + pos + 1)};
    Status s;
    if (op == 0x03) s = read_schema(c, b.record);
    else if (op == 0x04) s = read_channel(c, b.record);
    else if (op == 0x05 && c.n >= 22) count_message(le16(c.p), counts, b);
    if (!s.ok()) return s;
    pos += 9 + c.n;
  }
  return {};
}

Status McapBackend::open() {
  const std::uint8_t* buf = map_->data();
  const std::uint64_t size = map_->size();
  if (size < 8 || std::memcmp(buf, kMagic, 8) != 0) return {ErrorCode::parse_error, name_ + ": not an MCAP file (bad magic)"};

  // Footer: <opcode 0x02><u64 20><summary_start><summary_offset_start><crc> then the magic.
  std::uint64_t summary_start = 0, summary_end = 0;
  const bool has_footer = size >= 8 + 29 + 8 && std::memcmp(buf + size - 8, kMagic, 8) == 0 &&
                          buf[size - 37] == 0x02 && le64(buf + size - 36) == 20;
  if (has_footer) {
    summary_start = le64(buf + size - 28);
    const std::uint64_t offsets = le64(buf + size - 20);
    summary_end = offsets != 0 && offsets < size - 37 ? offsets : size - 37;
    if (summary_start >= summary_end || summary_start < 8) summary_start = 0;
  }
  const std::uint64_t data_end = summary_start != 0 ? summary_start : (has_footer ? size - 37 : size);

  // The data section, top level.
  std::vector<Block> blocks;
  std::vector<std::uint64_t> counts;  // by channel id
  Block run;          // the current run of messages outside chunks
  bool in_run = false;
  auto close_run = [&]() {
    if (in_run) blocks.push_back(run);
    in_run = false;
  };
  std::uint64_t pos = 8;
  bool truncated = false;
  while (pos < data_end) {
    if (data_end - pos < 9 || le64(buf + pos + 1) > data_end - pos - 9) {
      truncated = true;
      break;
    }
    const std::uint8_t op = buf[pos];
    const std::uint64_t len = le64(buf + pos + 1);
    Cursor c{buf + pos + 9, len};
    Status s;
    if (op == 0x0F || op == 0x02) break;  // DataEnd; a footer right after the data (no summary)
    if (op != 0x05) close_run();
    if (op == 0x03) {
      s = read_schema(c, pos);
    } else if (op == 0x04) {
      s = read_channel(c, pos);
    } else if (op == 0x05) {
      if (len < 22) return {ErrorCode::parse_error, at_byte(name_, pos, "message record of " + std::to_string(len) + " bytes")};
      const std::int64_t t = to_ns(le64(c.p + 6));
      if (!in_run) {
        run = Block{};
        run.offset = run.record = pos;
        run.start_ns = run.end_ns = t;
        in_run = true;
      }
      run.size = pos + 9 + len - run.offset;
      run.start_ns = std::min(run.start_ns, t);
      run.end_ns = std::max(run.end_ns, t);
      count_message(le16(c.p), counts, run);
    } else if (op == 0x06) {
      Block b;
      b.record = pos;
      b.start_ns = to_ns(c.u64());
      b.end_ns = to_ns(c.u64());
      b.uncompressed = c.u64();
      c.u32();  // crc
      const std::string comp = c.str();
      b.size = c.u64();
      if (!c.ok || !c.need(b.size)) return {ErrorCode::parse_error, at_byte(name_, pos, "chunk record cut off")};
      b.offset = pos + 9 + c.i;
      if (comp.empty()) b.compression = Compression::none;
      else if (comp == "lz4") b.compression = Compression::lz4;
      else if (comp == "zstd") b.compression = Compression::zstd;
      else return {ErrorCode::unsupported, at_byte(name_, pos, "chunk with unknown compression '" + comp + "'")};
      if (b.compression == Compression::none) b.uncompressed = b.size;
      blocks.push_back(std::move(b));
    }
    if (!s.ok()) return s;
    pos += 9 + len;
  }
  close_run();
  if (truncated && !options_.allow_truncated)
    return {ErrorCode::parse_error, at_byte(name_, pos, "truncated MCAP: record cut off")};

  // The summary: channels, statistics, chunk indexes.
  bool have_stats = false;
  std::vector<std::uint64_t> stat_counts;  // by channel id
  struct ChunkChannels {
    std::uint64_t chunk_start;
    std::vector<std::uint16_t> channels;
  };
  std::vector<ChunkChannels> chunk_channels;
  if (summary_start != 0) {
    std::uint64_t p = summary_start;
    while (p < summary_end) {
      if (summary_end - p < 9 || le64(buf + p + 1) > summary_end - p - 9)
        return {ErrorCode::parse_error, at_byte(name_, p, "summary record cut off")};
      const std::uint8_t op = buf[p];
      Cursor c{buf + p + 9, le64(buf + p + 1)};
      Status s;
      if (op == 0x03) s = read_schema(c, p);
      else if (op == 0x04) s = read_channel(c, p);
      else if (op == 0x0B) {
        c.u64();  // message_count
        c.u16();
        c.u32();
        c.u32();
        c.u32();
        c.u32();
        c.u64();
        c.u64();
        const std::uint32_t bytes = c.u32();
        if (!c.ok || !c.need(bytes) || bytes % 10 != 0)
          return {ErrorCode::parse_error, at_byte(name_, p, "statistics record cut off")};
        for (std::uint32_t k = 0; k < bytes / 10; ++k) {
          const std::uint16_t ch = le16(c.p + c.i + 10 * k);
          if (stat_counts.size() <= ch) stat_counts.resize(std::size_t(ch) + 1, 0);
          stat_counts[ch] = le64(c.p + c.i + 10 * k + 2);
        }
        have_stats = true;
      } else if (op == 0x08) {
        ChunkChannels cc;
        c.u64();
        c.u64();
        cc.chunk_start = c.u64();
        c.u64();
        const std::uint32_t bytes = c.u32();
        if (!c.ok || !c.need(bytes) || bytes % 10 != 0)
          return {ErrorCode::parse_error, at_byte(name_, p, "chunk index record cut off")};
        for (std::uint32_t k = 0; k < bytes / 10; ++k) cc.channels.push_back(le16(c.p + c.i + 10 * k));
        chunk_channels.push_back(std::move(cc));
      }
      if (!s.ok()) return s;
      p += 9 + c.n;
    }
  }

  // Counts: the statistics when they cover every chunk's channels, else a scan of the chunks.
  std::sort(chunk_channels.begin(), chunk_channels.end(),
            [](const ChunkChannels& a, const ChunkChannels& b) { return a.chunk_start < b.chunk_start; });
  bool indexed = have_stats;
  for (Block& b : blocks) {
    if (b.compression == Compression::none && b.offset == b.record) continue;  // a run: counted
    auto it = std::lower_bound(chunk_channels.begin(), chunk_channels.end(), b.record,
                               [](const ChunkChannels& cc, std::uint64_t r) { return cc.chunk_start < r; });
    if (it == chunk_channels.end() || it->chunk_start != b.record) {
      indexed = false;
      break;
    }
    for (std::uint16_t ch : it->channels) {
      if (topic_of(ch) < 0) indexed = false;
      else if (std::find(b.topics.begin(), b.topics.end(), std::uint32_t(topic_of(ch))) == b.topics.end())
        b.topics.push_back(std::uint32_t(topic_of(ch)));
    }
  }
  if (indexed) {
    counts.assign(channel_topic_.size(), 0);
    for (std::size_t ch = 0; ch < counts.size() && ch < stat_counts.size(); ++ch)
      if (channel_topic_[ch] >= 0) counts[ch] = stat_counts[ch];
  } else {
    for (Block& b : blocks) {
      if (b.compression == Compression::none && b.offset == b.record) continue;
      b.topics.clear();
      Status s = scan_block(b, counts);
      if (!s.ok()) return s;
    }
  }
  for (std::size_t ch = 0; ch < counts.size(); ++ch)
    if (topic_of(std::uint16_t(ch)) >= 0) topics[std::size_t(channel_topic_[ch])].count += counts[ch];

  bool any = false;
  for (const Block& b : blocks) {
    const bool is_run = b.compression == Compression::none && b.offset == b.record;
    if (!is_run) {
      const char* cn = compression_name(b.compression);
      if (std::find(compression.begin(), compression.end(), cn) == compression.end()) compression.emplace_back(cn);
    }
    if (b.topics.empty()) continue;
    start_ns = any ? std::min(start_ns, b.start_ns) : b.start_ns;
    end_ns = any ? std::max(end_ns, b.end_ns) : b.end_ns;
    any = true;
  }
  bool has_run = false;
  for (const Block& b : blocks) has_run = has_run || (b.compression == Compression::none && b.offset == b.record);
  if (has_run && std::find(compression.begin(), compression.end(), "none") == compression.end()) compression.emplace_back("none");
  std::sort(compression.begin(), compression.end());
  merger_.reset(&name_, map_.get(), std::move(blocks), this, options_);
  return {};
}

}  // namespace

std::unique_ptr<Backend> open_mcap(const std::string& name, std::unique_ptr<MappedFile> map,
                                   const BagOpenOptions& options, Status& error) {
  auto b = std::make_unique<McapBackend>(name, std::move(map), options);
  error = b->open();
  if (!error.ok()) return nullptr;
  return b;
}

}  // namespace lidarloc::bag_detail
