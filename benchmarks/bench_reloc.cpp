// Relocalization benchmark (issues 5, 17): kidnapping trials on three maps — a generated 50 m × 50 m
// office at 5 cm, a corridor with repetitive structure, and the real socspioneer lgfloor map with
// simulated Hokuyo scans — in three scenarios (valid 3σ prior, kidnapped with a stale pre-kidnap
// history, no prior at all), each with ablations (no IMU yaw, no dynamic filter, no features; the
// history's answers without the global cross-check, or with it for trusted prior answers too;
// and the same trials with 5 earlier scans placed by noisy odometry as extra evidence).
// Success = position error ≤ 0.2 m and yaw error ≤ 3°; found-but-wrong = a pose returned that is
// farther off; ambiguous = no pose, distinct places tied (RelocStatus::ambiguous). Every
// configuration runs the same pre-generated trials (fixed seed), one trial per benchmark
// iteration; the reported time is the wall time of relocalize() (manual time), and the counters
// give success, found-but-wrong, ambiguous and not-found rates, the mean error of the successes,
// median / p95 thread-CPU time and the stage counts.
// A markdown summary is printed at the end (docs/benchmarks.md).
// BM_KidnapDrive/<map>: the Tracker (reloc/tracker.hpp) over drives with a kidnapping
// (sim::KidnapDriveScenario, seeds 1…N: the drives of `simulate_kidnap --mode drive --sensor hokuyo
// --laser-pose 0.135,0,0 --count 200` and scripts/reloc_track_eval.py), one scan per iteration:
// thread-CPU time per scan (median / p95, overall and while tracking / relocalizing), and the
// figures of the issue — re-localized (10 consecutive scans within 0.2 m / 3°) within 20 scans,
// confidently wrong post-kidnap scans, pre-kidnap scans within tolerance.
//
//   bench_reloc [--benchmark_filter=...]          LIDARLOC_RELOC_TRIALS=N (default 40)
//   LIDARLOC_RELOC_DRIVES=N (default 20)          drives per map of BM_KidnapDrive
//   LIDARLOC_DATA_DIR=... for the lgfloor map (skipped when absent)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include <benchmark/benchmark.h>

#include "lidarloc/io/map.hpp"
#include "lidarloc/reloc/relocalizer.hpp"
#include "lidarloc/reloc/tracker.hpp"
#include "lidarloc/sim/grid_worlds.hpp"
#include "lidarloc/sim/kidnap_drive.hpp"
#include "lidarloc/sim/kidnap_scenario.hpp"

using namespace lidarloc;

namespace {

double thread_cpu_ms() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
}

int trials_per_config() {
  const char* v = std::getenv("LIDARLOC_RELOC_TRIALS");
  return v ? std::max(1, std::atoi(v)) : 40;
}

std::string data_dir() {
  if (const char* v = std::getenv("LIDARLOC_DATA_DIR")) return v;
  // Run from the source tree or from a build directory inside it.
  for (const char* d : {"../shared/data", "../../shared/data", "/work/shared/data"})
    if (FILE* f = std::fopen((std::string(d) + "/socspioneer-lgfloor/lgfloor.yaml").c_str(), "r")) {
      std::fclose(f);
      return d;
    }
  return "../shared/data";
}

struct MapCase {
  std::string name;
  OccupancyGrid grid;
  sim::KidnapScenarioParams scenario;  // sensor preset
};

sim::KidnapScenarioParams sensor_360() { return sim::KidnapScenarioParams{}; }

sim::KidnapScenarioParams sensor_hokuyo() {
  sim::KidnapScenarioParams p;
  p.sensor.angle_min = -1.5707963f;
  p.sensor.angle_increment = 0.0061359233f;
  p.sensor.beams = 512;
  p.sensor.range_min = 0.02f;
  p.sensor.range_max = 5.6f;
  p.T_base_laser = Pose2d(0.135, 0.0, 0.0);
  return p;
}

