// Adjacent piles (issue 17): a pile observation must not combine segments of two piles. The
// footprint window of pile_extent_check on constructed segments (closed form), and the pipeline
// on arenas whose neighbouring piles are 1.5 m apart (sim/arena.hpp pile_gap_m = 0.1, red beside
// green) and 1.9 m apart (the thesis's layout), LiDAR-only and with colour, the pattern gate off
// (the detector alone, as before any pattern estimate exists): no observation between two piles.
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/bricks/detail/pile_footprint.hpp"
#include "lidarloc/bricks/pipeline.hpp"
#include "lidarloc/sim/arena.hpp"
#include "lidarloc/sim/arena_camera.hpp"
#include "lidarloc/sim/camera_renderer.hpp"
#include "lidarloc/sim/lidar_simulator.hpp"

using namespace lidarloc;

namespace {

struct AdjacentOutcome {
  std::size_t piles = 0;     ///< reported piles
  std::size_t between = 0;   ///< > 0.5 m from its own pile, within 1.5 m of it and of another pile
  std::size_t combined = 0;  ///< this frame's members are segments of two piles (majority labels)
  std::size_t split = 0;     ///< hypotheses cut to one pile (BrickFrameResult::piles_split)
  std::size_t wrong = 0;     ///< > 0.5 m from its own pile's centre
};

/// The first loop round the piles (frames 0–109) of arena `seed` with neighbouring piles
/// `gap_m` apart at their ends; the pattern gate off unless `gate`.
AdjacentOutcome run_adjacent(std::uint64_t seed, double gap_m, bool checks, bool colour, bool gate = false) {
  sim::ArenaParams ap;
  ap.seed = seed;
  ap.frames = 200;
  ap.pile_gap_m = gap_m;
  sim::MbzircArena arena(ap);
  sim::LidarSimulator lidar(sim::LidarModel::vlp16());
  sim::LidarFrame<float> f;
  Rng rng(seed ^ 0x6c69646172ULL);
  BrickPipelineParams pp = BrickPipelineParams::with_arena(-30, 30, -20, 20);
  pp.pile_gap_m = gap_m;
  if (!gate) pp.pattern_gate_m = 0.0;
  pp.pile_extent_check = pp.pile_overlap_check = checks;
  BrickPipeline<float> pipe(pp);
  const PinholeCamera<double> camera = sim::arena_camera();
  const Rigid3d T_cam_lidar = sim::arena_T_cam_lidar(deg_to_rad(90.0)), T_lidar_cam = T_cam_lidar.inverse();
  if (colour) REQUIRE(pipe.set_camera(camera, T_cam_lidar).ok());
  const std::vector<Rgb8> albedo = colour ? sim::arena_albedo(arena) : std::vector<Rgb8>{};
  sim::CameraRenderer renderer;
  Rng image_rng(seed ^ 0x63616d657261ULL);
  Image image;
  AdjacentOutcome o;
  for (std::size_t k = 0; k < 110; ++k) {
    arena.set_frame(k);
    const Rigid3d& T = arena.sensor_pose(k);
    lidar.simulate(arena.scene(), T, rng, f);
    BrickFrameResult r;
    if (colour) {
      renderer.render(arena.scene(), Span<const Rgb8>(albedo.data(), albedo.size()), camera, T * T_lidar_cam, {}, image_rng, image);
      r = pipe.process(f.cloud.view(), T, &image);
    } else {
      r = pipe.process(f.cloud.view(), T);
    }
    REQUIRE(r.ok());
    o.split += r.piles_split;
    for (std::size_t i = 0; i < pipe.piles().size(); ++i) {
      const BrickPile& p = pipe.piles()[i];
      ++o.piles;
      const double own = (p.center - arena.pile_center(p.colour)).norm();
      double other = 1e9;
      for (std::size_t c = 0; c < kBrickColourCount; ++c)
        if (BrickClass(c) != p.colour) other = std::min(other, (p.center - arena.pile_center(BrickClass(c))).norm());
      o.between += own > 0.5 && own < 1.5 && other < 1.5;
      o.wrong += own > 0.5;
      // The true pile of each member segment of this frame (majority of its points' labels).
      std::array<int, kBrickColourCount> from{};
      for (const std::uint32_t m : pipe.pile_members(i)) {
        const auto& ls = pipe.line_segments()[pipe.segments()[m].segment];
        std::array<int, kBrickColourCount + 1> votes{};
        for (const std::uint32_t q : pipe.line_points(ls)) {
          const sim::ArenaPrimitiveTruth t = arena.truth(f.label[q]);
          ++votes[t.pile >= 0 ? std::size_t(t.pile) : kBrickColourCount];
        }
        std::size_t best = 0;
        for (std::size_t v = 1; v < votes.size(); ++v)
          if (votes[v] > votes[best]) best = v;
        if (best < kBrickColourCount) ++from[best];
      }
      int piles_hit = 0;
      for (const int n : from) piles_hit += n > 0;
      o.combined += piles_hit >= 2;
    }
  }
  return o;
}

}  // namespace

