// BagReader: recognises the container (by content, not by name), reads a rosbag2 folder's
// metadata.yaml, opens every file of a split bag and hands iteration to the backend.
#include "lidarloc/io/bag/bag_reader.hpp"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <sstream>

#include <dirent.h>
#include <sys/stat.h>

#include "backend.hpp"

namespace lidarloc {

using bag_detail::Backend;
using bag_detail::MappedFile;

BagFeatures bag_features() {
  BagFeatures f;
#if LIDARLOC_HAVE_LZ4
  f.lz4 = true;
#endif
#if LIDARLOC_HAVE_BZ2
  f.bz2 = true;
#endif
#if LIDARLOC_HAVE_ZSTD
  f.zstd = true;
#endif
#if LIDARLOC_HAVE_SQLITE3
  f.sqlite3 = true;
#endif
  return f;
}

BagReader::BagReader() = default;
BagReader::~BagReader() = default;
BagReader::BagReader(BagReader&&) noexcept = default;
BagReader& BagReader::operator=(BagReader&&) noexcept = default;

namespace {

bool is_little_endian() {
  const std::uint16_t one = 1;
  unsigned char b;
  std::memcpy(&b, &one, 1);
  return b == 1;
}

enum class Sniffed { ros1, mcap, sqlite, zstd, unknown };

Sniffed sniff(const std::uint8_t* p, std::size_t n) {
  if (n >= 9 && std::memcmp(p, "#ROSBAG V", 9) == 0) return Sniffed::ros1;
  if (n >= 11 && std::memcmp(p, "#ROSRECORD ", 11) == 0) return Sniffed::ros1;
  if (n >= 8 && std::memcmp(p, "\x89MCAP0\r\n", 8) == 0) return Sniffed::mcap;
  if (n >= 16 && std::memcmp(p, "SQLite format 3", 16) == 0) return Sniffed::sqlite;
  if (n >= 4 && p[0] == 0x28 && p[1] == 0xB5 && p[2] == 0x2F && p[3] == 0xFD) return Sniffed::zstd;
  return Sniffed::unknown;
}

bool is_directory(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}
bool exists(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0;
}
bool ends_with(const std::string& s, const char* suffix) {
  const std::size_t n = std::strlen(suffix);
  return s.size() >= n && s.compare(s.size() - n, n, suffix) == 0;
}
std::string unquote(std::string v) {
  while (!v.empty() && (v.back() == ' ' || v.back() == '\r')) v.pop_back();
  std::size_t b = 0;
  while (b < v.size() && v[b] == ' ') ++b;
  v = v.substr(b);
  if (v.size() >= 2 && (v.front() == '"' || v.front() == '\'') && v.back() == v.front()) v = v.substr(1, v.size() - 2);
  return v;
}

/// What BagReader needs of a rosbag2 metadata.yaml (a small YAML subset: `key: value` lines and
/// the `relative_file_paths` list).
struct Metadata {
  std::string storage, compression, mode;
  std::vector<std::string> files;
};

Status read_metadata(const std::string& path, Metadata& m) {
  std::ifstream in(path);
  if (!in) return {ErrorCode::io_error, "cannot open '" + path + "'"};
  std::string line;
  bool in_files = false;
  std::size_t files_indent = 0;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const std::size_t indent = line.find_first_not_of(' ');
    if (indent == std::string::npos) continue;
    const std::string body = line.substr(indent);
    if (in_files) {
      if (body.rfind("- ", 0) == 0 && indent >= files_indent) {
        m.files.push_back(unquote(body.substr(2)));
        continue;
      }
      in_files = false;
    }
    const std::size_t colon = body.find(':');
    if (colon == std::string::npos) continue;
    const std::string key = body.substr(0, colon), value = unquote(body.substr(colon + 1));
    if (key == "storage_identifier") m.storage = value;
    else if (key == "compression_format") m.compression = value;
    else if (key == "compression_mode") m.mode = value;
    else if (key == "relative_file_paths") {
      in_files = true;
      files_indent = indent;
    }
  }
  if (m.files.empty()) return {ErrorCode::parse_error, path + ": no relative_file_paths (" + std::to_string(n) + " lines read)"};
  return {};
}

std::string dir_of(const std::string& p) {
  const std::size_t s = p.rfind('/');
  return s == std::string::npos ? std::string(".") : p.substr(0, s);
}

std::unique_ptr<Backend> open_one(const std::string& path, const void* memory, std::size_t memory_size,
                                  const Metadata* meta, const BagOpenOptions& options, Status& error) {
  auto map = std::make_unique<MappedFile>();
  if (memory != nullptr) {
    map->borrow(memory, memory_size);
  } else {
    error = map->open(path);
    if (!error.ok()) return nullptr;
  }
  const std::string comp = meta ? meta->compression : std::string();
  const std::string mode = meta ? meta->mode : std::string();
  switch (sniff(map->data(), map->size())) {
    case Sniffed::ros1: return bag_detail::open_ros1(path, std::move(map), options, error);
    case Sniffed::mcap: return bag_detail::open_mcap(path, std::move(map), options, error);
    case Sniffed::sqlite:
      if (memory != nullptr) return bag_detail::open_sqlite(path, memory, memory_size, comp, mode, options, error);
      return bag_detail::open_sqlite(path, nullptr, 0, comp == "zstd" && mode == "file" ? "" : comp, mode, options, error);
    case Sniffed::zstd:
      if (memory != nullptr) return bag_detail::open_sqlite(path, memory, memory_size, "zstd", "file", options, error);
      return bag_detail::open_sqlite(path, nullptr, 0, "zstd", "file", options, error);
    case Sniffed::unknown: break;
  }
  error = Status(ErrorCode::parse_error, path + ": not a bag (neither ROS 1 bag, MCAP nor sqlite3)");
  return nullptr;
}

}  // namespace

