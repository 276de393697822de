// Brick pipeline (bricks/pipeline.hpp) on simulated VLP-16 frames of the MBZIRC arena
// (sim/arena.hpp, seed 1, 40 frames along the path: piles, ridge, wall, people, ~16–21k points):
//  - BM_BrickPipeline/em:1 — the whole per-frame pipeline with the EM pattern fit over the map
//    (the thesis's 4.3 ms per frame on an i7-7700K); em:0 — without the pattern fit (the per-frame
//    part: ground, rings, lines, classes, map, piles, RANSAC);
//  - its stages: ground filter (local planes, and the thesis's fixed z), rings + split-and-merge;
//  - BM_EmPattern/N — the EM pattern fitter against the map size: N clusters (16 on the piles, the
//    rest clutter of random colours over the 60 m × 40 m arena), cold start (φ₀ = 0, φ + π restart
//    and 8 starts) and warm start (the previous estimate, as the pipeline runs it);
//  - BM_BrickPipelineColour/em:1 — the pipeline with the colour path (bricks/colour_segments.hpp)
//    on the same frames, each with its 320 × 240 arena camera image (sim/arena_camera.hpp): the
//    colour path's per-frame cost is its difference to BM_BrickPipeline/em:1;
//  - BM_ArenaCameraRender — sim::CameraRenderer, one 320 × 240 arena image (the simulator's cost).
#include <array>
#include <cstdint>
#include <vector>

#include <benchmark/benchmark.h>

#include "lidarloc/bricks/pipeline.hpp"
#include "lidarloc/sim/arena.hpp"
#include "lidarloc/sim/arena_camera.hpp"
#include "lidarloc/sim/camera_renderer.hpp"
#include "lidarloc/sim/lidar_simulator.hpp"

using namespace lidarloc;

