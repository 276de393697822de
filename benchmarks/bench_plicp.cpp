// PLICP per scan pair (180, 360, 1081 beams) in a simulated room with 1 cm range noise; the
// correspondence search (Censi's jump tables vs brute force vs a nanoflann k-d tree); and the
// whole Intel Research Lab log through ScanOdometry (when the dataset is present).
//
//   build/bin/bench_plicp --benchmark_format=json
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/io/carmen.hpp"
#include "lidarloc/scan2d/plicp.hpp"
#include "lidarloc/scan2d/scan_odometry.hpp"
#include "lidarloc/sim/scan_simulator_2d.hpp"
#if defined(__cpp_exceptions) && __has_include(<nanoflann.hpp>)
#include "lidarloc/search/kdtree_search.hpp"
#define LIDARLOC_BENCH_KDTREE 1
#endif

using namespace lidarloc;

namespace {
// A pose with x in [x0, x1), y in [y0, y1), yaw in [−yaw_max, yaw_max): drawn yaw, y, x — the
// order g++ evaluated the former one-expression form in, so every pair keeps its data.
Pose2d random_pose(Rng& rng, double x0, double x1, double y0, double y1, double yaw_max) {
  const double yaw = rng.uniform(-yaw_max, yaw_max), y = rng.uniform(y0, y1), x = rng.uniform(x0, x1);
  return Pose2d(x, y, yaw);
}
}  // namespace

namespace {

std::string data_dir() {
  if (const char* env = std::getenv("LIDARLOC_DATA_DIR")) return env;
  // benchmarks/ → project root → ../shared/data (CMake passes sources by absolute path).
  return (std::filesystem::path(__FILE__).parent_path().parent_path().parent_path() / "shared" / "data").string();
}

ScanSimulator2DParams beams(int n) {
  ScanSimulator2DParams p;
  p.beam_count = n;
  const double fov = n == 1081 ? deg_to_rad(270.0) : pi_v<double>;  // 1081: a 270° SICK/Hokuyo
  p.angle_min_rad = -fov / 2;
  p.angle_increment_rad = fov / (n - 1);
  p.range_noise_sigma_m = 0.01;
  return p;
}

struct Pairs {
  std::vector<LaserScan> ref, sens;
  std::vector<Pose2d> truth;
};

// 16 pairs at random places of the room, motions up to 0.15 m / 6°, guess = identity.
const Pairs& pairs(int n) {
  static std::vector<std::pair<int, Pairs>> cache;
  for (auto& c : cache)
    if (c.first == n) return c.second;
  Pairs p;
  Rng rng(42);
  Scene2D room = Scene2D::room(10.0, 7.0);
  room.add_box(6.5, 1.0, 7.2, 1.5);
  for (int k = 0; k < 16; ++k) {
    // Named draws in a fixed order (a call's argument order is unspecified: g++ and clang++ would
    // build other data from one seed). The order is the one g++ used, so the figures stand.
    const Pose2d a = random_pose(rng, 2.0, 7.5, 1.5, 5.0, 3.1);
    const Pose2d mo = random_pose(rng, -0.15, 0.15, -0.1, 0.1, 0.1);
    p.ref.push_back(simulate_scan(room, a, beams(n), &rng));
    p.sens.push_back(simulate_scan(room, a * mo, beams(n), &rng));
    p.truth.push_back(mo);
  }
  cache.emplace_back(n, std::move(p));
  return cache.back().second;
}

void BM_Plicp(benchmark::State& state, IcpMetric metric, bool jump, bool dense = false) {
  const int n = int(state.range(0));
  const Pairs& P = pairs(n);
  PlicpParams params = dense ? PlicpParams::dense_scan() : PlicpParams();
  params.metric = metric;
  params.use_jump_tables = jump;
  if (metric == IcpMetric::point_to_point) params.max_iterations = 100;
  PlicpMatcher<double> m(params);
  // Prepared scans: the odometry keeps the keyframe's tables, so a pair costs one assign + match.
  std::vector<PolarScan<double>> ref(P.ref.size()), sens(P.sens.size());
  for (std::size_t k = 0; k < P.ref.size(); ++k) {
    ref[k].assign(P.ref[k]);
    sens[k].assign(P.sens[k]);
  }
  // Accuracy over the 16 pairs once, outside the timed loop: averaged over the timed matches it
  // would depend on how many iterations Google Benchmark chose (pair 12 alone is ≈ 56 mm off).
  double iters = 0, err = 0, ok = 0;
  for (std::size_t k = 0; k < P.ref.size(); ++k) {
    const auto r = m.match(ref[k], sens[k], Pose2d());
    iters += r.iterations;
    err += std::hypot(r.T_ref_sens.x - P.truth[k].x, r.T_ref_sens.y - P.truth[k].y);
    ok += r.ok();
  }
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(m.match(ref[k], sens[k], Pose2d()).T_ref_sens);
    k = (k + 1) % P.ref.size();
  }
  const double pairs_n = double(P.ref.size());
  state.counters["iterations"] = iters / pairs_n;
  state.counters["error_mm"] = 1e3 * err / pairs_n;
  state.counters["ok_fraction"] = ok / pairs_n;
}