std::vector<MapCase>& maps() {
  static std::vector<MapCase> m = [] {
    std::vector<MapCase> v;
    v.push_back({"office50", sim::make_office_map(), sensor_360()});
    v.push_back({"corridor", sim::make_corridor_map(), sensor_360()});
    Result<OccupancyGrid> lg = load_map_yaml(data_dir() + "/socspioneer-lgfloor/lgfloor.yaml");
    if (lg.ok()) v.push_back({"lgfloor", std::move(lg.value()), sensor_hokuyo()});
    else std::fprintf(stderr, "bench_reloc: lgfloor map absent (%s), skipped\n", lg.error_message().c_str());
    return v;
  }();
  return m;
}

struct Ablation {
  const char* name;
  bool imu, dynamic, features, history_check, check_trusted;
  std::size_t odometry_scans;  ///< earlier scans placed by odometry in every request
};
const Ablation kAblations[] = {{"full", true, true, true, true, false, 0},
                               {"no_imu", false, true, true, true, false, 0},
                               {"no_dynamic", true, false, true, true, false, 0},
                               {"no_features", true, true, false, true, false, 0},
                               {"no_history_check", true, true, true, false, false, 0},
                               {"check_trusted_prior", true, true, true, true, true, 0},
                               {"odometry_scans", true, true, true, true, false, 5}};

const sim::HistoryMode kModes[] = {sim::HistoryMode::valid_prior, sim::HistoryMode::kidnapped,
                                   sim::HistoryMode::no_prior};

/// Pre-generated trials per (map, scenario, odometry scans), shared by the ablations (the trials
/// with odometry scans are the same trials, plus the scans).
const std::vector<sim::KidnapTrial>& trials(std::size_t map_index, sim::HistoryMode mode, std::size_t odometry_scans = 0) {
  static std::map<std::tuple<std::size_t, int, std::size_t>, std::vector<sim::KidnapTrial>> cache;
  auto key = std::make_tuple(map_index, int(mode), odometry_scans);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  sim::KidnapScenarioParams p = maps()[map_index].scenario;
  p.mode = mode;
  p.odometry_scans = odometry_scans;
  sim::KidnapScenario sc(maps()[map_index].grid, p);
  Rng rng(1000 + 17 * map_index + std::uint64_t(mode));
  std::vector<sim::KidnapTrial> v(static_cast<std::size_t>(trials_per_config()));
  for (auto& t : v)
    if (!sc.generate(rng, t)) std::fprintf(stderr, "bench_reloc: trial generation failed\n");
  return cache[key] = std::move(v);
}

/// One relocalizer per (map, ablation), built once.
Relocalizer<double>& relocalizer(std::size_t map_index, const Ablation& a) {
  static std::map<std::string, std::unique_ptr<Relocalizer<double>>> cache;
  const std::string key = maps()[map_index].name + "/" + a.name;
  auto& r = cache[key];
  if (!r) {
    RelocalizerParams p;
    p.use_imu = a.imu;
    p.use_dynamic_filter = a.dynamic;
    p.use_features = a.features;
    p.prior_global_check = p.spiral_global_check = a.history_check;
    p.check_trusted_prior = a.check_trusted;
    r = std::make_unique<Relocalizer<double>>();
    if (!r->build(maps()[map_index].grid, p).ok()) std::fprintf(stderr, "bench_reloc: build failed\n");
  }
  return *r;
}

struct Summary {
  std::string map, scenario, ablation;
  int trials = 0, success = 0, wrong = 0, ambiguous = 0, ambiguous_with_truth = 0, not_found = 0, valid_priors = 0;
  double median_ms = 0, p95_ms = 0, median_wall_ms = 0, mean_err_m = 0, mean_err_deg = 0;
  int stage[4] = {0, 0, 0, 0};
  int stage_success[4] = {0, 0, 0, 0};
  double stage_median_ms[4] = {0, 0, 0, 0};
  double stage_p95_ms[4] = {0, 0, 0, 0};
};
std::vector<Summary>& summaries() {
  static std::vector<Summary> s;
  return s;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::size_t(q * double(v.size() - 1) + 0.5)];
}

