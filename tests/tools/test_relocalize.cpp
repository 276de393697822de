// relocalize and simulate_kidnap, run as built (build/bin): simulated kidnapping requests on a
// generated map, the output contract (scripts/check_contract.py), malformed lines, and
// real lgfloor scans given as bare LaserScan lines. Skips when the tools or the data are absent.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <unistd.h>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/io/map.hpp"
#include "lidarloc/sim/grid_worlds.hpp"
#include "support/run_tool.hpp"
#include "support/temp_dir.hpp"
#include "support/text_files.hpp"
#include "support/test_data.hpp"

using namespace lidarloc::test;

namespace {
std::string temp_file(const std::string& name) { return scratch_dir().file("relocalize_" + name); }

std::vector<double> json_triple(const std::string& json, const std::string& key) {
  const auto p = json.find("\"" + key + "\": [");
  if (p == std::string::npos) return {};
  double a, b, c;
  if (std::sscanf(json.c_str() + p + key.size() + 4, "[%lf, %lf, %lf]", &a, &b, &c) != 3) return {};
  return {a, b, c};
}

std::string small_map() {
  const std::string yaml = temp_file("office.yaml");
  lidarloc::sim::OfficeMapParams p;
  p.width_m = p.height_m = 20.0;
  p.seed = 7;
  REQUIRE(lidarloc::save_map_yaml(lidarloc::sim::make_office_map(p), yaml).ok());
  return yaml;
}
}  // namespace

TEST_CASE("simulate_kidnap -> relocalize: contract, order, accuracy against the truth", "[tools][relocalize]") {
  LIDARLOC_REQUIRE_TOOL("relocalize");
  LIDARLOC_REQUIRE_TOOL("simulate_kidnap");
  const std::string map = small_map(), req = temp_file("req.jsonl"), out = temp_file("out.jsonl");
  const ToolRun sim = run_tool("simulate_kidnap", "--map '" + map + "' --seed 3 --count 6 > '" + req + "'");
  REQUIRE(sim.exit_code == 0);
  const ToolRun again = run_tool("simulate_kidnap", "--map '" + map + "' --seed 3 --count 6");
  const std::string request_text = read_text(req);
  CHECK(again.out == request_text);  // same seed, same requests
  const std::vector<std::string> requests = lines_of(request_text);
  REQUIRE(requests.size() == 6);
  CHECK(contains(requests[0], "\"truth\": ["));
  CHECK(contains(requests[0], "\"previous_scans\": ["));
  const ToolRun r = run_tool("relocalize", "--map '" + map + "' --requests '" + req + "' > '" + out + "'");
  REQUIRE(r.exit_code == 0);
  LIDARLOC_CHECK_CONTRACT("relocalize", out);
  const std::vector<std::string> results = lines_of(read_text(out));
  REQUIRE(results.size() == 6);
  int ok = 0;
  for (std::size_t i = 0; i < 6; ++i) {
    const std::vector<double> t = json_triple(requests[i], "truth");
    REQUIRE(t.size() == 3);
    if (!contains(results[i], "\"found\": true")) continue;
    const double e = std::hypot(json_number(results[i], "x") - t[0], json_number(results[i], "y") - t[1]);
    const double ey = std::abs(lidarloc::angle_diff(json_number(results[i], "yaw"), t[2]));
    ok += e <= 0.2 && ey <= lidarloc::deg_to_rad(3.0) ? 1 : 0;
  }
  CHECK(ok >= 5);
}

