// Memory map, bounded decompression, the time-ordered chunk merger and the split-file merger
// shared by the bag containers.
#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "backend.hpp"

#if LIDARLOC_HAVE_LZ4
#include <lz4frame.h>
#endif
#if LIDARLOC_HAVE_BZ2
#include <bzlib.h>
#endif
#if LIDARLOC_HAVE_ZSTD
#include <zstd.h>
#endif

namespace lidarloc::bag_detail {

std::string at_byte(const std::string& file, std::uint64_t offset, const std::string& what) {
  return file + ": " + what + " at byte " + std::to_string(offset);
}

// ------------------------------------------------------------------------------------------------
MappedFile::~MappedFile() {
  if (map_ != nullptr) ::munmap(map_, map_size_);
}

Status MappedFile::open(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return {ErrorCode::io_error, "cannot open '" + path + "': " + std::strerror(errno)};
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    return {ErrorCode::io_error, "'" + path + "' is not a regular file"};
  }
  size_ = static_cast<std::size_t>(st.st_size);
  if (size_ > 0) {
    void* m = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
    if (m == MAP_FAILED) {
      const int e = errno;
      ::close(fd);
      return {ErrorCode::io_error, "cannot map '" + path + "': " + std::strerror(e)};
    }
    ::madvise(m, size_, MADV_WILLNEED);
    map_ = m;
    map_size_ = size_;
    data_ = static_cast<const std::uint8_t*>(m);
  }
  ::close(fd);
  return {};
}

void ByteBuffer::reserve(std::size_t n) {
  if (n <= capacity_) return;
  std::size_t cap = std::max<std::size_t>(n, capacity_ + capacity_ / 2);
  std::unique_ptr<std::uint8_t[]> d(new std::uint8_t[cap]);
  if (size_ > 0) std::memcpy(d.get(), data_.get(), size_);
  data_ = std::move(d);
  capacity_ = cap;
}

const char* compression_name(Compression c) {
  switch (c) {
    case Compression::none: return "none";
    case Compression::bz2: return "bz2";
    case Compression::lz4: return "lz4";
    case Compression::zstd: return "zstd";
  }
  return "unknown";
}

// ------------------------------------------------------------------------------------------------
Decompressor::~Decompressor() {
#if LIDARLOC_HAVE_LZ4
  if (lz4_ != nullptr) LZ4F_freeDecompressionContext(static_cast<LZ4F_dctx*>(lz4_));
#endif
#if LIDARLOC_HAVE_ZSTD
  if (zstd_ != nullptr) ZSTD_freeDCtx(static_cast<ZSTD_DCtx*>(zstd_));
#endif
}

namespace {
// The first reservation: the declared size when the input could plausibly expand to it, else a
// ratio-limited guess (the buffer grows as data really comes out).
std::size_t first_reservation(std::size_t in_size, std::uint64_t expected, std::uint64_t max_out) {
  const std::uint64_t plausible = std::uint64_t(in_size) * 16 + 65536;
  std::uint64_t r = expected != 0 ? std::min(expected, plausible) : plausible;
  r = std::min(r, max_out);
  return static_cast<std::size_t>(std::max<std::uint64_t>(r, 1));
}

// Room for more output: doubles, never beyond max_out. False when max_out is reached.
[[maybe_unused]] bool grow(ByteBuffer& out, std::size_t used, std::uint64_t max_out) {
  if (used >= max_out) return false;
  const std::uint64_t want = std::min<std::uint64_t>(std::max<std::uint64_t>(2 * std::uint64_t(out.capacity()), 65536), max_out);
  out.resize(used);
  out.reserve(static_cast<std::size_t>(want));
  return true;
}

Status bomb(std::uint64_t max_out) {
  return {ErrorCode::out_of_range, "decompressed data exceed the limit of " + std::to_string(max_out) +
                                       " bytes (BagOpenOptions::max_chunk_bytes)"};
}
}  // namespace

