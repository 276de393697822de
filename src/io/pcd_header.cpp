// PCD header parsing (PCD v0.7, as PCL documents and writes it).
#include <cstring>

#include "file_io.hpp"
#include "pcd_detail.hpp"

namespace lidarloc {

const PcdField* PcdHeader::find(std::string_view field_name) const {
  for (const PcdField& f : fields)
    if (f.name == field_name) return &f;
  return nullptr;
}

namespace io_detail {

namespace {

enum Key { kVersion, kFields, kSize, kType, kCount, kWidth, kHeight, kViewpoint, kPoints, kKeyCount };
constexpr const char* kKeyNames[kKeyCount] = {"VERSION", "FIELDS", "SIZE",      "TYPE",  "COUNT",
                                              "WIDTH",   "HEIGHT", "VIEWPOINT", "POINTS"};

bool equals_nocase(std::string_view a, const char* b) {
  const std::size_t n = std::strlen(b);
  if (a.size() != n) return false;
  for (std::size_t i = 0; i < n; ++i) {
    char c = a[i];
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    if (c != b[i]) return false;
  }
  return true;
}

bool valid_type_size(char type, std::uint32_t size) {
  if (type == 'F') return size == 4 || size == 8;
  if (type == 'U' || type == 'I') return size == 1 || size == 2 || size == 4 || size == 8;
  return false;
}

class HeaderParser {
 public:
  HeaderParser(const unsigned char* data, std::size_t size, const std::string& name, PcdHeader& h)
      : data_(reinterpret_cast<const char*>(data)), size_(size), name_(name), h_(h) {}

  Status run(bool* incomplete) {
    reset_header();
    std::size_t pos = 0;
    std::uint32_t line_no = 0;
    while (pos < size_) {
      ++line_no;
      const char* begin = data_ + pos;
      const void* nl = std::memchr(begin, '\n', size_ - pos);
      const std::size_t len = nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - begin) : size_ - pos;
      const std::size_t next = nl ? pos + len + 1 : size_;
      std::string_view rest(begin, len);
      std::string_view key;
      pos = next;
      if (!next_token(rest, key) || key.front() == '#') continue;  // blank line or comment
      line_ = line_no;
      if (key == "DATA") {
        if (Status s = parse_data(rest); !s) return s;
        h_.data_offset = next;
        h_.data_line = line_no;
        return finish();
      }
      Status s = parse_line(key, rest);
      if (!s) return s;
    }
    if (incomplete) *incomplete = true;
    return error_at_end("no DATA line found (truncated header, or not a PCD file)");
  }

 private:
  void reset_header() {
    h_.version.clear();
    for (PcdField& f : h_.fields) {  // keep the names' capacity: a repeated layout allocates nothing
      f.type = 'F';
      f.size = 4;
      f.count = 1;
      f.offset = 0;
    }
    h_.width = 0;
    h_.height = 1;
    h_.points = 0;
    h_.viewpoint = PcdViewpoint{};
    h_.format = PcdFormat::ascii;
    h_.point_size = 0;
    h_.data_offset = 0;
    h_.data_line = 0;
  }

  Status error(const std::string& what) const {
    return {ErrorCode::parse_error, name_ + ": line " + std::to_string(line_) + ": " + what};
  }
  Status error_at(std::uint32_t line, ErrorCode code, const std::string& what) const {
    return {code, name_ + ": line " + std::to_string(line) + ": " + what};
  }
  Status error_at_end(const std::string& what) const {
    return {ErrorCode::parse_error, name_ + ": " + what};
  }

  // The field entry `i`, grown on demand (SIZE may legally precede nothing, but a malformed file
  // can put it before FIELDS: the counts are compared at the end).
  PcdField& field(std::size_t i) {
    if (i >= h_.fields.size()) h_.fields.emplace_back();
    return h_.fields[i];
  }

