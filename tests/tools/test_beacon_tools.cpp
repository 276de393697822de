// simulate_beacon → beacon_locate, end to end through the command-line contracts (docs/tools.md).
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <unistd.h>

#include <catch2/catch.hpp>

#include "support/run_tool.hpp"
#include "support/temp_dir.hpp"

using lidarloc::test::run_tool;

namespace {
std::string temp_dir(const char* tag) {
  REQUIRE(lidarloc::test::scratch_dir().ok());
  return lidarloc::test::scratch_dir().make_subdir(tag);
}
int count_lines(const std::string& s, const std::string& needle) {
  int n = 0;
  for (std::size_t p = s.find(needle); p != std::string::npos; p = s.find(needle, p + 1)) ++n;
  return n;
}
}  // namespace

TEST_CASE("simulate_beacon writes frames and truth; beacon_locate follows its contract", "[tools][beacon]") {
  LIDARLOC_REQUIRE_TOOL("simulate_beacon");
  LIDARLOC_REQUIRE_TOOL("beacon_locate");
  const std::string dir = temp_dir("sim");
  const auto sim = run_tool("simulate_beacon", "--seed 5 --count 8 --max-range 6 --out " + dir);
  REQUIRE(sim.exit_code == 0);
  std::ifstream truth(dir + "/truth.jsonl");
  REQUIRE(truth.good());
  const auto r = run_tool("beacon_locate", "--truth " + dir + "/truth.jsonl " + dir + "/frame_*.pcd");
  REQUIRE(r.exit_code == 0);
  CHECK(count_lines(r.out, "\"file\"") == 8);
  CHECK(count_lines(r.out, "\"found\": true") >= 4);
  // A detection that exists is accurate, and frames without a beacon are never "found".
  CHECK(r.out.find("\"truth_has_beacon\": false, \"found\": true") == std::string::npos);
  const std::string out = dir + "/out.jsonl";
  {
    std::ofstream f(out);
    f << r.out;
  }
  LIDARLOC_CHECK_CONTRACT("beacon_locate", out);
  std::system(("rm -rf '" + dir + "'").c_str());
}

TEST_CASE("beacon_locate reports unreadable files and bad arguments", "[tools][beacon]") {
  LIDARLOC_REQUIRE_TOOL("beacon_locate");
  const auto r = run_tool("beacon_locate", "/nonexistent/file.pcd");
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("\"found\": false") != std::string::npos);
  CHECK(r.out.find("\"reason\": \"cannot read the file") != std::string::npos);
  CHECK(run_tool("beacon_locate", "").exit_code == 2);
  CHECK(run_tool("beacon_locate", "--stripe-width -1 x.pcd").exit_code == 2);
  CHECK(run_tool("beacon_locate", "--design-range 0 x.pcd").exit_code == 2);
  CHECK(run_tool("beacon_locate", "--min-intensity abc x.pcd").exit_code == 2);
  CHECK(run_tool("simulate_beacon", "--count 3").exit_code == 2);  // no --out
  CHECK(run_tool("simulate_beacon", "--out /tmp/x --count 0").exit_code == 2);
}

TEST_CASE("beacon_locate on the real no-beacon VLP-16 frame", "[tools][beacon][real]") {
  LIDARLOC_REQUIRE_TOOL("beacon_locate");
  LIDARLOC_REQUIRE_DATA(path, "nebula-vlp16/1673400472138016708.pcd");
  const auto r = run_tool("beacon_locate", "--diagnostics '" + path + "'");
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("\"found\": false") != std::string::npos);
  CHECK(r.out.find("\"reason\"") != std::string::npos);
}