void BM_Kidnap(benchmark::State& state, std::size_t map_index, sim::HistoryMode mode, Ablation ab) {
  const auto& ts = trials(map_index, mode, ab.odometry_scans);
  Relocalizer<double>& rel = relocalizer(map_index, ab);
  Summary s;
  s.map = maps()[map_index].name;
  s.scenario = sim::to_string(mode);
  s.ablation = ab.name;
  std::vector<double> cpu, wall, stage_cpu[4];
  double err_sum = 0, deg_sum = 0;
  PoseHistory<double> h;
  std::vector<Eigen::Vector2d> extra, origins, pts;
  std::size_t k = 0;
  for (auto _ : state) {
    const sim::KidnapTrial& t = ts[k++ % ts.size()];
    h.clear();
    for (const Pose2d& p : t.history) h.add(p);
    extra.clear();
    origins.clear();
    for (const sim::OdometryScan& o : t.odometry_scans) {
      const Pose2d T_now_laser = o.T_now_then * t.T_base_laser;
      scan_to_points(o.scan, T_now_laser, pts);
      extra.insert(extra.end(), pts.begin(), pts.end());
      origins.insert(origins.end(), pts.size(), T_now_laser.translation());
    }
    RelocalizationRequest<double> req;
    req.extra_points_base = Span<const Eigen::Vector2d>(extra.data(), extra.size());
    req.extra_origins_base = Span<const Eigen::Vector2d>(origins.data(), origins.size());
    req.scan = &t.scan;
    req.T_base_laser = t.T_base_laser;
    req.previous_scans = Span<const LaserScan>(t.previous_scans.data(), t.previous_scans.size());
    req.history = t.history.empty() ? nullptr : &h;
    req.has_imu_yaw = t.has_imu_yaw;
    req.imu_yaw = t.imu_yaw;
    const double c0 = thread_cpu_ms();
    const auto w0 = std::chrono::steady_clock::now();
    const RelocalizationResult<double> r = rel.relocalize(req);
    const double w = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    const double c = thread_cpu_ms() - c0;
    state.SetIterationTime(w);
    benchmark::DoNotOptimize(r.score);
    cpu.push_back(c);
    wall.push_back(w * 1e3);
    ++s.trials;
    s.valid_priors += t.prior_valid ? 1 : 0;
    const int st = int(r.stage);
    s.stage[st]++;
    stage_cpu[st].push_back(c);
    const auto near_truth = [&](const Pose2d& T) {
      return (T.translation() - t.truth.translation()).norm() <= 0.2 &&
             rad_to_deg(std::abs(angle_diff(T.yaw, t.truth.yaw))) <= 3.0;
    };
    if (r.status == RelocStatus::ambiguous) {
      ++s.ambiguous;
      bool with_truth = false;
      for (std::size_t i = 0; i < r.candidate_count; ++i) with_truth = with_truth || near_truth(r.candidates[i].T_map_base);
      s.ambiguous_with_truth += with_truth ? 1 : 0;
      continue;
    }
    if (!r.ok()) {
      ++s.not_found;
      continue;
    }
    const double e = (r.T_map_base.translation() - t.truth.translation()).norm();
    const double ey = rad_to_deg(std::abs(angle_diff(r.T_map_base.yaw, t.truth.yaw)));
    if (e <= 0.2 && ey <= 3.0) {
      ++s.success;
      s.stage_success[st]++;
      err_sum += e;
      deg_sum += ey;
    } else {
      ++s.wrong;
    }
  }
  s.median_ms = quantile(cpu, 0.5);
  s.p95_ms = quantile(cpu, 0.95);
  s.median_wall_ms = quantile(wall, 0.5);
  for (int i = 0; i < 4; ++i) {
    s.stage_median_ms[i] = quantile(stage_cpu[i], 0.5);
    s.stage_p95_ms[i] = quantile(stage_cpu[i], 0.95);
  }
  if (s.success) {
    s.mean_err_m = err_sum / s.success;
    s.mean_err_deg = deg_sum / s.success;
  }
  state.counters["success_pct"] = 100.0 * s.success / std::max(1, s.trials);
  state.counters["wrong_pct"] = 100.0 * s.wrong / std::max(1, s.trials);
  state.counters["ambiguous_pct"] = 100.0 * s.ambiguous / std::max(1, s.trials);
  state.counters["median_cpu_ms"] = s.median_ms;
  state.counters["p95_cpu_ms"] = s.p95_ms;
  state.counters["mean_err_cm"] = 100.0 * s.mean_err_m;
  state.counters["mean_err_deg"] = s.mean_err_deg;
  state.counters["prior"] = s.stage[1];
  state.counters["spiral"] = s.stage[2];
  state.counters["global"] = s.stage[3];
  summaries().push_back(s);
}

