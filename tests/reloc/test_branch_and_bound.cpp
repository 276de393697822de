#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/grid2d/branch_and_bound.hpp"

using namespace lidarloc;

namespace {
struct World {
  OccupancyGrid grid;
  LikelihoodField field;
  LikelihoodPyramid pyr, ok;
  std::vector<std::uint8_t> ok_cells;
};

World random_world(Rng& rng, int w, int h, double res) {
  World W;
  W.grid = OccupancyGrid(w, h, res, Pose2d(-0.7, 0.4, 0.3), CellState::free);
  for (int i = 0; i < w * h / 25; ++i) {
    // (named draws: a call's argument order is unspecified; this is the order g++ used)
    const int cy = int(rng.uniform_index(std::uint32_t(h))), cx = int(rng.uniform_index(std::uint32_t(w)));
    W.grid.set(cx, cy, CellState::occupied);
  }
  LikelihoodFieldParams p;
  p.sigma_hit_m = 2 * res;
  REQUIRE(W.field.build(W.grid, p).ok());
  W.pyr.build(W.field, 5);
  W.ok_cells.resize(std::size_t(w) * h);
  for (auto& c : W.ok_cells) c = rng.uniform01() < 0.8 ? 1 : 0;
  W.ok.build_from_bytes(W.ok_cells, w, h, 5);
  return W;
}

// The lattice score of (x, y, rotation r) computed directly on level 0.
double brute_score(const World& W, const std::vector<Eigen::Vector2d>& pts, double yaw_map, int x, int y) {
  const double res = W.grid.resolution();
  const double yg = yaw_map - W.grid.T_map_grid().yaw;
  const double c = std::cos(yg), s = std::sin(yg);
  double sum = 0;
  for (const auto& p : pts) {
    const int ix = x + int(std::floor(0.5 + (c * p.x() - s * p.y()) / res));
    const int iy = y + int(std::floor(0.5 + (s * p.x() + c * p.y()) / res));
    sum += W.pyr.level(0).value(ix, iy);
  }
  return sum / (255.0 * double(pts.size()));
}
}  // namespace

TEST_CASE("Branch and bound returns exactly the brute-force best lattice pose", "[reloc][bnb]") {
  Rng rng(21);
  BranchAndBoundMatcher matcher;
  BranchAndBoundResult res;
  for (int trial = 0; trial < 6; ++trial) {
    World W = random_world(rng, 48, 40, 0.1);
    std::vector<Eigen::Vector2d> pts;
    for (int k = 0; k < 25; ++k) {
      const double y = rng.uniform(-1.5, 1.5), x = rng.uniform(-1.5, 1.5);  // (g++'s order)
      pts.emplace_back(x, y);
    }
    SearchRegion region;
    region.window = {5, 3, 40, 33};
    if (trial % 2 == 1) {
      region.use_include_ellipse = true;
      region.include_ellipse = CellEllipse::from_covariance(Eigen::Vector2d(22, 18), Eigen::Matrix2d::Identity() * 16, 3.0);
    }
    if (trial == 4) {
      region.use_exclude_box = true;
      region.exclude_box = {15, 10, 25, 20};
    }
    BranchAndBoundParams bp;
    bp.min_score = 0.0;
    const double ylo = -0.6, yhi = 0.9;
    REQUIRE(matcher.match(W.pyr, &W.ok, W.grid.resolution(), W.grid.T_map_grid(), pts, {}, ylo, yhi, region, bp, res));
    double best = -1;
    for (std::size_t r = 0; r < res.rotations; ++r) {
      const double yaw = ylo + double(r) * res.angular_step_rad;
      for (int y = region.window.y0; y <= region.window.y1; ++y)
        for (int x = region.window.x0; x <= region.window.x1; ++x) {
          if (!region.accepts(x, y) || !W.ok_cells[std::size_t(y) * 48 + x]) continue;
          best = std::max(best, brute_score(W, pts, yaw, x, y));
        }
    }
    CHECK(res.score == Approx(best).margin(1e-12));
    CHECK(region.accepts(res.cell_x, res.cell_y));
    CHECK(W.ok_cells[std::size_t(res.cell_y) * 48 + res.cell_x] == 1);
    CHECK(res.leaves_scored < res.rotations * 36 * 31);  // it did prune
    // The reported pose reproduces the score.
    const Eigen::Vector2i cell = W.field.cell_of(res.T_map_base.translation());
    CHECK(cell.x() == res.cell_x);
    CHECK(cell.y() == res.cell_y);
    CHECK(brute_score(W, pts, res.T_map_base.yaw, res.cell_x, res.cell_y) == Approx(res.score).margin(1e-12));
  }
}

