// scan_match and slam_eval, run as built (build/bin): the docs/tools.md contract on real CARMEN
// data (checked with scripts/check_contract.py), and a regression bound on the first two
// minutes of the Intel Research Lab log scored with the Kümmerle relations. Skips when a tool,
// python3 or the data are absent.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include <catch2/catch.hpp>
#include <unistd.h>

#include "support/run_tool.hpp"
#include "support/temp_dir.hpp"
#include "support/text_files.hpp"
#include "support/test_data.hpp"

using namespace lidarloc::test;

namespace {
std::string temp_file(const std::string& name) { return scratch_dir().file("scan_match_" + name); }

// The first `lines` lines of a file (a log excerpt; the dataset itself is never modified).
void head_lines(const std::string& from, const std::string& to, int lines) {
  std::ifstream in(from);
  std::ofstream out(to);
  std::string line;
  for (int k = 0; k < lines && std::getline(in, line); ++k) out << line << '\n';
}

}  // namespace

TEST_CASE("scan_match on a 2-minute Intel excerpt: contract and relation error bound", "[tools][scan_match][data]") {
  LIDARLOC_REQUIRE_TOOL("scan_match");
  LIDARLOC_REQUIRE_TOOL("slam_eval");
  LIDARLOC_REQUIRE_DATA(log, "intel-lab/intel.clf");
  LIDARLOC_REQUIRE_DATA(relations, "intel-lab/intel.relations");
  const std::string excerpt = temp_file("intel_head.clf"), out = temp_file("traj.txt");
  head_lines(log, excerpt, 1820);  // 120 s: 610 scans, 48 relations inside
  const ToolRun r = run_tool("scan_match", "--log '" + excerpt + "' --quiet > '" + out + "'");
  REQUIRE(r.exit_code == 0);
  std::ifstream in(out);
  std::string line;
  int lines = 0;
  double t0 = 0;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    double t, x, y, yaw;
    REQUIRE(static_cast<bool>(ss >> t >> x >> y >> yaw));
    if (lines == 0) t0 = t;
    CHECK(std::abs(yaw) <= M_PI + 1e-9);
    ++lines;
  }
  CHECK(lines == 610);
  CHECK(t0 == Approx(976052857.337530).epsilon(1e-15));
  LIDARLOC_CHECK_CONTRACT("scan_match", out);

  const ToolRun e = run_tool("slam_eval", "--relations '" + relations + "' --trajectory '" + out + "'");
  REQUIRE(e.exit_code == 0);
  INFO(e.out);
  CHECK(json_number(e.out, "matched") == 48);
  // Regression bound: measured 0.0151 ± 0.0099 m / 0.163° with the tool's defaults
  // (docs/benchmarks.md); fails on a 2× regression.
  CHECK(json_number(e.out, "trans_mean_m") < 0.030);
  CHECK(json_number(e.out, "rot_mean_deg") < 0.33);
  std::remove(excerpt.c_str());
  std::remove(out.c_str());
}

TEST_CASE("scan_match and slam_eval report bad input", "[tools][scan_match]") {
  LIDARLOC_REQUIRE_TOOL("scan_match");
  LIDARLOC_REQUIRE_TOOL("slam_eval");
  CHECK(run_tool("scan_match", "").exit_code == 2);
  CHECK(run_tool("scan_match", "--log /nonexistent.clf").exit_code == 1);
  CHECK(run_tool("scan_match", "--log x.clf --max-iterations 0").exit_code == 2);
  CHECK(run_tool("scan_match", "--log x.clf --bogus").exit_code == 2);
  // The dense-scan options are validated like the others (PlicpParams names the field).
  CHECK(run_tool("scan_match", "--log x.clf --dense --normal-points 4").exit_code == 2);
  CHECK(run_tool("scan_match", "--log x.clf --min-point-spacing-deg -1").exit_code == 2);
  CHECK(run_tool("scan_match", "--log x.clf --min-relative-error-decrease 1").exit_code == 2);
  // A log with only malformed lines: warnings with line numbers, no scans, exit 1.
  const std::string bad = temp_file("bad.clf");
  std::ofstream(bad) << "FLASER 3 1 2\nODOM x\n";
  const ToolRun r = run_tool("scan_match", "--log '" + bad + "'", true);
  CHECK(r.exit_code == 1);
  CHECK(r.out.find(bad + ":1:") != std::string::npos);
  CHECK(r.out.find(bad + ":2:") != std::string::npos);
  CHECK(run_tool("slam_eval", "--relations '" + bad + "' --trajectory '" + bad + "'").exit_code == 1);
  CHECK(run_tool("slam_eval", "--relations a").exit_code == 2);
  std::remove(bad.c_str());
}

TEST_CASE("scan_match --help prints usage", "[tools][scan_match]") {
  LIDARLOC_REQUIRE_TOOL("scan_match");
  const ToolRun r = run_tool("scan_match", "--help");
  CHECK(r.exit_code == 0);
  CHECK(r.out.find("--max-iterations") != std::string::npos);
  CHECK(r.out.find("--dense") != std::string::npos);
}