  Status parse_line(std::string_view key, std::string_view rest) {
    int k = 0;
    while (k < kKeyCount && key != kKeyNames[k]) ++k;
    if (k == kKeyCount) {
      if (key == "COLUMNS") k = kFields;  // PCD v0.5 spelling
      else return error("unknown header keyword " + quote(key));
    }
    if (key_line_[k] != 0)
      return error(std::string("second ") + kKeyNames[k] + " line (the first is line " +
                   std::to_string(key_line_[k]) + ")");
    key_line_[k] = line_;
    std::string_view tok;
    std::size_t n = 0;
    switch (k) {
      case kVersion:
        if (!next_token(rest, tok)) return error("VERSION has no value");
        h_.version.assign(tok.data(), tok.size());
        break;
      case kFields:
        while (next_token(rest, tok)) field(n++).name.assign(tok.data(), tok.size());
        if (n == 0) return error("FIELDS lists no field");
        break;
      case kSize:
        while (next_token(rest, tok)) {
          std::uint32_t v = 0;
          if (!parse_unsigned(tok, v)) return error("SIZE value " + quote(tok) + " is not a number");
          field(n++).size = v;
        }
        break;
      case kType:
        while (next_token(rest, tok)) {
          char c = tok.size() == 1 ? tok[0] : '?';
          if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
          if (c != 'F' && c != 'U' && c != 'I')
            return error("TYPE value " + quote(tok) + " is not F, U or I");
          field(n++).type = c;
        }
        break;
      case kCount:
        while (next_token(rest, tok)) {
          std::uint32_t v = 0;
          if (!parse_unsigned(tok, v) || v == 0)
            return error("COUNT value " + quote(tok) + " is not a positive integer");
          field(n++).count = v;
        }
        break;
      case kWidth:
      case kHeight: {
        std::uint32_t v = 0;
        if (!next_token(rest, tok) || !parse_unsigned(tok, v))
          return error(std::string(kKeyNames[k]) + " needs a non-negative integer below 2^32, got " +
                       quote(tok));
        (k == kWidth ? h_.width : h_.height) = v;
        break;
      }
      case kPoints:
        if (!next_token(rest, tok) || !parse_unsigned(tok, h_.points))
          return error("POINTS needs a non-negative integer, got " + quote(tok));
        break;
      case kViewpoint: {
        double v[7];
        for (double& x : v)
          if (!next_token(rest, tok) || !parse_double(tok, x))
            return error("VIEWPOINT needs 7 numbers (tx ty tz qw qx qy qz)");
        h_.viewpoint = {v[0], v[1], v[2], v[3], v[4], v[5], v[6]};
        break;
      }
      default: break;
    }
    count_[k] = n;
    if (next_token(rest, tok) && k != kFields && k != kSize && k != kType && k != kCount)
      return error(std::string(kKeyNames[k]) + " has an extra value " + quote(tok));
    return {};
  }

  Status parse_data(std::string_view rest) {
    std::string_view tok;
    if (!next_token(rest, tok)) return error("DATA needs ascii, binary or binary_compressed");
    if (equals_nocase(tok, "ascii")) h_.format = PcdFormat::ascii;
    else if (equals_nocase(tok, "binary")) h_.format = PcdFormat::binary;
    else if (equals_nocase(tok, "binary_compressed")) h_.format = PcdFormat::binary_compressed;
    else return error("DATA " + quote(tok) + " is not ascii, binary or binary_compressed");
    if (next_token(rest, tok)) return error("DATA has an extra value " + quote(tok));
    return {};
  }

