// Certified correspondences (PlicpMatcher::set_certified_search): a point whose previous j1 is
// provably still the nearest in its window skips the search. The certificate must reproduce the
// search's answer exactly — not the true nearest point, which the jump tables can miss (the
// brute-force test in test_plicp.cpp accepts 2 % disagreement) — so the oracle here is the same
// matcher with certification off: every iteration's correspondences (max_iterations = 1, 2, …:
// the perturbation sequence of one match), every result field, on scans chosen to stress the
// certificate: 180° scans (windows cut at the scan ends), full-circle scans (virtual indices
// across the seam), 1081 dense beams, noise-free scans of identical beams (exact ties at the
// start) and a near-circular room seen from its centre (many reference points at nearly the
// same distance).
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/scan2d/plicp.hpp"
#include "lidarloc/sim/scan_simulator_2d.hpp"

using namespace lidarloc;

namespace {

ScanSimulator2DParams cert_test_beams(int n, double fov_deg, double sigma) {
  ScanSimulator2DParams p;
  p.beam_count = n;
  const double fov = deg_to_rad(fov_deg);
  const bool full = fov_deg >= 360.0;
  p.angle_min_rad = -fov / 2;
  p.angle_increment_rad = full ? fov / n : fov / (n - 1);
  p.range_noise_sigma_m = sigma;
  return p;
}

struct CertTestCase {
  Scene2D scene;
  Pose2d at, motion;
  int beams;
  double fov_deg, sigma;
};

// Compares the certified matcher with the plain one on one pair after 1, 2, … iterations and
// after the full match; returns the certified searches skipped.
template <typename S>
long cert_test_compare(const CertTestCase& tc, const PlicpParams& params, Rng& rng, int& compared) {
  const LaserScan ref = simulate_scan(tc.scene, tc.at, cert_test_beams(tc.beams, tc.fov_deg, tc.sigma), &rng);
  const LaserScan sens = simulate_scan(tc.scene, tc.at * tc.motion, cert_test_beams(tc.beams, tc.fov_deg, tc.sigma), &rng);
  PolarScan<S> a, b;
  REQUIRE(a.assign(ref).ok());
  REQUIRE(b.assign(sens).ok());
  long certified = 0;
  for (int iters : {1, 2, 4, 8, 40}) {
    PlicpParams p = params;
    p.max_iterations = iters;
    PlicpMatcher<S> plain(p), cert(p);
    plain.set_certified_search(false);
    const auto rp = plain.match(a, b, Pose2<S>());
    const auto rc = cert.match(a, b, Pose2<S>());
    INFO("beams " << tc.beams << " fov " << tc.fov_deg << " iterations " << iters);
    REQUIRE(rc.status == rp.status);
    REQUIRE(rc.iterations == rp.iterations);
    REQUIRE(rc.coarse_iterations == rp.coarse_iterations);
    REQUIRE(rc.valid_correspondences == rp.valid_correspondences);
    REQUIRE(rc.candidate_correspondences == rp.candidate_correspondences);
    // (margins, not ==: with FMA contraction the two call sites of one d² may round differently)
    CHECK(double(rc.T_ref_sens.x) == Approx(double(rp.T_ref_sens.x)).margin(1e-9));
    CHECK(double(rc.T_ref_sens.y) == Approx(double(rp.T_ref_sens.y)).margin(1e-9));
    CHECK(double(rc.T_ref_sens.yaw) == Approx(double(rp.T_ref_sens.yaw)).margin(1e-9));
    CHECK(rc.mean_error_m == Approx(rp.mean_error_m).margin(1e-12));
    int diff = 0;
    for (std::size_t i = 0; i < b.size(); ++i) diff += cert.correspondence(i) != plain.correspondence(i);
    REQUIRE(diff == 0);
    CHECK(plain.search_stats().certified == 0);
    certified += cert.search_stats().certified;
    ++compared;
  }
  return certified;
}

std::vector<CertTestCase> cert_test_cases(Rng& rng) {
  std::vector<CertTestCase> cases;
  Scene2D room = Scene2D::room(10.0, 7.0);
  room.add_box(6.5, 1.0, 7.2, 1.5);
  Scene2D round_room;
  round_room.add_circle(Eigen::Vector2d(0, 0), 2.0, 720);  // ≈ equidistant from its centre
  round_room.add_box(1.2, -0.2, 1.4, 0.2);                 // (something to lock the rotation)
  for (int k = 0; k < 3; ++k) {
    const double yaw = rng.uniform(-3.1, 3.1), y = rng.uniform(1.5, 5.0), x = rng.uniform(2.0, 7.5);
    const double myaw = rng.uniform(-0.1, 0.1), my = rng.uniform(-0.1, 0.1), mx = rng.uniform(-0.15, 0.15);
    const Pose2d at(x, y, yaw), mo(mx, my, myaw);
    cases.push_back({room, at, mo, 180, 180.0, 0.01});
    cases.push_back({room, at, mo, 360, 360.0, 0.01});
    cases.push_back({room, at, mo, 1081, 270.0, 0.01});
  }
  cases.push_back({room, Pose2d(4.0, 3.0, 3.1), Pose2d(0, 0, 0), 360, 180.0, 0.0});      // identical beams
  cases.push_back({room, Pose2d(4.0, 3.0, 3.1), Pose2d(-0.1, 0.05, 0.1), 720, 360.0, 0.0});  // the seam
  cases.push_back({round_room, Pose2d(0.01, -0.02, 0.3), Pose2d(0.03, 0.02, 0.02), 720, 360.0, 0.002});
  cases.push_back({round_room, Pose2d(0.0, 0.0, 0.0), Pose2d(0.0, 0.0, 0.0), 360, 180.0, 0.0});
  return cases;
}

}  // namespace

TEMPLATE_TEST_CASE("PLICP certified correspondences reproduce the search, iteration by iteration",
                   "[scan2d][plicp][certified]", float, double) {
  Rng rng(2026);
  const std::vector<CertTestCase> cases = cert_test_cases(rng);
  long certified = 0;
  int compared = 0;
  PlicpParams point_to_point;
  point_to_point.metric = IcpMetric::point_to_point;
  for (const PlicpParams& params : {PlicpParams(), PlicpParams::dense_scan(), point_to_point})
    for (const CertTestCase& tc : cases) certified += cert_test_compare<TestType>(tc, params, rng, compared);
  INFO(compared << " comparisons, " << certified << " searches certified");
  CHECK(compared == 3 * int(cases.size()) * 5);
  // The comparison is not vacuous: certificates were used (≈ 170 000 here).
  CHECK(certified > 50000);
}

TEST_CASE("PLICP certified correspondences: empty and degenerate input as without them", "[scan2d][plicp][certified]") {
  // All-NaN sensor scan and a reference of three points: the same failure results either way.
  LaserScan ref, sens;
  ref.angle_min = -1.5f;
  ref.angle_increment = 0.01f;
  ref.range_min = 0.1f;
  ref.range_max = 30.f;
  sens = ref;
  for (int k = 0; k < 300; ++k) {
    ref.ranges.push_back(k % 100 == 50 ? 2.0f : std::nanf(""));
    sens.ranges.push_back(std::nanf(""));
  }
  for (bool on : {false, true}) {
    PlicpMatcher<double> m;
    m.set_certified_search(on);
    const auto r = m.match(ref, sens, Pose2d());
    CHECK(r.status == PlicpStatus::invalid_input);
    CHECK(m.search_stats().certified == 0);
  }
}
