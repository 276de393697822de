// BrickPipeline (ground → rings → lines → classes → symbolic map → piles → RANSAC / EM pattern)
// on the simulated MBZIRC arena (sim/arena.hpp): truth from the simulator's per-point labels.
// The allocation counter is defined in allocation_counter_definition.cpp (no order between files).
#include "support/allocation_counter.hpp"  // defined in allocation_counter_definition.cpp

#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/bricks/pipeline.hpp"
#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/sim/arena.hpp"
#include "lidarloc/sim/lidar_simulator.hpp"

using namespace lidarloc;

namespace {

sim::ArenaParams small_arena(std::uint64_t seed) {
  sim::ArenaParams p;
  p.seed = seed;
  p.frames = 200;
  return p;
}

/// Frame 20 of the seed-1 arena (the front of the piles), simulated into f.
void arena_frame_20(sim::MbzircArena& arena, sim::LidarFrame<float>& f) {
  sim::LidarSimulator lidar(sim::LidarModel::vlp16());
  Rng rng(7);
  arena.set_frame(20);
  lidar.simulate(arena.scene(), arena.sensor_pose(20), rng, f);
}

/// Majority primitive label of a segment's points.
template <typename Scalar>
sim::PrimitiveId majority(const sim::LidarFrame<Scalar>& f, IndexSpan pts) {
  std::map<sim::PrimitiveId, int> n;
  for (const std::uint32_t i : pts) ++n[f.label[i]];
  sim::PrimitiveId best = sim::kNoHit;
  int bc = -1;
  for (const auto& kv : n)
    if (kv.second > bc) {
      bc = kv.second;
      best = kv.first;
    }
  return best;
}

}  // namespace

TEST_CASE("MBZIRC arena: size, objects, truth labels, terrain and path", "[bricks][sim][arena]") {
  sim::MbzircArena arena(small_arena(3));
  REQUIRE(arena.frame_count() == 200);
  std::size_t bricks = 0, walls = 0, people = 0, trees = 0;
  for (sim::PrimitiveId id = 0; id < arena.scene().size(); ++id) {
    const sim::ArenaPrimitiveTruth t = arena.truth(id);
    bricks += t.kind == sim::ArenaPrimitiveTruth::brick_k;
    walls += t.kind == sim::ArenaPrimitiveTruth::wall_k;
    people += t.kind == sim::ArenaPrimitiveTruth::person;
    trees += t.kind == sim::ArenaPrimitiveTruth::tree;
    if (t.kind == sim::ArenaPrimitiveTruth::brick_k) {
      CHECK(is_brick_colour(t.cls));
      CHECK(int(t.pile) == int(index_of(t.cls)));
    }
  }
  CHECK(bricks == arena.model().bricks.size());
  CHECK(walls == 4);
  CHECK(people == 6);
  CHECK(trees == 2 * (14 + 3));
  CHECK(arena.truth(sim::kNoHit).cls == BrickClass::none);
  // The ridge: flat outside |x| ≥ 6, plateau 4 m wide at 4·tan(8°).
  CHECK(arena.terrain_height(-10.0, 0.0) == 0.0);
  CHECK(arena.terrain_height(0.5, 3.0) == Approx(4.0 * std::tan(deg_to_rad(8.0))));
  CHECK(arena.terrain_height(4.0, 0.0) == Approx(0.5 * 4.0 * std::tan(deg_to_rad(8.0))));
  // The path stays in the arena, the sensor 0.45 m above the terrain (along its normal).
  for (std::size_t k = 0; k < arena.frame_count(); ++k) {
    const Eigen::Vector3d t = arena.sensor_pose(k).translation();
    CHECK(std::abs(t.x()) < 30.0);
    CHECK(std::abs(t.y()) < 20.0);
    CHECK(t.z() - arena.terrain_height(t.x(), t.y()) == Approx(0.45).margin(0.02));
  }
  // Pile centres follow k_pile along the pattern direction.
  const Eigen::Vector2d r = arena.pile_center(BrickClass::red), o = arena.pile_center(BrickClass::orange);
  CHECK((o - r).norm() == Approx(2.75 + 2.9));
  // Deterministic by seed; invalid params are reported.
  sim::MbzircArena again(small_arena(3));
  CHECK(again.T_map_pattern().x == arena.T_map_pattern().x);
  sim::ArenaParams bad = small_arena(1);
  bad.frames = 0;
  sim::MbzircArena empty;
  const Status s = empty.build(bad);
  CHECK_FALSE(s.ok());
  CHECK(s.message().find("frames") != std::string::npos);
  CHECK(empty.scene().empty());
}

