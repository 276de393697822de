// simulate_flange → flange_locate, end to end through the command-line contract (issue 6), and
// flange_locate's error reporting.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include <catch2/catch.hpp>

#include "support/run_tool.hpp"
#include "support/temp_dir.hpp"
#include "support/text_files.hpp"

using lidarloc::test::run_tool;

namespace {
std::string temp_dir() {
  REQUIRE(lidarloc::test::scratch_dir().ok());
  return lidarloc::test::scratch_dir().make_subdir("flange");
}

/// The numbers of `"key": [a, b, c]` in a JSON line (empty when absent or null).
std::vector<double> array_of(const std::string& line, const std::string& key) {
  std::vector<double> out;
  const std::size_t at = line.find("\"" + key + "\": [");
  if (at == std::string::npos) return out;
  const char* p = line.c_str() + at + key.size() + 5;
  for (;;) {
    char* end = nullptr;
    const double v = std::strtod(p, &end);
    if (end == p) break;
    out.push_back(v);
    p = end;
    while (*p == ',' || *p == ' ') ++p;
    if (*p == ']') break;
  }
  return out;
}

using lidarloc::test::write_text;
}  // namespace

TEST_CASE("simulate_flange → flange_locate: contract and accuracy", "[tools][flange]") {
  LIDARLOC_REQUIRE_TOOL("simulate_flange");
  LIDARLOC_REQUIRE_TOOL("flange_locate");
  const std::string dir = temp_dir();
  REQUIRE(run_tool("simulate_flange", "--seed 9 --count 6 --out " + dir).exit_code == 0);
  std::ifstream truth(dir + "/truth.jsonl");
  REQUIRE(truth.good());
  std::string line, all;
  int k = 0, found = 0;
  while (std::getline(truth, line)) {
    char name[32];
    std::snprintf(name, sizeof name, "/frame_%04d", k++);
    const auto r = run_tool("flange_locate", "--calib " + dir + "/calib.yaml --cloud " + dir + name + ".pcd --circles " + dir + name +
                                                 ".circles.json");
    REQUIRE(r.exit_code == 0);
    all += r.out;
    INFO(r.out);
    CHECK(r.out.find("\"file\"") != std::string::npos);
    for (const char* key : {"\"left_px\"", "\"right_px\"", "\"center_lidar\"", "\"normal\"", "\"radius\"", "\"roi_points\"",
                            "\"inliers\"", "\"ms\""})
      CHECK(r.out.find(key) != std::string::npos);
    if (r.out.find("\"found\": true") == std::string::npos) {
      CHECK(r.out.find("\"reason\"") != std::string::npos);
      continue;
    }
    ++found;
    const std::vector<double> c = array_of(r.out, "center"), t = array_of(line, "center");
    REQUIRE(c.size() == 3);
    REQUIRE(t.size() == 3);
    CHECK(std::hypot(c[0] - t[0], c[1] - t[1], c[2] - t[2]) < 0.03);
    const std::vector<double> cl = array_of(r.out, "center_lidar"), tl = array_of(line, "center_lidar");
    REQUIRE(cl.size() == 3);
    CHECK(std::hypot(cl[0] - tl[0], cl[1] - tl[1], cl[2] - tl[2]) < 0.03);
  }
  CHECK(k == 6);
  CHECK(found >= 4);
  write_text(dir + "/out.jsonl", all);
  LIDARLOC_CHECK_CONTRACT("flange_locate", dir + "/out.jsonl");
  std::system(("rm -rf '" + dir + "'").c_str());
}

