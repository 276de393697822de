#include <cmath>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/reloc/dynamic_filter.hpp"

using namespace lidarloc;

namespace {
LaserScan flat_scan(std::size_t n, float r) {
  LaserScan s;
  s.angle_min = -1.f;
  s.angle_increment = 2.f / float(n);
  s.range_min = 0.1f;
  s.range_max = 10.f;
  s.ranges.assign(n, r);
  return s;
}
}  // namespace

TEST_CASE("Dynamic filter on scripted frames: a person arriving, the indicator neighbourhood", "[reloc][dynamic]") {
  DynamicFilterParams p;
  p.threshold_m = 0.3;
  p.neighborhood = 1;
  DynamicFilter f(p);
  std::vector<LaserScan> hist(3, flat_scan(20, 5.f));
  LaserScan cur = flat_scan(20, 5.f);
  for (std::size_t i = 8; i <= 11; ++i) cur.ranges[i] = 2.f;  // a person in beams 8–11
  cur.ranges[15] = 5.2f;                                        // noise below T
  DynamicFilterResult r = f.apply(cur, hist);
  REQUIRE(r.status == DynamicFilterStatus::ok);
  CHECK(r.history_used == 3);
  for (std::size_t i = 0; i < 20; ++i) {
    const bool expect = i >= 7 && i <= 12;  // 8–11 plus the neighbourhood ring 7 and 12
    CHECK(bool(f.dynamic()[i]) == expect);
  }
  CHECK(r.dynamic_count == 6);
  p.neighborhood = 0;
  DynamicFilter f0(p);
  r = f0.apply(cur, hist);
  CHECK(r.dynamic_count == 4);
}

TEST_CASE("Dynamic filter exception: beams that newly see the background after the person left", "[reloc][dynamic]") {
  DynamicFilter f;  // T = 0.3, n = 1, stable_frames = 1
  // Oldest two frames: person on beams 4–6; newest history frame and now: background (wall at 5 m).
  std::vector<LaserScan> hist(3, flat_scan(12, 5.f));
  for (std::size_t m = 0; m < 2; ++m)
    for (std::size_t i = 4; i <= 6; ++i) hist[m].ranges[i] = 1.5f;
  const LaserScan cur = flat_scan(12, 5.f);
  DynamicFilterResult r = f.apply(cur, hist);
  REQUIRE(r.status == DynamicFilterStatus::ok);
  CHECK(f.dynamic()[5] == 0);  // own increase, stable for one frame: revealed background
  CHECK(r.revealed_count >= 3);
  // Neighbours 3 and 7 only changed through the indicator neighbourhood: dynamic (conservative).
  CHECK(f.dynamic()[3] == 1);
  CHECK(f.dynamic()[7] == 1);
  // Without the exception the revealed beams are dropped too.
  DynamicFilterParams noexc;
  noexc.revealed_background_exception = false;
  DynamicFilter g(noexc);
  r = g.apply(cur, hist);
  CHECK(g.dynamic()[5] == 1);
  // A person walking away radially keeps increasing: not stable, stays dynamic.
  std::vector<LaserScan> away(3, flat_scan(12, 5.f));
  for (std::size_t m = 0; m < 3; ++m) away[m].ranges[6] = 1.0f + 0.5f * float(m);
  LaserScan cur2 = flat_scan(12, 5.f);
  cur2.ranges[6] = 2.5f;
  r = f.apply(cur2, away);
  CHECK(f.dynamic()[6] == 1);
}

TEST_CASE("Dynamic filter degenerate input: no history, mismatch, no returns", "[reloc][dynamic]") {
  DynamicFilter f;
  DynamicFilterResult r;
  const LaserScan cur = flat_scan(10, 3.f);
  r = f.apply(cur, Span<const LaserScan>());
  CHECK(r.status == DynamicFilterStatus::no_history);
  CHECK(r.dynamic_count == 0);
  std::vector<LaserScan> other(1, flat_scan(11, 3.f));
  r = f.apply(cur, other);
  CHECK(r.status == DynamicFilterStatus::geometry_mismatch);
  CHECK(std::string(r.reason).find("beam count") != std::string::npos);
  // All-NaN current and history: nothing valid, nothing flagged.
  LaserScan nan = flat_scan(10, std::numeric_limits<float>::quiet_NaN());
  std::vector<LaserScan> hn(2, nan);
  r = f.apply(nan, hn);
  CHECK(r.status == DynamicFilterStatus::ok);
  CHECK(r.dynamic_count == 0);
  // A person stepping into a beam that had no return (far) is a decrease: dynamic.
  LaserScan c2 = nan;
  c2.ranges[4] = 1.f;
  r = f.apply(c2, hn);
  CHECK(f.dynamic()[4] == 1);
}

TEST_CASE("Dynamic filter with invalid parameters names the field on every call", "[reloc][dynamic]") {
  DynamicFilterParams p;
  p.threshold_m = 0;
  REQUIRE(p.invalid_reason() != nullptr);
  DynamicFilter f(p);
  std::vector<LaserScan> hist(2, flat_scan(10, 3.f));
  const DynamicFilterResult r = f.apply(flat_scan(10, 3.f), hist);
  CHECK(r.status == DynamicFilterStatus::invalid_params);
  CHECK_FALSE(r.ok());
  CHECK(std::string(r.reason) == "DynamicFilterParams.threshold_m must be > 0");
  CHECK(f.dynamic().size() == 10);
  CHECK(std::string(to_string(r.status)) == "invalid_params");
  CHECK_FALSE(validate(p).ok());
}
