// ROS 1 bag v2.0 (wiki.ros.org/Bags/Format/2.0): "#ROSBAG V2.0\n", then records of
// <u32 header_len><header: fields u32 len + "name=value"><u32 data_len><data>. op 0x03 bag header,
// 0x05 chunk (compression none/bz2/lz4, size = uncompressed bytes) holding 0x07 connection and
// 0x02 message records, each chunk followed by 0x04 index records; at index_pos the 0x07
// connections and 0x06 chunk infos (time range and message count per connection of each chunk).
//
// The file is walked record by record from the start (an unindexed bag — a recording that was
// killed — has no index section). Messages are always found by parsing the chunk data; index
// records are only stepped over, and where an index record's data length disagrees with its
// entry count the length that lands on a well-formed next record wins. Chunks without a chunk
// info are parsed at open for their connections, times and counts.
#include <algorithm>
#include <cstring>
#include <limits>
#include <string_view>

#include "backend.hpp"

namespace lidarloc::bag_detail {
namespace {

constexpr char kMagic[] = "#ROSBAG V2.0\n";
constexpr std::size_t kMagicSize = 13;
constexpr std::uint32_t kMaxConnectionId = 1u << 20;

struct Record {
  std::uint64_t pos = 0;      ///< offset of the record within the buffer
  const std::uint8_t* header = nullptr;
  std::uint32_t header_len = 0;
  const std::uint8_t* data = nullptr;
  std::uint32_t data_len = 0;
  std::uint64_t end = 0;      ///< offset just past the record
  int op = -1;
};

/// Finds header field `name`; false when absent.
bool field(const Record& r, std::string_view name, const std::uint8_t*& value, std::uint32_t& len) {
  std::uint32_t i = 0;
  while (i + 4 <= r.header_len) {
    const std::uint32_t n = le32(r.header + i);
    i += 4;
    if (n > r.header_len - i) return false;
    const auto* f = r.header + i;
    const void* eq = std::memchr(f, '=', n);
    if (eq != nullptr) {
      const std::size_t k = static_cast<std::size_t>(static_cast<const std::uint8_t*>(eq) - f);
      if (std::string_view(reinterpret_cast<const char*>(f), k) == name) {
        value = f + k + 1;
        len = static_cast<std::uint32_t>(n - k - 1);
        return true;
      }
    }
    i += n;
  }
  return false;
}

bool field_u32(const Record& r, std::string_view name, std::uint32_t& v) {
  const std::uint8_t* p;
  std::uint32_t n;
  if (!field(r, name, p, n) || n != 4) return false;
  v = le32(p);
  return true;
}
bool field_u64(const Record& r, std::string_view name, std::uint64_t& v) {
  const std::uint8_t* p;
  std::uint32_t n;
  if (!field(r, name, p, n) || n != 8) return false;
  v = le64(p);
  return true;
}
bool field_str(const Record& r, std::string_view name, std::string& v) {
  const std::uint8_t* p;
  std::uint32_t n;
  if (!field(r, name, p, n)) return false;
  v.assign(reinterpret_cast<const char*>(p), n);
  return true;
}
/// ROS time (u32 sec, u32 nsec) to ns.
std::int64_t ros_time(std::uint64_t packed) {
  return std::int64_t(packed & 0xffffffffu) * 1000000000 + std::int64_t(packed >> 32);
}
bool field_time(const Record& r, std::string_view name, std::int64_t& ns) {
  std::uint64_t v;
  if (!field_u64(r, name, v)) return false;
  ns = ros_time(v);
  return true;
}

/// Reads the record at `pos` of buf[0, size); `what` names the failure.
bool read_record(const std::uint8_t* buf, std::uint64_t size, std::uint64_t pos, Record& r, std::string& what) {
  r = Record{};
  r.pos = pos;
  if (size - pos < 4) {
    what = "record header length cut off";
    return false;
  }
  r.header_len = le32(buf + pos);
  if (r.header_len > size - pos - 4) {
    what = "record header of " + std::to_string(r.header_len) + " bytes runs past the end";
    return false;
  }
  r.header = buf + pos + 4;
  const std::uint64_t dpos = pos + 4 + r.header_len;
  if (size - dpos < 4) {
    what = "record data length cut off";
    return false;
  }
  r.data_len = le32(buf + dpos);
  if (r.data_len > size - dpos - 4) {
    what = "record data of " + std::to_string(r.data_len) + " bytes runs past the end";
    return false;
  }
  r.data = buf + dpos + 4;
  r.end = dpos + 4 + r.data_len;
  const std::uint8_t* op;
  std::uint32_t n;
  if (!field(r, "op", op, n) || n != 1) {
    what = "record without an op field";
    return false;
  }
  r.op = op[0];
  return true;
}

struct Connection {
  std::uint32_t id = 0;
  std::string topic, type, definition;
};

/// Connection fields live in the header (conn, topic) and, encoded like a header, in the data
/// (topic, type, md5sum, message_definition, …).
bool parse_connection(const Record& r, Connection& c) {
  if (!field_u32(r, "conn", c.id) || !field_str(r, "topic", c.topic)) return false;
  Record d = r;
  d.header = r.data;
  d.header_len = r.data_len;
  if (!field_str(d, "type", c.type)) return false;
  field_str(d, "message_definition", c.definition);
  return true;
}

class Ros1Backend final : public ChunkedBackend {
 public:
  Ros1Backend(std::string name, std::unique_ptr<MappedFile> map, const BagOpenOptions& options)
      : ChunkedBackend(BagFormat::ros1, std::move(name), std::move(map), options) {}
  Status open();