TEST_CASE("pile_footprint_window: the members one pile can hold, closed form", "[bricks][footprint]") {
  // A red pile (1.5 m: four 0.3 m bricks, 0.1 m gaps) along 20° centred at C, its front faces in
  // two layers, and beyond a 0.1 m gap the red-length pieces of the green pile next to it.
  const double phi = deg_to_rad(20.0);
  const Eigen::Vector2d u(std::cos(phi), std::sin(phi)), nrm(-u.y(), u.x()), C(-18.0, 2.0);
  std::vector<Eigen::Vector2d> a, b;
  for (int layer = 0; layer < 2; ++layer)
    for (int i = 0; i < 4; ++i) {
      const double s = -0.75 + 0.4 * i;
      a.push_back(C + s * u + 0.1 * nrm);
      b.push_back(C + (s + 0.3) * u + 0.1 * nrm);
    }
  const std::size_t red = a.size();
  const auto ends = [&](std::size_t k, Eigen::Vector2d& p, Eigen::Vector2d& q) {
    p = a[k];
    q = b[k];
  };
  std::vector<std::uint32_t> keep;
  std::vector<Eigen::Vector3d> scratch;
  // The red pile alone fits: every member kept.
  CHECK(detail::pile_footprint_window(red, ends, 1.5, 0.15, keep, scratch));
  CHECK(keep.size() == red);
  // Green pieces 0.85–1.15 and 1.25–1.55 m along (the green pile starts 0.1 m after the red end).
  for (const double s : {0.85, 1.25, 0.85}) {
    a.push_back(C + s * u + 0.1 * nrm);
    b.push_back(C + (s + 0.3) * u + 0.1 * nrm);
  }
  CHECK_FALSE(detail::pile_footprint_window(a.size(), ends, 1.5, 0.15, keep, scratch));
  REQUIRE(keep.size() == red);  // the window with the most segment length: the red pile
  for (std::size_t k = 0; k < red; ++k) CHECK(keep[k] == k);
  // End faces only (the row seen end-on; all across it, so their own direction is across): the
  // axis from their places along the row, same cut — four red end faces, two green ones.
  std::vector<Eigen::Vector2d> ea, eb;
  for (const double s : {1.25, 1.55, -0.75, -0.45, -0.05, 0.45}) {
    ea.push_back(C + s * u - 0.1 * nrm);
    eb.push_back(C + s * u + 0.1 * nrm);
  }
  const auto eends = [&](std::size_t k, Eigen::Vector2d& p, Eigen::Vector2d& q) {
    p = ea[k];
    q = eb[k];
  };
  CHECK_FALSE(detail::pile_footprint_window(ea.size(), eends, 1.5, 0.15, keep, scratch));
  REQUIRE(keep.size() == 4);
  for (std::size_t k = 0; k < 4; ++k) CHECK(keep[k] == k + 2);
  // No members: fits.
  CHECK(detail::pile_footprint_window(0, ends, 1.5, 0.15, keep, scratch));
  CHECK(keep.empty());
}