// Component costs on the 50 m × 50 m office map.
void BM_BuildRelocalizer(benchmark::State& state) {
  const OccupancyGrid& g = maps()[0].grid;
  for (auto _ : state) {
    Relocalizer<double> r;
    benchmark::DoNotOptimize(r.build(g, RelocalizerParams{}).ok());
  }
  state.counters["cells"] = double(g.cell_count());
}

void BM_LikelihoodField(benchmark::State& state) {
  const OccupancyGrid& g = maps()[0].grid;
  LikelihoodField f;
  for (auto _ : state) benchmark::DoNotOptimize(f.build(g, LikelihoodFieldParams{}).ok());
}

void BM_Features(benchmark::State& state) {
  const sim::KidnapTrial& t = trials(0, sim::HistoryMode::valid_prior)[0];
  std::vector<Eigen::Vector2d> pts;
  std::vector<int> beams;
  scan_to_points(t.scan, pts, &beams);
  ScanFeatureExtractor<double> ex;
  ScanFeatures<double> f;
  for (auto _ : state) {
    ex.extract(pts, beams, f);
    benchmark::DoNotOptimize(f.kept.data());
  }
  state.counters["reduction"] = f.reduction_ratio;
}

void BM_DynamicFilter(benchmark::State& state) {
  const sim::KidnapTrial& t = trials(0, sim::HistoryMode::valid_prior)[0];
  DynamicFilter f;
  DynamicFilterResult r;
  for (auto _ : state) {
    f.filter(t.scan, Span<const LaserScan>(t.previous_scans.data(), t.previous_scans.size()), r);
    benchmark::DoNotOptimize(r.dynamic.data());
  }
  state.counters["dynamic"] = double(r.dynamic_count);
}

constexpr std::size_t kDriveScans = 200;

int drives_per_map() {
  const char* v = std::getenv("LIDARLOC_RELOC_DRIVES");
  return v ? std::max(1, std::atoi(v)) : 20;
}

/// The drives of one map (seeds 1…N), generated once.
const std::vector<sim::KidnapDrive>& drives(std::size_t map_index) {
  static std::map<std::size_t, std::vector<sim::KidnapDrive>> cache;
  auto it = cache.find(map_index);
  if (it != cache.end()) return it->second;
  sim::KidnapDriveParams p;  // Hokuyo-like at 5 Hz, kidnapped before scan 80
  p.scan_count = kDriveScans;
  p.T_base_laser = Pose2d(0.135, 0.0, 0.0);
  sim::KidnapDriveScenario sc(maps()[map_index].grid, p);
  std::vector<sim::KidnapDrive> v(static_cast<std::size_t>(drives_per_map()));
  for (std::size_t i = 0; i < v.size(); ++i) {
    Rng rng(i + 1);
    if (!sc.generate(rng, v[i])) std::fprintf(stderr, "bench_reloc: drive generation failed\n");
  }
  return cache[map_index] = std::move(v);
}

struct DriveSummary {
  std::string map;
  int runs = 0, relocalized = 0, pre = 0, pre_ok = 0, pre_wrong = 0, post = 0, post_ok = 0, post_wrong = 0;
  double median_ms = 0, p95_ms = 0, track_median_ms = 0, reloc_median_ms = 0, reloc_p95_ms = 0;
};
std::vector<DriveSummary>& drive_summaries() {
  static std::vector<DriveSummary> s;
  return s;
}

