// simulate_arena → brick_detect, end to end through the command-line contracts (issue 7).
#include <array>
#include <cmath>
#include <map>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "support/run_tool.hpp"
#include "support/temp_dir.hpp"

using lidarloc::test::run_tool;

namespace {
std::string temp_dir(const char* tag) {
  REQUIRE(lidarloc::test::scratch_dir().ok());
  return lidarloc::test::scratch_dir().make_subdir(tag);
}
using lidarloc::test::lines_of;
}  // namespace

TEST_CASE("simulate_arena writes frames, poses and truth; brick_detect finds the pattern", "[tools][bricks]") {
  LIDARLOC_REQUIRE_TOOL("simulate_arena");
  LIDARLOC_REQUIRE_TOOL("brick_detect");
  const std::string dir = temp_dir("arena");
  // Frames 14 … 26 of 200 look at the front of the piles from 3–6 m.
  const auto sim = run_tool("simulate_arena", "--seed 1 --frames 200 --first 14 --last 26 --out " + dir);
  REQUIRE(sim.exit_code == 0);
  std::ifstream truth_in(dir + "/truth.json");
  REQUIRE(truth_in.good());
  const nlohmann::json truth = nlohmann::json::parse(truth_in);
  REQUIRE(truth.at("piles").size() == 4);
  const double tx = truth["pattern"]["x"], ty = truth["pattern"]["y"], tphi = truth["pattern"]["phi"];
  std::ifstream poses(dir + "/POSES.txt");
  std::string first;
  std::getline(poses, first);
  CHECK(first.rfind("frame_0014.pcd ", 0) == 0);
  std::string files;
  for (int k = 14; k <= 26; ++k) {
    char name[64];
    std::snprintf(name, sizeof name, "/frame_%04d.pcd", k);
    files += " '" + dir + name + "'";
  }
  const auto det = run_tool("brick_detect", "--poses '" + dir + "/POSES.txt'" + files);
  REQUIRE(det.exit_code == 0);
  const auto lines = lines_of(det.out);
  REQUIRE(lines.size() == 13);
  int piles = 0;
  bool pattern = false;
  double err = 1e9, err_phi = 1e9;
  for (const std::string& l : lines) {
    const nlohmann::json j = nlohmann::json::parse(l);
    REQUIRE(j.contains("segments"));
    CHECK(j["segments"].contains("red"));
    piles += int(j["piles"].size());
    if (!j["pattern"].is_null()) {
      pattern = true;
      err = std::hypot(double(j["pattern"]["x"]) - tx, double(j["pattern"]["y"]) - ty);
      err_phi = std::abs(std::remainder(double(j["pattern"]["phi"]) - tphi, 2 * 3.14159265358979));
    }
  }
  CHECK(piles >= 6);
  REQUIRE(pattern);
  CHECK(err < 0.1);
  CHECK(err_phi < 2.0 * 3.14159265358979 / 180.0);
  const std::string out_file = dir + "/detect.jsonl";
  std::ofstream(out_file) << det.out;
  LIDARLOC_CHECK_CONTRACT("brick_detect", out_file);
  std::system(("rm -rf '" + dir + "'").c_str());
}

TEST_CASE("simulate_arena --pile-gap 0.1 → brick_detect --pile-gap 0.1: piles 1.5 m apart, each on its own pile",
          "[tools][bricks][adjacent]") {
  LIDARLOC_REQUIRE_TOOL("simulate_arena");
  LIDARLOC_REQUIRE_TOOL("brick_detect");
  const std::string dir = temp_dir("arena_gap");
  REQUIRE(run_tool("simulate_arena", "--seed 2 --frames 200 --first 10 --last 30 --pile-gap 0.1 --out " + dir).exit_code == 0);
  std::ifstream truth_in(dir + "/truth.json");
  REQUIRE(truth_in.good());
  const nlohmann::json truth = nlohmann::json::parse(truth_in);
  CHECK(double(truth.at("pile_gap")) == Approx(0.1));
  std::map<std::string, std::array<double, 2>> centre;
  for (const auto& q : truth.at("piles")) centre[q.at("colour").get<std::string>()] = {double(q.at("x")), double(q.at("y"))};
  REQUIRE(centre.size() == 4);
  CHECK(std::hypot(centre["red"][0] - centre["green"][0], centre["red"][1] - centre["green"][1]) == Approx(1.5).margin(1e-9));
  std::string files;
  for (int k = 10; k <= 30; ++k) {
    char name[64];
    std::snprintf(name, sizeof name, "/frame_%04d.pcd", k);
    files += " '" + dir + name + "'";
  }
  const auto det = run_tool("brick_detect", "--pile-gap 0.1 --poses '" + dir + "/POSES.txt'" + files);
  REQUIRE(det.exit_code == 0);
  int piles = 0;
  for (const std::string& l : lines_of(det.out)) {
    const nlohmann::json j = nlohmann::json::parse(l);
    for (const auto& p : j["piles"]) {
      ++piles;
      const std::array<double, 2>& c = centre[p.at("colour").get<std::string>()];
      INFO(l);
      CHECK(std::hypot(double(p["x"]) - c[0], double(p["y"]) - c[1]) < 0.5);
    }
  }
  CHECK(piles >= 10);
  CHECK(run_tool("simulate_arena", "--seed 1 --pile-gap 0.05 --out " + dir).exit_code == 2);
  CHECK(run_tool("brick_detect", "--pile-gap -1 --poses '" + dir + "/POSES.txt'" + files).exit_code == 2);
  std::system(("rm -rf '" + dir + "'").c_str());
}

TEST_CASE("brick_detect reports bad input with file and line, never crashes", "[tools][bricks]") {
  LIDARLOC_REQUIRE_TOOL("brick_detect");
  const std::string dir = temp_dir("bad");
  std::system(("mkdir -p '" + dir + "'").c_str());
  std::ofstream(dir + "/POSES.txt") << "# comment\nframe_a.pcd 1 2 0.45 0 0 0\nframe_b.pcd 1 2\n";
  auto r = run_tool("brick_detect", "--poses '" + dir + "/POSES.txt' '" + dir + "/frame_a.pcd'", true);
  CHECK(r.exit_code == 2);
  CHECK(r.out.find("POSES.txt:3") != std::string::npos);
  std::ofstream(dir + "/POSES.txt") << "frame_a.pcd 1 2 0.45 0 0 0\n";
  std::ofstream(dir + "/frame_a.pcd") << "not a pcd\n";
  r = run_tool("brick_detect", "--poses '" + dir + "/POSES.txt' '" + dir + "/frame_a.pcd' '" + dir + "/frame_c.pcd'");
  CHECK(r.exit_code == 1);
  const auto lines = lines_of(r.out);
  REQUIRE(lines.size() == 2);
  CHECK(nlohmann::json::parse(lines[0]).contains("error"));
  CHECK(nlohmann::json::parse(lines[1])["error"].get<std::string>().find("no pose") != std::string::npos);
  r = run_tool("brick_detect", "'" + dir + "/frame_a.pcd'");
  CHECK(r.exit_code == 2);
  r = run_tool("simulate_arena", "--seed 1");
  CHECK(r.exit_code == 2);
  std::system(("rm -rf '" + dir + "'").c_str());
}