Status Decompressor::run(Compression c, const std::uint8_t* in, std::size_t in_size, std::uint64_t expected,
                         std::uint64_t max_out, ByteBuffer& out) {
  out.clear();
  if (c == Compression::none) {
    if (in_size > max_out) return bomb(max_out);
    out.resize(in_size);
    if (in_size) std::memcpy(out.data(), in, in_size);
    return {};
  }
  out.reserve(first_reservation(in_size, expected, max_out));
  std::size_t used = 0;
  (void)used;  // unused when built without any decompressor
  switch (c) {
    case Compression::lz4: {
#if LIDARLOC_HAVE_LZ4
      if (lz4_ == nullptr) {
        LZ4F_dctx* d = nullptr;
        if (LZ4F_isError(LZ4F_createDecompressionContext(&d, LZ4F_VERSION)))
          return {ErrorCode::io_error, "lz4: cannot create a decompression context"};
        lz4_ = d;
      }
      auto* d = static_cast<LZ4F_dctx*>(lz4_);
      LZ4F_resetDecompressionContext(d);
      std::size_t pos = 0;
      std::size_t hint = 1;
      while (pos < in_size) {
        if (used == out.capacity() && !grow(out, used, max_out)) return bomb(max_out);
        std::size_t dst = out.capacity() - used, src = in_size - pos;
        hint = LZ4F_decompress(d, out.data() + used, &dst, in + pos, &src, nullptr);
        if (LZ4F_isError(hint))
          return {ErrorCode::parse_error, std::string("lz4: ") + LZ4F_getErrorName(hint) + " at input byte " +
                                              std::to_string(pos)};
        pos += src;
        used += dst;
        if (hint == 0 && pos < in_size) LZ4F_resetDecompressionContext(d);  // concatenated frames
        if (src == 0 && dst == 0 && used < out.capacity()) break;           // no progress
      }
      if (hint != 0) return {ErrorCode::parse_error, "lz4: the frame is truncated"};
      out.resize(used);
      return {};
#else
      return {ErrorCode::unsupported, "lz4 compression: lidarloc was built without liblz4"};
#endif
    }
    case Compression::zstd: {
#if LIDARLOC_HAVE_ZSTD
      if (zstd_ == nullptr) {
        zstd_ = ZSTD_createDCtx();
        if (zstd_ == nullptr) return {ErrorCode::io_error, "zstd: cannot create a decompression context"};
      }
      auto* d = static_cast<ZSTD_DCtx*>(zstd_);
      ZSTD_DCtx_reset(d, ZSTD_reset_session_only);
      ZSTD_inBuffer ib{in, in_size, 0};
      std::size_t ret = 1;
      while (ib.pos < ib.size || ret != 0) {
        if (used == out.capacity() && !grow(out, used, max_out)) return bomb(max_out);
        ZSTD_outBuffer ob{out.data(), out.capacity(), used};
        const std::size_t before_in = ib.pos;
        ret = ZSTD_decompressStream(d, &ob, &ib);
        if (ZSTD_isError(ret))
          return {ErrorCode::parse_error, std::string("zstd: ") + ZSTD_getErrorName(ret) + " at input byte " +
                                              std::to_string(ib.pos)};
        const bool progress = ob.pos != used || ib.pos != before_in;
        used = ob.pos;
        if (ret != 0 && ib.pos == ib.size && used < out.capacity())
          return {ErrorCode::parse_error, "zstd: the frame is truncated"};
        if (!progress && used < out.capacity()) return {ErrorCode::parse_error, "zstd: no progress"};
      }
      out.resize(used);
      return {};
#else
      return {ErrorCode::unsupported, "zstd compression: lidarloc was built without libzstd"};
#endif
    }
    case Compression::bz2: {
#if LIDARLOC_HAVE_BZ2
      bz_stream s{};
      if (BZ2_bzDecompressInit(&s, 0, 0) != BZ_OK) return {ErrorCode::io_error, "bz2: cannot initialise"};
      s.next_in = const_cast<char*>(reinterpret_cast<const char*>(in));
      s.avail_in = static_cast<unsigned>(std::min<std::size_t>(in_size, std::numeric_limits<unsigned>::max()));
      int rc = BZ_OK;
      for (;;) {
        if (used == out.capacity() && !grow(out, used, max_out)) {
          BZ2_bzDecompressEnd(&s);
          return bomb(max_out);
        }
        const std::size_t room = std::min<std::size_t>(out.capacity() - used, std::numeric_limits<unsigned>::max());
        s.next_out = reinterpret_cast<char*>(out.data() + used);
        s.avail_out = static_cast<unsigned>(room);
        rc = BZ2_bzDecompress(&s);
        used += room - s.avail_out;
        if (rc == BZ_STREAM_END) break;
        if (rc != BZ_OK) {
          BZ2_bzDecompressEnd(&s);
          return {ErrorCode::parse_error, "bz2: corrupt data (code " + std::to_string(rc) + ")"};
        }
        if (s.avail_in == 0 && s.avail_out != 0) {
          BZ2_bzDecompressEnd(&s);
          return {ErrorCode::parse_error, "bz2: the stream is truncated"};
        }
      }
      BZ2_bzDecompressEnd(&s);
      out.resize(used);
      return {};
#else
      return {ErrorCode::unsupported, "bz2 compression: lidarloc was built without libbz2"};
#endif
    }
    case Compression::none: break;
  }
  return {ErrorCode::unsupported, "unknown compression"};
}

