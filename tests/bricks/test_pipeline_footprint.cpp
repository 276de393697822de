// BrickPipeline's pile centre from the known footprint (BrickPipelineParams::footprint_center):
// piles seen from beyond an end of the row, on the simulated arena (sim/arena.hpp), truth the
// simulator's pile centres.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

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
  // The detector's centre (the mean of the faces seen) is pulled toward the near end; the
  // footprint's middle is not.
  // Measured (g++ -O2): 0.107 / 0.265 m against 0.128 / 0.302 m, 48 piles in 83 frames.
  CHECK(footprint_test_mean(e.footprint) < 0.92 * footprint_test_mean(e.detector));
  CHECK(fp_max < 0.3);
}

TEST_CASE("brick pipeline: footprint_min_coherence is validated",
          "[bricks][pipeline][footprint]") {
  lidarloc::BrickPipelineParams p;
  p.footprint_min_coherence = 1.5;
  CHECK(p.validate().message().find("footprint_min_coherence") != std::string::npos);
  p.footprint_min_coherence = 0.5;
  CHECK(p.validate().ok());
}