TEST_CASE("relocalize: a malformed line gives found=false with an error, and processing continues",
          "[tools][relocalize]") {
  LIDARLOC_REQUIRE_TOOL("relocalize");
  LIDARLOC_REQUIRE_TOOL("simulate_kidnap");
  const std::string map = small_map(), req = temp_file("bad.jsonl"), out = temp_file("bad_out.jsonl");
  const ToolRun sim = run_tool("simulate_kidnap", "--map '" + map + "' --seed 5 --count 1 --mode no_prior");
  REQUIRE(sim.exit_code == 0);
  const std::string good = lines_of(sim.out).at(0);
  {
    std::ofstream f(req);
    f << good << "\n"
      << "this is not json\n"
      << "{\"scan\": 5}\n"
      << "\n"  // blank: skipped, no output line
      << "{\"history\": [[0, 0, 0]]}\n"
      << "{\"scan\": {\"angle_min\": 0, \"angle_increment\": 0, \"range_max\": 10, \"ranges\": [1, 2]}}\n"
      << "{\"scan\": {\"angle_min\": 0, \"angle_increment\": 0.01, \"range_max\": 10, \"ranges\": [null, \"x\"]}, "
         "\"imu_yaw\": \"north\"}\n"
      << "{\"scan\": {\"angle_min\": 0, \"angle_increment\": 0.01, \"range_min\": 0.1, \"range_max\": 10, "
         "\"ranges\": [null, null, 0.01, 50]}}\n"
      << good << "\n";
  }
  const ToolRun r = run_tool("relocalize", "--map '" + map + "' --requests '" + req + "' > '" + out + "'");
  REQUIRE(r.exit_code == 0);
  LIDARLOC_CHECK_CONTRACT("relocalize", out);
  const std::vector<std::string> res = lines_of(read_text(out));
  REQUIRE(res.size() == 8);
  CHECK(contains(res[0], "\"found\": true"));
  for (int i : {1, 2, 3, 4, 5}) {
    CHECK(contains(res[std::size_t(i)], "\"found\": false"));
    CHECK(contains(res[std::size_t(i)], "\"error\": "));
  }
  CHECK(contains(res[1], ":2: invalid JSON"));
  CHECK(contains(res[3], "missing \\\"scan\\\""));
  CHECK(contains(res[5], "imu_yaw"));
  // All ranges are "no return" (null, below range_min, above range_max): not found, no error.
  CHECK(contains(res[6], "\"found\": false"));
  CHECK(contains(res[6], "too_few_points"));
  CHECK(contains(res[7], "\"found\": true"));
  CHECK(run_tool("relocalize", "--requests x").exit_code == 2);
  CHECK(run_tool("relocalize", "--map /nonexistent.yaml --requests '" + req + "'").exit_code == 1);
  CHECK(run_tool("simulate_kidnap", "--map '" + map + "' --count 2").exit_code == 2);
  CHECK(run_tool("simulate_kidnap", "--map '" + map + "' --seed 1 --count 1 --mode sideways").exit_code == 2);
}

TEST_CASE("relocalize on real lgfloor Hokuyo scans (bare LaserScan lines, --track)", "[tools][relocalize][data]") {
  LIDARLOC_REQUIRE_TOOL("relocalize");
  LIDARLOC_REQUIRE_DATA(yaml, "socspioneer-lgfloor/lgfloor.yaml");
  LIDARLOC_REQUIRE_DATA(scans, "socspioneer-lgfloor/scans.jsonl");
  const std::string req = temp_file("lg.jsonl"), out = temp_file("lg_out.jsonl");
  {
    std::ifstream in(scans);
    std::ofstream f(req);
    std::string line;
    for (int k = 0; std::getline(in, line) && k < 200; ++k)
      if (k % 20 == 0) f << line << "\n";
  }
  const ToolRun r =
      run_tool("relocalize", "--map '" + yaml + "' --requests '" + req + "' --laser-pose 0.135,0,0 --track > '" + out + "'");
  REQUIRE(r.exit_code == 0);
  LIDARLOC_CHECK_CONTRACT("relocalize", out);
  const std::vector<std::string> res = lines_of(read_text(out));
  REQUIRE(res.size() == 10);
  int found = 0;
  double aligned = 0, max_step = 0, px = 0, py = 0;
  for (const std::string& l : res) {
    if (!contains(l, "\"found\": true")) continue;
    const double x = json_number(l, "x"), y = json_number(l, "y");
    if (found++ > 0) max_step = std::max(max_step, std::hypot(x - px, y - py));
    px = x;
    py = y;
    aligned += json_number(l, "aligned_fraction");
  }
  // Two of the ten scans (2 s apart, no odometry) fit places metres apart equally well: ambiguous,
  // where the answers used to jump 3.5 and 7 m away; the found poses follow the robot (without
  // odometry the tiny prior region of two equal poses can lag behind it by a metre or two).
  CHECK(found >= 8);
  CHECK(max_step < 2.5);
  CHECK(aligned / std::max(1, found) > 0.75);
}