// Coarse to fine at a fixed stride (PlicpParams::coarse_stride = range(1) with
// coarse_min_points = 1; stride 1 = off): the same pairs and counters, plus the coarse phase's
// iterations.
void BM_PlicpCoarseStride(benchmark::State& state) {
  const int n = int(state.range(0));
  const Pairs& P = pairs(n);
  PlicpParams params;
  params.coarse_stride = int(state.range(1));
  params.coarse_min_points = 1;  // the stride as given
  PlicpMatcher<double> m(params);
  std::vector<PolarScan<double>> ref(P.ref.size()), sens(P.sens.size());
  for (std::size_t k = 0; k < P.ref.size(); ++k) {
    ref[k].assign(P.ref[k]);
    sens[k].assign(P.sens[k]);
  }
  double iters = 0, coarse = 0, err = 0, ok = 0;
  for (std::size_t k = 0; k < P.ref.size(); ++k) {
    const auto r = m.match(ref[k], sens[k], Pose2d());
    iters += r.iterations;
    coarse += r.coarse_iterations;
    err += std::hypot(r.T_ref_sens.x - P.truth[k].x, r.T_ref_sens.y - P.truth[k].y);
    ok += r.ok();
  }
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(m.match(ref[k], sens[k], Pose2d()).T_ref_sens);
    k = (k + 1) % P.ref.size();
  }
  const double pairs_n = double(P.ref.size());
  state.counters["iterations"] = iters / pairs_n;
  state.counters["coarse_iterations"] = coarse / pairs_n;
  state.counters["error_mm"] = 1e3 * err / pairs_n;
  state.counters["ok_fraction"] = ok / pairs_n;
}