TEMPLATE_TEST_CASE("brick pipeline on the arena: piles, segment precision, RANSAC pattern pose", "[bricks][pipeline]",
                   float, double) {
  sim::MbzircArena arena(small_arena(1));
  sim::LidarSimulator lidar(sim::LidarModel::vlp16());
  sim::LidarFrame<TestType> f;
  Rng rng(7);
  BrickPipeline<TestType> pipe(BrickPipelineParams::with_arena(-30, 30, -20, 20));
  std::size_t tp = 0, fp = 0, piles_true = 0, piles_false = 0, ransac = 0;
  double worst_pos = 0.0, worst_deg = 0.0;
  // Frames 14 … 26 of seed 1: the front of the piles from 3–6 m.
  for (std::size_t k = 14; k <= 26; k += 2) {
    arena.set_frame(k);
    lidar.simulate(arena.scene(), arena.sensor_pose(k), rng, f);
    const BrickFrameResult r = pipe.process(f.cloud.view(), arena.sensor_pose(k));
    REQUIRE(r.ok());
    CHECK(r.ground_points > r.points / 2);
    for (const BrickSegment& s : pipe.segments()) {
      const auto truth = arena.truth(majority(f, pipe.line_points(pipe.line_segments()[s.segment])));
      (truth.cls == s.cls ? tp : fp) += 1;
    }
    for (const BrickPile& p : pipe.piles()) ((p.center - arena.pile_center(p.colour)).norm() < 0.5 ? piles_true : piles_false) += 1;
    if (r.ransac == PatternRansacStatus::ok) {
      ++ransac;
      const Pose2d T = r.pattern_ransac.T_map_pattern, G = arena.T_map_pattern();
      worst_pos = std::max(worst_pos, std::hypot(T.x - G.x, T.y - G.y));
      worst_deg = std::max(worst_deg, std::abs(rad_to_deg(wrap_angle(T.yaw - G.yaw))));
    }
  }
  INFO("segments tp " << tp << " fp " << fp << "; piles " << piles_true << " / " << piles_false << "; ransac " << ransac);
  CHECK(double(tp) / double(tp + fp) > 0.8);
  CHECK(piles_true >= 10);
  CHECK(piles_false == 0);
  CHECK(ransac >= 4);
  CHECK(worst_pos < 0.05);
  CHECK(worst_deg < 1.0);
  // The current estimate is the RANSAC one; the EM fit from the map agrees to a few decimetres.
  REQUIRE(pipe.pattern().source == PatternSource::ransac);
  const BrickFrameResult last = pipe.process(f.cloud.view(), arena.sensor_pose(26));
  REQUIRE(last.pattern_em.valid());
  const Pose2d E = last.pattern_em.T_map_pattern, G = arena.T_map_pattern();
  CHECK(std::hypot(E.x - G.x, E.y - G.y) < 0.3);
  CHECK(std::abs(wrap_angle(E.yaw - G.yaw)) < deg_to_rad(5.0));
  CHECK(pipe.map().size() > 5);
}

TEST_CASE("brick pipeline: the pile detector on the last frames' segments reports the piles in more frames",
          "[bricks][pipeline][history]") {
  // Frames 0 … 59 of seed 1 (the approach to the piles and along them): true / false pile
  // reports per frame with this frame's segments only and with the last 3 frames' segments.
  std::size_t reports_true[2] = {0, 0}, reports_false[2] = {0, 0};
  for (int variant = 0; variant < 2; ++variant) {
    sim::MbzircArena arena(small_arena(1));
    sim::LidarSimulator lidar(sim::LidarModel::vlp16());
    sim::LidarFrame<float> f;
    Rng rng(5);
    BrickPipelineParams pp = BrickPipelineParams::with_arena(-30, 30, -20, 20);
    pp.pile_history_frames = variant == 0 ? 1 : 3;
    BrickPipeline<float> pipe(pp);
    for (std::size_t k = 0; k < 60; ++k) {
      arena.set_frame(k);
      lidar.simulate(arena.scene(), arena.sensor_pose(k), rng, f);
      REQUIRE(pipe.process(f.cloud.view(), arena.sensor_pose(k)).ok());
      for (const BrickPile& p : pipe.piles())
        ((p.center - arena.pile_center(p.colour)).norm() < 0.5 ? reports_true : reports_false)[variant] += 1;
    }
  }
  INFO("true / false pile reports: this frame " << reports_true[0] << " / " << reports_false[0] << ", last 3 frames "
                                                << reports_true[1] << " / " << reports_false[1]);
  CHECK(reports_true[0] >= 20);
  CHECK(double(reports_true[1]) > 1.15 * double(reports_true[0]));
  // Precision stays: a false report is a pile seen from one end, its centre 0.5–0.6 m off (the
  // count differs by compiler and FMA contraction, 0–2 here).
  CHECK(double(reports_false[1]) <= 0.02 * double(reports_true[1]));
  BrickPipelineParams bad;
  bad.pile_history_frames = 0;
  CHECK(validate(bad).message().find("pile_history_frames") != std::string::npos);
}