  Status finish() {
    const std::uint32_t data_line = line_;
    if (key_line_[kFields] == 0) return error("DATA before any FIELDS line");
    const std::size_t nf = count_[kFields];
    for (int k : {kSize, kType}) {
      if (key_line_[k] == 0) return error(std::string("DATA before any ") + kKeyNames[k] + " line");
      if (count_[k] != nf)
        return error_at(key_line_[k], ErrorCode::parse_error,
                        std::string(kKeyNames[k]) + " has " + std::to_string(count_[k]) +
                            " values but FIELDS has " + std::to_string(nf));
    }
    if (key_line_[kCount] != 0 && count_[kCount] != nf)
      return error_at(key_line_[kCount], ErrorCode::parse_error,
                      "COUNT has " + std::to_string(count_[kCount]) + " values but FIELDS has " +
                          std::to_string(nf));
    h_.fields.resize(nf);
    std::uint64_t offset = 0;
    for (PcdField& f : h_.fields) {
      if (!valid_type_size(f.type, f.size))
        return error_at(key_line_[kType], ErrorCode::unsupported,
                        "field " + quote(f.name) + " has TYPE " + f.type + " with SIZE " +
                            std::to_string(f.size) + " (supported: F4 F8 U1 U2 U4 U8 I1 I2 I4 I8)");
      f.offset = offset;
      if (f.bytes() > UINT64_MAX - offset)
        return error_at(key_line_[kCount], ErrorCode::out_of_range, "point size overflows 64 bits");
      offset += f.bytes();
    }
    h_.point_size = offset;

    // WIDTH, HEIGHT and POINTS must agree; old writers omit HEIGHT (→ 1) or POINTS (→ W × H).
    const std::uint64_t wh = std::uint64_t(h_.width) * h_.height;
    if (key_line_[kWidth] == 0) {
      if (key_line_[kPoints] == 0) return error("DATA before any WIDTH or POINTS line");
      if (h_.height != 1 || h_.points > UINT32_MAX)
        return error_at(key_line_[kPoints], ErrorCode::parse_error, "missing WIDTH line");
      h_.width = static_cast<std::uint32_t>(h_.points);
    } else if (key_line_[kPoints] == 0) {
      h_.points = wh;
    } else if (h_.points != wh) {
      return error_at(key_line_[kPoints], ErrorCode::parse_error,
                      "POINTS " + std::to_string(h_.points) + " differs from WIDTH × HEIGHT = " +
                          std::to_string(h_.width) + " × " + std::to_string(h_.height) + " = " +
                          std::to_string(wh));
    }
    if (h_.height == 0 && (h_.points != 0 || h_.width != 0))
      return error_at(key_line_[kHeight], ErrorCode::parse_error, "HEIGHT is 0");
    if (h_.height == 0) h_.height = 1;
    std::uint64_t total = 0;
    if (!checked_mul(h_.points, h_.point_size, total))
      return error_at(data_line, ErrorCode::out_of_range,
                      "declared data size (POINTS × point size) overflows 64 bits");
    return {};
  }

  const char* data_;
  std::size_t size_;
  const std::string& name_;
  PcdHeader& h_;
  std::uint32_t line_ = 0;
  std::uint32_t key_line_[kKeyCount] = {};
  std::size_t count_[kKeyCount] = {};
};

}  // namespace

Status parse_header_into(const unsigned char* data, std::size_t size, const std::string& name,
                         PcdHeader& h, bool* incomplete) {
  if (incomplete) *incomplete = false;
  return HeaderParser(data, size, name, h).run(incomplete);
}

}  // namespace io_detail

Result<PcdHeader> parse_pcd_header(const void* data, std::size_t size, const std::string& name) {
  PcdHeader h;
  if (data == nullptr && size != 0) return Status(ErrorCode::invalid_argument, name + ": null data");
  Status s = io_detail::parse_header_into(static_cast<const unsigned char*>(data), size, name, h, nullptr);
  if (!s) return s;
  return h;
}

Result<PcdHeader> read_pcd_header(const std::string& path) {
  // Headers are a few hundred bytes: read a prefix, and the whole file only if the prefix ends
  // inside the header.
  constexpr std::size_t kPrefix = 64 * 1024;
  std::vector<unsigned char> buf;
  std::uint64_t file_size = 0;
  if (Status s = io_detail::read_file_prefix(path, kPrefix, buf, file_size); !s) return s;
  PcdHeader h;
  bool incomplete = false;
  Status s = io_detail::parse_header_into(buf.data(), buf.size(), path, h, &incomplete);
  if (!s && incomplete && file_size > buf.size()) {
    if (Status r = io_detail::read_file(path, buf); !r) return r;
    s = io_detail::parse_header_into(buf.data(), buf.size(), path, h, nullptr);
  }
  if (!s) return s;
  return h;
}

}  // namespace lidarloc
