// The real-data alignment check (OccupancyGrid::near_occupied / fraction_near_occupied) against a
// brute-force oracle, the likelihood field's surface-only distances on a filled block, and the
// Relocalizer's extra (odometry-placed) end points.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/grid2d/likelihood_field.hpp"
#include "lidarloc/reloc/relocalizer.hpp"
#include "lidarloc/sim/grid_worlds.hpp"
#include "lidarloc/sim/kidnap_scenario.hpp"

using namespace lidarloc;

TEST_CASE("near_occupied: an occupied cell centre within the tolerance of the point's cell centre", "[reloc][grid]") {
  OccupancyGrid g(40, 30, 0.05, Pose2d(1.0, -2.0, 0.3), CellState::free);
  Rng rng(3);
  for (int k = 0; k < 25; ++k) {
    // (named draws: a call's argument order is unspecified; this is the order g++ used)
    const int cy = int(rng.uniform(0.0, 30.0)), cx = int(rng.uniform(0.0, 40.0));
    g.set(cx, cy, CellState::occupied);
  }
  for (double tol : {0.0, 0.05, 0.1, 0.12, 0.3}) {
    int mismatches = 0;
    for (int iy = 0; iy < g.height(); ++iy)
      for (int ix = 0; ix < g.width(); ++ix) {
        const Eigen::Vector2d p = g.cell_center(ix, iy);
        bool oracle = false;  // brute force over all occupied cells
        for (int y = 0; y < g.height(); ++y)
          for (int x = 0; x < g.width(); ++x)
            oracle = oracle || (g.is_occupied(x, y) && (g.cell_center(x, y) - p).norm() <= tol + 1e-9);
        mismatches += oracle != g.near_occupied(p, tol) ? 1 : 0;
      }
    INFO("tolerance " << tol);
    CHECK(mismatches == 0);
  }
  // Closed cases around one isolated cell.
  OccupancyGrid one(20, 20, 0.05, Pose2d(), CellState::free);
  one.set(10, 10, CellState::occupied);
  CHECK(one.near_occupied(one.cell_center(12, 10), 0.1));        // 0.10 m
  CHECK_FALSE(one.near_occupied(one.cell_center(13, 10), 0.1));  // 0.15 m
  CHECK(one.near_occupied(one.cell_center(11, 11), 0.1));        // 0.071 m
  CHECK_FALSE(one.near_occupied(one.cell_center(12, 11), 0.1));  // 0.112 m
  CHECK_FALSE(one.near_occupied(Eigen::Vector2d(-5.0, -5.0), 0.1));  // outside the map
  const std::vector<Eigen::Vector2d> pts{one.cell_center(10, 10), one.cell_center(12, 10), one.cell_center(13, 10),
                                         Eigen::Vector2d(50.0, 50.0)};
  CHECK(one.fraction_near_occupied(pts, 0.1) == Approx(0.5));
  CHECK(one.fraction_near_occupied(std::vector<Eigen::Vector2d>{}, 0.1) == 0.0);
  const std::vector<Eigen::Vector2f> ptsf{one.cell_center(10, 10).cast<float>()};
  CHECK(one.fraction_near_occupied(ptsf, 0.1) == 1.0);
}

