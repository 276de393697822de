// Benchmarks of lidarloc/search and lidarloc/segmentation at the reflective beacon's distances
// (leaf ≈ 0.017 m, cluster distance l = max(h, w) ≈ 0.42 m): search build and queries per
// backend, Euclidean clustering per backend on clouds of a few hundred to a few thousand points
// (voxelised stripe patches plus clutter), and the first three pipeline stages on VLP-16 frames.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <vector>

#include <benchmark/benchmark.h>

#include "lidarloc/filters.hpp"
#include "lidarloc/search.hpp"
#include "lidarloc/segmentation.hpp"
#include "seg_bench_data.hpp"

using namespace lidarloc;

namespace {
constexpr double kTolerance = 0.419;  // l = max(h, w), eq. (4), 6 m VLP-16 design
constexpr float kIntensityDiff = 60.f;

/// Clustering inputs: 0 → 1 beacon + 150 clutter (~650 points), 1 → 2 beacons + 500 clutter
/// (~1.5k), 2 → 2 close beacons with 2× stripes + 1000 clutter (~5k).
const PointCloudf& cloud(int which) {
  static const PointCloudf c0 = bench::make_beacon_cloud(1, 1.0, 150);
  static const PointCloudf c1 = bench::make_beacon_cloud(2, 1.0, 500);
  static const PointCloudf c2 = bench::make_beacon_cloud(2, 2.0, 1000);
  return which == 0 ? c0 : which == 1 ? c1 : c2;
}

EuclideanClusterParams beacon_cluster_params() {
  EuclideanClusterParams p;
  p.cluster_tolerance_m = kTolerance;
  p.max_intensity_diff = kIntensityDiff;
  p.min_cluster_size = 3;
  p.max_cluster_size = 1000;
  return p;
}

template <typename Clusterer>
void run_clustering(benchmark::State& st) {
  const PointCloudf& c = cloud(int(st.range(0)));
  Clusterer ec(beacon_cluster_params());
  const PointView v = c.view();
  EuclideanClusterResult r;
  for (auto _ : st) {
    r = ec.extract(v);
    benchmark::DoNotOptimize(ec.clusters().indices.data());
  }
  st.counters["points"] = double(c.size());
  st.counters["clusters"] = double(r.cluster_count);
  st.counters["rejected"] = double(r.rejected_small_count + r.rejected_large_count);
}
}  // namespace

// ---- clustering -----------------------------------------------------------------------------

static void BM_Cluster_Grid(benchmark::State& st) { run_clustering<EuclideanCluster<float>>(st); }
BENCHMARK(BM_Cluster_Grid)->Arg(0)->Arg(1)->Arg(2);

static void BM_Cluster_KdTree(benchmark::State& st) { run_clustering<EuclideanCluster<float, KdTreeSearch<float>>>(st); }
BENCHMARK(BM_Cluster_KdTree)->Arg(0)->Arg(1)->Arg(2);

static void BM_Cluster_BruteForce(benchmark::State& st) {
  run_clustering<EuclideanCluster<float, BruteForceSearch<float>>>(st);
}
BENCHMARK(BM_Cluster_BruteForce)->Arg(0)->Arg(1);

// ---- search: build, radius queries at l, k-NN -------------------------------------------------

template <typename Backend>
static void BM_Search_Build(benchmark::State& st) {
  const PointView v = cloud(int(st.range(0))).view();
  Backend b;
  if constexpr (std::is_same_v<Backend, UniformGridSearch<float>>) b.set_params(UniformGridSearchParams{kTolerance, 2.0});
  for (auto _ : st) {
    b.build(v);
    benchmark::ClobberMemory();
  }
  st.counters["points"] = double(v.size());
}
BENCHMARK_TEMPLATE(BM_Search_Build, UniformGridSearch<float>)->Arg(0)->Arg(1)->Arg(2);
BENCHMARK_TEMPLATE(BM_Search_Build, KdTreeSearch<float>)->Arg(0)->Arg(1)->Arg(2);