  Status parse(const std::uint8_t* data, std::size_t size, const Block& block, const std::vector<char>& selected,
               std::vector<BlockMessage>& out) override {
    std::uint64_t pos = 0;
    Record r;
    std::string what;
    while (pos < size) {
      if (!read_record(data, size, pos, r, what))
        return {ErrorCode::parse_error, at_byte(name_, block.record, "chunk: " + what + " (chunk byte " +
                                                                         std::to_string(pos) + ")")};
      if (r.op == 0x02) {
        std::uint32_t conn;
        std::uint64_t t;
        if (!field_u32(r, "conn", conn) || !field_u64(r, "time", t))
          return {ErrorCode::parse_error, at_byte(name_, block.record, "chunk: message record without conn/time (chunk byte " +
                                                                           std::to_string(pos) + ")")};
        const int topic = conn < conn_topic_.size() ? conn_topic_[conn] : -1;
        if (topic >= 0 && std::size_t(topic) < selected.size() && selected[std::size_t(topic)]) {
          BlockMessage m;
          m.topic = std::uint32_t(topic);
          m.time_ns = ros_time(t);
          m.data = r.data;
          m.size = r.data_len;
          out.push_back(m);
        }
      }
      pos = r.end;
    }
    return {};
  }

 private:
  void add_connection(const Connection& c) {
    if (c.id >= kMaxConnectionId) return;
    if (conn_topic_.size() <= c.id) conn_topic_.resize(c.id + 1, -1);
    if (conn_topic_[c.id] >= 0) return;
    std::size_t t = 0;
    while (t < topics.size() && !(topics[t].name == c.topic && topics[t].type == c.type)) ++t;
    if (t == topics.size()) {
      BagTopic bt;
      bt.name = c.topic;
      bt.type = c.type;
      bt.serialization = "ros1";
      bt.encoding = MessageEncoding::ros1;
      bt.definition = c.definition;
      topics.push_back(std::move(bt));
    }
    conn_topic_[c.id] = int(t);
  }
  Status scan_chunk(Block& b);

