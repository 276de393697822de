// scan_match and slam_eval, run as built (build/bin): the docs/tools.md contract on real CARMEN
// data (checked with scripts/check_contract.py), and a regression bound on the first two
// minutes of the Intel Research Lab log scored with the Kümmerle relations. Skips when a tool,
// python3 or the data are absent.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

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

// The first `lines` lines of a CARMEN log as a laser-only log (what a logger without wheel
// odometry writes): no ODOM lines, and the FLASER lines' two poses (x y θ odom_x odom_y odom_θ)
// zero.
void laser_only_excerpt(const std::string& from, const std::string& to, int lines) {
  std::ifstream in(from);
  std::ofstream out(to);
  std::string line;
  for (int k = 0; k < lines && std::getline(in, line); ++k) {
    std::istringstream ss(line);
    std::vector<std::string> f;
    for (std::string w; ss >> w;) f.push_back(w);
    if (!f.empty() && f[0] == "ODOM") continue;
    if (f.size() > 2 && f[0] == "FLASER") {
      const std::size_t n = std::stoul(f[1]);
      for (std::size_t i = 2 + n; i < 8 + n && i < f.size(); ++i) f[i] = "0.000000";
      line.clear();
      for (const std::string& w : f) line += (line.empty() ? "" : " ") + w;
    }
    out << line << '\n';
  }
}

struct Trajectory {
  std::vector<double> t, x, y, yaw;
};

Trajectory read_trajectory_file(const std::string& path) {
  Trajectory tr;
  std::ifstream in(path);
  double t, x, y, yaw;
  while (in >> t >> x >> y >> yaw) tr.t.push_back(t), tr.x.push_back(x), tr.y.push_back(y), tr.yaw.push_back(yaw);
  return tr;
}

// The motion between consecutive poses (robot frame): what the relation metric compares.
void step(const Trajectory& tr, std::size_t k, double& dx, double& dy, double& dyaw) {
  const double c = std::cos(tr.yaw[k - 1]), s = std::sin(tr.yaw[k - 1]);
  const double ex = tr.x[k] - tr.x[k - 1], ey = tr.y[k] - tr.y[k - 1];
  dx = c * ex + s * ey;
  dy = -s * ex + c * ey;
  dyaw = std::remainder(tr.yaw[k] - tr.yaw[k - 1], 2 * M_PI);
}

// Runs a tool with stdout to `out` and stderr to `err`; returns its exit code (run_tool keeps
// only stdout or both in one stream).
int run_tool_split(const std::string& tool, const std::string& args, const std::string& out, const std::string& err) {
  return run_tool(tool, args + " > '" + out + "' 2> '" + err + "' || exit $?").exit_code;
}

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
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
  // The acceptance and recovery options are validated too (ScanOdometryParams names the field).
  CHECK(run_tool("scan_match", "--log x.clf --accept-residual-ratio 2").exit_code == 2);  // below the retry ratio
  CHECK(run_tool("scan_match", "--log x.clf --accept-min-valid-fraction 1.5").exit_code == 2);
  CHECK(run_tool("scan_match", "--log x.clf --tracking-linear 0").exit_code == 2);
  CHECK(run_tool("scan_match", "--log x.clf --retry-angular-deg 200").exit_code == 2);
  CHECK(run_tool("scan_match", "--log x.clf --correlative-resolution nan").exit_code == 2);
  CHECK(run_tool("scan_match", "--log x.clf --status /nonexistent/dir/s.txt").exit_code == 1);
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

