#pragma once
// Paths to the real public datasets in ../shared/data (never copied into the project).
// LIDARLOC_DATA_DIR in the environment overrides the configured folder. A test that needs a file
// calls LIDARLOC_REQUIRE_DATA: when the file is absent the test is skipped (support/skip.hpp:
// ctest reports SKIPPED; a failure under LIDARLOC_STRICT=1).

#include <cstdlib>
#include <fstream>
#include <string>

#include <catch2/catch.hpp>

#include "support/skip.hpp"

namespace lidarloc::test {

inline std::string data_dir() {
  if (const char* env = std::getenv("LIDARLOC_DATA_DIR")) return env;
  return LIDARLOC_DATA_DIR;
}

/// Full path of a dataset file, e.g. data_path("nebula-vlp16/1673400472138016708.pcd").
inline std::string data_path(const std::string& relative) { return data_dir() + "/" + relative; }

inline bool file_exists(const std::string& path) { return std::ifstream(path).good(); }

/// Folder of the built executables (build/bin), for tests that run the command-line tools.
inline std::string bin_dir() {
  if (const char* env = std::getenv("LIDARLOC_BIN_DIR")) return env;
  return LIDARLOC_BIN_DIR;
}

inline std::string source_dir() { return LIDARLOC_SOURCE_DIR; }

}  // namespace lidarloc::test

/// Declares `var` = full path of `relative`; skips the rest of the test if the file is absent.
#define LIDARLOC_REQUIRE_DATA(var, relative)                                                          \
  const std::string var = ::lidarloc::test::data_path(relative);                                      \
  if (!::lidarloc::test::file_exists(var))                                                            \
  LIDARLOC_SKIP("dataset file " << var << " is absent (set LIDARLOC_DATA_DIR to the datasets' folder)")
