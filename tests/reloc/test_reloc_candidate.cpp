#include <catch2/catch.hpp>

#include "lidarloc/reloc/reloc_candidate.hpp"

using namespace lidarloc;

TEST_CASE("insert_candidate keeps distinct places best first in a fixed array", "[reloc][candidates]") {
  RelocCandidateArray<double> list{};
  std::size_t n = 0;
  auto c = [](double x, double yaw, double score) { return RelocCandidate<double>{Pose2d(x, 0.0, yaw), score, 1.0}; };
  CHECK(insert_candidate(list, n, c(0, 0, 0.7), 1.0, 0.35));
  CHECK(insert_candidate(list, n, c(5, 0, 0.9), 1.0, 0.35));
  REQUIRE(n == 2);
  CHECK(list[0].T_map_base.x == 5);
  // The same place (0.5 m, 0.1 rad away): a worse one is dropped, a better one replaces it.
  CHECK_FALSE(insert_candidate(list, n, c(5.5, 0.1, 0.8), 1.0, 0.35));
  CHECK(n == 2);
  CHECK(insert_candidate(list, n, c(0.4, 0.0, 0.95), 1.0, 0.35));
  REQUIRE(n == 2);
  CHECK(list[0].T_map_base.x == 0.4);
  CHECK(list[1].T_map_base.x == 5);
  // Same position, yaw half a turn apart: distinct.
  CHECK(insert_candidate(list, n, c(0.4, 3.1, 0.5), 1.0, 0.35));
  CHECK(n == 3);
  // A full list drops its worst entry; a candidate worse than all of a full list is not kept.
  for (int i = 0; i < 10; ++i) insert_candidate(list, n, c(10.0 + 2 * i, 0, 0.6 + 0.01 * i), 1.0, 0.35);
  CHECK(n == kMaxRelocCandidates);
  for (std::size_t i = 1; i < n; ++i) CHECK(list[i - 1].rank() >= list[i].rank());
  CHECK(list[n - 1].rank() > 0.5);
  CHECK_FALSE(insert_candidate(list, n, c(100, 0, 0.1), 1.0, 0.35));
}
