#pragma once
// Scratch space for the tests of the command-line tools: one directory per test executable,
// created on first use under $TMPDIR (or /tmp) with a unique name (mkdtemp, so concurrent runs of
// the suite — g++, clang++, sanitizers — never share it) and removed with everything in it at
// exit, so a run leaves nothing behind. Test-only code (POSIX).

#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

namespace lidarloc::test {

class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    const char* base = std::getenv("TMPDIR");
    std::string tmpl = std::string(base && *base ? base : "/tmp") + "/lidarloc_" + tag + "_XXXXXX";
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    if (mkdtemp(buf.data()) != nullptr) path_ = buf.data();
  }
  ~TempDir() {
    std::error_code ec;  // never throws from a destructor; a leftover is only untidy
    if (!path_.empty()) std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  bool ok() const { return !path_.empty(); }
  const std::string& path() const { return path_; }
  /// A path inside the directory (not created: a file name, or an --out DIR a tool creates).
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  /// A fresh subdirectory, created (numbered, so repeated calls with one tag never collide).
  std::string make_subdir(const std::string& tag) {
    const std::string d = file(tag + "_" + std::to_string(subdirs_++));
    ::mkdir(d.c_str(), 0700);
    return d;
  }

 private:
  std::string path_;
  int subdirs_ = 0;
};

/// The scratch directory of this test executable (destroyed, with its contents, at exit).
inline TempDir& scratch_dir() {
  static TempDir dir("tool_tests");
  return dir;
}

/// The non-empty lines of a text.
inline std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> v;
  std::istringstream in(text);
  std::string l;
  while (std::getline(in, l))
    if (!l.empty()) v.push_back(l);
  return v;
}

}  // namespace lidarloc::test
