// Benchmarks of lidarloc/filters: the intensity filter over a VLP-16-sized frame (the first stage
// of the beacon pipeline, docs/design.md, "Performance targets"), the other point filters, and the voxel grid on ~2k and
// ~20k points — with the sort-based voxel grid we measured against (kept here for the record).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <benchmark/benchmark.h>

#include "lidarloc/filters.hpp"
#include "seg_bench_data.hpp"

using namespace lidarloc;

namespace {
const std::vector<bench::VelodynePoint>& frame(int beacon_cm) {
  static const auto near = bench::make_vlp16_frame(1.5);
  static const auto far = bench::make_vlp16_frame(6.0);
  return beacon_cm <= 150 ? near : far;
}

/// The frame as structure of arrays (a parsed PCD / PointCloud).
const PointCloudf& frame_soa() {
  static const PointCloudf c = [] {
    PointCloudf out;
    out.has_intensity = true;
    for (const auto& p : frame(150)) out.push_back(p.x, p.y, p.z, p.intensity);
    return out;
  }();
  return c;
}

/// Intensity-filtered points before downsampling: dense stripes (0.9 cm spacing: close range)
/// plus clutter. ~2k and ~20k points.
const PointCloudf& raw_bright(std::size_t n) {
  static const PointCloudf small = bench::make_beacon_cloud(1, 1.0, 300, 0.009);
  static const PointCloudf large = bench::make_beacon_cloud(9, 1.0, 3000, 0.009);
  return n <= 2000 ? small : large;
}
}  // namespace

// ---- intensity filter -----------------------------------------------------------------------

static void BM_IntensityFilter_Vlp16(benchmark::State& st) {
  const auto& pts = frame(int(st.range(0)));
  const PointView v = make_point_view(pts);
  IntensityFilterParams p;  // ≥ 101, drop non-finite
  std::vector<std::uint32_t> out;
  for (auto _ : st) {
    intensity_filter(v, p, out);
    benchmark::DoNotOptimize(out.data());
  }
  st.counters["points"] = double(pts.size());
  st.counters["kept"] = double(out.size());
  st.counters["ns_per_point"] = benchmark::Counter(double(pts.size()), benchmark::Counter::kIsIterationInvariantRate |
                                                                            benchmark::Counter::kInvert) ;
  st.SetLabel("32-byte PointXYZIRT, float intensity; beacon at " + std::to_string(st.range(0)) + " cm");
}
BENCHMARK(BM_IntensityFilter_Vlp16)->Arg(150)->Arg(600);

static void BM_IntensityFilter_Vlp16_SoA(benchmark::State& st) {
  const PointView v = frame_soa().view();
  IntensityFilterParams p;
  std::vector<std::uint32_t> out;
  for (auto _ : st) {
    intensity_filter(v, p, out);
    benchmark::DoNotOptimize(out.data());
  }
  st.counters["kept"] = double(out.size());
  st.SetLabel("structure of arrays (PointCloudf)");
}
BENCHMARK(BM_IntensityFilter_Vlp16_SoA);

static void BM_IntensityFilter_HalfKept(benchmark::State& st) {
  const PointView v = make_point_view(frame(150));
  IntensityFilterParams p;
  p.min_intensity = 30;  // about half the diffuse returns pass: the worst case for a branchy filter
  std::vector<std::uint32_t> out;
  for (auto _ : st) {
    intensity_filter(v, p, out);
    benchmark::DoNotOptimize(out.data());
  }
  st.counters["kept"] = double(out.size());
}
BENCHMARK(BM_IntensityFilter_HalfKept);

static void BM_IntensityFilter_ToCloud(benchmark::State& st) {
  const PointView v = make_point_view(frame(150));
  IntensityFilterParams p;
  PointCloudf out;
  for (auto _ : st) {
    intensity_filter(v, p, out);
    benchmark::DoNotOptimize(out.x.data());
  }
  st.counters["kept"] = double(out.size());
}
BENCHMARK(BM_IntensityFilter_ToCloud);