void BM_KidnapDrive(benchmark::State& state, std::size_t map_index) {
  const std::vector<sim::KidnapDrive>& ds = drives(map_index);
  Relocalizer<double> rel;
  RelocalizerParams rp;
  rp.field.sigma_hit_m = std::max(0.1, 2.0 * maps()[map_index].grid.resolution());  // relocalize's default
  if (!rel.build(maps()[map_index].grid, rp).ok()) std::fprintf(stderr, "bench_reloc: build failed\n");
  Tracker<double> tr;
  DriveSummary s;
  s.map = maps()[map_index].name;
  std::vector<double> cpu, tracking_cpu, reloc_cpu;
  std::size_t run = 0, k = 0;
  int streak = 0;
  bool relocalized = false;
  PoseHistory<double> start;
  for (auto _ : state) {
    const sim::KidnapDrive& d = ds[run];
    if (k == 0) {
      if (!tr.init(rel).ok()) std::fprintf(stderr, "bench_reloc: tracker init failed\n");
      start.clear();
      start.add(d.scans[0].truth);
      streak = 0;
      relocalized = false;
    }
    const sim::DriveScan& sc = d.scans[k];
    TrackerRequest<double> q;
    q.scan = &sc.scan;
    q.T_base_laser = d.T_base_laser;
    q.has_odom = true;
    q.T_odom_base = sc.odom;
    q.history = k == 0 ? &start : nullptr;
    const bool was_tracking = tr.has_pose();
    const double c0 = thread_cpu_ms();
    const auto w0 = std::chrono::steady_clock::now();
    const TrackerResult<double> r = tr.track(q);
    const double w = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    const double c = thread_cpu_ms() - c0;
    state.SetIterationTime(w);
    benchmark::DoNotOptimize(r.score);
    cpu.push_back(c);
    (was_tracking ? tracking_cpu : reloc_cpu).push_back(c);
    const bool good = r.ok() && (r.T_map_base.translation() - sc.truth.translation()).norm() <= 0.2 &&
                      std::abs(angle_diff(r.T_map_base.yaw, sc.truth.yaw)) <= deg_to_rad(3.0);
    const bool wrong = r.ok() && !good;
    if (sc.after_kidnap) {
      ++s.post;
      s.post_ok += good;
      s.post_wrong += wrong;
      streak = good ? streak + 1 : 0;
      if (streak == 10 && !relocalized) {
        relocalized = true;
        s.relocalized += int(k) - 9 - int(d.kidnap_scan) <= 20 ? 1 : 0;
      }
    } else {
      ++s.pre;
      s.pre_ok += good;
      s.pre_wrong += wrong;
    }
    if (++k == d.scans.size()) {
      k = 0;
      ++s.runs;
      run = (run + 1) % ds.size();
    }
  }
  s.median_ms = quantile(cpu, 0.5);
  s.p95_ms = quantile(cpu, 0.95);
  s.track_median_ms = quantile(tracking_cpu, 0.5);
  s.reloc_median_ms = quantile(reloc_cpu, 0.5);
  s.reloc_p95_ms = quantile(reloc_cpu, 0.95);
  state.counters["median_cpu_ms"] = s.median_ms;
  state.counters["p95_cpu_ms"] = s.p95_ms;
  state.counters["relocalized"] = s.relocalized;
  state.counters["post_wrong_pct"] = 100.0 * s.post_wrong / std::max(1, s.post);
  state.counters["pre_ok_pct"] = 100.0 * s.pre_ok / std::max(1, s.pre);
  drive_summaries().push_back(s);
}