// Round 5, dense scans: the option sets of PlicpParams (docs/algorithms/scan2d.md, "Dense
// scans") on five sets of 16 pairs — the benchmark's 360- and 1081-beam pairs (1 cm), 1081 beams
// with 0.5 cm and 2 cm range noise, and 1081 beams with partial overlap (each scan of a pair
// misses a different random quarter of its beams). Accuracy vs the simulated truth, computed
// once outside the timed loop: mean / max translation (mm) and rotation (deg) error over the 15
// pairs other than pair 12 (the sensor 0.1–0.5 m from walls with a 0.1 m motion: the defaults
// end 53–158 mm off there, every fitted-line option fails it with correction_exceeded), which is
// reported alone (pair12_mm, pair12_ok), and the ok fraction over all 16.
struct DenseSet {
  std::vector<PolarScan<double>> ref, sens;
  std::vector<Pose2d> truth;
};
const DenseSet& dense_set(int which) {
  static std::vector<std::pair<int, DenseSet>> cache;
  for (auto& c : cache)
    if (c.first == which) return c.second;
  const int n = which == 0 ? 360 : 1081;
  ScanSimulator2DParams sp = beams(n);
  sp.range_noise_sigma_m = which == 2 ? 0.005 : which == 3 ? 0.02 : 0.01;
  const bool partial = which == 4;
  DenseSet d;
  Rng rng(42), cut(7);  // the same places and motions as pairs(n)
  Scene2D room = Scene2D::room(10.0, 7.0);
  room.add_box(6.5, 1.0, 7.2, 1.5);
  for (int k = 0; k < 16; ++k) {
    // Named draws in a fixed order (a call's argument order is unspecified: g++ and clang++ would
    // build other data from one seed). The order is the one g++ used, so the figures stand.
    const Pose2d a = random_pose(rng, 2.0, 7.5, 1.5, 5.0, 3.1);
    const Pose2d mo = random_pose(rng, -0.15, 0.15, -0.1, 0.1, 0.1);
    LaserScan r = simulate_scan(room, a, sp, &rng), q = simulate_scan(room, a * mo, sp, &rng);
    if (partial)
      for (LaserScan* sc : {&r, &q}) {
        const int len = n / 4, b = int(cut.uniform(0.0, double(n - len)));
        for (int i = b; i < b + len; ++i) sc->ranges[std::size_t(i)] = std::numeric_limits<float>::infinity();
      }
    d.ref.emplace_back();
    d.ref.back().assign(r);
    d.sens.emplace_back();
    d.sens.back().assign(q);
    d.truth.push_back(mo);
  }
  cache.emplace_back(which, std::move(d));
  return cache.back().second;
}

PlicpParams dense_config(int c) {
  PlicpParams p;
  switch (c) {
    case 0: break;                                  // defaults (Censi's PLICP, Table 4.1)
    case 1: p.sensor_stride = 3; break;             // (a) alone
    case 2: p.normal_points = 5; break;             // (b) alone
    case 3: p.min_relative_error_decrease = 1e-3; break;  // (c) alone
    case 4: p.min_point_spacing_deg = 0.75; p.normal_points = 5; break;  // (a) + (b)
    case 5: p.min_point_spacing_deg = 0.75; p.normal_points = 9; break;
    case 6: p.min_point_spacing_deg = 0.75; p.normal_points = 5; p.min_relative_error_decrease = 1e-3; break;
    case 7: p = PlicpParams::dense_scan(); break;   // (a) + (b) + (c): 0.75°, k = 9, 1e-3
    case 8: p.min_point_spacing_deg = 0.75; break;  // (a) as a bearing rule
    case 9: p.normal_points = 9; break;             // (b) alone, k = 9
    case 10: p.min_point_spacing_deg = 0.75; p.normal_points = 9; p.min_relative_error_decrease = 1e-2; break;
    case 11: p.min_point_spacing_deg = 1.0; p.normal_points = 11; p.min_relative_error_decrease = 1e-3; break;
    default: break;
  }
  return p;
}