/// One radius query at l around every point (what PCL's clustering issues).
template <typename Backend>
static void BM_Search_RadiusAll(benchmark::State& st) {
  const PointCloudf& c = cloud(int(st.range(0)));
  Backend b;
  if constexpr (std::is_same_v<Backend, UniformGridSearch<float>>) b.set_params(UniformGridSearchParams{kTolerance, 2.0});
  b.build(c.view());
  std::vector<std::uint32_t> out;
  std::size_t found = 0;
  for (auto _ : st) {
    for (std::size_t i = 0; i < c.size(); ++i) found += b.radius_search(c.point(i), float(kTolerance), out);
    benchmark::DoNotOptimize(found);
  }
  st.counters["queries"] = double(c.size());
  st.counters["ns_per_query"] =
      benchmark::Counter(double(c.size()), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK_TEMPLATE(BM_Search_RadiusAll, UniformGridSearch<float>)->Arg(0)->Arg(2);
BENCHMARK_TEMPLATE(BM_Search_RadiusAll, KdTreeSearch<float>)->Arg(0)->Arg(2);

template <typename Backend>
static void BM_Search_Knn8(benchmark::State& st) {
  const PointCloudf& c = cloud(int(st.range(0)));
  Backend b;
  // Grid cells sized near the 8th-neighbour distance of the stripes (0.017 m lattice).
  if constexpr (std::is_same_v<Backend, UniformGridSearch<float>>) b.set_params(UniformGridSearchParams{0.02, 2.0});
  b.build(c.view());
  std::uint32_t idx[8];
  float d2[8];
  std::size_t found = 0;
  for (auto _ : st) {
    for (std::size_t i = 0; i < c.size(); ++i) found += b.knn_search(c.point(i), 8, idx, d2);
    benchmark::DoNotOptimize(found);
  }
  st.counters["ns_per_query"] =
      benchmark::Counter(double(c.size()), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK_TEMPLATE(BM_Search_Knn8, UniformGridSearch<float>)->Arg(0)->Arg(2);
BENCHMARK_TEMPLATE(BM_Search_Knn8, KdTreeSearch<float>)->Arg(0)->Arg(2);

// ---- the first three beacon-pipeline stages on a VLP-16 frame ----------------------------------

/// intensity filter → voxel grid (0.017 m) → clustering (l, i_d), per frame; reports the median
/// and 95th percentile of the per-frame times as counters (µs).
template <typename Clusterer>
static void BM_Stages123_Vlp16(benchmark::State& st) {
  static const auto near = bench::make_vlp16_frame(1.5, 6, 1);
  static const auto far = bench::make_vlp16_frame(6.0, 6, 2);
  const auto& pts = st.range(0) <= 150 ? near : far;
  const PointView v = make_point_view(pts);
  IntensityFilter reflective;
  VoxelGridParams vp;
  vp.leaf_size_m = 0.017;
  VoxelGrid vg(vp);
  Clusterer ec(beacon_cluster_params());
  std::vector<double> times;
  times.reserve(1 << 20);
  for (auto _ : st) {
    const auto t0 = std::chrono::steady_clock::now();
    reflective.apply(v);
    vg.apply(v, reflective.indices());
    ec.extract(vg.cloud().view());
    benchmark::DoNotOptimize(ec.clusters().indices.data());
    times.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(times.begin(), times.end());
  st.counters["median_us"] = times[times.size() / 2];
  st.counters["p95_us"] = times[std::min(times.size() - 1, times.size() * 95 / 100)];
  st.counters["kept"] = double(reflective.indices().size());
  st.counters["voxels"] = double(vg.size());
  st.counters["clusters"] = double(ec.clusters().size());
}
BENCHMARK_TEMPLATE(BM_Stages123_Vlp16, EuclideanCluster<float>)->Arg(150)->Arg(600);
BENCHMARK_TEMPLATE(BM_Stages123_Vlp16, EuclideanCluster<float, KdTreeSearch<float>>)->Arg(150)->Arg(600);

BENCHMARK_MAIN();