TEST_CASE("adjacent piles 1.5 m apart: no pile observation between two piles (LiDAR only, no pattern gate)",
          "[bricks][pipeline][adjacent]") {
  AdjacentOutcome off, on;
  for (const std::uint64_t seed : {1ull, 2ull}) {
    const AdjacentOutcome a = run_adjacent(seed, 0.1, false, false), b = run_adjacent(seed, 0.1, true, false);
    off.piles += a.piles;
    off.between += a.between;
    off.combined += a.combined;
    on.piles += b.piles;
    on.between += b.between;
    on.combined += b.combined;
    on.split += b.split;
  }
  INFO("without the checks: " << off.piles << " piles, " << off.between << " between two piles, " << off.combined
                                    << " combining two; with it: " << on.piles << ", " << on.between << ", " << on.combined
                                    << " (" << on.split << " hypotheses cut)");
  CHECK(off.between + off.combined > 0);  // the failure is there without the checks
  CHECK(on.between == 0);
  CHECK(on.combined == 0);
  CHECK(on.split > 0);
  CHECK(on.piles >= off.piles * 9 / 10);  // the piles are still reported
}

TEST_CASE("adjacent piles: 1.5 m apart with colour, and the thesis's 1.9 m layout with the pattern gate",
          "[bricks][pipeline][adjacent]") {
  const AdjacentOutcome colour = run_adjacent(1, 0.1, true, true);
  INFO("1.5 m with colour, no gate: " << colour.piles << " piles, " << colour.between << " between two piles, "
                                      << colour.combined << " combining two");
  CHECK(colour.piles > 50);
  CHECK(colour.between == 0);
  // The default pipeline (pattern gate on): no wrong pile at all, 1.9 m and 1.5 m apart.
  for (const double gap : {0.5, 0.1}) {
    const AdjacentOutcome d = run_adjacent(3, gap, true, false, true);
    INFO("gap " << gap << " m, gate on: " << d.piles << " piles, " << d.wrong << " wrong, " << d.combined << " combining two");
    CHECK(d.piles > 50);
    CHECK(d.wrong == 0);
    CHECK(d.combined == 0);
  }
}

TEST_CASE("adjacent piles: parameters", "[bricks][pipeline][adjacent]") {
  BrickPipelineParams p;
  p.pile_extent_tolerance_m = -0.1;
  CHECK(std::string(p.invalid_reason()).find("pile_extent_tolerance_m") != std::string::npos);
  p = BrickPipelineParams{};
  p.pile_gap_m = -1.0;
  CHECK(std::string(p.invalid_reason()).find("pile_gap_m") != std::string::npos);
  sim::ArenaParams ap;
  ap.pile_gap_m = 0.05;
  CHECK_FALSE(ap.validate().ok());
  // The layout: k_pile of Table 4.1 at the default gap; 1.4 + g between the red and green centres.
  const BrickPatternModel m = BrickPatternModel::mbzirc2020(), close = BrickPatternModel::mbzirc2020(0.1);
  for (std::size_t c = 0; c < kBrickColourCount; ++c) CHECK(m.pile_offsets_m[c] == kPileOffsetsM[c]);
  CHECK(close.pile_offsets_m[1] - close.pile_offsets_m[0] == Approx(1.5));
  CHECK(close.pile_offsets_m[2] - close.pile_offsets_m[1] == Approx(1.35));
  CHECK(close.pile_offsets_m[3] - close.pile_offsets_m[2] == Approx(1.6));
  // Bricks follow their piles: the red pile's far end 0.1 m before the green pile's near end.
  double red_hi = -1e9, green_lo = 1e9;
  for (const PatternBrick& br : close.bricks) {
    if (br.colour == BrickClass::red) red_hi = std::max(red_hi, br.along_m + 0.5 * br.length_m);
    if (br.colour == BrickClass::green) green_lo = std::min(green_lo, br.along_m - 0.5 * br.length_m);
  }
  CHECK(green_lo - red_hi == Approx(0.1));
}