Result<BagReader> BagReader::open_memory(const void* data, std::size_t size, const std::string& name,
                                         const BagOpenOptions& options) {
  if (const char* why = options.invalid_reason()) return Result<BagReader>(ErrorCode::invalid_argument, why);
  if (!is_little_endian()) return Result<BagReader>(ErrorCode::unsupported, "bag reading needs a little-endian host");
  if (data == nullptr || size == 0) return Result<BagReader>(ErrorCode::empty_input, name + ": empty");
  Status error;
  std::unique_ptr<Backend> b = open_one(name, data, size, nullptr, options, error);
  if (!b) return Result<BagReader>(error);
  BagReader r;
  r.adopt(std::move(b), name);
  return r;
}

Result<BagReader> BagReader::open(const std::string& path_in, const BagOpenOptions& options) {
  if (const char* why = options.invalid_reason()) return Result<BagReader>(ErrorCode::invalid_argument, why);
  if (!is_little_endian()) return Result<BagReader>(ErrorCode::unsupported, "bag reading needs a little-endian host");
  std::string path = path_in;
  while (path.size() > 1 && path.back() == '/') path.pop_back();
  std::vector<std::string> files;
  Metadata meta;
  bool have_meta = false;
  std::string dir;
  if (is_directory(path)) {
    dir = path;
    if (exists(path + "/metadata.yaml")) {
      have_meta = true;
    } else {
      DIR* d = ::opendir(path.c_str());
      if (d == nullptr) return Result<BagReader>(ErrorCode::io_error, "cannot list '" + path + "'");
      while (dirent* e = ::readdir(d)) {
        const std::string n = e->d_name;
        if (ends_with(n, ".db3") || ends_with(n, ".mcap") || ends_with(n, ".db3.zstd") || ends_with(n, ".mcap.zstd"))
          files.push_back(path + "/" + n);
      }
      ::closedir(d);
      std::sort(files.begin(), files.end());
      if (files.empty())
        return Result<BagReader>(ErrorCode::io_error, path + ": a folder without metadata.yaml, .db3 or .mcap files");
    }
  } else if (ends_with(path, "metadata.yaml")) {
    dir = dir_of(path);
    have_meta = true;
  } else {
    files.push_back(path);
  }
  if (have_meta) {
    Status s = read_metadata(dir + "/metadata.yaml", meta);
    if (!s.ok()) return Result<BagReader>(s);
    for (const std::string& f : meta.files) {
      std::string p = dir + "/" + f;
      if (!exists(p)) {
        // Older rosbag2 versions list names without the extension, or the compressed file's.
        for (const char* ext : {".db3", ".mcap", ".zstd"})
          if (exists(p + ext)) {
            p += ext;
            break;
          }
      }
      files.push_back(p);
    }
  }
  std::vector<std::unique_ptr<Backend>> parts;
  for (const std::string& f : files) {
    Status error;
    std::unique_ptr<Backend> b = open_one(f, nullptr, 0, have_meta ? &meta : nullptr, options, error);
    if (!b) return Result<BagReader>(error);
    parts.push_back(std::move(b));
  }
  BagReader r;
  r.adopt(bag_detail::merge_backends(std::move(parts)), path);
  return r;
}

void BagReader::adopt(std::unique_ptr<bag_detail::Backend> backend, const std::string& path) {
  backend_ = std::move(backend);
  path_ = path;
  format_ = backend_->format;
  topics_ = backend_->topics;
  compression_ = backend_->compression;
  start_ns_ = backend_->start_ns;
  end_ns_ = backend_->end_ns;
  message_count_ = 0;
  for (const BagTopic& t : topics_) message_count_ += t.count;
}

int BagReader::find_topic(std::string_view name) const {
  for (std::size_t i = 0; i < topics_.size(); ++i)
    if (topics_[i].name == name) return int(i);
  return -1;
}

Status BagReader::begin(const std::vector<std::uint32_t>& topics) {
  if (!backend_) return {ErrorCode::invalid_argument, "BagReader::begin: no bag is open"};
  std::vector<char> selected(topics_.size(), topics.empty() ? 1 : 0);
  for (std::uint32_t t : topics) {
    if (t >= topics_.size())
      return {ErrorCode::invalid_argument, "BagReader::begin: topic index " + std::to_string(t) + " out of range"};
    selected[t] = 1;
  }
  status_ = backend_->begin(selected);
  iterating_ = status_.ok();
  ended_ = false;
  return status_;
}

bool BagReader::next(BagMessage& out) {
  if (!iterating_) {
    if (!backend_) {
      status_ = Status(ErrorCode::invalid_argument, "BagReader::next: no bag is open");
      return false;
    }
    if (ended_ || !status_.ok()) return false;  // after the end: begin() again to restart
    if (!begin().ok()) return false;
  }
  Status error;
  if (backend_->next(out, error)) return true;
  status_ = std::move(error);
  iterating_ = false;
  ended_ = true;
  return false;
}

}  // namespace lidarloc