// The plain branchy loop the filter replaces, for comparison.
static void BM_IntensityFilter_NaiveLoop(benchmark::State& st) {
  const auto& pts = frame(150);
  std::vector<std::uint32_t> out;
  out.reserve(pts.size());
  for (auto _ : st) {
    out.clear();
    for (std::size_t i = 0; i < pts.size(); ++i)
      if (pts[i].intensity >= 101.f) out.push_back(std::uint32_t(i));
    benchmark::DoNotOptimize(out.data());
  }
  st.counters["kept"] = double(out.size());
}
BENCHMARK(BM_IntensityFilter_NaiveLoop);

// ---- other point filters --------------------------------------------------------------------

static void BM_RemoveNonFinite_Vlp16(benchmark::State& st) {
  const PointView v = make_point_view(frame(150));
  std::vector<std::uint32_t> out;
  for (auto _ : st) {
    remove_non_finite(v, out);
    benchmark::DoNotOptimize(out.data());
  }
  st.counters["kept"] = double(out.size());
}
BENCHMARK(BM_RemoveNonFinite_Vlp16);

static void BM_RangeFilter_Vlp16(benchmark::State& st) {
  const PointView v = make_point_view(frame(150));
  RangeFilterParams p;
  p.min_range_m = 0.5;
  p.max_range_m = 8.0;
  std::vector<std::uint32_t> out;
  for (auto _ : st) {
    range_filter(v, p, out);
    benchmark::DoNotOptimize(out.data());
  }
  st.counters["kept"] = double(out.size());
}
BENCHMARK(BM_RangeFilter_Vlp16);

static void BM_BoxFilter_Vlp16(benchmark::State& st) {
  const PointView v = make_point_view(frame(150));
  BoxFilterParams p;
  p.min_m = Eigen::Vector3d(-0.5, -0.4, -1.0);  // cut out the robot body
  p.max_m = Eigen::Vector3d(0.5, 0.4, 0.5);
  p.keep_inside = false;
  std::vector<std::uint32_t> out;
  for (auto _ : st) {
    box_filter(v, p, out);
    benchmark::DoNotOptimize(out.data());
  }
  st.counters["kept"] = double(out.size());
}
BENCHMARK(BM_BoxFilter_Vlp16);

// ---- voxel grid -------------------------------------------------------------------------------

