// odometry_replay and odometry_calibrate, run as built (build/bin) on generated and real inputs;
// outputs checked with scripts/check_contract.py. Skips when a tool, python3 or the data
// are absent.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include "lidarloc/odometry/synchronised_run.hpp"
#include "support/run_tool.hpp"
#include "support/temp_dir.hpp"
#include "support/text_files.hpp"
#include "support/test_data.hpp"

namespace {
struct Run {
  int code = -1;
  std::string out, err;
};

std::string temp_path(const std::string& name) { return lidarloc::test::scratch_dir().file("odometry_" + name); }

using lidarloc::test::read_text;
using lidarloc::test::write_text;

Run run_tool(const std::string& cmdline, const std::string& tag) {
  const std::string out = temp_path(tag + ".out"), err = temp_path(tag + ".err");
  const int status = std::system((cmdline + " >" + out + " 2>" + err).c_str());
  Run r;
  r.code = status == -1 ? -1 : WEXITSTATUS(status);
  r.out = read_text(out);
  r.err = read_text(err);
  return r;
}


std::vector<std::vector<double>> numbers(const std::string& text) {
  std::vector<std::vector<double>> rows;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::vector<double> v;
    double x;
    while (ls >> x) v.push_back(x);
    rows.push_back(v);
  }
  return rows;
}

// Converts an OptiOdom synchronised run (t,x,y,th,ticks_right,ticks_left) into a tick log
// (t,left,right per-sample counts) and a truth log (t x y yaw) in temporary files.
bool convert_optiodom(const std::string& src, const std::string& ticks, const std::string& truth) {
  const lidarloc::Result<lidarloc::SynchronisedRun> run = lidarloc::parse_synchronised_run(read_text(src), src);
  if (!run.ok()) return false;
  std::ofstream t(ticks), g(truth);
  t << "# t,left_ticks,right_ticks (per 50 ms cycle)\n";
  g << "t x y yaw\n";
  char buf[256];
  for (std::size_t i = 0; i < run->samples.size(); ++i) {
    const lidarloc::TickSample& s = run->samples[i];
    const lidarloc::Pose2d& p = run->truth[i].pose;
    std::snprintf(buf, sizeof buf, "%.6f,%lld,%lld\n", s.t_s, (long long)s.left_ticks, (long long)s.right_ticks);
    t << buf;
    std::snprintf(buf, sizeof buf, "%.6f %.9f %.9f %.9f\n", s.t_s, p.x, p.y, p.yaw);
    g << buf;
  }
  return bool(t) && bool(g);
}

const char* kWheels = " --ticks-per-rev 2796.8 --wheel-diameter 0.084 --wheelbase 0.2";
}  // namespace

TEST_CASE("odometry_replay: closed-form circle, contract, cumulative vs increments", "[tools][odometry]") {
  LIDARLOC_REQUIRE_TOOL("odometry_replay");
  const std::string bin = lidarloc::test::bin_dir() + "/odometry_replay";
  // 2048 lines ×4 per revolution, 0.1524 m wheels, 0.5 m wheelbase; cumulative counts of a left turn.
  std::string cum = "t,left,right\n", inc = "# increments\n";
  for (int i = 0; i <= 200; ++i) {
    cum += std::to_string(0.05 * i) + "," + std::to_string(300 * i) + "," + std::to_string(500 * i) + "\n";
    inc += std::to_string(0.05 * i) + " " + (i ? "300 500" : "0 0") + "\n";
  }
  write_text(temp_path("cum.txt"), cum);
  write_text(temp_path("inc.txt"), inc);
  const std::string wheels = " --ticks-per-rev 2048 --quadrature 4 --wheel-diameter 0.1524 --wheelbase 0.5";
  const Run a = run_tool(bin + " --ticks " + temp_path("cum.txt") + wheels, "replay_cum");
  REQUIRE(a.code == 0);
  const Run b = run_tool(bin + " --ticks " + temp_path("inc.txt") + wheels + " --increments", "replay_inc");
  REQUIRE(b.code == 0);
  CHECK(a.out == b.out);
  const auto rows = numbers(a.out);
  REQUIRE(rows.size() == 201);
  CHECK(rows[0] == std::vector<double>{0, 0, 0, 0});
  // Closed form: R = (L/2)(d_R + d_L)/(d_R − d_L) = 1 m here, θ = n·(d_R − d_L)/L.
  const double m = M_PI * 0.1524 / 8192, dth = 200 * m / 0.5, R = 0.25 * 800.0 / 200.0;
  const double th = 200 * dth;
  CHECK(rows[200][1] == Approx(R * std::sin(th)).margin(2e-6));
  CHECK(rows[200][2] == Approx(R * (1 - std::cos(th))).margin(2e-6));
  CHECK(rows[200][3] == Approx(std::remainder(th, 2 * M_PI)).margin(2e-6));
  write_text(temp_path("replay.out"), a.out);
  LIDARLOC_CHECK_CONTRACT("odometry_replay", temp_path("replay.out"));
}