TEST_CASE("scan_match on a laser-only log: notices the missing odometry, runs as --no-odometry", "[tools][scan_match][data]") {
  LIDARLOC_REQUIRE_TOOL("scan_match");
  LIDARLOC_REQUIRE_DATA(log, "intel-lab/intel.clf");
  const std::string head = temp_file("lo_head.clf"), laser = temp_file("lo_laser.clf");
  const std::string a = temp_file("lo_noodo.txt"), b = temp_file("lo_laser.txt"), status = temp_file("lo_status.txt");
  const std::string err = temp_file("lo_err.txt");
  head_lines(log, head, 700);  // 46 s: 232 scans
  laser_only_excerpt(log, laser, 700);
  const ToolRun r1 = run_tool("scan_match", "--log '" + head + "' --no-odometry --quiet > '" + a + "'");
  REQUIRE(r1.exit_code == 0);
  REQUIRE(run_tool_split("scan_match", "--log '" + laser + "' --status '" + status + "'", b, err) == 0);
  const std::string said = read_text(err);
  INFO(said);
  CHECK(said.find("no wheel odometry") != std::string::npos);  // said so on stderr
  CHECK(said.find("odometry none") != std::string::npos);      // and in the summary
  const Trajectory ta = read_trajectory_file(a), tb = read_trajectory_file(b);
  REQUIRE(ta.t.size() == 232);
  REQUIRE(tb.t.size() == ta.t.size());
  // The same path as --no-odometry: the frames differ by the log's first odometry pose only, so
  // every step (and hence every relation) is the same.
  double worst = 0;
  for (std::size_t k = 1; k < ta.t.size(); ++k) {
    CHECK(ta.t[k] == tb.t[k]);
    double ax, ay, ayaw, bx, by, byaw;
    step(ta, k, ax, ay, ayaw);
    step(tb, k, bx, by, byaw);
    worst = std::max({worst, std::abs(ax - bx), std::abs(ay - by), std::abs(ayaw - byaw)});
  }
  CHECK(worst < 1e-5);
  // The status file: a header, then one `timestamp status stage attempts` line per scan.
  std::ifstream in(status);
  std::string line;
  REQUIRE(std::getline(in, line));
  CHECK(line.rfind("# timestamp status stage attempts", 0) == 0);
  std::size_t lines = 0, tracked = 0;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    double t;
    std::string st, stage;
    int attempts = 0;
    REQUIRE(static_cast<bool>(ss >> t >> st >> stage >> attempts));
    CHECK((st == "initialized" || st == "matched" || st == "recovered" || st == "predicted" || st == "invalid"));
    CHECK(t == tb.t[lines]);
    tracked += stage == "tracking";
    ++lines;
  }
  CHECK(lines == tb.t.size());
  CHECK(tracked > lines / 2);  // without odometry each scan is first located by the tracking search
  for (const std::string& f : {head, laser, a, b, status, err}) std::remove(f.c_str());
}

TEST_CASE("scan_match flags every predicted scan: summary, --status and --verbose agree", "[tools][scan_match][data]") {
  LIDARLOC_REQUIRE_TOOL("scan_match");
  LIDARLOC_REQUIRE_DATA(log, "intel-lab/intel.clf");
  const std::string head = temp_file("pr_head.clf"), out = temp_file("pr_traj.txt"), status = temp_file("pr_status.txt");
  const std::string err = temp_file("pr_err.txt");
  head_lines(log, head, 400);
  // Constant-velocity predictions, no tracking search, no retries and a 1 cm window: some matches
  // fail, and their poses are predictions.
  REQUIRE(run_tool_split("scan_match", "--log '" + head + "' --no-odometry --no-tracking --no-recovery --max-linear-correction 0.01 "
                                       "--max-angular-correction-deg 0.5 --verbose --status '" + status + "'",
                         out, err) == 0);
  ToolRun r;
  r.out = read_text(err);
  std::ifstream in(status);
  std::string line, word;
  std::getline(in, line);
  std::size_t predicted = 0;
  while (std::getline(in, line)) predicted += line.find(" predicted ") != std::string::npos;
  INFO(r.out.substr(r.out.size() > 600 ? r.out.size() - 600 : 0));
  REQUIRE(predicted >= 1);
  CHECK(r.out.find(std::to_string(predicted) + " predicted (match failed)") != std::string::npos);
  CHECK(r.out.find("warning: " + std::to_string(predicted) + " scan poses are the prediction only") != std::string::npos);
  CHECK(count_of(r.out, " PREDICTED ") == predicted);  // --verbose flags each
  // With the retries (the default) on the same log, none is left.
  REQUIRE(run_tool_split("scan_match", "--log '" + head + "' --no-odometry --max-linear-correction 0.01 --max-angular-correction-deg 0.5",
                         out, err) == 0);
  const std::string d = read_text(err);
  INFO(d);
  CHECK(d.find(" 0 predicted (match failed)") != std::string::npos);
  for (const std::string& f : {head, out, status, err}) std::remove(f.c_str());
}
