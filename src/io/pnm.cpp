// PGM / PPM reader and writer (io/pnm.hpp).
#include "lidarloc/io/pnm.hpp"

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "file_io.hpp"

namespace lidarloc {

namespace {

constexpr std::uint32_t kPnmMaxSide = 65536;  // per side; larger is refused before any allocation

bool pnm_space(unsigned char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; }
bool pnm_digit(unsigned char c) { return c >= '0' && c <= '9'; }

struct PnmCursor {
  const unsigned char* d;
  std::size_t n, pos = 0;

  /// Skips whitespace and `#` comments (to the end of the line).
  void skip() {
    while (pos < n) {
      if (d[pos] == '#') {
        while (pos < n && d[pos] != '\n') ++pos;
      } else if (pnm_space(d[pos])) {
        ++pos;
      } else {
        break;
      }
    }
  }
  /// A decimal number ≤ limit; 0: ok, 1: end of data, 2: not a number, 3: above limit.
  int number(std::uint32_t limit, std::uint32_t& v) {
    skip();
    if (pos >= n) return 1;
    if (!pnm_digit(d[pos])) return 2;
    std::uint64_t x = 0;
    while (pos < n && pnm_digit(d[pos])) {
      x = x * 10 + std::uint64_t(d[pos] - '0');
      if (x > limit) return 3;
      ++pos;
    }
    if (pos < n && !pnm_space(d[pos]) && d[pos] != '#') return 2;  // "12x"
    v = std::uint32_t(x);
    return 0;
  }
};

}  // namespace

Status parse_pnm(const void* data, std::size_t size, const std::string& source, Image& out) {
  out.width = out.height = 0;
  out.samples.clear();
  PnmCursor cur{static_cast<const unsigned char*>(data), size};
  auto fail = [&](ErrorCode code, const std::string& why) {
    out.width = out.height = 0;
    out.samples.clear();
    return Status(code, source + ": byte " + std::to_string(cur.pos) + ": " + why);
  };
  if (size < 2 || cur.d[0] != 'P' || !(cur.d[1] == '2' || cur.d[1] == '3' || cur.d[1] == '5' || cur.d[1] == '6'))
    return fail(ErrorCode::parse_error, "not a PGM/PPM file (expected magic P2, P3, P5 or P6)");
  const char kind = char(cur.d[1]);
  const bool binary = kind == '5' || kind == '6';
  const std::uint32_t channels = (kind == '3' || kind == '6') ? 3 : 1;
  cur.pos = 2;
  if (cur.pos < size && !pnm_space(cur.d[cur.pos]) && cur.d[cur.pos] != '#')
    return fail(ErrorCode::parse_error, "expected whitespace after the magic number");
  const char* names[3] = {"width", "height", "maxval"};
  const std::uint32_t limits[3] = {kPnmMaxSide, kPnmMaxSide, 65535};
  std::uint32_t v[3] = {0, 0, 0};
  for (int k = 0; k < 3; ++k) {
    const int e = cur.number(limits[k], v[k]);
    if (e == 1) return fail(ErrorCode::parse_error, std::string("truncated header: missing ") + names[k]);
    if (e == 2) return fail(ErrorCode::parse_error, std::string("non-numeric ") + names[k]);
    if (e == 3)
      return fail(ErrorCode::out_of_range, std::string(names[k]) + " larger than " + std::to_string(limits[k]));
    if (v[k] == 0) return fail(ErrorCode::parse_error, std::string(names[k]) + " is 0");
  }
  const std::uint32_t w = v[0], h = v[1], maxval = v[2];
  const std::uint64_t count = std::uint64_t(w) * h * channels;
  if (binary) {
    if (cur.pos >= size || !pnm_space(cur.d[cur.pos]))
      return fail(ErrorCode::parse_error, "expected one whitespace byte before the pixel data");
    ++cur.pos;
    const std::uint64_t bps = maxval > 255 ? 2 : 1;
    const std::uint64_t need = count * bps, have = size - cur.pos;
    if (need > have)
      return fail(ErrorCode::out_of_range, "pixel data truncated: " + std::to_string(w) + " x " + std::to_string(h) + " x " +
                                               std::to_string(channels) + " samples need " + std::to_string(need) +
                                               " bytes, " + std::to_string(have) + " present");
    out.resize(w, h, channels, maxval);
    const unsigned char* p = cur.d + cur.pos;
    for (std::size_t i = 0; i < count; ++i) {
      const std::uint32_t s = bps == 2 ? (std::uint32_t(p[2 * i]) << 8) | p[2 * i + 1] : p[i];
      if (s > maxval) {
        cur.pos += i * bps;
        return fail(ErrorCode::parse_error, "sample " + std::to_string(s) + " exceeds maxval " + std::to_string(maxval));
      }
      out.samples[i] = std::uint16_t(s);
    }
    return {};
  }
  // Ascii: every sample but the last needs a digit and a separator.
  if (count > (std::uint64_t(size - cur.pos) + 1) / 2)
    return fail(ErrorCode::out_of_range, "pixel data truncated: " + std::to_string(count) + " samples declared, at most " +
                                             std::to_string((size - cur.pos + 1) / 2) + " fit in the remaining bytes");
  out.resize(w, h, channels, maxval);
  for (std::size_t i = 0; i < count; ++i) {
    std::uint32_t s = 0;
    const int e = cur.number(65535, s);
    if (e == 1)
      return fail(ErrorCode::out_of_range, "pixel data truncated: sample " + std::to_string(i) + " of " + std::to_string(count));
    if (e == 2) return fail(ErrorCode::parse_error, "non-numeric sample " + std::to_string(i));
    if (e == 3 || s > maxval) return fail(ErrorCode::parse_error, "sample " + std::to_string(i) + " exceeds maxval " + std::to_string(maxval));
    out.samples[i] = std::uint16_t(s);
  }
  return {};
}

Status read_pnm(const std::string& path, Image& out) {
  std::vector<unsigned char> buf;
  out.width = out.height = 0;
  out.samples.clear();
  if (Status s = io_detail::read_file(path, buf); !s.ok()) return s;
  return parse_pnm(buf.data(), buf.size(), path, out);
}

Result<Image> read_pnm(const std::string& path) {
  Image img;
  if (Status s = read_pnm(path, img); !s.ok()) return s;
  return img;
}

Result<std::string> format_pnm(const Image& image, PnmEncoding encoding) {
  if (image.empty() || !(image.channels == 1 || image.channels == 3) || image.maxval < 1 || image.maxval > 65535 ||
      image.samples.size() != std::size_t(image.width) * image.height * image.channels)
    return Result<std::string>(ErrorCode::invalid_argument, "format_pnm: empty or inconsistent image");
  const bool binary = encoding == PnmEncoding::binary;
  const char magic = image.channels == 3 ? (binary ? '6' : '3') : (binary ? '5' : '2');
  std::string s = std::string("P") + magic + "\n" + std::to_string(image.width) + " " + std::to_string(image.height) + "\n" +
                  std::to_string(image.maxval) + "\n";
  if (binary) {
    const bool two = image.maxval > 255;
    s.reserve(s.size() + image.samples.size() * (two ? 2 : 1));
    for (const std::uint16_t v : image.samples) {
      const std::uint16_t c = v > image.maxval ? std::uint16_t(image.maxval) : v;
      if (two) s.push_back(char(c >> 8));
      s.push_back(char(c & 0xff));
    }
  } else {
    const std::size_t per_row = std::size_t(image.width) * image.channels;
    for (std::size_t i = 0; i < image.samples.size(); ++i) {
      const std::uint16_t c = image.samples[i] > image.maxval ? std::uint16_t(image.maxval) : image.samples[i];
      s += std::to_string(c);
      s.push_back((i + 1) % per_row == 0 ? '\n' : ' ');
    }
  }
  return s;
}

Status write_pnm(const std::string& path, const Image& image, PnmEncoding encoding) {
  const Result<std::string> bytes = format_pnm(image, encoding);
  if (!bytes.ok()) return bytes.status();
  return io_detail::write_file(path, bytes.value().data(), bytes.value().size());
}

}  // namespace lidarloc