void BM_PlicpDense(benchmark::State& state) {
  const DenseSet& D = dense_set(int(state.range(0)));
  PlicpMatcher<double> m(dense_config(int(state.range(1))));
  double t_sum = 0, t_max = 0, r_sum = 0, r_max = 0, iters = 0, coarse = 0, ok = 0, p12 = 0, p12_ok = 0;
  for (std::size_t k = 0; k < D.ref.size(); ++k) {
    const auto r = m.match(D.ref[k], D.sens[k], Pose2d());
    const double te = 1e3 * std::hypot(r.T_ref_sens.x - D.truth[k].x, r.T_ref_sens.y - D.truth[k].y);
    const double re = rad_to_deg(std::abs(angle_diff(r.T_ref_sens.yaw, D.truth[k].yaw)));
    iters += r.iterations;
    coarse += r.coarse_iterations;
    ok += r.ok();
    if (k == 12) {
      p12 = te;
      p12_ok = r.ok();
      continue;
    }
    t_sum += te;
    t_max = std::max(t_max, te);
    r_sum += re;
    r_max = std::max(r_max, re);
  }
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(m.match(D.ref[k], D.sens[k], Pose2d()).T_ref_sens);
    k = (k + 1) % D.ref.size();
  }
  const double n = double(D.ref.size());
  state.counters["t_mean_mm"] = t_sum / (n - 1);
  state.counters["t_max_mm"] = t_max;
  state.counters["r_mean_deg"] = r_sum / (n - 1);
  state.counters["r_max_deg"] = r_max;
  state.counters["iterations"] = iters / n;
  state.counters["coarse_iterations"] = coarse / n;
  state.counters["ok_fraction"] = ok / n;
  state.counters["pair12_mm"] = p12;
  state.counters["pair12_ok"] = p12_ok;
}

// Real 512-beam Hokuyo scans (socspioneer-lgfloor/scans.jsonl, 0.35° spacing; no ground truth):
// scan i against scan i + 3 (0.3 s apart) for every 20th i, guess = identity, with the defaults
// (config 0), the dense preset (config 7) or the other option sets of dense_config. Truth-free accuracy: the forward-backward
// consistency of each pair (T(i→i+3) · T(i+3→i) should be the identity; fb_*), and the
// difference to the defaults' answer (to_default_*); medians over the pairs where all converged.
struct RealPairs {
  std::vector<PolarScan<double>> a, b;
};
const RealPairs* lgfloor_pairs() {
  static bool loaded = false;
  static RealPairs rp;
  if (loaded) return rp.a.empty() ? nullptr : &rp;
  loaded = true;
  std::ifstream in(data_dir() + "/socspioneer-lgfloor/scans.jsonl");
  std::vector<LaserScan> scans;
  auto number = [](const std::string& line, const char* key) {
    const std::size_t p = line.find(std::string("\"") + key + "\": ");
    return p == std::string::npos ? std::nan("") : std::strtod(line.c_str() + p + std::strlen(key) + 4, nullptr);
  };
  for (std::string line; std::getline(in, line);) {
    LaserScan sc;
    sc.angle_min = float(number(line, "angle_min"));
    sc.angle_max = float(number(line, "angle_max"));
    sc.angle_increment = float(number(line, "angle_increment"));
    sc.range_min = float(number(line, "range_min"));
    sc.range_max = float(number(line, "range_max"));
    std::size_t p = line.find("\"ranges\": [");
    if (p == std::string::npos) continue;
    p = line.find('[', p) + 1;
    const std::size_t e = line.find(']', p);
    while (p < e) {
      const char* c = line.c_str() + p;
      while (*c == ' ') ++c;
      sc.ranges.push_back(std::strncmp(c, "null", 4) == 0 ? std::numeric_limits<float>::quiet_NaN() : float(std::strtod(c, nullptr)));
      const std::size_t comma = line.find(',', p);
      p = comma == std::string::npos || comma > e ? e : comma + 1;
    }
    scans.push_back(std::move(sc));
  }
  for (std::size_t i = 0; i + 3 < scans.size(); i += 20) {
    rp.a.emplace_back();
    rp.b.emplace_back();
    if (!rp.a.back().assign(scans[i]).ok() || !rp.b.back().assign(scans[i + 3]).ok()) {
      rp.a.pop_back();
      rp.b.pop_back();
    }
  }
  return rp.a.empty() ? nullptr : &rp;
}

