#pragma once
// Line-oriented list files of the tools (POSES.txt, IMAGES.txt, ...): one record per line, blank
// lines and lines starting with '#' skipped. read_data_lines opens the file and hands each record
// line to `fn(line, cause)`; fn returns false with `cause` set to stop, and `error` becomes
// "path:line: cause". Without any record: "path: no <what>"; unreadable: "path: cannot open".
#include <fstream>
#include <string>

namespace lidarloc::cli {

template <typename Fn>
bool read_data_lines(const std::string& path, const char* what, std::string& error, Fn&& fn) {
  std::ifstream in(path);
  if (!in) {
    error = path + ": cannot open";
    return false;
  }
  std::string line;
  int n = 0, records = 0;
  while (std::getline(in, line)) {
    ++n;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::string cause;
    if (!fn(line, cause)) {
      error = path + ":" + std::to_string(n) + ": " + cause;
      return false;
    }
    ++records;
  }
  if (in.bad()) {
    error = path + ":" + std::to_string(n) + ": read error";
    return false;
  }
  if (records == 0) {
    error = path + ": no " + what;
    return false;
  }
  return true;
}

}  // namespace lidarloc::cli