Status block_bytes(const std::string& file, const MappedFile& map, const Block& b, Decompressor& dec,
                   std::uint64_t max_out, ByteBuffer& buf, const std::uint8_t*& data, std::size_t& size) {
  data = map.data() + b.offset;
  size = static_cast<std::size_t>(b.size);
  if (b.compression == Compression::none) return {};
  Status s = dec.run(b.compression, data, size, b.uncompressed, max_out, buf);
  if (!s.ok()) return {s.code(), at_byte(file, b.record, std::string(compression_name(b.compression)) + " chunk: " + s.message())};
  data = buf.data();
  size = buf.size();
  return {};
}

// ------------------------------------------------------------------------------------------------
void BlockMerger::reset(const std::string* file, const MappedFile* map, std::vector<Block> blocks,
                        BlockParser* parser, const BagOpenOptions& options) {
  file_ = file;
  map_ = map;
  parser_ = parser;
  blocks_ = std::move(blocks);
  std::stable_sort(blocks_.begin(), blocks_.end(),
                   [](const Block& a, const Block& b) { return a.start_ns < b.start_ns; });
  options_ = options;
  next_block_ = blocks_.size();
}

void BlockMerger::begin(const std::vector<char>& selected) {
  selected_ = selected;
  next_block_ = 0;
  window_.clear();
  window_pos_ = 0;
}

namespace {
bool block_wanted(const Block& b, const std::vector<char>& selected) {
  if (b.topics.empty()) return true;
  for (std::uint32_t t : b.topics)
    if (t < selected.size() && selected[t]) return true;
  return false;
}
}  // namespace

bool BlockMerger::fill_window(Status& error) {
  window_.clear();
  window_pos_ = 0;
  while (window_.empty() && next_block_ < blocks_.size()) {
    std::int64_t window_end = std::numeric_limits<std::int64_t>::min();
    std::uint64_t bytes = 0;
    std::size_t nbuf = 0, nblocks = 0;
    while (next_block_ < blocks_.size()) {
      const Block& b = blocks_[next_block_];
      if (nblocks > 0 && (b.start_ns > window_end || bytes + b.uncompressed > options_.max_window_bytes)) break;
      ++next_block_;
      if (!block_wanted(b, selected_)) continue;
      ++nblocks;
      window_end = std::max(window_end, b.end_ns);
      if (buffers_.size() <= nbuf) buffers_.resize(nbuf + 1);
      const std::uint8_t* data = nullptr;
      std::size_t size = 0;
      Status got = block_bytes(*file_, *map_, b, decompressor_, options_.max_chunk_bytes, buffers_[nbuf], data, size);
      if (!got.ok()) {
        error = std::move(got);
        return false;
      }
      if (b.compression != Compression::none) ++nbuf;
      bytes += size;
      const std::size_t first = window_.size();
      Status s = parser_->parse(data, size, b, selected_, window_);
      if (!s.ok()) {
        error = std::move(s);
        return false;
      }
      for (std::size_t i = first; i < window_.size(); ++i) {
        window_end = std::max(window_end, window_[i].time_ns);
      }
    }
    for (std::size_t i = 0; i < window_.size(); ++i) window_[i].order = static_cast<std::uint32_t>(i);
    const auto earlier = [](const BlockMessage& a, const BlockMessage& b) {
      return a.time_ns < b.time_ns || (a.time_ns == b.time_ns && a.order < b.order);
    };
    if (!std::is_sorted(window_.begin(), window_.end(), earlier)) std::sort(window_.begin(), window_.end(), earlier);
  }
  return !window_.empty();
}