void print_summary() {
  if (!drive_summaries().empty()) {
    std::printf("\n| map | runs | re-localized <= 20 scans | post-kidnap within tol. | confidently wrong (post) | pre-kidnap within tol. | wrong (pre) | median / p95 CPU ms per scan | tracking median | relocalizing median / p95 |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
    for (const DriveSummary& d : drive_summaries())
      std::printf("| %s | %d | %d | %.1f %% | %.2f %% | %.2f %% | %.2f %% | %.2f / %.1f | %.2f | %.0f / %.0f |\n", d.map.c_str(),
                  d.runs, d.relocalized, 100.0 * d.post_ok / std::max(1, d.post), 100.0 * d.post_wrong / std::max(1, d.post),
                  100.0 * d.pre_ok / std::max(1, d.pre), 100.0 * d.pre_wrong / std::max(1, d.pre), d.median_ms, d.p95_ms,
                  d.track_median_ms, d.reloc_median_ms, d.reloc_p95_ms);
  }
  if (summaries().empty()) return;
  std::printf("\n| map | scenario | ablation | trials | success | found-but-wrong | ambiguous (truth among candidates) | not found | mean error (succ.) | median / p95 CPU ms | median wall ms | stages prior/spiral/global (success) |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Summary& s : summaries()) {
    std::printf("| %s | %s | %s | %d | %.0f %% | %.1f %% | %.0f %% (%d) | %.0f %% | %.3f m, %.2f° | %.1f / %.1f | %.1f | %d (%d) / %d (%d) / %d (%d) |\n",
                s.map.c_str(), s.scenario.c_str(), s.ablation.c_str(), s.trials, 100.0 * s.success / s.trials,
                100.0 * s.wrong / s.trials, 100.0 * s.ambiguous / s.trials, s.ambiguous_with_truth,
                100.0 * s.not_found / s.trials, s.mean_err_m, s.mean_err_deg, s.median_ms, s.p95_ms, s.median_wall_ms,
                s.stage[1], s.stage_success[1], s.stage[2], s.stage_success[2], s.stage[3], s.stage_success[3]);
  }
  std::printf("\nper-stage median / p95 CPU ms (full pipeline; the stage that ended the request):\n");
  for (const Summary& s : summaries())
    if (s.ablation == std::string("full"))
      std::printf("  %s / %s: prior %.1f / %.1f, spiral %.1f / %.1f, global %.1f / %.1f, none %.1f / %.1f\n",
                  s.map.c_str(), s.scenario.c_str(), s.stage_median_ms[1], s.stage_p95_ms[1], s.stage_median_ms[2],
                  s.stage_p95_ms[2], s.stage_median_ms[3], s.stage_p95_ms[3], s.stage_median_ms[0], s.stage_p95_ms[0]);
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RegisterBenchmark("BM_BuildRelocalizer/office50", BM_BuildRelocalizer)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_LikelihoodField/office50", BM_LikelihoodField)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_Features/office50", BM_Features)->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("BM_DynamicFilter/office50", BM_DynamicFilter)->Unit(benchmark::kMicrosecond);
  const int n = trials_per_config();
  for (std::size_t m = 0; m < maps().size(); ++m)
    for (sim::HistoryMode mode : kModes)
      for (const Ablation& a : kAblations) {
        if ((!a.history_check || a.check_trusted) && mode == sim::HistoryMode::no_prior) continue;  // no history
        const std::string name = "BM_Kidnap/" + maps()[m].name + "/" + sim::to_string(mode) + "/" + a.name;
        benchmark::RegisterBenchmark(name.c_str(), BM_Kidnap, m, mode, a)
            ->Iterations(n)
            ->UseManualTime()
            ->Unit(benchmark::kMillisecond);
      }
  for (std::size_t m = 0; m < maps().size(); ++m) {
    if (maps()[m].name == "corridor") continue;  // the maps: lgfloor and the generated office
    const std::string name = "BM_KidnapDrive/" + maps()[m].name;
    benchmark::RegisterBenchmark(name.c_str(), BM_KidnapDrive, m)
        ->Iterations(std::int64_t(drives_per_map()) * std::int64_t(kDriveScans))
        ->UseManualTime()
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::RunSpecifiedBenchmarks();
  print_summary();
  benchmark::Shutdown();
  return 0;
}
