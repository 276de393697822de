// LZF encoder and decoder (format in include/lidarloc/io/detail/lzf.hpp).
#include "lidarloc/io/detail/lzf.hpp"

#include <algorithm>
#include <cstring>

namespace lidarloc::detail {

namespace {
constexpr std::size_t kMaxLiteral = 32;          // a literal control byte holds run − 1 in 5 bits
constexpr std::size_t kMinMatch = 3;
constexpr std::size_t kMaxMatch = 7 + 255 + 2;   // long form: 7 + extra byte, plus the implied 2
constexpr std::size_t kMaxDistance = 8192;       // 13 bits of distance − 1
constexpr int kHashBits = 14;

inline std::uint32_t hash3(const std::uint8_t* p) {
  const std::uint32_t v = std::uint32_t(p[0]) << 16 | std::uint32_t(p[1]) << 8 | p[2];
  return (v * 2654435761u) >> (32 - kHashBits);  // Knuth's multiplicative hash
}
}  // namespace

LzfDecodeResult lzf_decompress(const std::uint8_t* in, std::size_t in_size, std::uint8_t* out,
                               std::size_t out_capacity) {
  LzfDecodeResult r;
  std::size_t ip = 0;
  std::size_t op = 0;
  while (ip < in_size) {
    const std::size_t chunk = ip;
    // Every error names the chunk (its control byte's offset) where decoding stopped.
    const auto fail = [&r, chunk](const char* cause) {
      r.error = cause;
      r.error_offset = chunk;
    };
    const unsigned ctrl = in[ip++];
    if (ctrl < 32) {
      const std::size_t len = ctrl + 1;
      if (len > in_size - ip) {
        fail("literal run extends past the end of the compressed data");
        break;
      }
      if (len > out_capacity - op) {
        fail("decompressed data exceed the declared uncompressed size");
        break;
      }
      std::memcpy(out + op, in + ip, len);
      ip += len;
      op += len;
      continue;
    }
    std::size_t len = ctrl >> 5;
    if (len == 7) {
      if (ip >= in_size) {
        fail("back reference truncated (missing length byte)");
        break;
      }
      len += in[ip++];
    }
    if (ip >= in_size) {
      fail("back reference truncated (missing distance byte)");
      break;
    }
    const std::size_t distance = ((std::size_t(ctrl) & 31) << 8 | in[ip++]) + 1;
    len += 2;
    if (distance > op) {
      fail("back reference points before the start of the output");
      break;
    }
    if (len > out_capacity - op) {
      fail("decompressed data exceed the declared uncompressed size");
      break;
    }
    const std::uint8_t* ref = out + op - distance;
    std::uint8_t* dst = out + op;
    if (distance >= len) {
      std::memcpy(dst, ref, len);
    } else if (distance == 1) {
      std::memset(dst, *ref, len);  // a run of one byte value: the common case in sparse columns
    } else {
      for (std::size_t k = 0; k < len; ++k) dst[k] = ref[k];  // overlapping: byte order matters
    }
    op += len;
  }
  r.written = op;
  return r;
}

std::size_t lzf_compress(const std::uint8_t* in, std::size_t in_size, std::uint8_t* out,
                         std::size_t out_capacity, std::vector<std::uint32_t>& hash_table) {
  if (in_size == 0) return 0;
  // Slot value = position + 1, so that 0 means "empty" and the table needs no second array.
  hash_table.assign(std::size_t(1) << kHashBits, 0u);
  std::size_t op = 0;
  std::size_t literal_start = 0;

  // Emits in[literal_start, end) as runs of at most 32 bytes; false when out is full.
  auto flush_literals = [&](std::size_t end) {
    while (literal_start < end) {
      const std::size_t run = std::min(kMaxLiteral, end - literal_start);
      if (run + 1 > out_capacity - op) return false;
      out[op++] = static_cast<std::uint8_t>(run - 1);
      std::memcpy(out + op, in + literal_start, run);
      op += run;
      literal_start += run;
    }
    return true;
  };

  std::size_t ip = 0;
  while (ip + kMinMatch <= in_size) {
    const std::uint32_t h = hash3(in + ip);
    const std::uint32_t slot = hash_table[h];
    hash_table[h] = static_cast<std::uint32_t>(ip + 1);
    if (slot != 0) {
      const std::size_t ref = slot - 1;
      const std::size_t distance = ip - ref;
      if (distance <= kMaxDistance && std::memcmp(in + ref, in + ip, kMinMatch) == 0) {
        const std::size_t max_len = std::min(kMaxMatch, in_size - ip);
        std::size_t len = kMinMatch;
        while (len < max_len && in[ref + len] == in[ip + len]) ++len;
        if (!flush_literals(ip)) return 0;
        const std::size_t l = len - 2;       // stored length
        const std::size_t d = distance - 1;  // stored distance
        const std::size_t need = l < 7 ? 2 : 3;
        if (need > out_capacity - op) return 0;
        if (l < 7) {
          out[op++] = static_cast<std::uint8_t>(l << 5 | d >> 8);
        } else {
          out[op++] = static_cast<std::uint8_t>(7 << 5 | d >> 8);
          out[op++] = static_cast<std::uint8_t>(l - 7);
        }
        out[op++] = static_cast<std::uint8_t>(d & 0xff);
        // Index the positions inside the match so later data can refer to them.
        const std::size_t end = ip + len;
        for (std::size_t k = ip + 1; k < end && k + kMinMatch <= in_size; ++k)
          hash_table[hash3(in + k)] = static_cast<std::uint32_t>(k + 1);
        ip = end;
        literal_start = ip;
        continue;
      }
    }
    ++ip;
  }
  if (!flush_literals(in_size)) return 0;
  return op;
}

}  // namespace lidarloc::detail