TEST_CASE("simulate_flange --stray-objects/--stray-artefacts → flange_locate: refused or right, never a wrong flange",
          "[tools][flange]") {
  LIDARLOC_REQUIRE_TOOL("simulate_flange");
  LIDARLOC_REQUIRE_TOOL("flange_locate");
  const std::string dir = temp_dir();
  REQUIRE(run_tool("simulate_flange", "--seed 21 --count 8 --stray-objects 1.5 --stray-artefacts 1.5 --out " + dir).exit_code == 0);
  std::ifstream truth(dir + "/truth.jsonl");
  std::string line;
  int k = 0, found = 0, strays = 0, rejected = 0;
  while (std::getline(truth, line)) {
    const std::size_t at = line.find("\"strays\": ");
    REQUIRE(at != std::string::npos);
    strays += std::atoi(line.c_str() + at + 10);
    char name[32];
    std::snprintf(name, sizeof name, "/frame_%04d", k++);
    const auto r = run_tool("flange_locate", "--calib " + dir + "/calib.yaml --cloud " + dir + name + ".pcd --circles " + dir + name +
                                                 ".circles.json");
    REQUIRE(r.exit_code == 0);
    INFO(r.out);
    const std::size_t lr = r.out.find("\"lidar_rejected\": ");
    REQUIRE(lr != std::string::npos);
    rejected += std::atoi(r.out.c_str() + lr + 18);
    if (r.out.find("\"found\": true") == std::string::npos) continue;
    ++found;
    const std::vector<double> c = array_of(r.out, "center"), t = array_of(line, "center");
    REQUIRE(c.size() == 3);
    REQUIRE(t.size() == 3);
    CHECK(std::hypot(c[0] - t[0], c[1] - t[1], c[2] - t[2]) < 0.05);
  }
  CHECK(k == 8);
  CHECK(strays >= 8);
  CHECK(rejected >= 1);
  CHECK(found >= 4);
  CHECK(run_tool("simulate_flange", "--seed 1 --count 1 --stray-objects -1 --out " + dir).exit_code == 2);
  std::system(("rm -rf '" + dir + "'").c_str());
}

TEST_CASE("flange_locate reports bad input with the file and the cause", "[tools][flange]") {
  LIDARLOC_REQUIRE_TOOL("simulate_flange");
  LIDARLOC_REQUIRE_TOOL("flange_locate");
  const std::string dir = temp_dir();
  REQUIRE(run_tool("simulate_flange", "--seed 2 --count 1 --out " + dir).exit_code == 0);
  const std::string calib = " --calib " + dir + "/calib.yaml", cloud = " --cloud " + dir + "/frame_0000.pcd";
  const std::string circles = " --circles " + dir + "/frame_0000.circles.json";
  CHECK(run_tool("flange_locate", "").exit_code == 2);
  CHECK(run_tool("flange_locate", calib + cloud).exit_code == 2);                       // no circles/image
  CHECK(run_tool("flange_locate", calib + cloud + circles + " --method magic").exit_code == 2);
  CHECK(run_tool("flange_locate", "--help").exit_code == 0);

  write_text(dir + "/bad.yaml", "fx: 1\nfy: oops\n");
  auto r = run_tool("flange_locate", " --calib " + dir + "/bad.yaml" + cloud + circles, true);
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("bad.yaml:2: 'oops' is not a number") != std::string::npos);

  write_text(dir + "/bad.json", "[{\"u\": 1, \"v\": 2, \"r\": 3}, {\"u\": 1,");
  r = run_tool("flange_locate", calib + cloud + " --circles " + dir + "/bad.json", true);
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("bad.json: byte") != std::string::npos);
  write_text(dir + "/bad2.json", "[{\"u\": 1, \"v\": 2}]");
  r = run_tool("flange_locate", calib + cloud + " --circles " + dir + "/bad2.json", true);
  CHECK(r.out.find("element 0: \"r\" must be a number") != std::string::npos);

  r = run_tool("flange_locate", calib + " --cloud " + dir + "/missing.pcd" + circles, true);
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("missing.pcd") != std::string::npos);

  // No circles: a not-found line with a reason, exit 0.
  write_text(dir + "/none.json", "[]");
  r = run_tool("flange_locate", calib + cloud + " --circles " + dir + "/none.json");
  CHECK(r.exit_code == 0);
  CHECK(r.out.find("\"found\": false") != std::string::npos);
  CHECK(r.out.find("\"reason\": \"no_candidates") != std::string::npos);
  std::system(("rm -rf '" + dir + "'").c_str());
}

