// simulate_arena --images → brick_detect --camera --images (issue 7's colour path, end to end):
// colour used per frame, the LiDAR-only contract unchanged without the flags, malformed camera /
// images files refused with the file and line, a missing image → per-frame LiDAR-only fallback.
#include <cstdio>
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
std::string colour_tool_dir() {
  REQUIRE(lidarloc::test::scratch_dir().ok());
  return lidarloc::test::scratch_dir().make_subdir("bricks_colour");
}
std::vector<nlohmann::json> colour_tool_lines(const std::string& s) {
  std::vector<nlohmann::json> out;
  std::istringstream in(s);
  std::string l;
  while (std::getline(in, l))
    if (!l.empty()) out.push_back(nlohmann::json::parse(l));
  return out;
}
void colour_tool_write(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
}
}  // namespace

TEST_CASE("brick_detect --camera --images: colour per frame, fallback, malformed files", "[tools][bricks][colour]") {
  LIDARLOC_REQUIRE_TOOL("simulate_arena");
  LIDARLOC_REQUIRE_TOOL("brick_detect");
  const std::string dir = colour_tool_dir();
  const auto sim = run_tool("simulate_arena", "--seed 1 --first 38 --last 43 --images --out '" + dir + "'");
  REQUIRE(sim.exit_code == 0);
  std::ifstream list(dir + "/images.txt");
  std::string first;
  std::getline(list, first);
  CHECK(first == "frame_0038.pcd frame_0038.ppm");
  std::string files;
  for (int k = 38; k <= 43; ++k) {
    char name[64];
    std::snprintf(name, sizeof name, "/frame_%04d.pcd", k);
    files += " '" + dir + name + "'";
  }
  const std::string poses = "--poses '" + dir + "/POSES.txt'";
  const std::string cam = " --camera '" + dir + "/camera.yaml'";
  const std::string imgs = " --images '" + dir + "/images.txt'";

  const auto plain = run_tool("brick_detect", poses + files);
  REQUIRE(plain.exit_code == 0);
  const auto a = colour_tool_lines(plain.out);
  REQUIRE(a.size() == 6);
  for (const auto& j : a) CHECK_FALSE(j.contains("colour"));

  const auto col = run_tool("brick_detect", poses + cam + imgs + files);
  REQUIRE(col.exit_code == 0);
  const auto b = colour_tool_lines(col.out);
  REQUIRE(b.size() == 6);
  std::size_t coloured = 0;
  for (const auto& j : b) {
    CHECK(j.at("colour") == true);
    coloured += std::size_t(j.at("coloured_points"));
  }
  CHECK(coloured > 500);

  // A frame without an image line, and one whose image is missing: LiDAR-only, said so.
  colour_tool_write(dir + "/partial.txt", "# two frames only\nframe_0038.pcd frame_0038.ppm\nframe_0039.pcd nowhere.ppm\n");
  const auto part = run_tool("brick_detect", poses + cam + " --images '" + dir + "/partial.txt'" + files);
  REQUIRE(part.exit_code == 0);
  const auto c = colour_tool_lines(part.out);
  REQUIRE(c.size() == 6);
  CHECK(c[0].at("colour") == true);
  CHECK(c[1].at("colour") == false);
  CHECK(std::string(c[1].at("colour_reason")).find("nowhere.ppm") != std::string::npos);
  CHECK(c[2].at("colour") == false);
  CHECK(std::string(c[2].at("colour_reason")).find("no image listed") != std::string::npos);
  // The LiDAR-only frames equal the plain run's segments.
  CHECK(c[2].at("segments") == a[2].at("segments"));

  // Malformed inputs: refused with the file (and line), exit code 2.
  colour_tool_write(dir + "/bad_images.txt", "frame_0038.pcd\n");
  auto bad = run_tool("brick_detect", poses + cam + " --images '" + dir + "/bad_images.txt'" + files, true);
  CHECK(bad.exit_code == 2);
  CHECK(bad.out.find("bad_images.txt:1: expected `pcd_file image_file`") != std::string::npos);
  colour_tool_write(dir + "/bad_camera.yaml", "fx: 100\nfy: abc\n");
  bad = run_tool("brick_detect", poses + " --camera '" + dir + "/bad_camera.yaml'" + imgs + files, true);
  CHECK(bad.exit_code == 2);
  CHECK(bad.out.find("bad_camera.yaml") != std::string::npos);
  bad = run_tool("brick_detect", poses + cam + files, true);
  CHECK(bad.exit_code == 2);
  CHECK(bad.out.find("--camera and --images go together") != std::string::npos);
  // A corrupt image: the frame falls back, the reason names the file and the cause.
  colour_tool_write(dir + "/frame_0040.ppm", "P6\n320 240\n255\nshort");
  const auto corrupt = run_tool("brick_detect", poses + cam + imgs + files);
  REQUIRE(corrupt.exit_code == 0);
  const auto d = colour_tool_lines(corrupt.out);
  REQUIRE(d.size() == 6);
  CHECK(d[2].at("colour") == false);
  CHECK(std::string(d[2].at("colour_reason")).find("frame_0040.ppm: byte") != std::string::npos);
  std::system(("rm -rf '" + dir + "'").c_str());
}
