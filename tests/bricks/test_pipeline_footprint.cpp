// BrickPipeline's pile centre from the known footprint (BrickPipelineParams::footprint_center):
// piles seen from beyond an end of the row, on the simulated arena (sim/arena.hpp), truth the
// simulator's pile centres.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/bricks/detail/pile_footprint.hpp"
#include "lidarloc/bricks/pipeline.hpp"
#include "lidarloc/sim/arena.hpp"
#include "lidarloc/sim/lidar_simulator.hpp"

namespace {

struct FootprintErrors {
  std::vector<double> footprint, detector;  ///< |centre − truth| per reported pile (m)
  std::size_t frames = 0;
};

/// Seed-1 arena frames (the first 110) whose sensor is beyond an end of the pile row (|along| > 4 m in the
/// pattern frame; the row ends at ±3.65 m): each reported pile's error with the footprint
/// centre and with the detector's centre (same run: BrickPile keeps both).
FootprintErrors footprint_errors_beyond_ends() {
  lidarloc::sim::ArenaParams ap;
  ap.seed = 1;
  ap.frames = 200;
  lidarloc::sim::MbzircArena arena(ap);
  lidarloc::sim::LidarSimulator lidar(lidarloc::sim::LidarModel::vlp16());
  lidarloc::sim::LidarFrame<float> f;
  lidarloc::Rng rng(21);
  lidarloc::BrickPipeline<float> pipe(lidarloc::BrickPipelineParams::with_arena(-30, 30, -20, 20));
  const lidarloc::Pose2d G = arena.T_map_pattern();
  FootprintErrors e;
  for (std::size_t k = 0; k < 110; ++k) {  // the first loop round the piles
    const Eigen::Vector2d s = G.inverse() * Eigen::Vector2d(arena.sensor_pose(k).translation().head<2>());
    if (std::abs(s.x()) < 4.0) continue;
    arena.set_frame(k);
    lidar.simulate(arena.scene(), arena.sensor_pose(k), rng, f);
    REQUIRE(pipe.process(f.cloud.view(), arena.sensor_pose(k)).ok());
    ++e.frames;
    for (const lidarloc::BrickPile& p : pipe.piles()) {
      const Eigen::Vector2d truth = arena.pile_center(p.colour);
      e.footprint.push_back((p.center - truth).norm());
      e.detector.push_back((p.detector_center - truth).norm());
    }
  }
  return e;
}

double footprint_test_mean(const std::vector<double>& v) {
  double s = 0.0;
  for (const double x : v) s += x;
  return v.empty() ? 0.0 : s / double(v.size());
}

}  // namespace

TEST_CASE("brick pipeline: pile centres from the known footprint when a pile is seen from one end",
          "[bricks][pipeline][footprint]") {
  const FootprintErrors e = footprint_errors_beyond_ends();
  REQUIRE(e.footprint.size() == e.detector.size());
  const double fp_max = e.footprint.empty() ? 0.0 : *std::max_element(e.footprint.begin(), e.footprint.end());
  const double det_max = e.detector.empty() ? 0.0 : *std::max_element(e.detector.begin(), e.detector.end());
  INFO(e.frames << " frames, " << e.footprint.size() << " piles; error mean / max: footprint "
                << footprint_test_mean(e.footprint) << " / " << fp_max << " m, detector " << footprint_test_mean(e.detector)
                << " / " << det_max << " m");
  CHECK(e.frames >= 20);
  CHECK(e.footprint.size() >= 15);
  // The detector's centre (the mean of the faces seen) is pulled toward the seen end; the
  // footprint's middle is not. On this LiDAR-only stretch the gain is small and depends on the
  // simulated frames, which differ by compiler (g++ -O2: 0.107 / 0.265 m against 0.128 / 0.302 m,
  // 48 piles in 83 frames; clang++ -O2: 0.111 / 0.225 against 0.111 / 0.219 m, 42 in 79) — the
  // false piles it removes are rare (docs/benchmarks.md): here, never worse and never far off.
  CHECK(footprint_test_mean(e.footprint) <= 1.03 * footprint_test_mean(e.detector) + 0.005);
  CHECK(fp_max < 0.3);
}

TEST_CASE("brick pipeline: footprint_min_coherence is validated",
          "[bricks][pipeline][footprint]") {
  lidarloc::BrickPipelineParams p;
  p.footprint_min_coherence = 1.5;
  CHECK(validate(p).message().find("footprint_min_coherence") != std::string::npos);
  p.footprint_min_coherence = 0.5;
  CHECK(validate(p).ok());
}

TEST_CASE("pile_footprint_center: the middle of the members' extent along the row, closed form",
          "[bricks][footprint]") {
  // An orange pile (1.8 m) along 30°, centre C: one long face (1.78 m, 0.1 m in front) and eight
  // 0.2 m end-face pieces at its +end — the pieces of a pile seen from that end.
  const double phi = lidarloc::deg_to_rad(30.0);
  const Eigen::Vector2d u(std::cos(phi), std::sin(phi)), nrm(-u.y(), u.x()), C(-16.4, 0.1);
  std::vector<Eigen::Vector2d> a, b;
  a.push_back(C - 0.89 * u + 0.1 * nrm);
  b.push_back(C + 0.89 * u + 0.1 * nrm);
  for (int k = 0; k < 8; ++k) {
    a.push_back(C + 0.9 * u - 0.1 * nrm);
    b.push_back(C + 0.9 * u + 0.1 * nrm);
  }
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (std::size_t k = 0; k < a.size(); ++k) mean += 0.5 * (a[k] + b[k]);
  mean /= double(a.size());
  const auto ends = [&](std::size_t k, Eigen::Vector2d& p, Eigen::Vector2d& q) {
    p = a[k];
    q = b[k];
  };
  // The mean of the midpoints sits 0.8 m toward the seen end (8 of 9 pieces there).
  CHECK((mean - C).dot(u) == Approx(0.8).margin(1e-9));
  const Eigen::Vector2d c = lidarloc::detail::pile_footprint_center(a.size(), ends, mean, 1.8, 0.5);
  // Along: the middle of [−0.89, 0.9] = 0.005 m; across: the mean's offset stays.
  CHECK((c - C).dot(u) == Approx(0.005).margin(1e-9));
  CHECK((c - C).dot(nrm) == Approx((mean - C).dot(nrm)).margin(1e-9));
  // Members longer than the pile (clutter), directions that disagree, no members: unchanged.
  CHECK((lidarloc::detail::pile_footprint_center(a.size(), ends, mean, 1.5, 0.5) - mean).norm() == 0.0);
  CHECK((lidarloc::detail::pile_footprint_center(a.size(), ends, mean, 1.8, 0.95) - mean).norm() == 0.0);
  CHECK((lidarloc::detail::pile_footprint_center(0, ends, mean, 1.8, 0.5) - mean).norm() == 0.0);
  // All-NaN endpoints: unchanged (no direction).
  const auto nan_ends = [](std::size_t, Eigen::Vector2d& p, Eigen::Vector2d& q) {
    p = q = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  };
  CHECK((lidarloc::detail::pile_footprint_center(3, nan_ends, mean, 1.8, 0.5) - mean).norm() == 0.0);
}
