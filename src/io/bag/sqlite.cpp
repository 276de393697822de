// rosbag2 sqlite3 storage: tables topics(id, name, type, serialization_format[, offered_qos_profiles]
// [, type_description_hash]) and messages(id, topic_id, timestamp, data); from schema version 3 a
// `schema` table, from Iron a `message_definitions` table (topic_type, encoding,
// encoded_message_definition, …). Only columns present in every version are read.
//
// Read-only without side effects: a database with no -wal/-journal file beside it is opened with
// `immutable=1` (no locks, no -shm, nothing created even for WAL-mode files); one that has them is
// opened `mode=ro` so that committed WAL content is read. A per-file zstd database is decompressed
// (bounded) into memory and opened from there; per-message zstd blobs are decompressed per message.
#include <algorithm>
#include <string>

#include <sys/stat.h>

#include "backend.hpp"

#if LIDARLOC_HAVE_SQLITE3
#include <sqlite3.h>
#endif

namespace lidarloc::bag_detail {

#if LIDARLOC_HAVE_SQLITE3
namespace {

bool file_exists(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0;
}

std::string uri_escape(const std::string& path) {
  std::string out;
  for (unsigned char ch : path) {
    if (ch == '%' || ch == '?' || ch == '#' || ch < 0x20 || ch >= 0x7f) {
      static const char hex[] = "0123456789abcdef";
      out += '%';
      out += hex[ch >> 4];
      out += hex[ch & 15];
    } else {
      out += char(ch);
    }
  }
  return out;
}

class SqliteBackend final : public Backend {
 public:
  SqliteBackend(std::string name, const BagOpenOptions& options) : name_(std::move(name)), options_(options) {
    format = BagFormat::ros2_sqlite3;
  }
  ~SqliteBackend() override {
    if (stmt_ != nullptr) sqlite3_finalize(stmt_);
    if (db_ != nullptr) sqlite3_close(db_);
  }

  Status open(const void* memory, std::size_t memory_size, const std::string& comp, const std::string& mode);

  Status begin(const std::vector<char>& selected) override {
    if (stmt_ != nullptr) sqlite3_finalize(stmt_);
    stmt_ = nullptr;
    std::string ids;
    for (std::size_t t = 0; t < selected.size(); ++t)
      if (selected[t])
        for (std::size_t k = 0; k < topic_of_id_.size(); ++k)
          if (topic_of_id_[k].second == int(t)) ids += (ids.empty() ? "" : ",") + std::to_string(topic_of_id_[k].first);
    if (ids.empty()) return {};
    const std::string sql = "SELECT topic_id, timestamp, data FROM messages WHERE topic_id IN (" + ids +
                            ") ORDER BY timestamp, id";
    if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &stmt_, nullptr) != SQLITE_OK) return error("cannot query messages");
    row_ = 0;
    return {};
  }

  bool next(BagMessage& out, Status& err) override {
    if (stmt_ == nullptr) return false;
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_DONE) return false;
    if (rc != SQLITE_ROW) {
      err = error("reading message row " + std::to_string(row_));
      return false;
    }
    ++row_;
    const sqlite3_int64 id = sqlite3_column_int64(stmt_, 0);
    out.topic = 0;
    for (const auto& [k, t] : topic_of_id_)
      if (k == id) out.topic = std::uint32_t(t);
    out.time_ns = sqlite3_column_int64(stmt_, 1);
    const auto* blob = static_cast<const std::uint8_t*>(sqlite3_column_blob(stmt_, 2));
    const auto size = static_cast<std::size_t>(sqlite3_column_bytes(stmt_, 2));
    if (per_message_zstd_ && size >= 4 && le32(blob) == 0xFD2FB528u) {
      Status s = decompressor_.run(Compression::zstd, blob, size, 0, options_.max_chunk_bytes, message_);
      if (!s.ok()) {
        err = Status(s.code(), name_ + ": message row " + std::to_string(row_ - 1) + ": " + s.message());
        return false;
      }
      out.data = Span<const std::uint8_t>(message_.data(), message_.size());
    } else {
      out.data = Span<const std::uint8_t>(blob, size);
    }
    return true;
  }

 private:
  Status error(const std::string& what) const {
    return {ErrorCode::parse_error, name_ + ": " + what + ": sqlite: " + (db_ ? sqlite3_errmsg(db_) : "no database")};
  }
  bool has_table(const char* table) {
    sqlite3_stmt* s = nullptr;
    bool found = false;
    if (sqlite3_prepare_v2(db_, "SELECT 1 FROM sqlite_master WHERE type='table' AND name=?", -1, &s, nullptr) == SQLITE_OK) {
      sqlite3_bind_text(s, 1, table, -1, SQLITE_STATIC);
      found = sqlite3_step(s) == SQLITE_ROW;
    }
    sqlite3_finalize(s);
    return found;
  }
  static std::string text(sqlite3_stmt* s, int col) {
    const unsigned char* t = sqlite3_column_text(s, col);
    return t ? std::string(reinterpret_cast<const char*>(t)) : std::string();
  }

  std::string name_;
  BagOpenOptions options_;
  sqlite3* db_ = nullptr;
  sqlite3_stmt* stmt_ = nullptr;
  std::vector<std::pair<sqlite3_int64, int>> topic_of_id_;
  bool per_message_zstd_ = false;
  ByteBuffer file_image_;  ///< a decompressed per-file-zstd database
  ByteBuffer message_;
  Decompressor decompressor_;
  std::uint64_t row_ = 0;
};

