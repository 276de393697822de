#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/grid2d/likelihood_field.hpp"
#include "lidarloc/grid2d/likelihood_pyramid.hpp"

using namespace lidarloc;

namespace {
// A 4 m × 3 m room at 5 cm with walls on the border and a pillar.
OccupancyGrid small_room(double yaw = 0.0) {
  OccupancyGrid g(80, 60, 0.05, Pose2d(-1.0, 0.5, yaw), CellState::free);
  for (int x = 0; x < 80; ++x) {
    g.set(x, 0, CellState::occupied);
    g.set(x, 59, CellState::occupied);
  }
  for (int y = 0; y < 60; ++y) {
    g.set(0, y, CellState::occupied);
    g.set(79, y, CellState::occupied);
  }
  g.set(30, 30, CellState::occupied);
  return g;
}
}  // namespace

TEST_CASE("OccupancyGrid frames: cells, centres and a rotated origin", "[reloc][grid]") {
  const OccupancyGrid g = small_room(0.5);
  const Eigen::Vector2d c = g.cell_center(10, 20);
  const Eigen::Vector2i back = g.cell_of(c);
  CHECK(back.x() == 10);
  CHECK(back.y() == 20);
  const Eigen::Vector2d expected = Pose2d(-1.0, 0.5, 0.5) * Eigen::Vector2d(10.5 * 0.05, 20.5 * 0.05);
  CHECK((c - expected).norm() < 1e-12);
  CHECK_FALSE(g.in_bounds(80, 0));
  CHECK(g.state_or_unknown(-1, 3) == CellState::unknown);
  const OccupancyGrid coarse = coarsen(g, 4);
  CHECK(coarse.width() == 20);
  CHECK(coarse.resolution() == Approx(0.2));
  CHECK(coarse.state(0, 5) == CellState::occupied);
  CHECK(coarse.state(7, 7) == CellState::occupied);  // the pillar survives
  CHECK(coarse.state(3, 3) == CellState::free);
}

TEMPLATE_TEST_CASE("LikelihoodField: distances, Gaussian hit values, scores and gradient", "[reloc][field]", float,
                   double) {
  using V = Eigen::Matrix<TestType, 2, 1>;
  const OccupancyGrid g = small_room(0.3);
  LikelihoodFieldParams p;
  p.sigma_hit_m = 0.1;
  p.max_distance_m = 0.5;
  LikelihoodField f;
  REQUIRE(f.build(g, p).ok());
  // Cell (30, 33) is 3 cells from the pillar: d = 0.15 m.
  CHECK(f.distance_m(30, 33) == Approx(0.15).margin(1e-6));
  CHECK(f.hit(30, 33) == Approx(std::exp(-0.15 * 0.15 / (2 * 0.01))).margin(1e-6));
  CHECK(f.distance_m(40, 40) == Approx(0.5));  // capped
  CHECK(f.hit(-1, 0) == 0.f);
  // Points far off the grid (even beyond int's range in cells) read as 0, the grid says "out".
  for (const double far : {1e20, -1e20, 1e30}) {  // (finite as float too)
    CHECK(f.hit_at(V(TestType(far), TestType(-far))) == 0.f);
    V grad;
    CHECK(f.interpolate(V(TestType(far), TestType(far)), &grad) == TestType(0));
    const Eigen::Vector2i c = g.cell_of(Eigen::Vector2d(far, 0.5 * far));
    CHECK_FALSE(g.in_bounds(c.x(), c.y()));
    CHECK_FALSE(g.near_occupied(Eigen::Vector2d(far, far), 0.1));
  }
  CHECK(f.hit(30, 30) == 1.f);
  // Points on the pillar and on a wall score 1; log-likelihood follows the mixture.
  const Pose2<TestType> T = g.T_map_grid().cast<TestType>();
  const std::vector<V> on = {V(30.5 * 0.05, 30.5 * 0.05), V(0.025, 1.0)};
  CHECK(f.mean_hit(on, T) == Approx(1.0));
  CHECK(f.log_likelihood(on, T) == Approx(2 * std::log(0.95 + 0.05 / 30.0)).epsilon(1e-6));
  CHECK(f.fraction_within(on, T, 0.1) == Approx(1.0));
  const std::vector<V> off = {V(30.5 * 0.05, 36.5 * 0.05)};
  CHECK(f.mean_hit(off, T) == Approx(std::exp(-0.09 / 0.02)).margin(1e-6));
  CHECK(f.fraction_within(off, T, 0.1) == 0.0);
  CHECK(f.mean_hit(std::vector<V>{}, T) == 0.0);
  // Gradient of the bilinear field against central differences.
  const V q = T * V(TestType(1.61), TestType(1.43));
  V grad;
  f.interpolate(q, &grad);
  const TestType e = TestType(1e-3);
  const TestType gx = (f.interpolate(V(q + V(e, 0)), static_cast<V*>(nullptr)) -
                       f.interpolate(V(q - V(e, 0)), static_cast<V*>(nullptr))) / (2 * e);
  const TestType gy = (f.interpolate(V(q + V(0, e)), static_cast<V*>(nullptr)) -
                       f.interpolate(V(q - V(0, e)), static_cast<V*>(nullptr))) / (2 * e);
  CHECK(grad.x() == Approx(gx).margin(2e-2));
  CHECK(grad.y() == Approx(gy).margin(2e-2));
  CHECK(std::abs(grad.x()) + std::abs(grad.y()) > 0.1);
}

TEST_CASE("LikelihoodField rejects bad parameters and empty grids", "[reloc][field]") {
  LikelihoodField f;
  LikelihoodFieldParams p;
  CHECK(f.build(OccupancyGrid(), p).code() == ErrorCode::empty_input);
  p.sigma_hit_m = 0;
  const Status s = f.build(small_room(), p);
  CHECK(s.code() == ErrorCode::invalid_argument);
  CHECK(s.message().find("sigma_hit_m") != std::string::npos);
  // No occupied cell at all: valid, every distance is the cap.
  LikelihoodFieldParams ok;
  REQUIRE(f.build(OccupancyGrid(10, 10, 0.1, Pose2d(), CellState::free), ok).ok());
  CHECK(f.distance_m(5, 5) == Approx(ok.max_distance_m));
}

TEST_CASE("LikelihoodPyramid level h is the max over the 2^h block, brute force", "[reloc][pyramid]") {
  Rng rng(3);
  const int w = 37, h = 29;
  std::vector<std::uint8_t> base(std::size_t(w) * h);
  for (auto& b : base) b = std::uint8_t(rng.uniform_index(256));
  LikelihoodPyramid pyr;
  pyr.build_from_bytes(base, w, h, 5);
  REQUIRE(pyr.levels() == 5);
  for (int lv = 0; lv < 5; ++lv) {
    const int s = 1 << lv;
    for (int y = -s - 2; y < h + 2; ++y)
      for (int x = -s - 2; x < w + 2; ++x) {
        int m = 0;
        for (int yy = y; yy < y + s; ++yy)
          for (int xx = x; xx < x + s; ++xx)
            if (xx >= 0 && yy >= 0 && xx < w && yy < h) m = std::max<int>(m, base[std::size_t(yy) * w + xx]);
        REQUIRE(int(pyr.level(lv).value(x, y)) == m);
      }
  }
  LikelihoodField f;
  REQUIRE(f.build(small_room(), LikelihoodFieldParams{}).ok());
  pyr.build(f, 3);
  CHECK(pyr.level(0).value(30, 30) == 255);
  CHECK(pyr.level(2).value(27, 27) == 255);
}