TEST_CASE("Branch and bound: several distinct optima, min_score, weights and empty input", "[reloc][bnb]") {
  Rng rng(4);
  World W = random_world(rng, 40, 40, 0.1);
  std::vector<Eigen::Vector2d> pts;
  for (int k = 0; k < 20; ++k) {
    const double y = rng.uniform(-1.0, 1.0), x = rng.uniform(-1.0, 1.0);  // (g++'s order)
    pts.emplace_back(x, y);
  }
  BranchAndBoundMatcher matcher;
  BranchAndBoundResult one, many;
  SearchRegion region;
  region.window = {0, 0, 39, 39};
  BranchAndBoundParams bp;
  bp.min_score = 0.0;
  REQUIRE(matcher.match(W.pyr, nullptr, 0.1, W.grid.T_map_grid(), pts, {}, -3.2, 3.2, region, bp, one));
  bp.max_results = 4;
  bp.min_separation_cells = 5;
  REQUIRE(matcher.match(W.pyr, nullptr, 0.1, W.grid.T_map_grid(), pts, {}, -3.2, 3.2, region, bp, many));
  REQUIRE(many.candidates.size() == 4);
  CHECK(many.candidates[0].score == Approx(one.score));
  for (std::size_t i = 1; i < many.candidates.size(); ++i) {
    CHECK(many.candidates[i].score <= many.candidates[i - 1].score);
    for (std::size_t j = 0; j < i; ++j) {
      const bool apart = std::abs(many.candidates[i].cell_x - many.candidates[j].cell_x) > 5 ||
                         std::abs(many.candidates[i].cell_y - many.candidates[j].cell_y) > 5 ||
                         std::abs(many.candidates[i].rotation - many.candidates[j].rotation) > 8;
      CHECK(apart);
    }
  }
  // A min_score above the optimum finds nothing.
  bp.max_results = 1;
  bp.min_score = std::min(1.0, one.score + 0.01);
  CHECK_FALSE(matcher.match(W.pyr, nullptr, 0.1, W.grid.T_map_grid(), pts, {}, -3.2, 3.2, region, bp, one));
  // Integer weights: equal weights change nothing.
  bp.min_score = 0.0;
  BranchAndBoundResult wres;
  std::vector<std::uint16_t> w(pts.size(), 3);
  REQUIRE(matcher.match(W.pyr, nullptr, 0.1, W.grid.T_map_grid(), pts, w, -3.2, 3.2, region, bp, wres));
  CHECK(wres.score == Approx(many.candidates[0].score));
  CHECK_FALSE(matcher.match(W.pyr, nullptr, 0.1, W.grid.T_map_grid(), std::vector<Eigen::Vector2d>{}, {}, -1.0, 1.0,
                            region, bp, wres));
  SearchRegion empty;
  CHECK_FALSE(matcher.match(W.pyr, nullptr, 0.1, W.grid.T_map_grid(), pts, {}, -1.0, 1.0, empty, bp, wres));
  BranchAndBoundParams bad;
  bad.max_results = 0;
  CHECK_FALSE(bad.validate().ok());
}

TEST_CASE("Search regions: ellipse membership and conservative block tests", "[reloc][bnb]") {
  const CellEllipse e = CellEllipse::from_covariance(Eigen::Vector2d(10, 10), Eigen::Vector2d(4, 1).asDiagonal(), 3.0);
  CHECK(e.contains(15.9, 10));
  CHECK_FALSE(e.contains(16.1, 10));
  CHECK(e.contains(10, 12.9));
  CHECK_FALSE(e.contains(10, 13.1));
  SearchRegion r;
  r.window = {0, 0, 30, 30};
  r.use_include_ellipse = true;
  r.include_ellipse = e;
  // Every accepted cell lies in a block that may_contain says yes to, at every block size.
  for (int size : {1, 2, 4, 8, 16})
    for (int y = -size; y < 31; y += size)
      for (int x = -size; x < 31; x += size) {
        bool any = false;
        for (int yy = y; yy < y + size; ++yy)
          for (int xx = x; xx < x + size; ++xx) any = any || r.accepts(xx, yy);
        if (any) CHECK(r.may_contain(x, y, size));
      }
  SearchRegion ring;
  ring.window = {0, 0, 30, 30};
  ring.use_exclude_ellipse = true;
  ring.exclude_ellipse = e;
  CHECK_FALSE(ring.accepts(10, 10));
  CHECK(ring.accepts(0, 0));
  CHECK_FALSE(ring.may_contain(9, 9, 2));
}