TEMPLATE_TEST_CASE("brick pipeline: the UAV wall's own pattern, side from the segment directions", "[bricks][pipeline][wall]",
                   float, double) {
  // Every second frame of 60 … 150 of seed 1: the path crosses the ridge and loops round the wall.
  sim::MbzircArena arena(small_arena(1));
  sim::LidarSimulator lidar(sim::LidarModel::vlp16());
  sim::LidarFrame<TestType> f;
  Rng rng(9);
  BrickPipeline<TestType> pipe(BrickPipelineParams::with_arena(-30, 30, -20, 20));
  BrickFrameResult r;
  std::size_t wall_segments = 0;
  for (std::size_t k = 60; k <= 150; k += 2) {
    arena.set_frame(k);
    lidar.simulate(arena.scene(), arena.sensor_pose(k), rng, f);
    r = pipe.process(f.cloud.view(), arena.sensor_pose(k));
    REQUIRE(r.ok());
    wall_segments += r.per_class[index_of(BrickClass::wall)];
  }
  REQUIRE(wall_segments > 25);
  REQUIRE(r.wall.valid());
  const Pose2d E = r.wall.T_map_pattern, W = arena.T_map_wall();
  INFO("wall estimate " << E.x << " " << E.y << " " << E.yaw << " truth " << W.x << " " << W.y << " " << W.yaw << "; votes "
                        << r.wall_votes_for << " / " << r.wall_votes_against);
  CHECK(std::hypot(E.x - W.x, E.y - W.y) < 0.1);
  CHECK(std::abs(wrap_angle(E.yaw - W.yaw)) < deg_to_rad(2.0));  // a W turned by π would be 180° off
  CHECK(r.wall_votes_for > 10 * std::max<std::uint32_t>(1, r.wall_votes_against));
  CHECK(r.wall.confidence >= 0.75);
  // Off: no wall estimate.
  BrickPipelineParams off = BrickPipelineParams::with_arena(-30, 30, -20, 20);
  off.run_wall_fit = false;
  BrickPipeline<TestType> pipe_off(off);
  CHECK_FALSE(pipe_off.process(f.cloud.view(), arena.sensor_pose(150)).wall.valid());
}

TEST_CASE("brick pipeline: the people and the partly hidden wall are dropped by the clearance and bulge tests",
          "[bricks][pipeline]") {
  sim::MbzircArena arena(small_arena(1));
  sim::LidarSimulator lidar(sim::LidarModel::vlp16());
  sim::LidarFrame<float> f;
  Rng rng(3);
  BrickPipelineParams on = BrickPipelineParams::with_arena(-30, 30, -20, 20), off = on;
  off.clear_cell_m = 0.0;
  off.max_bulge_m = 0.0;
  BrickPipeline<float> a(on), b(off);
  std::size_t fp_on = 0, fp_off = 0, rejected = 0;
  for (std::size_t k = 100; k < 140; k += 4) {  // round the wall, people about
    arena.set_frame(k);
    lidar.simulate(arena.scene(), arena.sensor_pose(k), rng, f);
    const BrickFrameResult ra = a.process(f.cloud.view(), arena.sensor_pose(k));
    b.process(f.cloud.view(), arena.sensor_pose(k));
    rejected += ra.rejected_clearance + ra.rejected_bulge;
    for (const BrickSegment& s : a.segments())
      fp_on += is_brick_colour(s.cls) && arena.truth(majority(f, a.line_points(a.line_segments()[s.segment]))).cls != s.cls;
    for (const BrickSegment& s : b.segments())
      fp_off += is_brick_colour(s.cls) && arena.truth(majority(f, b.line_points(b.line_segments()[s.segment]))).cls != s.cls;
  }
  INFO("false brick segments with the tests " << fp_on << ", without " << fp_off);
  CHECK(rejected > 0);
  CHECK(fp_off > 3 * fp_on + 10);
}

