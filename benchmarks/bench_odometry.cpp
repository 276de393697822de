// Wheel odometry: integration throughput (samples/s) of the exact-arc dead reckoning (float and
// double), of the gyro-fused variant and of the tick-log parser; trajectory calibration time on
// OptiOdom's real circular runs (skipped with a message when ../shared/data is absent).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "lidarloc/odometry.hpp"

using namespace lidarloc;

namespace {

std::string data_dir() {
  if (const char* env = std::getenv("LIDARLOC_DATA_DIR")) return env;
  // benchmarks/ → project root → ../shared/data (CMake passes sources by absolute path).
  return (std::filesystem::path(__FILE__).parent_path().parent_path().parent_path() / "shared" / "data").string();
}

// Per-sample counts of a robot that weaves (turn rates change every sample, both signs).
std::vector<TickIncrement> weaving_counts(std::size_t n) {
  std::vector<TickIncrement> v(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t base = 60 + std::int64_t(i % 17), turn = std::int64_t(i % 41) - 20;
    v[i] = {base - turn, base + turn};
  }
  return v;
}

template <typename Scalar>
void BM_DiffDriveIntegrate(benchmark::State& state) {
  const std::vector<TickIncrement> counts = weaving_counts(std::size_t(state.range(0)));
  const auto p = DiffDriveParams<Scalar>::symmetric(Scalar(2796.8), Scalar(0.084), Scalar(0.2));
  DiffDriveOdometry<Scalar> odo(p);
  for (auto _ : state) {
    odo.reset();
    for (const TickIncrement& c : counts) odo.update_increments(c.left, c.right);
    benchmark::DoNotOptimize(odo.pose());
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * state.range(0));
}
BENCHMARK_TEMPLATE(BM_DiffDriveIntegrate, float)->Arg(100000);
BENCHMARK_TEMPLATE(BM_DiffDriveIntegrate, double)->Arg(100000);

void BM_DiffDriveCumulative16Bit(benchmark::State& state) {
  const std::vector<TickIncrement> counts = weaving_counts(std::size_t(state.range(0)));
  std::vector<std::uint16_t> left(counts.size()), right(counts.size());
  std::uint16_t l = 0, r = 0;
  for (std::size_t i = 0; i < counts.size(); ++i) {
    left[i] = l = std::uint16_t(l + counts[i].left);
    right[i] = r = std::uint16_t(r + counts[i].right);
  }
  DiffDriveOdometry<double> odo(DiffDriveParams<double>::symmetric(2796.8, 0.084, 0.2), 16);
  for (auto _ : state) {
    odo.reset();
    for (std::size_t i = 0; i < left.size(); ++i) odo.update_counts(left[i], right[i]);
    benchmark::DoNotOptimize(odo.pose());
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * state.range(0));
}
BENCHMARK(BM_DiffDriveCumulative16Bit)->Arg(100000);

template <typename Scalar>
void BM_GyroOdometry(benchmark::State& state) {
  const std::vector<TickIncrement> counts = weaving_counts(std::size_t(state.range(0)));
  GyroOdometry<Scalar> odo(DiffDriveParams<Scalar>::symmetric(Scalar(2796.8), Scalar(0.084), Scalar(0.2)));
  for (auto _ : state) {
    odo.reset();
    for (std::size_t i = 0; i < counts.size(); ++i)
      odo.update(counts[i].left, counts[i].right, Scalar(0.01) * Scalar(std::int64_t(i % 41) - 20), Scalar(0.05));
    benchmark::DoNotOptimize(odo.pose());
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * state.range(0));
}
BENCHMARK_TEMPLATE(BM_GyroOdometry, float)->Arg(100000);
BENCHMARK_TEMPLATE(BM_GyroOdometry, double)->Arg(100000);

void BM_ParseTickLog(benchmark::State& state) {
  std::string text = "t,left,right,gyro_z\n";
  char line[96];
  for (int i = 0; i < state.range(0); ++i) {
    std::snprintf(line, sizeof line, "%.2f,%d,%d,%.5f\n", 0.05 * i, 61 * i, 67 * i, 0.001 * (i % 50));
    text += line;
  }
  for (auto _ : state) {
    Result<TickLog> log = parse_tick_log(text);
    benchmark::DoNotOptimize(log.value().rows.data());
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * state.range(0));
  state.SetBytesProcessed(std::int64_t(state.iterations()) * std::int64_t(text.size()));
}
BENCHMARK(BM_ParseTickLog)->Arg(100000);

// OptiOdom synchronised run: time, x, y, theta, ticks_right, ticks_left.
bool load_optiodom(const std::string& path, CalibrationRun& out) {
  Result<CalibrationRun> r = read_synchronised_calibration_run(path);
  if (!r.ok()) return false;
  out = std::move(r).value();
  return true;
}

// state.range(0): 1 = estimate the marker mount (default), 0 = wheels only.
void BM_CalibrateOptiOdomCircular(benchmark::State& state) {
  const std::string dir = data_dir() + "/optiodom-diff/diff/circular/231220200157/";
  std::vector<CalibrationRun> runs(2);
  if (!load_optiodom(dir + "231220200157_run-01.csv", runs[0]) || !load_optiodom(dir + "231220200157_run-02.csv", runs[1])) {
    state.SkipWithError("optiodom-diff data absent (set LIDARLOC_DATA_DIR)");
    return;
  }
  const auto nominal = DiffDriveParams<double>::symmetric(64 * 43.7, 0.084, 0.2);
  TrajectoryCalibrationParams cp;
  cp.estimate_truth_mount = state.range(0) != 0;
  TrajectoryCalibrationResult r;
  for (auto _ : state) {
    r = calibrate_trajectory(runs, nominal, cp);
    benchmark::DoNotOptimize(r.params);
  }
  state.counters["samples"] = double(r.samples);
  state.counters["iterations"] = r.iterations;
  state.counters["rms_before_mm"] = 1000 * r.rms_before_m;
  state.counters["rms_after_mm"] = 1000 * r.rms_after_m;
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(r.samples));
}
BENCHMARK(BM_CalibrateOptiOdomCircular)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