namespace {

struct Frames {
  std::vector<PointCloudf> clouds;
  std::vector<Rigid3d> poses;
  std::vector<Image> images;  ///< the arena camera's image per frame (colour benchmarks)
};

const Frames& arena_frames() {
  static const Frames f = [] {
    Frames out;
    sim::ArenaParams p;
    p.seed = 1;
    p.frames = 200;
    sim::MbzircArena arena(p);
    sim::LidarSimulator lidar(sim::LidarModel::vlp16());
    Rng rng(11);
    sim::LidarFrame<float> frame;
    const std::vector<Rgb8> albedo = sim::arena_albedo(arena);
    sim::CameraRenderer renderer;
    Rng image_rng(12);
    const Rigid3d T_lidar_cam = sim::arena_T_cam_lidar().inverse();
    for (std::size_t k = 0; k < arena.frame_count(); k += 5) {
      arena.set_frame(k);
      lidar.simulate(arena.scene(), arena.sensor_pose(k), rng, frame);
      out.clouds.push_back(frame.cloud);
      out.poses.push_back(arena.sensor_pose(k));
      out.images.emplace_back();
      renderer.render(arena.scene(), Span<const Rgb8>(albedo.data(), albedo.size()), sim::arena_camera(),
                      arena.sensor_pose(k) * T_lidar_cam, {}, image_rng, out.images.back());
    }
    return out;
  }();
  return f;
}

void BM_BrickPipeline(benchmark::State& state) {
  const Frames& f = arena_frames();
  BrickPipelineParams p = BrickPipelineParams::with_arena(-30, 30, -20, 20);
  p.run_pattern_em = state.range(0) != 0;
  BrickPipeline<float> pipe(p);
  for (std::size_t k = 0; k < f.clouds.size(); ++k) pipe.process(f.clouds[k].view(), f.poses[k]);  // warm-up: the map
  std::size_t k = 0, points = 0;
  for (auto _ : state) {
    const BrickFrameResult r = pipe.process(f.clouds[k].view(), f.poses[k]);
    benchmark::DoNotOptimize(r.piles);
    points += r.points;
    k = (k + 1) % f.clouds.size();
  }
  state.counters["points_per_frame"] = double(points) / double(state.iterations());
  state.counters["map_objects"] = double(pipe.map().size());
}
BENCHMARK(BM_BrickPipeline)->ArgName("em")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_BrickPipelineColour(benchmark::State& state) {
  const Frames& f = arena_frames();
  BrickPipelineParams p = BrickPipelineParams::with_arena(-30, 30, -20, 20);
  p.run_pattern_em = state.range(0) != 0;
  BrickPipeline<float> pipe(p);
  pipe.set_camera(sim::arena_camera(), sim::arena_T_cam_lidar());
  for (std::size_t k = 0; k < f.clouds.size(); ++k) pipe.process(f.clouds[k].view(), f.poses[k], &f.images[k]);  // warm-up
  std::size_t k = 0, coloured = 0;
  for (auto _ : state) {
    const BrickFrameResult r = pipe.process(f.clouds[k].view(), f.poses[k], &f.images[k]);
    benchmark::DoNotOptimize(r.piles);
    coloured += r.coloured_points;
    k = (k + 1) % f.clouds.size();
  }
  state.counters["coloured_points"] = benchmark::Counter(double(coloured), benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_BrickPipelineColour)->ArgName("em")->Arg(1)->Unit(benchmark::kMillisecond);

void BM_ArenaCameraRender(benchmark::State& state) {
  sim::ArenaParams ap;
  ap.seed = 1;
  sim::MbzircArena arena(ap);
  arena.set_frame(40);
  const std::vector<Rgb8> albedo = sim::arena_albedo(arena);
  sim::CameraRenderer renderer;
  Rng rng(3);
  Image image;
  const Rigid3d T = arena.sensor_pose(40) * sim::arena_T_cam_lidar().inverse();
  for (auto _ : state) {
    renderer.render(arena.scene(), Span<const Rgb8>(albedo.data(), albedo.size()), sim::arena_camera(), T, {}, rng, image);
    benchmark::DoNotOptimize(image.samples.data());
  }
}
BENCHMARK(BM_ArenaCameraRender)->Unit(benchmark::kMillisecond);

void BM_GroundFilter(benchmark::State& state) {
  const Frames& f = arena_frames();
  GroundFilterParams p;
  p.method = state.range(0) ? GroundMethod::local_planes : GroundMethod::fixed_z;
  GroundFilter<float> g;
  std::size_t k = 0;
  for (auto _ : state) {
    g.set_params(p);
    const GroundFilterResult r = g.apply(f.clouds[k].view());
    benchmark::DoNotOptimize(r.ground_points);
    k = (k + 1) % f.clouds.size();
  }
}
BENCHMARK(BM_GroundFilter)->ArgName("local_planes")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_RingsAndLines(benchmark::State& state) {
  const Frames& f = arena_frames();
  // Non-ground points of every frame, once.
  std::vector<std::vector<std::uint32_t>> keep(f.clouds.size());
  GroundFilter<float> g;
  for (std::size_t k = 0; k < f.clouds.size(); ++k) {
    g.set_params(GroundFilterParams{});
    g.apply(f.clouds[k].view());
    for (std::uint32_t i = 0; i < f.clouds[k].size(); ++i)
      if (!g.is_ground(i)) keep[k].push_back(i);
  }
  RingSplitter<float> rings;
  SplitMerge<float> lines;
  const SplitMergeParams sp = brick_split_defaults();
  std::size_t k = 0;
  for (auto _ : state) {
    rings.set_params(RingSplitParams{});
    rings.split(f.clouds[k].view(), IndexSpan(keep[k].data(), keep[k].size()));
    lines.set_params(sp);
    const SplitMergeResult r = lines.segment_rings(f.clouds[k].view(), rings);
    benchmark::DoNotOptimize(r.segments);
    k = (k + 1) % f.clouds.size();
  }
}
BENCHMARK(BM_RingsAndLines)->Unit(benchmark::kMillisecond);

void BM_EmPattern(benchmark::State& state) {
  const std::size_t n = std::size_t(state.range(0));
  const bool warm = state.range(1) != 0;
  const BrickPatternModel model = BrickPatternModel::mbzirc2020();
  const Pose2d T(-18.0, 4.0, 0.7);
  Rng rng(5);
  std::vector<Eigen::Vector2d> xy;
  std::vector<std::uint32_t> type;
  std::vector<double> w;
  for (std::size_t i = 0; i < n; ++i) {
    if (i < 16) {  // four clusters per pile along it
      const std::size_t c = i % 4;
      // Named draws in a fixed order (argument order is unspecified; this is g++'s).
      const double across = rng.uniform(-0.2, 0.2), along = rng.uniform(-0.5, 0.5);
      xy.push_back(T * Eigen::Vector2d(model.pile_offsets_m[c] + along, across));
      type.push_back(std::uint32_t(c));
      w.push_back(rng.uniform(0.5, 3.0));
    } else {
      const double y = rng.uniform(-20, 20), x = rng.uniform(-30, 30);
      xy.emplace_back(x, y);
      type.push_back(rng.uniform_index(4));
      w.push_back(rng.uniform(0.1, 0.5));
    }
  }
  std::array<PatternComponent, 4> comps;
  for (std::size_t c = 0; c < 4; ++c) comps[c] = PatternComponent{std::uint32_t(c), model.pile_offsets_m[c]};
  EmPatternFitter<double> fitter{EmPatternParams{}};
  const Eigen::Vector2d mu0 = T.translation() + Eigen::Vector2d(0.2, -0.1);
  const double phi0 = T.yaw + 0.05;
  std::uint32_t iterations = 0;
  for (auto _ : state) {
    const EmPatternResult<double> r =
        fitter.fit(Span<const Eigen::Vector2d>(xy.data(), xy.size()), Span<const std::uint32_t>(type.data(), type.size()),
                   Span<const double>(w.data(), w.size()), Span<const PatternComponent>(comps.data(), comps.size()),
                   warm ? &mu0 : nullptr, warm ? &phi0 : nullptr);
    benchmark::DoNotOptimize(r.mu);
    iterations = r.total_iterations;
  }
  state.counters["em_iterations"] = double(iterations);
}
BENCHMARK(BM_EmPattern)
    ->ArgNames({"map", "warm"})
    ->ArgsProduct({{16, 64, 256, 1024, 4096}, {0, 1}})
    ->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