TEST_CASE("brick pipeline: empty, all-NaN, bad pose and bad parameters", "[bricks][pipeline]") {
  BrickPipeline<float> pipe;
  PointCloud<float> empty;
  BrickFrameResult r = pipe.process(empty.view(), Rigid3d::Identity());
  CHECK(r.status == BrickPipelineStatus::empty_input);
  CHECK_FALSE(r.pattern.valid());
  PointCloud<float> nan;
  const float q = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < 100; ++i) nan.push_back(q, q, q);
  r = pipe.process(nan.view(), Rigid3d::Identity());
  CHECK(r.status == BrickPipelineStatus::empty_input);
  CHECK(std::string(r.reason).size() > 0);
  Rigid3d bad = Rigid3d::Identity();
  bad.translation().x() = std::numeric_limits<double>::quiet_NaN();
  r = pipe.process(nan.view(), bad);
  CHECK(r.status == BrickPipelineStatus::invalid_pose);
  BrickPipelineParams p;
  p.segment_confidence = 0.0;
  CHECK_FALSE(validate(p).ok());
  CHECK(validate(p).message().find("segment_confidence") != std::string::npos);
  BrickPipeline<float> broken(p);
  r = broken.process(nan.view(), Rigid3d::Identity());
  CHECK(r.status == BrickPipelineStatus::invalid_params);
  p = BrickPipelineParams{};
  p.split.cluster_distance_m = -1.0;
  CHECK(validate(p).message().find("cluster_distance_m") != std::string::npos);
}

TEST_CASE("brick pipeline: a finite but absurd pose (1e20 m away) is a frame outside the arena", "[bricks][pipeline]") {
  // A real arena frame placed 1e20 m away: before the grid indices were saturated
  // (core/grid_index.hpp) the clearance cells converted 1e19 to int64 — undefined behaviour,
  // which CI's sanitizer stage aborts on. Outside the arena nothing may be reported.
  sim::MbzircArena arena(small_arena(1));
  sim::LidarFrame<float> f;
  arena_frame_20(arena, f);
  BrickPipeline<float> pipe(BrickPipelineParams::with_arena(-30, 30, -20, 20));
  REQUIRE(pipe.process(f.cloud.view(), arena.sensor_pose(20)).ok());
  REQUIRE_FALSE(pipe.segments().empty());  // (the frame itself shows bricks)
  BrickPipeline<float> far_pipe(BrickPipelineParams::with_arena(-30, 30, -20, 20));
  Rigid3d far = arena.sensor_pose(20);
  far.translation() += Eigen::Vector3d(1e20, -1e20, 0.0);
  const BrickFrameResult r = far_pipe.process(f.cloud.view(), far);
  REQUIRE(r.ok());
  CHECK(far_pipe.segments().empty());
  CHECK(far_pipe.piles().empty());
  CHECK(far_pipe.map().size() == 0);
}

TEST_CASE("brick pipeline: a frame of the same size allocates nothing after warm-up", "[bricks][pipeline][alloc]") {
  sim::MbzircArena arena(small_arena(1));
  sim::LidarFrame<float> f;
  arena_frame_20(arena, f);
  BrickPipeline<float> pipe(BrickPipelineParams::with_arena(-30, 30, -20, 20));
  const Rigid3d T = arena.sensor_pose(20);
  BrickFrameResult r;
  // Warm-up: the pile history fills for pile_history_frames frames, then its size repeats.
  for (std::uint32_t i = 0; i < pipe.params().pile_history_frames + 3; ++i) r = pipe.process(f.cloud.view(), T);
  REQUIRE(r.ok());
  REQUIRE(r.piles > 0);
  const std::size_t n = test::count_allocations([&] { r = pipe.process(f.cloud.view(), T); });
  CHECK(n == 0);
  CHECK(r.ok());
}
