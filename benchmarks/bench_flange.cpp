// Flange localization (paper 003): time per frame of the locator (projection → candidates → ROI →
// plane → rims → circle fit) on simulated RS-16 frames of the paper's rig, and — with `--study` —
// the accuracy study of docs/benchmarks.md "## flange": per-axis MAE / RMSE of the 3D centre over
// distance, angle and noise for the fused, LiDAR-only, camera-ray and paper methods and the
// monocular baseline, next to the Cramér–Rao bound of each frame's own measurements.
//
//   bench_flange [google-benchmark flags]
//   bench_flange --study [--frames N] [--seed S] [--no-face-test]   (LIDARLOC_FLANGE_STUDY_VERBOSE=1: print the
//                                                 frames whose fused error exceeds 3 cm)
//   bench_flange --stray-study [--frames N] [--seed S]   scenes with stray circles of a flange
//                                                 circle's pixel radius (sim/flange_scenes.hpp):
//                                                 found / found-but-wrong / ambiguous, the LiDAR
//                                                 face test off and on (docs/algorithms/flange.md)
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "lidarloc/flange/locator.hpp"
#include "lidarloc/flange/monocular.hpp"
#include "lidarloc/sim/flange_scenes.hpp"
#include "lidarloc/sim/lidar_simulator.hpp"

using namespace lidarloc;

