#pragma once
// Paths and bytes of the committed bag fixtures (tests/bag/data, scripts/bag_fixtures/).
#include <cstdint>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "support/test_data.hpp"

namespace lidarloc::test {

inline std::string bag_fixture(const std::string& name) { return source_dir() + "/tests/bag/data/" + name; }

inline std::vector<std::uint8_t> read_file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace lidarloc::test
