// GroundFilter against the simulator's truth labels on the MBZIRC arena's 8° ridge
// (sim/arena.hpp): what the local planes remove and keep where the thesis's fixed z failed (§4.2).
#include <cmath>
#include <cstddef>
#include <cstdint>

#include <catch2/catch.hpp>

#include "lidarloc/segmentation/ground_filter.hpp"
#include "lidarloc/sim/arena.hpp"
#include "lidarloc/sim/lidar_simulator.hpp"

using namespace lidarloc;

namespace {

/// Ground removed / kept by class within 10 m of the sensor (the pipeline's range gate).
struct ArenaGroundScore {
  double ridge_ground = 0, ridge_ground_removed = 0;  ///< terrain points on the ridge (|x| < 6.2 m)
  double flat_ground = 0, flat_ground_removed = 0;
  double bricks = 0, bricks_removed = 0, walls = 0, walls_removed = 0;
  double brick_height_abs_err = 0;  ///< Σ |height − true height above the terrain| of brick points
  double ridge_removed() const { return ridge_ground_removed / ridge_ground; }
  double flat_removed() const { return flat_ground_removed / flat_ground; }
  double bricks_removed_ratio() const { return bricks_removed / bricks; }
  double walls_removed_ratio() const { return walls_removed / walls; }
  double brick_height_mae() const { return brick_height_abs_err / bricks; }
};

/// Every `step`-th frame of arena seed 1 (the path crosses the ridge and passes the piles).
template <typename Scalar>
ArenaGroundScore score_arena_ground(const GroundFilterParams& gp, std::size_t step) {
  sim::ArenaParams ap;
  ap.seed = 1;
  ap.frames = 200;
  sim::MbzircArena arena(ap);
  sim::LidarSimulator lidar(sim::LidarModel::vlp16());
  Rng rng(21);
  sim::LidarFrame<Scalar> f;
  GroundFilter<Scalar> g;
  ArenaGroundScore s;
  std::size_t frames = 0;
  for (std::size_t k = 0; k < arena.frame_count(); ++k) {
    const Rigid3d T = arena.sensor_pose(k);
    if (k % step != 0) continue;
    ++frames;
    arena.set_frame(k);
    lidar.simulate(arena.scene(), T, rng, f);
    REQUIRE(g.apply(f.cloud.view(), gp).ok());
    for (std::size_t i = 0; i < f.size(); ++i) {
      if (f.label[i] == sim::kNoHit) continue;
      const Eigen::Vector3d q = f.cloud.point(i).template cast<double>();
      if (!q.allFinite() || std::hypot(q.x(), q.y()) > 10.0) continue;
      const Eigen::Vector3d m = T * q;
      const sim::ArenaPrimitiveTruth t = arena.truth(f.label[i]);
      const double removed = g.is_ground(i) ? 1.0 : 0.0;
      if (t.kind == sim::ArenaPrimitiveTruth::ground) {
        if (std::abs(m.x()) < 6.2) {
          s.ridge_ground += 1;
          s.ridge_ground_removed += removed;
        } else {
          s.flat_ground += 1;
          s.flat_ground_removed += removed;
        }
      } else if (t.kind == sim::ArenaPrimitiveTruth::brick_k) {
        s.bricks += 1;
        s.bricks_removed += removed;
        s.brick_height_abs_err += std::abs(double(g.heights()[i]) - (m.z() - arena.terrain_height(m.x(), m.y())));
      } else if (t.kind == sim::ArenaPrimitiveTruth::wall_k) {
        s.walls += 1;
        s.walls_removed += removed;
      }
    }
  }
  REQUIRE(frames >= 5);
  return s;
}

}  // namespace

TEMPLATE_TEST_CASE("arena truth labels: the local ground planes remove the ridge and keep the bricks",
                   "[bricks][ground][arena]", float, double) {
  GroundFilterParams fixed;
  fixed.method = GroundMethod::fixed_z;
  const ArenaGroundScore sf = score_arena_ground<TestType>(fixed, 8);
  const ArenaGroundScore sl = score_arena_ground<TestType>(GroundFilterParams{}, 8);
  INFO("ridge ground removed: fixed z " << sf.ridge_removed() << ", local planes " << sl.ridge_removed()
       << "; flat " << sl.flat_removed() << "; bricks removed " << sl.bricks_removed_ratio() << ", walls removed "
       << sl.walls_removed_ratio() << "; brick height MAE " << sl.brick_height_mae() << " m");
  REQUIRE(sl.ridge_ground > 10000);
  REQUIRE(sl.bricks > 1000);
  CHECK(sf.ridge_removed() < 0.9);   // the thesis's failure: the ridge is left in the cloud
  CHECK(sl.ridge_removed() > 0.95);  // 97.2 % over 300 frames of 3 seeds (docs/algorithms/bricks.md)
  CHECK(sl.flat_removed() > 0.99);
  // A brick is 0.2 m tall and its lowest 5 cm are "ground" by the threshold: ≈ 25 % of a face
  // seen square-on; more than that removed means the plane rose under the brick.
  CHECK(sl.bricks_removed_ratio() < 0.2);
  CHECK(sl.walls_removed_ratio() < 0.06);
  CHECK(sl.brick_height_mae() < 0.01);
}
