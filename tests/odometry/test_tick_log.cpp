#include <cmath>
#include <string>

#include <catch2/catch.hpp>

#include "lidarloc/core/stamped_pose.hpp"
#include "lidarloc/odometry/tick_log.hpp"

using namespace lidarloc;

TEST_CASE("Tick logs: commas or blanks, comments, a header, BOM and CRLF", "[odometry][tick_log]") {
  const std::string text =
      "\xEF\xBB\xBFt,left_ticks,right_ticks\r\n"
      "# a comment\r\n"
      "0.00, 100, 200\r\n"
      "\r\n"
      "0.05 110\t215\n"
      "  0.10,120 ,230,\n"  // one trailing comma tolerated
      "0.15 130 245.0\n";
  const Result<TickLog> log = parse_tick_log(text, "t.csv");
  REQUIRE(log.ok());
  REQUIRE(log->rows.size() == 4);
  CHECK_FALSE(log->has_gyro);
  CHECK(log->rows[1].left == 110);
  CHECK(log->rows[2].right == 230);
  CHECK(log->rows[3].right == 245);
  CHECK(log->line_numbers[0] == 3);
  CHECK(std::isnan(log->rows[0].gyro_z_rad_s));
  const std::vector<TickSample> inc = tick_log_to_samples(log.value(), true);
  CHECK(inc[0].left_ticks == 0);  // the start carries no motion
  CHECK(inc[1].left_ticks == 10);
  CHECK(inc[1].right_ticks == 15);
  CHECK(inc[3].right_ticks == 15);
  const std::vector<TickSample> per_sample = tick_log_to_samples(log.value(), false);
  CHECK(per_sample[0].left_ticks == 0);
  CHECK(per_sample[1].left_ticks == 110);
}

TEST_CASE("Tick logs: gyro column and 16-bit wrap of cumulative counts", "[odometry][tick_log]") {
  const Result<TickLog> log = parse_tick_log("0 65530 10 0.01\n0.05 4 -6 -0.02\n0.1 20 -20 1e-3\n");
  REQUIRE(log.ok());
  CHECK(log->has_gyro);
  CHECK(log->rows[1].gyro_z_rad_s == Approx(-0.02));
  const std::vector<TickSample> s = tick_log_to_samples(log.value(), true, 16);
  CHECK(s[1].left_ticks == 10);
  CHECK(s[1].right_ticks == -16);
  CHECK(s[2].left_ticks == 16);
  CHECK(s[2].gyro_z_rad_s == Approx(1e-3));
  // Without the wrap width the jump is taken literally.
  CHECK(tick_log_to_samples(log.value(), true, 64)[1].left_ticks == -65526);
}

TEST_CASE("Tick logs: malformed lines are errors with the line number", "[odometry][tick_log]") {
  const auto err = [](const std::string& text) {
    const Result<TickLog> r = parse_tick_log(text, "f.txt");
    REQUIRE_FALSE(r.ok());
    return r.error_message();
  };
  CHECK(err("0 1 2\n0.1 1 x\n") == "f.txt:2: right count 'x' is not an integer");
  CHECK(err("0 1 2\n0.1 1.5 2\n").find("f.txt:2: left count") == 0);
  CHECK(err("0 1 2\n# c\n0.1 1 2 3\n") == "f.txt:3: 4 fields where the first data line had 3");
  CHECK(err("0 1 2\n0.1 1\n").find("f.txt:2: expected 3 or 4 fields") == 0);
  CHECK(err("0 1 2 3 4\n").find("f.txt:1: expected 3 or 4 fields") == 0);
  CHECK(err("0,1,,2\n") == "f.txt:1: empty field");
  CHECK(err("1 1 2\n0.5 1 2\n") == "f.txt:2: time goes backwards");
  CHECK(err("0 1 2 nan\n") == "f.txt:1: gyro rate 'nan' is not a finite number");
  CHECK(err("0 1 2\ninf 1 2\n") == "f.txt:2: time 'inf' is not a finite number");
  CHECK(err("0 1 2\nt left right\n").find("f.txt:2: time 't'") == 0);  // a header after data is an error
  CHECK(err("") == "f.txt: no data lines");
  CHECK(err("# only comments\nheader,line\n") == "f.txt: no data lines");
  CHECK(err("0 99999999999999999999999 2\n").find("f.txt:1: left count") == 0);
  CHECK(read_tick_log("/nonexistent/ticks.txt").status().code() == ErrorCode::io_error);
}

TEST_CASE("Pose logs: t x y yaw", "[odometry][pose_log]") {
  const Result<std::vector<StampedPose2>> p = parse_pose_file("t x y yaw\n0 0 0 0\n0.5,1.0,2.0,3.5\n", "gt");
  REQUIRE(p.ok());
  REQUIRE(p->size() == 2);
  CHECK((*p)[1].pose.x == 1.0);
  CHECK((*p)[1].pose.yaw == Approx(3.5 - 2 * M_PI));  // wrapped
  CHECK(parse_pose_file("0 0 0\n", "gt").error_message() == "gt:1: expected 4 fields (t x y yaw), found 3");
  CHECK(parse_pose_file("0 0 0 0\n1 0 y 0\n", "gt").error_message() == "gt:2: y 'y' is not a finite number");
  CHECK(parse_pose_file("1 0 0 0\n0 0 0 0\n", "gt").error_message() == "gt:2: time goes backwards");
  CHECK_FALSE(parse_pose_file("", "gt").ok());
}
