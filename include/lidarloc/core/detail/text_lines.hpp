#pragma once
// Internal: lidarloc's one reader of numeric text lines (tick logs, pose files, synchronised runs,
// relation files). Lines end in LF or CRLF (a UTF-8 byte-order mark is skipped); fields are
// separated by commas and/or blanks; one trailing comma is tolerated (spreadsheet exports), an
// empty field between two commas is not. '#' starts a comment line. Never throws; never reads
// past the text. Heap: only the error messages and read_text_file's string.

#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>

#include "lidarloc/core/result.hpp"

namespace lidarloc::text_detail {

constexpr std::size_t kMaxFields = 8;

struct LineFields {
  std::string_view field[kMaxFields];
  std::size_t count = 0;     ///< fields found (at most kMaxFields are stored)
  bool too_many = false;     ///< more than kMaxFields
  bool empty_field = false;  ///< ",," or a leading comma
  bool comment_or_blank = false;
};

inline bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

inline LineFields split_fields(std::string_view line) {
  LineFields f;
  std::size_t i = 0;
  while (i < line.size() && is_blank(line[i])) ++i;
  if (i == line.size() || line[i] == '#') {
    f.comment_or_blank = true;
    return f;
  }
  bool expect_field = true;  // at the start or right after a comma
  bool after_comma = false;
  while (i < line.size()) {
    const char c = line[i];
    if (is_blank(c)) {
      ++i;
      continue;
    }
    if (c == ',') {
      if (expect_field) f.empty_field = true;  // leading comma or ",,"
      expect_field = true;
      after_comma = true;
      ++i;
      continue;
    }
    const std::size_t b = i;
    while (i < line.size() && !is_blank(line[i]) && line[i] != ',') ++i;
    if (f.count < kMaxFields) f.field[f.count] = line.substr(b, i - b);
    else f.too_many = true;
    ++f.count;
    expect_field = false;
    after_comma = false;
  }
  (void)after_comma;  // a single trailing comma is tolerated
  return f;
}

/// A finite double spanning the whole field.
inline bool parse_double(std::string_view s, double& v) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && p == s.data() + s.size() && std::isfinite(v);
}

/// An integer count spanning the whole field ("42", "-7", or an integral decimal like "42.0").
inline bool parse_count(std::string_view s, std::int64_t& v) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec == std::errc() && p == s.data() + s.size()) return true;
  double d = 0;
  if (!parse_double(s, d) || d != std::floor(d) || std::abs(d) > 9007199254740992.0) return false;
  v = std::int64_t(d);
  return true;
}

/// Iterates the lines of a text (LF or CRLF), skipping a UTF-8 byte-order mark; numbers from 1.
class LineReader {
 public:
  explicit LineReader(std::string_view text) : text_(text) {
    if (text_.size() >= 3 && text_.substr(0, 3) == "\xEF\xBB\xBF") text_.remove_prefix(3);
  }
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    const std::size_t e = text_.find('\n', pos_);
    const std::size_t end = e == std::string_view::npos ? text_.size() : e;
    line = text_.substr(pos_, end - pos_);
    pos_ = end + 1;
    ++number_;
    return true;
  }
  std::size_t line_number() const { return number_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t number_ = 0;
};

inline std::string where(std::string_view source, std::size_t line) {
  return std::string(source) + ":" + std::to_string(line) + ": ";
}

/// The data lines of a numeric text file (every numeric format lidarloc reads shares the rules):
/// '#' comments and blank lines are skipped anywhere; before the first data line, a line whose
/// first field is not a number is a header and skipped; an empty field (",,", a leading comma) is
/// an error. next() gives the next data line's fields, false at the end or on an error — then
/// status() names the line and the cause.
class DataLineReader {
 public:
  DataLineReader(std::string_view text, std::string_view source) : lines_(text), source_(source) {}
  bool next(LineFields& f) {
    std::string_view line;
    while (lines_.next(line)) {
      f = split_fields(line);
      if (f.comment_or_blank) continue;
      double first = 0;
      if (!seen_data_ && f.count > 0 && !parse_double(f.field[0], first)) continue;  // header line
      if (f.empty_field) {
        status_ = Status(ErrorCode::parse_error, where(source_, lines_.line_number()) + "empty field");
        return false;
      }
      seen_data_ = true;
      return true;
    }
    return false;
  }
  std::size_t line_number() const { return lines_.line_number(); }
  const Status& status() const { return status_; }

 private:
  LineReader lines_;
  std::string_view source_;
  bool seen_data_ = false;
  Status status_;
};

inline Result<std::string> read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status(ErrorCode::io_error, path + ": cannot open");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return Status(ErrorCode::io_error, path + ": read error");
  return ss.str();
}

/// Fields 0–3 of a data line as a stamped pose `t x y yaw` (finite numbers) into v[0..3]; the
/// error names the line and the field (pose files and synchronised runs share this layout).
inline Status parse_stamped_pose_fields(const LineFields& f, std::string_view source, std::size_t line, double v[4]) {
  static const char* const kNames[4] = {"time", "x", "y", "yaw"};
  for (std::size_t k = 0; k < 4; ++k)
    if (!parse_double(f.field[k], v[k]))
      return Status(ErrorCode::parse_error, where(source, line) + kNames[k] + " '" + std::string(f.field[k]) +
                                                "' is not a finite number");
  return Status::success();
}

}  // namespace lidarloc::text_detail