TEST_CASE("LikelihoodField surface_only: distances to the surface of a filled block", "[reloc][field]") {
  OccupancyGrid g(30, 30, 0.1, Pose2d(), CellState::free);
  for (int y = 10; y < 19; ++y)
    for (int x = 10; x < 19; ++x) g.set(x, y, CellState::occupied);  // 9 × 9 filled block
  LikelihoodFieldParams p;
  p.max_distance_m = 2.0;
  LikelihoodField surf, all;
  REQUIRE(surf.build(g, p).ok());
  p.surface_only = false;
  REQUIRE(all.build(g, p).ok());
  // The block's centre (14, 14) is 4 cells from its boundary ring.
  CHECK(surf.distance_m(14, 14) == Approx(0.4).margin(1e-5));
  CHECK(all.distance_m(14, 14) == Approx(0.0).margin(1e-6));
  CHECK(surf.distance_m(12, 14) == Approx(0.2).margin(1e-5));
  // Outside the block both agree (the nearest occupied cell is a surface cell).
  for (int x : {0, 5, 9, 20, 29}) CHECK(surf.distance_m(x, 14) == Approx(all.distance_m(x, 14)).margin(1e-5));
  CHECK(surf.distance_m(10, 10) == Approx(0.0).margin(1e-6));
  // A thin wall is all surface: the same field either way.
  OccupancyGrid w(30, 30, 0.1, Pose2d(), CellState::free);
  for (int y = 0; y < 30; ++y) w.set(15, y, CellState::occupied);
  LikelihoodField ws, wa;
  REQUIRE(wa.build(w, p).ok());
  p.surface_only = true;
  REQUIRE(ws.build(w, p).ok());
  for (int x = 0; x < 30; x += 3) CHECK(ws.distance_m(x, 7) == Approx(wa.distance_m(x, 7)).margin(1e-6));
}

TEST_CASE("Relocalizer: extra end points (odometry-placed scans) are matched with the scan's", "[reloc][relocalizer]") {
  sim::OfficeMapParams op;
  op.width_m = op.height_m = 16.0;
  op.seed = 9;
  const OccupancyGrid map = sim::make_office_map(op);
  Relocalizer<double> rel;
  REQUIRE(rel.build(map, RelocalizerParams{}).ok());
  sim::KidnapScenarioParams kp;
  kp.previous_scans = 0;
  kp.sensor.people_beam_fraction = 0.0;
  sim::KidnapScenario sc(map, kp);
  Rng rng(21);
  sim::KidnapTrial t;
  REQUIRE(sc.generate(rng, t));
  PoseHistory<double> h;
  for (const Pose2d& p : t.history) h.add(p);
  // The same scan again as if seen from 0.3 m behind (base frame now): end points of a
  // consistent "earlier" view, placed by an exact odometry increment.
  std::vector<Eigen::Vector2d> extra;
  for (std::size_t k = 0; k < t.scan.ranges.size(); k += 4) {
    const float r = t.scan.ranges[k];
    if (!t.scan.is_valid_range(r)) continue;
    const double a = t.scan.angle_min + double(k) * t.scan.angle_increment;
    extra.emplace_back(t.T_base_laser * Eigen::Vector2d(r * std::cos(a), r * std::sin(a)));
  }
  RelocalizationRequest<double> req;
  req.scan = &t.scan;
  req.T_base_laser = t.T_base_laser;
  req.history = &h;
  req.has_imu_yaw = t.has_imu_yaw;
  req.imu_yaw = t.imu_yaw;
  const auto plain = rel.relocalize(req);
  const std::size_t plain_points = plain.static_points;
  req.extra_points_base = Span<const Eigen::Vector2d>(extra.data(), extra.size());
  const auto r = rel.relocalize(req);
  CHECK(r.static_points == plain_points + extra.size());
  CHECK(rel.static_points().size() == r.static_points);
  REQUIRE(r.ok());
  CHECK((r.T_map_base.translation() - t.truth.translation()).norm() < 0.1);
  CHECK(std::abs(angle_diff(r.T_map_base.yaw, t.truth.yaw)) < deg_to_rad(2.0));
  // Extra points far off the map (a wrong odometry placement) lower the score but are not beams:
  // the free-space check still only looks at the scan.
  std::vector<Eigen::Vector2d> junk(50, Eigen::Vector2d(100.0, 100.0));
  req.extra_points_base = Span<const Eigen::Vector2d>(junk.data(), junk.size());
  const auto j = rel.relocalize(req);
  if (j.ok()) CHECK(j.score < r.score);
}