TEST_CASE("simulate_kidnap --mode drive -> relocalize --track: one line per scan, candidates while lost",
          "[tools][relocalize][track]") {
  LIDARLOC_REQUIRE_TOOL("relocalize");
  LIDARLOC_REQUIRE_TOOL("simulate_kidnap");
  const std::string map = small_map(), req = temp_file("drive.jsonl"), out = temp_file("drive_out.jsonl");
  const std::string sim_args = "--map '" + map + "' --mode drive --seed 2 --count 40 --kidnap-at 15";
  REQUIRE(run_tool("simulate_kidnap", sim_args + " > '" + req + "'").exit_code == 0);
  const std::string request_text = read_text(req);
  CHECK(run_tool("simulate_kidnap", sim_args).out == request_text);  // same seed, same drive
  const std::vector<std::string> requests = lines_of(request_text);
  REQUIRE(requests.size() == 40);
  CHECK(contains(requests[0], "\"history\": [["));
  CHECK_FALSE(contains(requests[1], "\"history\""));
  for (const char* key : {"\"odom\": [", "\"truth\": [", "\"scan_index\": ", "\"kidnap_scan\": 15", "\"after_kidnap\": ",
                          "\"mode\": \"drive\"", "\"people_fraction\": "})
    CHECK(contains(requests[3], key));
  CHECK(contains(requests[15], "\"kidnapped\": true"));
  CHECK(contains(requests[14], "\"kidnapped\": false"));
  CHECK(contains(requests[14], "\"after_kidnap\": false"));
  CHECK(contains(requests[16], "\"after_kidnap\": true"));
  CHECK_FALSE(contains(requests[3], "previous_scans"));

  REQUIRE(run_tool("relocalize", "--map '" + map + "' --requests '" + req + "' --track > '" + out + "'").exit_code == 0);
  LIDARLOC_CHECK_CONTRACT("relocalize", out);
  const std::vector<std::string> results = lines_of(read_text(out));
  REQUIRE(results.size() == 40);
  int wrong = 0, found_before = 0, lost_lines = 0;
  for (std::size_t i = 0; i < results.size(); ++i) {
    const std::string& l = results[i];
    INFO(l.substr(0, 200));
    CHECK(contains(l, "\"tracker\": \""));
    CHECK(contains(l, "\"ms\": "));
    CHECK(contains(l, "\"points\": "));
    if (contains(l, "\"found\": true")) {
      for (const char* key : {"\"x\": ", "\"score\": ", "\"stage\": ", "\"aligned_fraction\": ", "\"cov\": ["})
        CHECK(contains(l, key));
      CHECK_FALSE(contains(l, "\"candidates\""));
      const std::vector<double> t = json_triple(requests[i], "truth");
      REQUIRE(t.size() == 3);
      const bool good = std::hypot(json_number(l, "x") - t[0], json_number(l, "y") - t[1]) <= 0.2 &&
                        std::abs(lidarloc::angle_diff(json_number(l, "yaw"), t[2])) <= lidarloc::deg_to_rad(3.0);
      wrong += good ? 0 : 1;
      found_before += i < 15 ? 1 : 0;
    } else {
      CHECK(contains(l, "\"candidates\": ["));
      CHECK(contains(l, "\"detail\": \""));
      const bool known = contains(l, "\"reason\": \"suspect\"") || contains(l, "\"reason\": \"relocalizing\"") ||
                         contains(l, "\"reason\": \"ambiguous\"") || contains(l, "\"reason\": \"lost\"");
      CHECK(known);
      if (contains(l, "\"candidates\": [{")) {
        for (const char* key : {"\"x\": ", "\"y\": ", "\"yaw\": ", "\"score\": "}) CHECK(contains(l, key));
      }
      lost_lines += i >= 15 ? 1 : 0;
    }
  }
  CHECK(wrong == 0);
  CHECK(found_before == 15);
  CHECK(lost_lines >= 3);                               // the kidnapping is noticed, not answered
  CHECK(contains(results[15], "\"found\": false"));   // already on the first scan after it
  CHECK(contains(results.back(), "\"found\": true"));  // and re-localized by the end

  CHECK(run_tool("simulate_kidnap", "--map '" + map + "' --mode drive --seed 1 --count 5 --speed -1").exit_code == 2);
  CHECK(run_tool("simulate_kidnap", "--map '" + map + "' --mode drive --seed 1 --count 5 --odom-noise -1").exit_code == 2);
  CHECK(run_tool("simulate_kidnap", "--map '" + map + "' --mode drive --seed 1 --count 5 --rate 0").exit_code == 2);
  const std::string office = temp_file("office50.yaml");
  CHECK(run_tool("simulate_kidnap", "--write-office-map '" + office + "'").exit_code == 0);
  CHECK(lidarloc::load_map_yaml(office).ok());
}