static void BM_VoxelGrid(benchmark::State& st) {
  const PointCloudf& c = raw_bright(std::size_t(st.range(0)));
  VoxelGridParams p;
  p.leaf_size_m = 0.017;  // 0.1·min(h, w) of the 6 m VLP-16 beacon
  p.keep_source_indices = st.range(1) != 0;
  VoxelGrid<float> vg(p);
  const PointView v = c.view();
  VoxelGridResult r;
  for (auto _ : st) {
    r = vg.downsample(v);
    benchmark::DoNotOptimize(vg.cloud().x.data());
  }
  st.counters["points"] = double(c.size());
  st.counters["voxels"] = double(r.voxel_count);
  st.counters["ns_per_point"] =
      benchmark::Counter(double(c.size()), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  st.SetLabel(p.keep_source_indices ? "with source indices" : "centroids + counts");
}
BENCHMARK(BM_VoxelGrid)->Args({2000, 0})->Args({20000, 0})->Args({2000, 1})->Args({20000, 1});

// The intensity-filtered VLP-16 frame (indices into the frame) → voxel grid: the pipeline's step 2.
static void BM_VoxelGrid_AfterIntensityFilter(benchmark::State& st) {
  const auto& pts = frame(int(st.range(0)));
  const PointView v = make_point_view(pts);
  std::vector<std::uint32_t> kept;
  intensity_filter(v, IntensityFilterParams{}, kept);
  VoxelGridParams p;
  p.leaf_size_m = 0.017;
  VoxelGrid<float> vg(p);
  for (auto _ : st) {
    vg.downsample(v, kept);
    benchmark::DoNotOptimize(vg.cloud().x.data());
  }
  st.counters["points"] = double(kept.size());
  st.counters["voxels"] = double(vg.size());
}
BENCHMARK(BM_VoxelGrid_AfterIntensityFilter)->Arg(150)->Arg(600);

namespace {
/// The sort-based alternative, measured for the design decision (docs/algorithms/filters.md):
/// keys packed relative to the bounding box, LSD radix sort (11-bit digits, only the bits in
/// use), run-length centroids. Output in key order. Only the sensor-frame fast path.
struct SortVoxelGrid {
  std::vector<std::uint64_t> key, key2;
  std::vector<std::uint32_t> idx, idx2, hist;
  PointCloudf out;
  std::vector<std::uint32_t> counts;

  void run(const PointCloudf& c, double leaf) {
    const std::size_t n = c.size();
    const double inv = 1.0 / leaf;
    float lo[3] = {c.x[0], c.y[0], c.z[0]}, hi[3] = {lo[0], lo[1], lo[2]};
    for (std::size_t i = 0; i < n; ++i) {
      lo[0] = std::min(lo[0], c.x[i]), hi[0] = std::max(hi[0], c.x[i]);
      lo[1] = std::min(lo[1], c.y[i]), hi[1] = std::max(hi[1], c.y[i]);
      lo[2] = std::min(lo[2], c.z[i]), hi[2] = std::max(hi[2], c.z[i]);
    }
    std::int64_t q0[3];
    unsigned bits[3];
    for (int a = 0; a < 3; ++a) {
      q0[a] = std::int64_t(std::floor(lo[a] * inv));
      const std::int64_t span = std::int64_t(std::floor(hi[a] * inv)) - q0[a] + 1;
      bits[a] = 0;
      while ((std::int64_t(1) << bits[a]) < span) ++bits[a];
    }
    key.resize(n), key2.resize(n), idx.resize(n), idx2.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const auto ix = std::uint64_t(std::int64_t(std::floor(c.x[i] * inv)) - q0[0]);
      const auto iy = std::uint64_t(std::int64_t(std::floor(c.y[i] * inv)) - q0[1]);
      const auto iz = std::uint64_t(std::int64_t(std::floor(c.z[i] * inv)) - q0[2]);
      key[i] = (ix << (bits[1] + bits[2])) | (iy << bits[2]) | iz;
      idx[i] = std::uint32_t(i);
    }
    hist.resize(2048);
    for (unsigned sh = 0; sh < bits[0] + bits[1] + bits[2]; sh += 11) {
      std::fill(hist.begin(), hist.end(), 0u);
      for (std::size_t i = 0; i < n; ++i) ++hist[(key[i] >> sh) & 2047];
      std::uint32_t s = 0;
      for (auto& h : hist) {
        const std::uint32_t t = h;
        h = s;
        s += t;
      }
      for (std::size_t i = 0; i < n; ++i) {
        const std::uint32_t d = hist[(key[i] >> sh) & 2047]++;
        key2[d] = key[i];
        idx2[d] = idx[i];
      }
      key.swap(key2);
      idx.swap(idx2);
    }
    out.clear();
    out.has_intensity = true;
    counts.clear();
    for (std::size_t i = 0; i < n;) {
      std::size_t j = i;
      double sx = 0, sy = 0, sz = 0, si = 0;
      for (; j < n && key[j] == key[i]; ++j) {
        const std::uint32_t k = idx[j];
        sx += c.x[k], sy += c.y[k], sz += c.z[k], si += c.intensity[k];
      }
      const double w = 1.0 / double(j - i);
      out.push_back(float(sx * w), float(sy * w), float(sz * w), float(si * w));
      counts.push_back(std::uint32_t(j - i));
      i = j;
    }
  }
};
}  // namespace

static void BM_VoxelGrid_SortBasedReference(benchmark::State& st) {
  const PointCloudf& c = raw_bright(std::size_t(st.range(0)));
  SortVoxelGrid s;
  for (auto _ : st) {
    s.run(c, 0.017);
    benchmark::DoNotOptimize(s.out.x.data());
  }
  st.counters["points"] = double(c.size());
  st.counters["voxels"] = double(s.out.size());
}
BENCHMARK(BM_VoxelGrid_SortBasedReference)->Arg(2000)->Arg(20000);

BENCHMARK_MAIN();
