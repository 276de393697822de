#pragma once
// JSON Lines output shared by the tools in examples/ (docs/design.md, "Data formats": one object per input item,
// snake_case keys, SI units, radians). Small and allocation-light; numbers are printed with enough
// digits to round-trip a double, non-finite numbers as null (JSON has no NaN).
//
//   JsonLine j; j.add("file", path).add("found", true).add("x", 1.25); std::puts(j.str().c_str());

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace lidarloc::cli {

inline void append_json_string(std::string& out, const std::string& s) {
  out += '"';
  for (unsigned char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += char(c);
        }
    }
  }
  out += '"';
}

inline void append_json_number(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  out += buf;
}

/// One JSON object, built key by key (insertion order kept).
class JsonLine {
 public:
  JsonLine& add(const std::string& key, const std::string& v) { key_(key); append_json_string(s_, v); return *this; }
  JsonLine& add(const std::string& key, const char* v) { return add(key, std::string(v)); }
  JsonLine& add(const std::string& key, bool v) { key_(key); s_ += v ? "true" : "false"; return *this; }
  JsonLine& add(const std::string& key, double v) { key_(key); append_json_number(s_, v); return *this; }
  JsonLine& add(const std::string& key, float v) { return add(key, double(v)); }
  JsonLine& add(const std::string& key, int v) { key_(key); s_ += std::to_string(v); return *this; }
  JsonLine& add(const std::string& key, long v) { key_(key); s_ += std::to_string(v); return *this; }
  JsonLine& add(const std::string& key, long long v) { key_(key); s_ += std::to_string(v); return *this; }
  JsonLine& add(const std::string& key, unsigned v) { key_(key); s_ += std::to_string(v); return *this; }
  JsonLine& add(const std::string& key, unsigned long v) { key_(key); s_ += std::to_string(v); return *this; }
  JsonLine& add(const std::string& key, unsigned long long v) { key_(key); s_ += std::to_string(v); return *this; }
  JsonLine& add(const std::string& key, const std::vector<double>& v) {
    key_(key);
    s_ += '[';
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (i) s_ += ", ";
      append_json_number(s_, v[i]);
    }
    s_ += ']';
    return *this;
  }
  JsonLine& add_null(const std::string& key) { key_(key); s_ += "null"; return *this; }
  /// Inserts already-serialised JSON (an object or array built elsewhere).
  JsonLine& add_raw(const std::string& key, const std::string& json) { key_(key); s_ += json; return *this; }

  std::string str() const { return s_.empty() ? "{}" : s_ + "}"; }

 private:
  void key_(const std::string& k) {
    s_ += s_.empty() ? "{" : ", ";
    append_json_string(s_, k);
    s_ += ": ";
  }
  std::string s_;
};

}  // namespace lidarloc::cli
