// brick_study (examples/brick_study.cpp), run as built: the precision / recall report on a short
// simulated arena run, its determinism (the --dump of two runs is identical, bit for bit), the
// colour path, and bad options. Skips when the tool is absent.
#include <string>

#include <catch2/catch.hpp>

#include "support/run_tool.hpp"
#include "support/temp_dir.hpp"
#include "support/text_files.hpp"

using namespace lidarloc::test;

TEST_CASE("brick_study: report tables, deterministic dump, colour path", "[tools][bricks][brick_study]") {
  LIDARLOC_REQUIRE_TOOL("brick_study");
  REQUIRE(scratch_dir().ok());
  const std::string dump_a = scratch_dir().file("brick_study_a.txt"), dump_b = scratch_dir().file("brick_study_b.txt");
  const ToolRun a = run_tool("brick_study", "--seeds 1 --first-seed 3 --frames 24 --dump '" + dump_a + "'");
  REQUIRE(a.exit_code == 0);
  // The report: line segmentation per class next to the thesis, piles, pattern fits.
  CHECK(contains(a.out, "| line segments | true | false | precision | recall |"));
  CHECK(contains(a.out, "| piles (detectable) | recall |"));
  CHECK(contains(a.out, "frames with an EM estimate"));
  for (const char* c : {"| red |", "| green |", "| blue |", "| orange |"}) CHECK(contains(a.out, c));

  const ToolRun b = run_tool("brick_study", "--seeds 1 --first-seed 3 --frames 24 --dump '" + dump_b + "'");
  REQUIRE(b.exit_code == 0);
  CHECK(b.out == a.out);
  const std::string text_a = read_text(dump_a);
  CHECK(lines_of(text_a).size() >= 24);  // one line per frame at least
  CHECK(text_a == read_text(dump_b));

  // Another seed gives another run (the dump is not a constant).
  const std::string dump_c = scratch_dir().file("brick_study_c.txt");
  REQUIRE(run_tool("brick_study", "--seeds 1 --first-seed 4 --frames 24 --dump '" + dump_c + "'").exit_code == 0);
  CHECK(read_text(dump_c) != text_a);

  const ToolRun colour = run_tool("brick_study", "--seeds 1 --first-seed 3 --frames 12 --colour");
  REQUIRE(colour.exit_code == 0);
  CHECK(contains(colour.out, "| piles (detectable) | recall |"));
}

TEST_CASE("brick_study: bad options are usage errors", "[tools][bricks][brick_study]") {
  LIDARLOC_REQUIRE_TOOL("brick_study");
  CHECK(run_tool("brick_study", "--seeds 0").exit_code == 2);
  CHECK(run_tool("brick_study", "--frames 5").exit_code == 2);
  CHECK(run_tool("brick_study", "--frames many").exit_code == 2);
  CHECK(run_tool("brick_study", "--no-such-option").exit_code == 2);
  CHECK(run_tool("brick_study", "--seeds 1 --frames 10 --dump /nonexistent/dir/out.txt").exit_code == 1);
}