namespace {

struct Frame {
  sim::FlangeSceneTruth truth;
  PointCloud<float> cloud;
  std::vector<CircleCandidate> circles;
};

bool make_frame(const sim::FlangeSceneParams& sp, double sigma, Rng& rng, sim::Scene& scene, Frame& f) {
  f.truth = sim::make_flange_scene(sp, rng, scene);
  if (!f.truth.ok) return false;
  sim::LidarSimulator lidar(sim::rs16_model(sigma));
  sim::LidarFrame<float> lf;
  lidar.simulate(scene, Rigid3d::Identity(), rng, lf);
  f.cloud = lf.cloud;
  sim::simulate_flange_candidates(f.truth, sp, rng, f.circles);
  return true;
}

const std::vector<Frame>& bench_frames() {
  static std::vector<Frame> frames = [] {
    std::vector<Frame> v;
    sim::FlangeSceneParams sp;
    Rng rng(42);
    sim::Scene scene;
    Frame f;
    while (v.size() < 32)
      if (make_frame(sp, 0.02, rng, scene, f)) v.push_back(f);
    return v;
  }();
  return frames;
}

void BM_FlangeLocate(benchmark::State& state) {
  const std::vector<Frame>& frames = bench_frames();
  FlangeLocatorParams p;
  p.method = static_cast<FlangeFitMethod>(state.range(0));
  FlangeLocator<float> loc(p);
  const sim::FlangeSceneParams sp;
  loc.set_camera(sp.camera, sp.T_cam_lidar);
  for (const Frame& f : frames) loc.locate(f.cloud.view(), Span<const CircleCandidate>(f.circles.data(), f.circles.size()));
  std::size_t k = 0, found = 0, points = 0;
  for (auto _ : state) {
    const Frame& f = frames[k++ % frames.size()];
    const FlangeLocation& r = loc.locate(f.cloud.view(), Span<const CircleCandidate>(f.circles.data(), f.circles.size()));
    found += r.found();
    points += f.cloud.size();
    benchmark::DoNotOptimize(r.center_cam.data());
  }
  state.SetLabel(to_string(p.method));
  state.counters["found_share"] = benchmark::Counter(double(found) / double(std::max<std::size_t>(k, 1)));
  state.counters["points"] = benchmark::Counter(double(points) / double(std::max<std::size_t>(k, 1)));
}
BENCHMARK(BM_FlangeLocate)
    ->Arg(int(FlangeFitMethod::fused))
    ->Arg(int(FlangeFitMethod::rim))
    ->Arg(int(FlangeFitMethod::camera_ray))
    ->Arg(int(FlangeFitMethod::paper))
    ->Unit(benchmark::kMicrosecond);

/// The projection alone (the first stage), for the breakdown.
void BM_FlangeProjection(benchmark::State& state) {
  const std::vector<Frame>& frames = bench_frames();
  const sim::FlangeSceneParams sp;
  LidarCameraProjector<float> proj;
  Rigid3<float> T = Rigid3<float>::Identity();
  T.linear() = sp.T_cam_lidar.linear().cast<float>();
  T.translation() = sp.T_cam_lidar.translation().cast<float>();
  proj.set_camera(sp.camera.cast<float>(), T);
  ProjectedPoints<float> out;
  ProjectionParams pw;
  pw.min_depth_m = 0.2;
  pw.max_depth_m = 3.5;
  std::size_t k = 0;
  for (auto _ : state) {
    proj.project(frames[k++ % frames.size()].cloud.view(), pw, out);
    benchmark::DoNotOptimize(out.index.data());
  }
}
BENCHMARK(BM_FlangeProjection)->Unit(benchmark::kMicrosecond);

// ---------------------------------------------------------------------------------------------
// Study.

struct Stats {
  std::size_t n = 0, tried = 0, wrong = 0;  ///< wrong: found but > 5 cm off (the wrong flange or a wrong centre)
  double abs[3] = {0, 0, 0}, sq[3] = {0, 0, 0}, crb[3] = {0, 0, 0};
  std::size_t crb_n = 0;
  void add(const Eigen::Vector3d& e) {
    ++n;
    wrong += e.norm() > 0.05;
    for (int i = 0; i < 3; ++i) {
      abs[i] += std::abs(e(i));
      sq[i] += e(i) * e(i);
    }
  }
  void add_crb(const Eigen::Matrix3d& c) {
    ++crb_n;
    for (int i = 0; i < 3; ++i) crb[i] += c(i, i);
  }
  double mae(int i) const { return n ? abs[i] / double(n) : NAN; }
  double rmse(int i) const { return n ? std::sqrt(sq[i] / double(n)) : NAN; }
  double crb_rms(int i) const { return crb_n ? std::sqrt(crb[i] / double(crb_n)) : NAN; }
};

enum Method { fused, rim, camera_ray, paper, mono_radius, mono_conic, methods };
const char* kNames[methods] = {"fused", "rim (LiDAR only)", "camera_ray", "paper (fixed-R circle on face pts)",
                               "monocular pinhole radius", "monocular conic"};

struct Cell {
  Stats s[methods];
};

void print_row(const char* label, const Stats& s, bool with_crb) {
  std::printf("| %s | %zu/%zu | %zu | %.1f / %.1f / %.1f | %.1f / %.1f / %.1f |", label, s.n, s.tried, s.wrong, 1e3 * s.mae(0), 1e3 * s.mae(1),
              1e3 * s.mae(2), 1e3 * s.rmse(0), 1e3 * s.rmse(1), 1e3 * s.rmse(2));
  if (with_crb) std::printf(" %.1f / %.1f / %.1f |", 1e3 * s.crb_rms(0), 1e3 * s.crb_rms(1), 1e3 * s.crb_rms(2));
  else std::printf(" |");
  std::printf("\n");
}

/// Runs every method on `frames` frames of `sp` at range noise σ; per-method stats into `cell`
/// (and into the distance × angle bins when given).
bool g_face_test = true;  ///< --no-face-test: the candidate stage's weight rule alone (the figures before the LiDAR face test)

void run_study(sim::FlangeSceneParams sp, double sigma, int frames, std::uint64_t seed, Cell& cell, Cell (*bins)[3] = nullptr) {
  Rng rng(seed);
  sim::Scene scene;
  Frame f;
  FlangeLocator<float> loc[4];
  const FlangeFitMethod ms[4] = {FlangeFitMethod::fused, FlangeFitMethod::rim, FlangeFitMethod::camera_ray, FlangeFitMethod::paper};
  for (int m = 0; m < 4; ++m) {
    FlangeLocatorParams p;
    p.method = ms[m];
    p.fit.range_sigma_m = sigma;
    p.candidates.face_test.enabled = g_face_test;
    loc[m].set_params(p);
    loc[m].set_camera(sp.camera, sp.T_cam_lidar);
  }
  for (int k = 0; k < frames; ++k) {
    if (!make_frame(sp, sigma, rng, scene, f)) continue;
    const sim::FlangeTruth& t = f.truth.flanges[1];
    const double depth = t.center_cam.z(), yaw = std::abs(f.truth.yaw_rad);
    Cell* bin = nullptr;
    if (bins) {
      const int di = std::min(2, std::max(0, int((depth - 1.0) / 0.5)));
      const int ai = std::min(2, std::max(0, int(yaw / deg_to_rad(15.0))));
      bin = &bins[di][ai];
    }
    auto record = [&](int m, bool ok, const Eigen::Vector3d& c, const Eigen::Matrix3d* cov) {
      for (Cell* c2 : {&cell, bin}) {
        if (!c2) continue;
        ++c2->s[m].tried;
        if (!ok) continue;
        c2->s[m].add(c - t.center_cam);
        if (cov) c2->s[m].add_crb(*cov);
      }
    };
    const Span<const CircleCandidate> circles(f.circles.data(), f.circles.size());
    for (int m = 0; m < 4; ++m) {
      const FlangeLocation& r = loc[m].locate(f.cloud.view(), circles);
      if (m == 0 && std::getenv("LIDARLOC_FLANGE_STUDY_VERBOSE") && r.found() && (r.center_cam - t.center_cam).norm() > 0.03) {
        std::fprintf(stderr, "sigma %.3f frame %d err %.3f depth %.2f yaw %.1f target_px %.1f %.1f r_px %.1f rims %zu/%zu face %zu rings %zu\n",
                     sigma, k, (r.center_cam - t.center_cam).norm(), depth, rad_to_deg(f.truth.yaw_rad), r.target_px.x(),
                     r.target_px.y(), r.outer_radius_px, r.outer_rim_points, r.inner_rim_points, r.inliers, r.rings);
        for (const CircleCandidate& c : f.circles) std::fprintf(stderr, "  circle %.1f %.1f %.1f (%.1f)\n", c.u, c.v, c.r, c.score);
        std::fprintf(stderr, "  truth right %.1f %.1f a %.1f; left %.1f %.1f\n", t.outer_image.center.x(), t.outer_image.center.y(),
                     t.outer_image.a, f.truth.flanges[0].outer_image.center.x(), f.truth.flanges[0].outer_image.center.y());
      }
      const bool has_cov = r.found() && r.center_covariance_cam.trace() > 0;
      record(m, r.found(), r.center_cam, has_cov ? &r.center_covariance_cam : nullptr);
    }
    // Monocular: the same candidate selection (the fused locator's, LiDAR-depth radius filter).
    const FlangeCandidateResult& sel = loc[0].candidates();
    for (int m = 0; m < 2; ++m) {
      const MonocularFlangeResult mr = locate_flange_monocular(sel, circles, 1, sp.camera, sp.geometry,
                                                               m == 0 ? MonocularMethod::pinhole_radius : MonocularMethod::conic);
      record(mono_radius + m, sel.ok() && mr.ok, mr.center_cam, nullptr);
    }
  }
}

/// Outcome counts of the fused locator over scenes with stray circles.
struct StrayOutcome {
  std::size_t frames = 0, found = 0, wrong = 0, ambiguous = 0, other = 0, strays = 0, strays_passed = 0;
  double worst_found_m = 0;
};

/// Fused locator (defaults, face test `face_test`) over `frames` scenes of `sp`: found within
/// 5 cm of the right flange, found-but-wrong (> 5 cm: the wrong flange or a wrong centre),
/// ambiguous, other refusals.
StrayOutcome run_stray_study(const sim::FlangeSceneParams& sp, bool face_test, int frames, std::uint64_t seed) {
  StrayOutcome o;
  Rng rng(seed);
  sim::Scene scene;
  Frame f;
  FlangeLocatorParams p;
  p.candidates.face_test.enabled = face_test;
  FlangeLocator<float> loc(p);
  loc.set_camera(sp.camera, sp.T_cam_lidar);
  const bool verbose = std::getenv("LIDARLOC_FLANGE_STUDY_VERBOSE") != nullptr;
  for (int k = 0; k < frames; ++k) {
    if (!make_frame(sp, 0.02, rng, scene, f)) continue;
    ++o.frames;
    o.strays += f.truth.strays.size();
    const FlangeLocation& r = loc.locate(f.cloud.view(), Span<const CircleCandidate>(f.circles.data(), f.circles.size()));
    const double err = (r.center_cam - f.truth.flanges[1].center_cam).norm();
    if (r.found() && err <= 0.05) {
      ++o.found;
      o.worst_found_m = std::max(o.worst_found_m, err);
    } else if (r.found()) {
      ++o.wrong;
    } else if (r.status == FlangeStatus::ambiguous) {
      ++o.ambiguous;
    } else {
      ++o.other;
    }
    if (verbose && ((r.found() && err > 0.05) || r.status == FlangeStatus::ambiguous)) {
      std::fprintf(stderr, "face test %d frame %d: %s err %.3f depth %.2f yaw %.1f (%s)\n", int(face_test), k, to_string(r.status), err,
                   f.truth.flanges[1].center_cam.z(), rad_to_deg(f.truth.yaw_rad), r.reason);
      for (const sim::StrayCircleTruth& st : f.truth.strays)
        std::fprintf(stderr, "  stray %s %.1f %.1f r %.1f hole %d ratio %.2f\n", sim::to_string(st.kind), st.pixel.x(), st.pixel.y(),
                     st.radius_px, int(st.mimics_hole), st.depth_ratio);
    }
  }
  return o;
}

int stray_study(int frames, std::uint64_t seed) {
  std::printf("## Stray circles of a flange circle's pixel radius: %d frames per row, seed %llu\n\n", frames,
              static_cast<unsigned long long>(seed));
  std::printf("Fused locator, defaults, sigma = 20 mm; the default rig scenes (Poisson(1.5) spurious circles of any radius) plus "
              "the strays of the row. found = within 5 cm of the right flange; wrong = found but > 5 cm off (the wrong flange or "
              "a wrong centre). before = the LiDAR face test off (the candidate stage's weight rule alone), after = on.\n\n");
  std::printf("| strays per scene | frames | found before / after | found-but-wrong before / after | ambiguous before / after | other refusals before / after |\n|---|---|---|---|---|---|\n");
  struct Row {
    const char* label;
    double objects, artefacts;
  };
  const Row rows[] = {{"none (default scenes)", 0, 0},
                      {"bolt heads / pipe ends, Poisson(1)", 1, 0},
                      {"image artefacts, Poisson(1)", 0, 1},
                      {"both, Poisson(0.5) each", 0.5, 0.5},
                      {"both, Poisson(1) each", 1, 1}};
  for (const Row& row : rows) {
    sim::FlangeSceneParams sp;
    sp.stray_object_mean = row.objects;
    sp.stray_artefact_mean = row.artefacts;
    const StrayOutcome b = run_stray_study(sp, false, frames, seed), a = run_stray_study(sp, true, frames, seed);
    auto pct = [&](std::size_t n) { return 100.0 * double(n) / double(std::max<std::size_t>(b.frames, 1)); };
    std::printf("| %s | %zu | %.1f %% / %.1f %% | %zu / %zu | %.1f %% / %.1f %% | %.1f %% / %.1f %% |\n", row.label, b.frames, pct(b.found),
                pct(a.found), b.wrong, a.wrong, pct(b.ambiguous), pct(a.ambiguous), pct(b.other), pct(a.other));
  }
  std::printf("\n");
  return 0;
}

int study(int frames, std::uint64_t seed) {
  sim::FlangeSceneParams sp;
  std::printf("## Simulation study: %d frames per noise level, seed %llu, LiDAR face test %s\n\n", frames,
              static_cast<unsigned long long>(seed), g_face_test ? "on" : "off");
  std::printf("Errors of the right flange's 3D centre, camera frame (X right, Y down, Z depth), mm. "
              "found = located / frames. CRB = RMS over found frames of the Cramér–Rao σ of the frame's own "
              "measurements (inverse Fisher information of the joint fit).\n\n");
  for (const double sigma : {0.01, 0.02, 0.03}) {
    Cell cell;
    Cell bins[3][3];
    run_study(sp, sigma, sigma == 0.02 ? frames : frames / 2, seed + std::uint64_t(sigma * 1000), cell, sigma == 0.02 ? bins : nullptr);
    std::printf("### σ = %.0f mm, depth 1.0–2.5 m, yaw 0–45°\n\n", sigma * 1e3);
    std::printf("| method | found | found-but-wrong (> 5 cm) | MAE X / Y / Z | RMSE X / Y / Z | CRB X / Y / Z |\n|---|---|---|---|---|---|\n");
    for (int m = 0; m < methods; ++m) print_row(kNames[m], cell.s[m], m <= rim);
    std::printf("\n");
    if (sigma != 0.02) continue;
    std::printf("### σ = 20 mm by depth and yaw (fused / paper / monocular conic: MAE X / Y / Z)\n\n");
    std::printf("| depth \\ yaw | 0–15° | 15–30° | 30–45° |\n|---|---|---|---|\n");
    const char* dl[3] = {"1.0–1.5 m", "1.5–2.0 m", "2.0–2.5 m"};
    for (int d = 0; d < 3; ++d) {
      std::printf("| %s |", dl[d]);
      for (int a = 0; a < 3; ++a) {
        const Stats& s = bins[d][a].s[fused];
        const Stats& p = bins[d][a].s[paper];
        const Stats& c = bins[d][a].s[mono_conic];
        std::printf(" %.1f/%.1f/%.1f · %.0f/%.0f/%.0f · %.0f/%.0f/%.0f (n=%zu/%zu) |", 1e3 * s.mae(0), 1e3 * s.mae(1), 1e3 * s.mae(2),
                    1e3 * p.mae(0), 1e3 * p.mae(1), 1e3 * p.mae(2), 1e3 * c.mae(0), 1e3 * c.mae(1), 1e3 * c.mae(2), s.n, s.tried);
      }
      std::printf("\n");
    }
    std::printf("\n");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const bool strays = std::strcmp(argv[i], "--stray-study") == 0;
    if (std::strcmp(argv[i], "--study") != 0 && !strays) continue;
    int frames = 300;
    std::uint64_t seed = 1;
    for (int j = 1; j + 1 < argc; ++j) {
      if (std::strcmp(argv[j], "--frames") == 0) frames = std::max(2, std::atoi(argv[j + 1]));
      if (std::strcmp(argv[j], "--seed") == 0) seed = std::strtoull(argv[j + 1], nullptr, 10);
    }
    for (int j = 1; j < argc; ++j)
      if (std::strcmp(argv[j], "--no-face-test") == 0) g_face_test = false;
    return strays ? stray_study(frames, seed) : study(frames, seed);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