void BM_PlicpRealHokuyo(benchmark::State& state) {
  const RealPairs* R = lgfloor_pairs();
  if (!R) {
    state.SkipWithError("socspioneer-lgfloor/scans.jsonl absent");
    return;
  }
  PlicpMatcher<double> m(dense_config(int(state.range(0))));
  PlicpMatcher<double> m0;
  std::vector<double> fb_t, fb_r, d_t, d_r;
  double iters = 0, ok = 0;
  for (std::size_t k = 0; k < R->a.size(); ++k) {
    const auto f = m.match(R->a[k], R->b[k], Pose2d()), g = m.match(R->b[k], R->a[k], Pose2d());
    const auto f0 = m0.match(R->a[k], R->b[k], Pose2d());
    iters += f.iterations;
    ok += f.ok();
    if (!f.ok() || !g.ok() || !f0.ok()) continue;
    const Pose2d loop = f.T_ref_sens * g.T_ref_sens;
    fb_t.push_back(1e3 * std::hypot(loop.x, loop.y));
    fb_r.push_back(rad_to_deg(std::abs(loop.yaw)));
    d_t.push_back(1e3 * std::hypot(f.T_ref_sens.x - f0.T_ref_sens.x, f.T_ref_sens.y - f0.T_ref_sens.y));
    d_r.push_back(rad_to_deg(std::abs(angle_diff(f.T_ref_sens.yaw, f0.T_ref_sens.yaw))));
  }
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(m.match(R->a[k], R->b[k], Pose2d()).T_ref_sens);
    k = (k + 1) % R->a.size();
  }
  const double n = double(R->a.size());
  state.counters["pairs"] = n;
  state.counters["ok_fraction"] = ok / n;
  state.counters["iterations"] = iters / n;
  // Medians (a few pairs with a bad identity guess dominate a mean).
  auto median = [](std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  state.counters["fb_mm"] = median(fb_t);
  state.counters["fb_deg"] = median(fb_r);
  state.counters["to_default_mm"] = median(d_t);
  state.counters["to_default_deg"] = median(d_r);
}

void BM_PlicpPairFromLaserScans(benchmark::State& state) {
  // Including the conversion of both LaserScans (jump tables of the reference).
  const Pairs& P = pairs(int(state.range(0)));
  PlicpMatcher<double> m;
  std::size_t k = 0;
  for (auto _ : state) {
    const auto r = m.match(P.ref[k], P.sens[k], Pose2d());
    benchmark::DoNotOptimize(r.T_ref_sens);
    k = (k + 1) % P.ref.size();
  }
}

void BM_PlicpFloat(benchmark::State& state) {
  const Pairs& P = pairs(int(state.range(0)));
  PlicpMatcher<float> m;
  std::vector<PolarScan<float>> ref(P.ref.size()), sens(P.sens.size());
  for (std::size_t k = 0; k < P.ref.size(); ++k) {
    ref[k].assign(P.ref[k]);
    sens[k].assign(P.sens[k]);
  }
  std::size_t k = 0;
  for (auto _ : state) {
    const auto r = m.match(ref[k], sens[k], Pose2f());
    benchmark::DoNotOptimize(r.T_ref_sens);
    k = (k + 1) % P.ref.size();
  }
}

#ifdef LIDARLOC_BENCH_KDTREE
// Nearest reference point for every sensor point with a k-d tree (build + queries): the generic
// alternative to the jump-table search, for one correspondence pass.
void BM_CorrespondencesKdTree(benchmark::State& state) {
  const Pairs& P = pairs(int(state.range(0)));
  struct P3 {
    float x, y, z;
  };
  std::vector<std::vector<P3>> ref3(P.ref.size());
  std::vector<std::vector<Eigen::Vector3f>> sens3(P.ref.size());
  for (std::size_t k = 0; k < P.ref.size(); ++k) {
    std::vector<Eigen::Vector2f> pts;
    scan_to_points(P.ref[k], pts);
    for (auto& p : pts) ref3[k].push_back({p.x(), p.y(), 0.f});
    scan_to_points(P.sens[k], pts);
    for (auto& p : pts) sens3[k].emplace_back(p.x(), p.y(), 0.f);
  }
  KdTreeSearch<float> tree;
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& r = ref3[k];
    tree.build(make_point_view(r));
    std::uint32_t idx;
    float d2;
    std::size_t found = 0;
    for (const auto& q : sens3[k]) found += tree.knn_search(q, 1, &idx, &d2);
    benchmark::DoNotOptimize(found);
    k = (k + 1) % P.ref.size();
  }
}
#endif