Status SqliteBackend::open(const void* memory, std::size_t memory_size, const std::string& comp, const std::string& mode) {
  if (!comp.empty() && comp != "zstd")
    return {ErrorCode::unsupported, name_ + ": unknown compression_format '" + comp + "' in metadata.yaml"};
  const bool per_file = comp == "zstd" && mode != "message";
  per_message_zstd_ = comp == "zstd" && mode == "message";
  MappedFile compressed;
  if (per_file) {
    if (memory == nullptr) {
      Status s = compressed.open(name_);
      if (!s.ok()) return s;
      memory = compressed.data();
      memory_size = compressed.size();
    }
    Status s = decompressor_.run(Compression::zstd, static_cast<const std::uint8_t*>(memory), memory_size, 0,
                                 options_.max_chunk_bytes, file_image_);
    if (!s.ok()) return {s.code(), name_ + ": zstd-compressed database: " + s.message()};
    memory = file_image_.data();
    memory_size = file_image_.size();
  }
  if (memory != nullptr) {
    if (sqlite3_open_v2(":memory:", &db_, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) return error("cannot open");
    const int rc = sqlite3_deserialize(db_, "main", static_cast<unsigned char*>(const_cast<void*>(memory)),
                                       sqlite3_int64(memory_size), sqlite3_int64(memory_size),
                                       SQLITE_DESERIALIZE_READONLY);
    if (rc != SQLITE_OK) return error("cannot load the database image");
  } else {
    const bool side_files = file_exists(name_ + "-wal") || file_exists(name_ + "-journal");
    const std::string uri = "file:" + uri_escape(name_) + (side_files ? "?mode=ro" : "?mode=ro&immutable=1");
    if (sqlite3_open_v2(uri.c_str(), &db_, SQLITE_OPEN_READONLY | SQLITE_OPEN_URI, nullptr) != SQLITE_OK)
      return error("cannot open");
  }
  if (!has_table("topics") || !has_table("messages")) {
    if (sqlite3_errcode(db_) != SQLITE_OK && sqlite3_errcode(db_) != SQLITE_DONE && sqlite3_errcode(db_) != SQLITE_ROW)
      return error("not a readable sqlite3 database");
    return {ErrorCode::parse_error, name_ + ": not a rosbag2 database (no 'topics' and 'messages' tables)"};
  }
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(db_, "SELECT id, name, type, serialization_format FROM topics ORDER BY id", -1, &s, nullptr) != SQLITE_OK)
    return error("cannot read the topics table");
  int rc;
  while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
    BagTopic t;
    t.name = text(s, 1);
    t.type = text(s, 2);
    t.serialization = text(s, 3);
    t.encoding = t.serialization == "cdr" ? MessageEncoding::cdr : t.serialization == "ros1" ? MessageEncoding::ros1
                                                                                              : MessageEncoding::unknown;
    topic_of_id_.emplace_back(sqlite3_column_int64(s, 0), int(topics.size()));
    topics.push_back(std::move(t));
  }
  sqlite3_finalize(s);
  if (rc != SQLITE_DONE) return error("reading the topics table");
  if (has_table("message_definitions") &&
      sqlite3_prepare_v2(db_, "SELECT topic_type, encoded_message_definition FROM message_definitions", -1, &s, nullptr) ==
          SQLITE_OK) {
    while (sqlite3_step(s) == SQLITE_ROW) {
      const std::string type = text(s, 0);
      for (BagTopic& t : topics)
        if (t.type == type && t.definition.empty()) t.definition = text(s, 1);
    }
    sqlite3_finalize(s);
  }
  if (sqlite3_prepare_v2(db_, "SELECT topic_id, COUNT(*), MIN(timestamp), MAX(timestamp) FROM messages GROUP BY topic_id",
                         -1, &s, nullptr) != SQLITE_OK)
    return error("cannot count messages");
  bool any = false;
  while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
    const sqlite3_int64 id = sqlite3_column_int64(s, 0);
    for (const auto& [k, t] : topic_of_id_)
      if (k == id) topics[std::size_t(t)].count += std::uint64_t(sqlite3_column_int64(s, 1));
    const std::int64_t lo = sqlite3_column_int64(s, 2), hi = sqlite3_column_int64(s, 3);
    start_ns = any ? std::min(start_ns, lo) : lo;
    end_ns = any ? std::max(end_ns, hi) : hi;
    any = true;
  }
  sqlite3_finalize(s);
  if (rc != SQLITE_DONE) return error("counting messages");
  compression.emplace_back(comp.empty() ? "none" : comp);
  return {};
}

}  // namespace

std::unique_ptr<Backend> open_sqlite(const std::string& path, const void* memory, std::size_t memory_size,
                                     const std::string& compression, const std::string& mode,
                                     const BagOpenOptions& options, Status& error) {
  auto b = std::make_unique<SqliteBackend>(path, options);
  error = b->open(memory, memory_size, compression, mode);
  if (!error.ok()) return nullptr;
  return b;
}

#else

std::unique_ptr<Backend> open_sqlite(const std::string& path, const void*, std::size_t, const std::string&,
                                     const std::string&, const BagOpenOptions&, Status& error) {
  error = Status(ErrorCode::unsupported, path + ": ROS 2 sqlite3 bags need sqlite3, and lidarloc was built without it");
  return nullptr;
}

#endif

}  // namespace lidarloc::bag_detail
