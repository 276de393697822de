// Synchronised run files (odometry/synchronised_run.hpp): the OptiOdom layout, the wheel order,
// and every malformed line reported with its line number.
#include <fstream>
#include <string>

#include <catch2/catch.hpp>

#include "lidarloc/odometry/synchronised_run.hpp"
#include "support/temp_dir.hpp"

using namespace lidarloc;

TEST_CASE("Synchronised runs: fields, header, comments, wheel order", "[odometry][synchronised_run]") {
  const std::string text =
      "time,x,y,theta,right,left\r\n"
      "# comment\n"
      "0,0,0,0,0,0\n"
      "\n"
      "0.05 0.01 0.002 0.03 41 40\n"
      "0.10,0.02,0.004,0.06,42.0,39,\n";
  const Result<SynchronisedRun> run = parse_synchronised_run(text, "r.csv");
  REQUIRE(run.ok());
  REQUIRE(run->samples.size() == 3);
  REQUIRE(run->truth.size() == 3);
  CHECK(run->samples[1].right_ticks == 41);
  CHECK(run->samples[1].left_ticks == 40);
  CHECK(run->samples[2].right_ticks == 42);
  CHECK(run->truth[2].t_s == Approx(0.10));
  CHECK(run->truth[1].pose.x == Approx(0.01));
  CHECK(run->truth[1].pose.yaw == Approx(0.03));

  const Result<SynchronisedRun> swapped = parse_synchronised_run(text, "r.csv", SynchronisedRunLayout{false});
  REQUIRE(swapped.ok());
  CHECK(swapped->samples[1].left_ticks == 41);
  CHECK(swapped->samples[1].right_ticks == 40);
}

TEST_CASE("Synchronised runs: malformed lines name the line and the cause", "[odometry][synchronised_run]") {
  struct Case {
    const char* text;
    const char* expect;
  };
  const Case cases[] = {
      {"0,0,0,0,0,0\n0.05,0,0,0,1\n", "r.csv:2: expected 6 fields"},
      {"0,0,0,0,0,0\n0.05,0,0,0,1,2,3\n", "r.csv:2: expected 6 fields"},
      {"0,0,0,0,0,0\n0.05,0,nan,0,1,2\n", "r.csv:2: y 'nan' is not a finite number"},
      {"0,0,0,0,0,0\n0.05,0,0,0,1.5,2\n", "r.csv:2: count '1.5' is not an integer"},
      {"0,0,0,0,0,0\n0.05,,0,0,1,2\n", "r.csv:2: empty field"},
      {"0.1,0,0,0,0,0\n0.05,0,0,0,1,2\n", "r.csv:2: time goes backwards"},
      {"0,0,0,0,0,0\nx,0,0,0,1,2\n", "r.csv:2: time 'x' is not a finite number"},
  };
  for (const Case& c : cases) {
    const Result<SynchronisedRun> run = parse_synchronised_run(c.text, "r.csv");
    INFO(c.text);
    REQUIRE_FALSE(run.ok());
    CHECK(run.status().code() == ErrorCode::parse_error);
    CHECK(run.error_message().find(c.expect) == 0);
  }
  const Result<SynchronisedRun> empty = parse_synchronised_run("# nothing\n\n", "r.csv");
  REQUIRE_FALSE(empty.ok());
  CHECK(empty.status().code() == ErrorCode::empty_input);
}

TEST_CASE("Synchronised runs: a file is paired for calibration, a missing file is an error",
          "[odometry][synchronised_run]") {
  REQUIRE(test::scratch_dir().ok());
  const std::string path = test::scratch_dir().file("synchronised_run.csv");
  {
    std::ofstream out(path);
    out << "0,0,0,0,0,0\n";
    for (int i = 1; i <= 5; ++i) out << 0.05 * i << "," << 0.004 * i << ",0,0,41,41\n";
  }
  const Result<CalibrationRun> run = read_synchronised_calibration_run(path);
  REQUIRE(run.ok());
  CHECK(run->steps.size() == 5);
  CHECK(run->steps[0].left == 41);
  CHECK(run->T_start_base.back().x == Approx(0.02));

  const Result<CalibrationRun> missing = read_synchronised_calibration_run(path + ".absent");
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.status().code() == ErrorCode::io_error);
}