TEST_CASE("relocalize / simulate_kidnap: --help, bad arguments, wrongly typed optional fields", "[tools][relocalize]") {
  LIDARLOC_REQUIRE_TOOL("relocalize");
  LIDARLOC_REQUIRE_TOOL("simulate_kidnap");
  for (const char* tool : {"relocalize", "simulate_kidnap"}) {
    const ToolRun h = run_tool(tool, "--help");
    CHECK(h.exit_code == 0);
    CHECK(contains(h.out, std::string("usage: ") + tool));
    CHECK(contains(h.out, "--map"));
    CHECK(run_tool(tool, "--no-such-option").exit_code == 2);
  }
  const std::string map = small_map(), req = temp_file("typed.jsonl"), out = temp_file("typed_out.jsonl");
  CHECK(run_tool("relocalize", "--map '" + map + "' --requests '" + req + "' stray").exit_code == 2);
  CHECK(run_tool("relocalize", "--map '" + map + "' --requests '" + req + "' --sigma-hit abc").exit_code == 2);
  CHECK(run_tool("relocalize", "--map '" + map + "' --requests '" + req + "' --global-candidates 0").exit_code == 2);
  CHECK(run_tool("relocalize", "--map '" + map + "' --requests '" + req + "' --laser-pose 1,2").exit_code == 2);
  CHECK(run_tool("simulate_kidnap", "--map '" + map + "' --seed 1 --count 1 --sensor sonar").exit_code == 2);
  CHECK(run_tool("simulate_kidnap", "--map '" + map + "' --seed x --count 1").exit_code == 2);
  CHECK(run_tool("simulate_kidnap", "--map /nonexistent.yaml --seed 1 --count 1").exit_code == 1);
  const std::string scan = "{\"angle_min\": 0, \"angle_increment\": 0.01, \"range_max\": 10, \"ranges\": [1, 2, 3]}";
  {
    std::ofstream f(req);
    f << "{\"scan\": " << scan << ", \"previous_scans\": 5}\n"
      << "{\"scan\": " << scan << ", \"history\": [[0, 0]]}\n"
      << "{\"scan\": " << scan << ", \"laser_pose\": [0, 0, null]}\n"
      << "[1, 2, 3]\n";
  }
  const ToolRun r = run_tool("relocalize", "--map '" + map + "' --requests - < '" + req + "'");
  REQUIRE(r.exit_code == 0);
  const std::vector<std::string> res = lines_of(r.out);
  REQUIRE(res.size() == 4);
  for (const std::string& l : res) {
    CHECK(contains(l, "\"found\": false"));
    CHECK(contains(l, "\"error\": "));
  }
  CHECK(contains(res[0], "previous_scans"));
  CHECK(contains(res[1], "history"));
  CHECK(contains(res[2], "laser_pose"));
  CHECK(contains(res[3], "JSON object"));
}

