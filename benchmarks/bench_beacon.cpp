// The reflective-beacon pipeline (docs/design.md, "Performance targets"): the whole pipeline and each stage on simulated
// VLP-16 frames (≈ 28k points; beacon 1–6 m away, 15 % frames without one), close-range frames
// (thousands of stripe points) and 128-beam frames (≈ 260k points); two detectors on two threads
// ("the 3 ms budget on 2 cores"). Per-frame wall times are collected so the counters report the
// median and the 95th percentile (us), not only the mean. The `_u8` rows run the SAME frames
// converted to Vlp16Frame (the reflectivity as one byte, what a VLP-16 sends; lossless: the
// simulator quantises intensities to integers), so their counters equal the float rows'.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>

#include <benchmark/benchmark.h>

#include "beacon_bench_data.hpp"
#include "lidarloc/beacon/detector.hpp"
#include "lidarloc/filters/intensity_filter.hpp"
#include "lidarloc/io/vlp16_frame.hpp"

using namespace lidarloc;
using namespace lidarloc::bench;

namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// The frames in the uint8-reflectivity layout (converted once; the conversion is lossless).
std::vector<Vlp16Frame> to_u8(const std::vector<TruthFrame>& frames) {
  std::vector<Vlp16Frame> out(frames.size());
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const Status s = out[k].assign(frames[k].cloud.view());
    if (!s.ok()) {  // (simulated intensities are integers: a failure here is a broken benchmark)
      std::fprintf(stderr, "bench_beacon: frame %zu has no uint8 layout: %s\n", k, s.message().c_str());
      std::abort();
    }
  }
  return out;
}
const std::vector<Vlp16Frame>& vlp16_frames_u8() {
  static const std::vector<Vlp16Frame> f = to_u8(vlp16_frames());
  return f;
}
const std::vector<Vlp16Frame>& close_frames_u8() {
  static const std::vector<Vlp16Frame> f = to_u8(close_frames());
  return f;
}
const std::vector<Vlp16Frame>& frames_128_u8() {
  static const std::vector<Vlp16Frame> f = to_u8(frames_128());
  return f;
}
const PointCloudf& frame_data(const TruthFrame& f) { return f.cloud; }
const Vlp16Frame& frame_data(const Vlp16Frame& f) { return f; }

template <typename Frame>
void pipeline(benchmark::State& state, const std::vector<Frame>& frames) {
  BeaconDetector det;
  // The data counters come from the warm-up pass over every frame once, so they do not depend
  // on the iteration count (a float row and its `_u8` row report the same figures).
  std::size_t found = 0, points = 0;
  for (const auto& f : frames) {
    const BeaconDetection d = det.detect(frame_data(f).view());
    found += d.found() ? 1 : 0;
    points += frame_data(f).size();
  }
  std::vector<double> us;
  us.reserve(1 << 16);
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& f = frame_data(frames[k++ % frames.size()]);
    const double t0 = now_s();
    const BeaconDetection d = det.detect(f.view());
    const double t1 = now_s();
    benchmark::DoNotOptimize(d.pose);
    if (us.size() < us.capacity()) us.push_back((t1 - t0) * 1e6);
  }
  state.counters["median_us"] = percentile(us, 0.5);
  state.counters["p95_us"] = percentile(us, 0.95);
  state.counters["found_ratio"] = double(found) / double(frames.size());
  state.counters["points"] = double(points) / double(frames.size());
}

void BM_BeaconPipeline_VLP16(benchmark::State& state) { pipeline(state, vlp16_frames()); }
void BM_BeaconPipeline_VLP16_u8(benchmark::State& state) { pipeline(state, vlp16_frames_u8()); }
void BM_BeaconPipeline_CloseRange(benchmark::State& state) { pipeline(state, close_frames()); }
void BM_BeaconPipeline_CloseRange_u8(benchmark::State& state) { pipeline(state, close_frames_u8()); }
void BM_BeaconPipeline_128Beam(benchmark::State& state) { pipeline(state, frames_128()); }
void BM_BeaconPipeline_128Beam_u8(benchmark::State& state) { pipeline(state, frames_128_u8()); }