  std::vector<int> conn_topic_;
};

// Parses a chunk that has no chunk info: its connections, message count per topic and time range.
Status Ros1Backend::scan_chunk(Block& b) {
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
  if (Status s = read_block_at_open(b, data, size); !s.ok()) return s;
  std::uint64_t pos = 0;
  Record r;
  std::string what;
  b.start_ns = std::numeric_limits<std::int64_t>::max();
  b.end_ns = std::numeric_limits<std::int64_t>::min();
  while (pos < size) {
    if (!read_record(data, size, pos, r, what))
      return {ErrorCode::parse_error, at_byte(name_, b.record, "chunk: " + what + " (chunk byte " + std::to_string(pos) + ")")};
    if (r.op == 0x07) {
      Connection c;
      if (parse_connection(r, c)) add_connection(c);
    } else if (r.op == 0x02) {
      std::uint32_t conn;
      std::int64_t t;
      if (field_u32(r, "conn", conn) && field_time(r, "time", t) && conn < conn_topic_.size() && conn_topic_[conn] >= 0) {
        const auto topic = std::uint32_t(conn_topic_[conn]);
        ++topics[topic].count;
        if (std::find(b.topics.begin(), b.topics.end(), topic) == b.topics.end()) b.topics.push_back(topic);
        b.start_ns = std::min(b.start_ns, t);
        b.end_ns = std::max(b.end_ns, t);
      }
    }
    pos = r.end;
  }
  if (b.topics.empty()) b.start_ns = b.end_ns = 0;
  return {};
}

Status Ros1Backend::open() {
  const std::uint8_t* buf = map_->data();
  const std::uint64_t size = map_->size();
  if (size < kMagicSize || std::memcmp(buf, kMagic, kMagicSize) != 0) {
    const std::string head(reinterpret_cast<const char*>(buf), std::min<std::size_t>(size, 16));
    if (head.rfind("#ROSRECORD V", 0) == 0 || head.rfind("#ROSBAG V", 0) == 0) {
      const std::string version = head.substr(0, head.find('\n'));
      return {ErrorCode::unsupported, name_ + ": unsupported bag version '" + version +
                                          "' (lidarloc reads ROS bag v2.0; `rosbag fix` converts older bags)"};
    }
    return {ErrorCode::parse_error, name_ + ": not a ROS 1 bag (no '#ROSBAG V2.0' line)"};
  }
  struct ChunkInfo {
    std::uint64_t chunk_pos;
    std::int64_t start, end;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> counts;
  };
  std::vector<ChunkInfo> infos;
  std::vector<Block> chunks;
  std::vector<Connection> conns;
  std::uint64_t pos = kMagicSize;
  Record r;
  std::string what;
  while (pos < size) {
    if (!read_record(buf, size, pos, r, what)) {
      if (options_.allow_truncated) break;
      return {ErrorCode::parse_error, at_byte(name_, pos, "truncated or corrupt record: " + what)};
    }
    switch (r.op) {
      case 0x05: {
        std::string comp;
        std::uint32_t usize = 0;
        if (!field_str(r, "compression", comp) || !field_u32(r, "size", usize))
          return {ErrorCode::parse_error, at_byte(name_, pos, "chunk record without compression/size")};
        Block b;
        if (comp == "none") b.compression = Compression::none;
        else if (comp == "bz2") b.compression = Compression::bz2;
        else if (comp == "lz4") b.compression = Compression::lz4;
        else
          return {ErrorCode::unsupported, at_byte(name_, pos, "chunk with unknown compression '" + comp + "'")};
        b.offset = std::uint64_t(r.data - buf);
        b.size = r.data_len;
        b.uncompressed = b.compression == Compression::none ? r.data_len : usize;
        b.record = pos;
        chunks.push_back(std::move(b));
        break;
      }
      case 0x04: {
        // Index data (ver 1: count × (u64 time, u32 offset)). Where the data length disagrees with
        // the count, step by whichever lands on a well-formed record.
        std::uint32_t ver = 0, count = 0;
        if (field_u32(r, "ver", ver) && field_u32(r, "count", count) && ver == 1) {
          const std::uint64_t by_count = std::uint64_t(count) * 12;
          if (by_count != r.data_len) {
            const std::uint64_t alt = pos + (r.end - pos) - r.data_len + by_count;
            Record probe;
            std::string ignored;
            const bool len_ok = r.end >= size || read_record(buf, size, r.end, probe, ignored);
            const bool count_ok = alt <= size && (alt == size || read_record(buf, size, alt, probe, ignored));
            if (!len_ok && count_ok) r.end = alt;
          }
        }
        break;
      }
      case 0x07: {
        Connection c;
        if (!parse_connection(r, c))
          return {ErrorCode::parse_error, at_byte(name_, pos, "connection record without conn/topic/type")};
        conns.push_back(std::move(c));
        break;
      }
      case 0x06: {
        ChunkInfo ci;
        std::uint32_t ver = 0, count = 0;
        if (!field_u32(r, "ver", ver) || !field_u64(r, "chunk_pos", ci.chunk_pos) || !field_time(r, "start_time", ci.start) ||
            !field_time(r, "end_time", ci.end) || !field_u32(r, "count", count))
          return {ErrorCode::parse_error, at_byte(name_, pos, "chunk info record without ver/chunk_pos/start_time/end_time/count")};
        count = std::min<std::uint32_t>(count, r.data_len / 8);
        for (std::uint32_t k = 0; k < count; ++k)
          ci.counts.emplace_back(le32(r.data + 8 * k), le32(r.data + 8 * k + 4));
        infos.push_back(std::move(ci));
        break;
      }
      default: break;  // 0x03 bag header (its data is padding), 0x02 outside chunks (not in v2.0)
    }
    pos = r.end;
  }
  for (const Connection& c : conns) add_connection(c);
  std::sort(infos.begin(), infos.end(), [](const ChunkInfo& a, const ChunkInfo& b) { return a.chunk_pos < b.chunk_pos; });
  bool any = false;
  for (Block& b : chunks) {
    auto it = std::lower_bound(infos.begin(), infos.end(), b.record,
                               [](const ChunkInfo& ci, std::uint64_t p) { return ci.chunk_pos < p; });
    bool known = it != infos.end() && it->chunk_pos == b.record;
    if (known) {
      for (const auto& [conn, n] : it->counts)
        if (conn >= conn_topic_.size() || conn_topic_[conn] < 0) known = false;
    }
    if (known) {
      b.start_ns = it->start;
      b.end_ns = it->end;
      for (const auto& [conn, n] : it->counts) {
        const auto topic = std::uint32_t(conn_topic_[conn]);
        topics[topic].count += n;
        if (n > 0 && std::find(b.topics.begin(), b.topics.end(), topic) == b.topics.end()) b.topics.push_back(topic);
      }
    } else {
      Status s = scan_chunk(b);
      if (!s.ok()) return s;
    }
    if (!b.topics.empty()) {
      start_ns = any ? std::min(start_ns, b.start_ns) : b.start_ns;
      end_ns = any ? std::max(end_ns, b.end_ns) : b.end_ns;
      any = true;
    }
    const char* cn = compression_name(b.compression);
    if (std::find(compression.begin(), compression.end(), cn) == compression.end()) compression.emplace_back(cn);
  }
  std::sort(compression.begin(), compression.end());
  merger_.reset(&name_, map_.get(), std::move(chunks), this, options_);
  return {};
}

}  // namespace

std::unique_ptr<Backend> open_ros1(const std::string& name, std::unique_ptr<MappedFile> map,
                                   const BagOpenOptions& options, Status& error) {
  auto b = std::make_unique<Ros1Backend>(name, std::move(map), options);
  error = b->open();
  if (!error.ok()) return nullptr;
  return b;
}

}  // namespace lidarloc::bag_detail
