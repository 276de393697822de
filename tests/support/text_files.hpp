#pragma once
// Small text helpers shared by the tests of the command-line tools: whole files in and out, and
// the one number a test wants from a JSON line (the tools' own output; the full contract is checked
// by scripts/check_contract.py). Test-only code.

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace lidarloc::test {

/// The whole content of a file ("" when it cannot be read).
inline std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Writes `text` to `path` (replacing it); false when the file cannot be written.
inline bool write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  return bool(out);
}

inline bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

/// The number after `"key":` (blanks allowed) in a JSON line; NaN when the key is absent or its
/// value is not a number (e.g. null).
inline double json_number(const std::string& json, const std::string& key) {
  const std::string quoted = "\"" + key + "\":";
  const std::size_t p = json.find(quoted);
  if (p == std::string::npos) return std::nan("");
  const char* begin = json.c_str() + p + quoted.size();
  char* end = nullptr;
  const double v = std::strtod(begin, &end);
  return end == begin ? std::nan("") : v;
}

}  // namespace lidarloc::test