/// Stage times from the detector's own clock hook: the median per frame of each stage (us; a
/// median, not a mean, so a preempted frame on a shared machine does not count). `repeat` runs
/// every frame that many times in a row and counts only the repeats: against the cycled figure
/// (repeat = 1) that separates what a fresh frame costs in cache and branch-predictor misses
/// from the work itself (docs/algorithms/beacon.md, speed round 6).
template <typename Frame>
void stages(benchmark::State& state, const std::vector<Frame>& frames, int repeat) {
  BeaconDetectorParams p;
  p.clock = &now_s;
  BeaconDetector det(p);
  for (const auto& f : frames) benchmark::DoNotOptimize(det.detect(frame_data(f).view()));  // warm-up
  constexpr int kStages = 7;
  std::vector<double> us[kStages];
  for (auto& u : us) u.reserve(1 << 16);
  std::size_t it = 0;
  for (auto _ : state) {
    const std::size_t k = (it / std::size_t(repeat)) % frames.size();
    const bool counted = repeat == 1 || it % std::size_t(repeat) != 0;
    ++it;
    const BeaconDetection d = det.detect(frame_data(frames[k]).view());
    benchmark::DoNotOptimize(d.pose);
    if (!counted || us[0].size() == us[0].capacity()) continue;
    const BeaconStageTimes& t = d.times;
    const double v[kStages] = {t.filter_s, t.voxel_s, t.cluster_s, t.planes_s, t.pairs_s, t.pose_s, t.total_s};
    for (int s = 0; s < kStages; ++s) us[s].push_back(v[s] * 1e6);
  }
  const char* names[kStages] = {"filter_us", "voxel_us", "cluster_us", "planes_us", "pairs_us", "pose_us", "total_us"};
  for (int s = 0; s < kStages; ++s) state.counters[names[s]] = percentile(us[s], 0.5);
}
void BM_BeaconStages_VLP16(benchmark::State& state) { stages(state, vlp16_frames(), 1); }
void BM_BeaconStages_VLP16_u8(benchmark::State& state) { stages(state, vlp16_frames_u8(), 1); }
void BM_BeaconStages_VLP16_Repeated(benchmark::State& state) { stages(state, vlp16_frames(), 8); }
void BM_BeaconStages_VLP16_Repeated_u8(benchmark::State& state) { stages(state, vlp16_frames_u8(), 8); }

/// The intensity filter alone over a full frame: the part every frame pays.
template <typename Frame>
void filter_only(benchmark::State& state, const std::vector<Frame>& frames) {
  std::vector<std::uint32_t> kept;
  IntensityFilterParams p;
  std::size_t n_kept = 0;  // over one pass of the frames, as in pipeline()
  for (const auto& f : frames) {
    intensity_filter(frame_data(f).view(), p, kept);
    n_kept += kept.size();
  }
  std::size_t k = 0;
  for (auto _ : state) {
    intensity_filter(frame_data(frames[k++ % frames.size()]).view(), p, kept);
    benchmark::DoNotOptimize(kept.data());
  }
  state.counters["kept"] = double(n_kept) / double(frames.size());
}
void BM_BeaconIntensityFilter_VLP16(benchmark::State& state) { filter_only(state, vlp16_frames()); }
void BM_BeaconIntensityFilter_VLP16_u8(benchmark::State& state) { filter_only(state, vlp16_frames_u8()); }

/// Two streams on two cores, one detector each: frames per second for the pair.
void BM_BeaconTwoThreads_VLP16(benchmark::State& state) {
  const auto& frames = vlp16_frames();
  const int per_thread = 2000;
  for (auto _ : state) {
    auto work = [&](int offset) {
      BeaconDetector det;
      for (int i = 0; i < per_thread; ++i)
        benchmark::DoNotOptimize(det.detect(frames[std::size_t(i + offset) % frames.size()].cloud.view()));
    };
    std::thread a(work, 0), b(work, 17);
    a.join();
    b.join();
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(double(2 * per_thread), benchmark::Counter::kIsIterationInvariantRate);
}

}  // namespace

BENCHMARK(BM_BeaconPipeline_VLP16)->MinTime(1.0);
BENCHMARK(BM_BeaconPipeline_VLP16_u8)->MinTime(1.0);
BENCHMARK(BM_BeaconPipeline_CloseRange)->MinTime(1.0);
BENCHMARK(BM_BeaconPipeline_CloseRange_u8)->MinTime(1.0);
BENCHMARK(BM_BeaconPipeline_128Beam)->MinTime(1.0);
BENCHMARK(BM_BeaconPipeline_128Beam_u8)->MinTime(1.0);
BENCHMARK(BM_BeaconStages_VLP16)->MinTime(0.5);
BENCHMARK(BM_BeaconStages_VLP16_u8)->MinTime(0.5);
BENCHMARK(BM_BeaconStages_VLP16_Repeated)->MinTime(0.5);
BENCHMARK(BM_BeaconStages_VLP16_Repeated_u8)->MinTime(0.5);
BENCHMARK(BM_BeaconIntensityFilter_VLP16)->MinTime(0.5);
BENCHMARK(BM_BeaconIntensityFilter_VLP16_u8)->MinTime(0.5);
BENCHMARK(BM_BeaconTwoThreads_VLP16)->UseRealTime()->Iterations(3);
BENCHMARK_MAIN();