namespace {
/// A room symmetric under the half turn about its centre (two boxes and their twins).
std::string symmetric_room_map() {
  using lidarloc::CellState;
  const double W = 8.0, H = 5.0;
  lidarloc::OccupancyGrid m(int(W / 0.05), int(H / 0.05), 0.05, lidarloc::Pose2d(), CellState::unknown);
  lidarloc::sim::fill_rect(m, 0.5, 0.5, W - 0.5, H - 0.5, CellState::free);
  lidarloc::sim::wall(m, 0.5, 0.5, W - 0.5, 0.5);
  lidarloc::sim::wall(m, 0.5, H - 0.5, W - 0.5, H - 0.5);
  lidarloc::sim::wall(m, 0.5, 0.5, 0.5, H - 0.5);
  lidarloc::sim::wall(m, W - 0.5, 0.5, W - 0.5, H - 0.5);
  lidarloc::sim::fill_rect(m, 2.0, 1.0, 2.6, 1.4, CellState::occupied);
  lidarloc::sim::fill_rect(m, W - 2.6, H - 1.4, W - 2.0, H - 1.0, CellState::occupied);
  lidarloc::sim::fill_rect(m, 5.0, 3.2, 5.3, 4.5, CellState::occupied);
  lidarloc::sim::fill_rect(m, W - 5.3, H - 4.5, W - 5.0, H - 3.2, CellState::occupied);
  const std::string yaml = temp_file("room.yaml");
  REQUIRE(lidarloc::save_map_yaml(m, yaml).ok());
  return yaml;
}
}  // namespace

TEST_CASE("relocalize: an ambiguous place is one not-found line with reason \"ambiguous\" and the candidates",
          "[tools][relocalize]") {
  LIDARLOC_REQUIRE_TOOL("relocalize");
  LIDARLOC_REQUIRE_TOOL("simulate_kidnap");
  const std::string map = symmetric_room_map(), req = temp_file("room_req.jsonl"), out = temp_file("room_out.jsonl");
  REQUIRE(run_tool("simulate_kidnap", "--map '" + map + "' --seed 4 --count 3 --mode no_prior --no-imu > '" + req + "'")
              .exit_code == 0);
  const ToolRun r = run_tool("relocalize", "--map '" + map + "' --requests '" + req + "' > '" + out + "'");
  REQUIRE(r.exit_code == 0);
  LIDARLOC_CHECK_CONTRACT("relocalize", out);
  const std::vector<std::string> requests = lines_of(read_text(req)), res = lines_of(read_text(out));
  REQUIRE(res.size() == 3);
  for (std::size_t i = 0; i < res.size(); ++i) {
    const std::string& l = res[i];
    INFO(l);
    CHECK(contains(l, "\"found\": false, \"reason\": \"ambiguous\", \"detail\": \""));
    for (const char* key : {"\"candidates\": [{\"x\": ", "\"y\": ", "\"yaw\": ", "\"score\": ", "\"free_space\": ",
                            "\"ms\": ", "\"points\": ", "\"dynamic_removed\": ", "\"reduction_ratio\": ",
                            "\"spiral_rings\": ", "\"nodes\": "})
      CHECK(contains(l, key));
    // The true pose and its twin (half a turn about the room's centre) are both candidates.
    const std::vector<double> t = json_triple(requests[i], "truth");
    REQUIRE(t.size() == 3);
    int near_truth = 0, near_twin = 0;
    for (std::size_t p = l.find("{\"x\": "); p != std::string::npos; p = l.find("{\"x\": ", p + 1)) {
      double x, y, yaw;
      REQUIRE(std::sscanf(l.c_str() + p, "{\"x\": %lf, \"y\": %lf, \"yaw\": %lf", &x, &y, &yaw) == 3);
      near_truth += std::hypot(x - t[0], y - t[1]) < 0.2 && std::abs(lidarloc::angle_diff(yaw, t[2])) < 0.05 ? 1 : 0;
      near_twin += std::hypot(x - (8.0 - t[0]), y - (5.0 - t[1])) < 0.2 &&
                           std::abs(lidarloc::angle_diff(yaw, t[2] + M_PI)) < 0.05
                       ? 1
                       : 0;
    }
    CHECK(near_truth == 1);
    CHECK(near_twin == 1);
  }
  // --ambiguity-margin 0: every line is answered (one of the twins), with the other as a runner-up.
  const ToolRun any = run_tool("relocalize", "--map '" + map + "' --requests '" + req + "' --ambiguity-margin 0");
  REQUIRE(any.exit_code == 0);
  for (const std::string& l : lines_of(any.out)) {
    CHECK(contains(l, "\"found\": true"));
    CHECK(contains(l, "\"candidates\": [{"));
  }
  CHECK(run_tool("relocalize", "--map '" + map + "' --requests '" + req + "' --ambiguity-margin abc").exit_code == 2);
  CHECK(run_tool("relocalize", "--map '" + map + "' --requests '" + req + "' --ambiguity-margin 2").exit_code == 2);
}

