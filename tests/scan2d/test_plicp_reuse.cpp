// PlicpMatcher's per-match caches (round 8: the covariance's per-bin unit bearings and touched
// columns, stamped per match; the k-point line fits, stamped per match) must not leak from one
// match into the next. Oracle: a fresh matcher per pair. One matcher runs a sequence of pairs of
// different references and sizes (1081 → 360 → 1081 beams, so bins a previous reference filled
// are read again), with the defaults, the dense preset (fitted lines) and point-to-point; every
// result field must equal the fresh matcher's exactly (the same code on the same data: any
// difference is stale state).
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/scan2d/plicp.hpp"
#include "lidarloc/sim/scan_simulator_2d.hpp"
#include "plicp_test_beams.hpp"

using namespace lidarloc;

namespace {

struct ReusePair {
  PolarScan<double> ref, sens;
};

std::vector<ReusePair> plicp_reuse_pairs() {
  Rng rng(4242);
  Scene2D room = Scene2D::room(9.0, 6.0);
  room.add_box(5.5, 1.0, 6.2, 1.6);
  std::vector<ReusePair> out;
  for (int n : {1081, 360, 1081, 360, 1081}) {
    const Pose2d at = test::plicp_test_pose(rng, 2.0, 7.0, 1.5, 4.5, -3.0, 3.0);
    const Pose2d motion = test::plicp_test_pose(rng, -0.12, 0.12, -0.08, 0.08, -0.08, 0.08);
    const LaserScan a = simulate_scan(room, at, test::plicp_test_beams(n, 0.01), &rng);
    const LaserScan b = simulate_scan(room, at * motion, test::plicp_test_beams(n, 0.01), &rng);
    ReusePair p;
    REQUIRE(p.ref.assign(a).ok());
    REQUIRE(p.sens.assign(b).ok());
    out.push_back(std::move(p));
  }
  return out;
}

void require_same_plicp_result(const PlicpResult<double>& a, const PlicpResult<double>& b) {
  CHECK(a.status == b.status);
  CHECK(a.T_ref_sens.x == b.T_ref_sens.x);
  CHECK(a.T_ref_sens.y == b.T_ref_sens.y);
  CHECK(a.T_ref_sens.yaw == b.T_ref_sens.yaw);
  CHECK(a.iterations == b.iterations);
  CHECK(a.coarse_iterations == b.coarse_iterations);
  CHECK(a.valid_correspondences == b.valid_correspondences);
  CHECK(a.candidate_correspondences == b.candidate_correspondences);
  CHECK(a.mean_error_m == b.mean_error_m);
  for (int i = 0; i < 9; ++i) CHECK(a.covariance(i) == b.covariance(i));
  for (int i = 0; i < 3; ++i) CHECK(a.hessian_eigenvalues(i) == b.hessian_eigenvalues(i));
  CHECK(a.translation_conditioning == b.translation_conditioning);
}

}  // namespace

TEST_CASE("PLICP: a reused matcher gives every field of a fresh one (no cache leaks between matches)",
          "[scan2d][plicp][reuse]") {
  const std::vector<ReusePair> pairs = plicp_reuse_pairs();
  PlicpParams p2p;
  p2p.metric = IcpMetric::point_to_point;
  for (const PlicpParams& prm : {PlicpParams{}, PlicpParams::dense_scan(), p2p}) {
    PlicpMatcher<double> reused(prm);
    for (int round = 0; round < 2; ++round) {
      for (const ReusePair& p : pairs) {
        PlicpMatcher<double> fresh(prm);
        const PlicpResult<double> want = fresh.match(p.ref, p.sens, Pose2d());
        const PlicpResult<double> got = reused.match(p.ref, p.sens, Pose2d());
        if (want.ok()) CHECK(want.covariance.norm() > 0);  // (computed: the caches were used)
        require_same_plicp_result(got, want);
      }
    }
  }
}
