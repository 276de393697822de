// scripts/check_contract.py, the checker every tool test runs, against lines that keep and lines
// that break each contract (a checker that accepts anything would make those checks no-ops).
#include <string>

#include <catch2/catch.hpp>

#include "support/run_tool.hpp"
#include "support/temp_dir.hpp"
#include "support/text_files.hpp"

namespace {
/// The checker's exit code on `text` as TOOL's output, or -1 without Python.
int check(const std::string& tool, const std::string& text) {
  const std::string f = lidarloc::test::scratch_dir().file("checker_" + tool + ".out");
  REQUIRE(lidarloc::test::write_text(f, text));
  return lidarloc::test::check_contract(tool, f);
}
}  // namespace

TEST_CASE("check_contract.py accepts conforming output and rejects each broken rule", "[tools][contract]") {
  if (lidarloc::test::python3().empty()) LIDARLOC_SKIP("no python3 for scripts/check_contract.py");
  const std::string found =
      R"({"found": true, "x": 1.0, "y": 2.0, "yaw": 0.5, "score": 0.9, "stage": "global", "ms": 3.2})";
  const std::string ambiguous =
      R"({"found": false, "reason": "ambiguous", "detail": "two places", "ms": 40, "candidates": [{"x": 1, "y": 2, "yaw": 0.1, "score": 0.8}]})";
  CHECK(check("relocalize", found + "\n" + ambiguous + "\n") == 0);
  CHECK(check("relocalize", R"({"found": false, "error": "line 3: bad JSON"})" "\n") == 0);
  CHECK(check("relocalize", R"({"found": true, "x": 1.0, "y": 2.0, "yaw": 0.5, "score": 0.9, "stage": "tracked", "ms": 1})") == 1);
  CHECK(check("relocalize", R"({"found": true, "x": 1.0, "y": 2.0, "yaw": 4.5, "score": 0.9, "stage": "prior", "ms": 1})") == 1);
  CHECK(check("relocalize", R"({"found": false, "reason": "ambiguous", "ms": 4, "candidates": [{"x": 1}]})") == 1);
  CHECK(check("relocalize", R"({"found": false, "ms": 4})") == 1);
  CHECK(check("relocalize", "") == 1);  // no output lines
  CHECK(check("relocalize", "{not json}\n") == 1);

  const std::string beacon = R"({"file": "a.pcd", "found": true, "x": 4, "y": 0.1, "yaw": 0.2, "ms": 2, )"
                             R"("covariance": [1, 0, 0, 0, 1, 0, 0, 0, 1], "left_points": 40, "right_points": 38})";
  CHECK(check("beacon_locate", beacon) == 0);
  CHECK(check("beacon_locate", R"({"file": "a.pcd", "found": true, "x": 4, "y": 0.1, "yaw": 0.2, "ms": 2})") == 1);
  CHECK(check("beacon_locate", R"({"file": "a.pcd", "found": false, "reason": "", "ms": 2})") == 1);

  CHECK(check("scan_match", "# t x y yaw\n0.5 1 2 0.1\n") == 0);
  CHECK(check("scan_match", "0.5 1 2\n") == 1);
  CHECK(check("scan_match", "0.5 1 2 nan\n") == 1);

  CHECK(check("odometry_calibrate", R"({"wheel_diameter_left": 0.1, "wheel_diameter_right": 0.1, "wheelbase": 0.4})") == 0);
  CHECK(check("odometry_calibrate", R"({"wheel_diameter_left": -0.1, "wheel_diameter_right": 0.1, "wheelbase": 0.4})") == 1);

  const std::string bag = R"({"file": "b.mcap", "format": "mcap", "start": 1, "end": 2, "duration": 1, "messages": 3, )"
                          R"("compression": ["zstd"], "topics": [{"name": "/a", "type": "t", "count": 1, "serialization": "cdr"}, )"
                          R"({"name": "/b", "type": "t", "count": 2, "serialization": "cdr"}]})";
  CHECK(check("bag_info", bag) == 0);
  std::string unsorted = bag;
  unsorted.replace(unsorted.find("\"/a\""), 4, "\"/c\"");
  CHECK(check("bag_info", unsorted) == 1);
  CHECK(check("bag_info", R"({"file": "b", "format": "rosbag", "start": 1, "end": 2, "duration": 1, "messages": 0, "compression": [], "topics": []})") == 1);

  CHECK(check("brick_detect", R"({"pattern": {"x": 1, "y": 2, "phi": 0.1}, "piles": [{"x": 1, "y": 2, "colour": "red"}]})") == 0);
  CHECK(check("brick_detect", R"({"pattern": null, "piles": [{"x": 1, "colour": "red"}]})") == 1);
  CHECK(check("flange_locate", R"({"found": true, "center": [0, 0, 1], "left_px": [10, 5], "right_px": [30, 5], "ms": 1})") == 0);
  CHECK(check("flange_locate", R"({"found": true, "center": [0, 0, 1], "left_px": [30, 5], "right_px": [10, 5], "ms": 1})") == 1);
  CHECK(check("no_such_tool", "x") == 2);
}