TEST_CASE("odometry_replay: gyro column, --no-gyro, and errors with line numbers", "[tools][odometry]") {
  LIDARLOC_REQUIRE_TOOL("odometry_replay");
  const std::string bin = lidarloc::test::bin_dir() + "/odometry_replay";
  // Standing still 1 s (gyro bias 0.01 rad/s), then straight on the wheels while the right wheel
  // slips: the gyro says 0 (+ bias), the wheels say a turn.
  std::string text;
  for (int i = 0; i <= 40; ++i) {
    const int n = i <= 20 ? 0 : i - 20;
    text += std::to_string(0.05 * i) + " " + std::to_string(100 * n) + " " + std::to_string(130 * n) + " 0.01\n";
  }
  write_text(temp_path("gyro.txt"), text);
  const Run g = run_tool(bin + " --ticks " + temp_path("gyro.txt") + kWheels + " --verbose", "replay_gyro");
  REQUIRE(g.code == 0);
  const Run w = run_tool(bin + " --ticks " + temp_path("gyro.txt") + kWheels + " --no-gyro", "replay_nogyro");
  REQUIRE(w.code == 0);
  const auto gr = numbers(g.out), wr = numbers(w.out);
  REQUIRE(gr.size() == 41);
  REQUIRE(wr.size() == 41);
  CHECK(std::abs(gr[40][3]) < 0.01);  // gyro heading: bias learnt, no turn
  CHECK(wr[40][3] > 0.2);             // wheel heading: the slip turns it
  CHECK(g.err.find("slip samples") != std::string::npos);

  write_text(temp_path("bad.txt"), "t l r\n0 0 0\n0.05 10 12\n0.10 abc 13\n");
  const Run bad = run_tool(bin + " --ticks " + temp_path("bad.txt") + kWheels, "replay_bad");
  CHECK(bad.code == 1);
  CHECK(bad.out.empty());
  CHECK(bad.err.find("bad.txt:4: left count 'abc' is not an integer") != std::string::npos);
  const Run missing = run_tool(bin + " --ticks " + temp_path("bad.txt") + " --wheelbase 0.2", "replay_usage");
  CHECK(missing.code == 2);
  CHECK(missing.err.find("--ticks-per-rev") != std::string::npos);
  const Run nofile = run_tool(bin + " --ticks /nonexistent/x.txt" + std::string(kWheels), "replay_nofile");
  CHECK(nofile.code == 1);
  CHECK(nofile.err.find("/nonexistent/x.txt: cannot open") != std::string::npos);
}

TEST_CASE("odometry_calibrate on OptiOdom's circular runs: contract and improvement", "[tools][odometry]") {
  LIDARLOC_REQUIRE_TOOL("odometry_calibrate");
  LIDARLOC_REQUIRE_DATA(c1, "optiodom-diff/diff/circular/231220200157/231220200157_run-01.csv");
  LIDARLOC_REQUIRE_DATA(c2, "optiodom-diff/diff/circular/231220200157/231220200157_run-02.csv");
  REQUIRE(convert_optiodom(c1, temp_path("c1.ticks"), temp_path("c1.truth")));
  REQUIRE(convert_optiodom(c2, temp_path("c2.ticks"), temp_path("c2.truth")));
  const std::string bin = lidarloc::test::bin_dir() + "/odometry_calibrate";
  const Run r = run_tool(bin + " --ticks " + temp_path("c1.ticks") + "," + temp_path("c2.ticks") + " --truth " +
                             temp_path("c1.truth") + "," + temp_path("c2.truth") + kWheels + " --increments",
                         "calibrate");
  REQUIRE(r.code == 0);
  INFO(r.out);
  CHECK(r.out.find("\"wheel_diameter_left\": 0.0839") != std::string::npos);
  CHECK(r.out.find("\"status\": \"converged\"") != std::string::npos);
  // rms_after < rms_before, read back from the JSON.
  const auto value = [&](const std::string& key) {
    const std::size_t p = r.out.find("\"" + key + "\": ");
    REQUIRE(p != std::string::npos);
    return std::atof(r.out.c_str() + p + key.size() + 4);
  };
  CHECK(value("rms_after") < 0.6 * value("rms_before"));
  write_text(temp_path("calibrate.out"), r.out);
  LIDARLOC_CHECK_CONTRACT("odometry_calibrate", temp_path("calibrate.out"));
  // One turning direction only: still prints the JSON, warns, exit code 3.
  const Run one = run_tool(bin + " --ticks " + temp_path("c1.ticks") + " --truth " + temp_path("c1.truth") + kWheels +
                               " --increments",
                           "calibrate_one");
  CHECK(one.code == 3);
  CHECK(one.out.find("\"status\": \"unobservable\"") != std::string::npos);
  CHECK(one.err.find("warning") != std::string::npos);
  // Mismatched lists and malformed truth.
  const Run mismatch = run_tool(bin + " --ticks " + temp_path("c1.ticks") + " --truth a,b" + kWheels, "calibrate_mm");
  CHECK(mismatch.code == 2);
  write_text(temp_path("bad.truth"), "0 0 0 0\n0.05 0 0\n");
  const Run bad = run_tool(bin + " --ticks " + temp_path("c1.ticks") + " --truth " + temp_path("bad.truth") + kWheels +
                               " --increments",
                           "calibrate_bad");
  CHECK(bad.code == 1);
  CHECK(bad.err.find("bad.truth:2: expected 4 fields") != std::string::npos);
}