// One correspondence pass + step (max_iterations = 1) with the jump tables or brute force.
void BM_CorrespondencesOnePass(benchmark::State& state, bool jump) {
  const Pairs& P = pairs(int(state.range(0)));
  PlicpParams params;
  params.max_iterations = 1;
  params.compute_covariance = false;
  params.use_jump_tables = jump;
  PlicpMatcher<double> m(params);
  std::vector<PolarScan<double>> ref(P.ref.size()), sens(P.sens.size());
  for (std::size_t k = 0; k < P.ref.size(); ++k) {
    ref[k].assign(P.ref[k]);
    sens[k].assign(P.sens[k]);
  }
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(m.match(ref[k], sens[k], Pose2d()).T_ref_sens);
    k = (k + 1) % P.ref.size();
  }
}

void BM_IntelLog(benchmark::State& state, bool mapping) {
  const std::string path = data_dir() + "/intel-lab/intel.clf";
  auto log = read_carmen_log(path);
  if (!log.ok()) {
    state.SkipWithError("intel-lab/intel.clf absent");
    return;
  }
  ScanOdometryParams p;
  p.plicp.compute_covariance = false;
  if (mapping) {
    p.local_map_keyframes = 5;
    p.map_radius_m = 5.0;
  }
  const Pose2d mount = log->front_laser_mount();
  std::size_t scans = 0;
  for (auto _ : state) {
    ScanOdometry odo(p);
    odo.reset(log->lasers[0].robot_pose);
    scans = 0;
    for (const CarmenLaser& l : log->lasers) {
      if (l.kind == CarmenLaserKind::rlaser) continue;
      benchmark::DoNotOptimize(odo.update(l.scan, mount, &l.robot_pose).T_world_base);
      ++scans;
    }
  }
  state.counters["scans"] = double(scans);
  state.counters["ms_per_scan"] = benchmark::Counter(double(scans) * double(state.iterations()),
                                                     benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

}  // namespace

BENCHMARK_CAPTURE(BM_Plicp, point_to_line, IcpMetric::point_to_line, true)->Arg(180)->Arg(360)->Arg(1081)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Plicp, dense_preset, IcpMetric::point_to_line, true, true)->Arg(180)->Arg(360)->Arg(1081)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PlicpRealHokuyo)->ArgName("config")->DenseRange(0, 11)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PlicpDense)
    ->ArgNames({"set", "config"})
    ->ArgsProduct({{0, 1, 2, 3, 4}, {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11}})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Plicp, point_to_line_bruteforce, IcpMetric::point_to_line, false)->Arg(180)->Arg(360)->Arg(1081)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Plicp, point_to_point, IcpMetric::point_to_point, true)->Arg(180)->Arg(360)->Arg(1081)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PlicpCoarseStride)
    ->ArgNames({"beams", "stride"})
    ->ArgsProduct({{180, 360, 1081}, {1, 2, 3, 4, 6, 8}})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PlicpPairFromLaserScans)->Arg(180)->Arg(360)->Arg(1081)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PlicpFloat)->Arg(360)->Arg(1081)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_CorrespondencesOnePass, jump_tables, true)->Arg(360)->Arg(1081)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_CorrespondencesOnePass, brute_force, false)->Arg(360)->Arg(1081)->Unit(benchmark::kMicrosecond);
#ifdef LIDARLOC_BENCH_KDTREE
BENCHMARK(BM_CorrespondencesKdTree)->Arg(360)->Arg(1081)->Unit(benchmark::kMicrosecond);
#endif
BENCHMARK_CAPTURE(BM_IntelLog, odometry, false)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_IntelLog, mapping, true)->Iterations(1)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
