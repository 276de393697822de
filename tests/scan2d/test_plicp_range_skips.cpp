// The correspondence search's exact skips by range (PolarScan range bounds; PlicpMatcher's
// long-walk skips): the bounds are the blocks' true extremes, and near-sensor scans — where the
// skips act — still find the brute-force correspondences.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/scan2d/plicp.hpp"
#include "lidarloc/sim/scan_simulator_2d.hpp"
#include "plicp_test_beams.hpp"

using namespace lidarloc;

namespace {

ScanSimulator2DParams range_skip_test_beams(int n, double fov_deg, double sigma) {
  ScanSimulator2DParams p;
  p.beam_count = n;
  p.angle_min_rad = -deg_to_rad(fov_deg) / 2;
  p.angle_increment_rad = deg_to_rad(fov_deg) / (n - 1);
  p.range_noise_sigma_m = sigma;
  return p;
}

}  // namespace

TEMPLATE_TEST_CASE("PolarScan range bounds are the extremes of the blocks met", "[scan2d][plicp][skips]", float,
                   double) {
  Rng rng(77);
  for (int n : {1, 7, 8, 9, 97, 256, 1081}) {
    LaserScan s;
    s.angle_min = -2.3f;
    s.angle_increment = float(4.6 / n);
    s.range_min = 0.05f;
    s.range_max = 30.f;
    for (int k = 0; k < n; ++k) {
      const double u = rng.uniform01();
      // NaNs, whole empty stretches (an invalid block must not bound anything) and real ranges.
      const bool hole = (k / 8) % 5 == 3;
      s.ranges.push_back(u < 0.15 || hole ? std::numeric_limits<float>::quiet_NaN() : float(rng.uniform(0.06, 29.0)));
    }
    PolarScan<TestType> ps;
    REQUIRE(ps.assign(s).ok());
    const std::size_t B = PolarScan<TestType>::range_block;
    for (int trial = 0; trial < 200; ++trial) {
      std::size_t a = std::size_t(rng.uniform(0, n)), b = std::size_t(rng.uniform(0, n));
      a = std::min(a, std::size_t(n - 1));
      b = std::min(b, std::size_t(n - 1));
      if (a > b) std::swap(a, b);
      // Oracle: the valid ranges of the whole blocks meeting [a, b].
      TestType lo_ref = std::numeric_limits<TestType>::infinity(), hi_ref = -lo_ref;
      for (std::size_t k = a / B * B; k < std::min(std::size_t(n), (b / B + 1) * B); ++k) {
        if (!ps.valid(k)) continue;
        lo_ref = std::min(lo_ref, ps.range(k));
        hi_ref = std::max(hi_ref, ps.range(k));
      }
      TestType lo, hi;
      ps.range_bounds(a, b, lo, hi);
      INFO("n " << n << " [" << a << ", " << b << "]");
      CHECK(lo == lo_ref);
      CHECK(hi == hi_ref);
      if (a == b) {
        CHECK(ps.block_range_min(a) == lo_ref);
        CHECK(ps.block_range_max(a) == hi_ref);
      }
    }
  }
}

TEST_CASE("Near-sensor scans: the search with range skips finds the brute-force correspondences",
          "[scan2d][plicp][skips]") {
  // The sensor 2–20 cm from a box (ranges of centimetres: the angular bound ρ·sin Δθ never
  // stops the walk there) and 1081 beams: the long walks that the skips shorten.
  Scene2D room = Scene2D::room(10.0, 7.0);
  room.add_box(6.5, 1.0, 7.2, 1.5);
  Rng rng(2026);
  int agree = 0, total = 0, near = 0;
  for (int trial = 0; trial < 6; ++trial) {
    // (named draws in g++'s former argument order: yaw, y, x)
    const double yaw = rng.uniform(-3.1, 3.1), wall_gap = rng.uniform(0.02, 0.2), x = rng.uniform(6.6, 7.1);
    const Pose2d a(x, 1.5 + wall_gap, yaw);
    const Pose2d mo = test::plicp_test_pose(rng, -0.05, 0.05, -0.01, 0.01, -0.05, 0.05);
    const LaserScan ref = simulate_scan(room, a, range_skip_test_beams(1081, 270.0, 0.01), &rng);
    const LaserScan sens = simulate_scan(room, a * mo, range_skip_test_beams(1081, 270.0, 0.01), &rng);
    PlicpParams p;
    p.max_iterations = 1;  // the first correspondences, from the same guess
    p.coarse_stride = 1;
    PlicpMatcher<double> fast(p);
    p.use_jump_tables = false;
    PlicpMatcher<double> slow(p);
    fast.match(ref, sens, Pose2d());
    slow.match(ref, sens, Pose2d());
    for (std::size_t i = 0; i < sens.ranges.size(); ++i) {
      const int jf = fast.correspondence(i), js = slow.correspondence(i);
      if (js < 0 && jf < 0) continue;
      ++total;
      agree += jf == js;
      near += sens.ranges[i] < 0.4f;
    }
  }
  INFO(agree << " of " << total << " agree; " << near << " points nearer than 0.4 m");
  CHECK(near > 200);  // the scenes do exercise the near-sensor walks
  CHECK(double(agree) >= 0.99 * double(total));
}