TEST_CASE("flange_holes: pjlab round-hole board, every 4th ring", "[tools][flange][data]") {
  LIDARLOC_REQUIRE_TOOL("flange_holes");
  LIDARLOC_REQUIRE_DATA(f0, "pjlab-roundhole-board/2022-01-18-15-25-03-449.pcd");
  const auto r = run_tool("flange_holes", "--cloud " + f0 + " --box 2.8,4.0,-0.3,1.6,-1.0,0.5 --ring-step 4");
  REQUIRE(r.exit_code == 0);
  std::istringstream lines(r.out);
  std::string line;
  int n = 0, found = 0;
  while (std::getline(lines, line)) {
    ++n;
    INFO(line);
    for (const char* key : {"\"file\"", "\"ring_step\": 4", "\"ring_offset\"", "\"hole\"", "\"status\"", "\"center_plane\"",
                            "\"sigma\"", "\"rings\"", "\"location\"", "\"normal\"", "\"ms\""})
      CHECK(line.find(key) != std::string::npos);
    if (line.find("\"found\": true") == std::string::npos) continue;
    ++found;
    const std::vector<double> c = array_of(line, "center");
    REQUIRE(c.size() == 3);
    CHECK(c[0] == Approx(3.33).margin(0.03));  // the board, 3.3 m ahead
    CHECK(std::abs(c[2] + 0.03) < 0.01);       // the upper row of holes
  }
  CHECK(n == 16);     // 4 ring offsets × 4 holes
  CHECK(found == 8);  // the upper two holes in every subset
}

TEST_CASE("flange_holes reports bad input", "[tools][flange]") {
  LIDARLOC_REQUIRE_TOOL("flange_holes");
  CHECK(run_tool("flange_holes", "").exit_code == 2);
  CHECK(run_tool("flange_holes", "--cloud x.pcd --box 1,2,3").exit_code == 2);
  CHECK(run_tool("flange_holes", "--cloud x.pcd --ring-step 4 --ring-offset 4").exit_code == 2);
  CHECK(run_tool("flange_holes", "--help").exit_code == 0);
  const auto r = run_tool("flange_holes", "--cloud /nonexistent/missing.pcd", true);
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("missing.pcd") != std::string::npos);
}

TEST_CASE("simulate_flange --image → flange_locate --image (OpenCV front end)", "[tools][flange]") {
  LIDARLOC_REQUIRE_TOOL("simulate_flange");
  LIDARLOC_REQUIRE_TOOL("flange_locate");
  const std::string dir = temp_dir();
  REQUIRE(run_tool("simulate_flange", "--seed 4 --count 8 --max-angle-deg 20 --image --out " + dir).exit_code == 0);
  std::ifstream truth(dir + "/truth.jsonl");
  std::string line;
  int k = 0, found = 0;
  while (std::getline(truth, line)) {
    char name[32];
    std::snprintf(name, sizeof name, "/frame_%04d", k++);
    const auto r = run_tool("flange_locate", "--calib " + dir + "/calib.yaml --cloud " + dir + name + ".pcd --image " + dir + name + ".pgm");
    if (r.exit_code == 2) {
      std::system(("rm -rf '" + dir + "'").c_str());
      LIDARLOC_SKIP_OPTIONAL("flange_locate was built without the OpenCV image front end");
    }
    REQUIRE(r.exit_code == 0);
    INFO(r.out);
    if (r.out.find("\"found\": true") == std::string::npos) continue;
    ++found;
    const std::vector<double> c = array_of(r.out, "center"), t = array_of(line, "center");
    REQUIRE(c.size() == 3);
    REQUIRE(t.size() == 3);
    CHECK(std::hypot(c[0] - t[0], c[1] - t[1], c[2] - t[2]) < 0.03);
  }
  CHECK(k == 8);
  CHECK(found >= 6);  // measured: 8/8, worst centre error 17 mm
  const auto bad = run_tool("flange_locate", "--calib " + dir + "/calib.yaml --cloud " + dir + "/frame_0000.pcd --image " + dir + "/missing.pgm", true);
  CHECK(bad.exit_code != 0);
  std::system(("rm -rf '" + dir + "'").c_str());
}