TEST_CASE("simulate_kidnap --odometry-scans: earlier scans with odometry poses, used by relocalize", "[tools][relocalize]") {
  LIDARLOC_REQUIRE_TOOL("relocalize");
  LIDARLOC_REQUIRE_TOOL("simulate_kidnap");
  const std::string map = small_map(), req = temp_file("odo_req.jsonl");
  const ToolRun plain = run_tool("simulate_kidnap", "--map '" + map + "' --seed 8 --count 3 --mode no_prior");
  const ToolRun odo = run_tool("simulate_kidnap", "--map '" + map + "' --seed 8 --count 3 --mode no_prior --odometry-scans 4");
  REQUIRE(plain.exit_code == 0);
  REQUIRE(odo.exit_code == 0);
  CHECK_FALSE(contains(plain.out, "odometry_scans"));
  const std::vector<std::string> a = lines_of(plain.out), b = lines_of(odo.out);
  REQUIRE(a.size() == 3);
  REQUIRE(b.size() == 3);
  int with = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(json_triple(a[i], "truth") == json_triple(b[i], "truth"));  // the same trials, more evidence
    std::size_t n = 0;
    for (std::size_t p = b[i].find("\"pose\": ["); p != std::string::npos; p = b[i].find("\"pose\": [", p + 1)) ++n;
    CHECK(n <= 4);  // (fewer where the way back is blocked)
    with += contains(b[i], "\"odometry_scans\": [{\"scan\": {") && n >= 1 ? 1 : 0;
  }
  CHECK(with >= 2);
  { std::ofstream(req) << odo.out; }
  const ToolRun r = run_tool("relocalize", "--map '" + map + "' --requests '" + req + "'");
  REQUIRE(r.exit_code == 0);
  int ok = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    const std::string l = lines_of(r.out).at(i);
    const std::vector<double> t = json_triple(b[i], "truth");
    if (contains(l, "\"found\": true") && std::hypot(json_number(l, "x") - t[0], json_number(l, "y") - t[1]) < 0.2) ++ok;
  }
  CHECK(ok >= 2);
  CHECK(run_tool("simulate_kidnap", "--map '" + map + "' --seed 8 --count 1 --odometry-scans x").exit_code == 2);
}