bool BlockMerger::next(BagMessage& out, Status& error) {
  if (window_pos_ >= window_.size() && !fill_window(error)) return false;
  const BlockMessage& m = window_[window_pos_++];
  out.topic = m.topic;
  out.time_ns = m.time_ns;
  out.data = Span<const std::uint8_t>(m.data, m.size);
  return true;
}

// ------------------------------------------------------------------------------------------------
namespace {

class MergeBackend final : public Backend {
 public:
  explicit MergeBackend(std::vector<std::unique_ptr<Backend>> parts) : parts_(std::move(parts)) {
    format = parts_.front()->format;
    bool any = false;
    for (auto& p : parts_) {
      std::vector<std::uint32_t> map;
      for (const BagTopic& t : p->topics) {
        std::uint32_t g = 0;
        while (g < topics.size() && !(topics[g].name == t.name && topics[g].type == t.type)) ++g;
        if (g == topics.size()) {
          topics.push_back(t);
          topics.back().count = 0;
        }
        topics[g].count += t.count;
        if (topics[g].definition.empty()) topics[g].definition = t.definition;
        map.push_back(g);
      }
      to_global_.push_back(std::move(map));
      for (const std::string& c : p->compression)
        if (std::find(compression.begin(), compression.end(), c) == compression.end()) compression.push_back(c);
      bool has = false;
      for (const BagTopic& t : p->topics) has = has || t.count > 0;
      if (has) {
        start_ns = any ? std::min(start_ns, p->start_ns) : p->start_ns;
        end_ns = any ? std::max(end_ns, p->end_ns) : p->end_ns;
        any = true;
      }
    }
    std::sort(compression.begin(), compression.end());
    heads_.resize(parts_.size());
  }

  Status begin(const std::vector<char>& selected) override {
    for (std::size_t k = 0; k < parts_.size(); ++k) {
      std::vector<char> local(parts_[k]->topics.size(), 0);
      for (std::size_t t = 0; t < local.size(); ++t) local[t] = selected[to_global_[k][t]];
      Status s = parts_[k]->begin(local);
      if (!s.ok()) return s;
      heads_[k] = Head{};
      heads_[k].pending = true;
    }
    return {};
  }

  bool next(BagMessage& out, Status& error) override {
    int best = -1;
    for (std::size_t k = 0; k < parts_.size(); ++k) {
      Head& h = heads_[k];
      if (h.pending) {
        h.pending = false;
        h.valid = parts_[k]->next(h.msg, error);
        if (!error.ok()) return false;
        if (h.valid) h.msg.topic = to_global_[k][h.msg.topic];
      }
      if (h.valid && (best < 0 || h.msg.time_ns < heads_[std::size_t(best)].msg.time_ns)) best = int(k);
    }
    if (best < 0) return false;
    Head& h = heads_[std::size_t(best)];
    out = h.msg;
    h.pending = true;  // advanced on the next call, so `out.data` stays valid until then
    return true;
  }

 private:
  struct Head {
    BagMessage msg;
    bool valid = false;
    bool pending = false;
  };
  std::vector<std::unique_ptr<Backend>> parts_;
  std::vector<std::vector<std::uint32_t>> to_global_;
  std::vector<Head> heads_;
};

}  // namespace

std::unique_ptr<Backend> merge_backends(std::vector<std::unique_ptr<Backend>> parts) {
  if (parts.size() == 1) return std::move(parts.front());
  return std::make_unique<MergeBackend>(std::move(parts));
}

}  // namespace lidarloc::bag_detail
