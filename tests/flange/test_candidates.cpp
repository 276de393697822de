// Candidate circles → left/right flange centres: the paper's fixed-coefficient radius filter and
// the LiDAR-depth filter, K-means split by centre, the weighted centre of eq. (20) against its
// closed form, spurious circles, one flange, degenerate and invalid input.
#include <cmath>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include "flange/flange_test_support.hpp"
#include "lidarloc/camera/projection.hpp"
#include "lidarloc/flange/candidates.hpp"

using namespace lidarloc;
using lidarloc::test::span;

namespace {
// Paper eq. (15): outer 70 mm · 0.91 px/mm = 63.7 px, hole 22.5 mm · 0.91 = 20.475 px.
const double kOuterPx = 63.7, kHolePx = 20.475;

FlangeCandidateParams fixed_params() {
  FlangeCandidateParams p;
  p.radius_filter = RadiusFilter::fixed_scale;
  return p;
}

}  // namespace

TEST_CASE("fixed-scale radius filter classifies outer, hole and rejected circles", "[flange][candidates]") {
  const std::vector<CircleCandidate> c = {
      {300, 360, kOuterPx},        {302, 358, kHolePx},  // left flange
      {900, 350, kOuterPx * 1.1},  {899, 351, kHolePx * 0.9},  // right flange, radii off by 10 %
      {600, 100, 40.0},            {100, 600, 150.0},    // between the bands / too large
      {500, 500, 0.0},             {std::numeric_limits<double>::quiet_NaN(), 10, kOuterPx},
  };
  FlangeCandidateSelector<double> sel;
  const FlangeCandidateResult& r = sel.select(span(c), fixed_params());
  REQUIRE(r.status == CandidateStatus::ok);
  CHECK(r.role[0] == CircleRole::outer);
  CHECK(r.role[1] == CircleRole::hole);
  CHECK(r.role[2] == CircleRole::outer);
  CHECK(r.role[3] == CircleRole::hole);
  for (int i = 4; i < 8; ++i) CHECK(r.role[std::size_t(i)] == CircleRole::rejected);
  CHECK(r.passed == 4);
  // Left/right by u, each the eq. (20) weighted centre: (1.0·outer + 0.6·hole) / 1.6.
  CHECK(r.left().pixel.x() == Approx((300 + 0.6 * 302) / 1.6));
  CHECK(r.left().pixel.y() == Approx((360 + 0.6 * 358) / 1.6));
  CHECK(r.right().pixel.x() == Approx((900 + 0.6 * 899) / 1.6));
  CHECK(r.right().pixel.y() == Approx((350 + 0.6 * 351) / 1.6));
  CHECK(r.left().outer_count == 1);
  CHECK(r.left().hole_count == 1);
  CHECK(r.left().outer_weight_share == Approx(1.0 / 1.6));
  CHECK(r.side[0] == 0);
  CHECK(r.side[2] == 1);
  CHECK(r.side[4] == -1);
}

TEST_CASE("K-means split is independent of the candidate order and of the seed", "[flange][candidates]") {
  std::vector<CircleCandidate> c;
  Rng rng(11);
  for (int k = 0; k < 6; ++k) {
    c.push_back({400 + rng.normal(0, 2), 300 + rng.normal(0, 2), kOuterPx + rng.normal(0, 1)});
    c.push_back({800 + rng.normal(0, 2), 320 + rng.normal(0, 2), kHolePx + rng.normal(0, 0.5)});
  }
  FlangeCandidateParams p = fixed_params();
  FlangeCandidateSelector<double> sel;
  const FlangeCandidateResult r0 = sel.select(span(c), p);
  REQUIRE(r0.ok());
  for (std::uint64_t seed : {1ull, 77ull, 123456789ull}) {
    p.kmeans.seed = seed;
    std::vector<CircleCandidate> shuffled = c;
    for (std::size_t i = shuffled.size(); i > 1; --i) std::swap(shuffled[i - 1], shuffled[rng.uniform_index(std::uint32_t(i))]);
    const FlangeCandidateResult& r = sel.select(span(shuffled), p);
    REQUIRE(r.ok());
    CHECK((r.left().pixel - r0.left().pixel).norm() < 1e-9);
    CHECK((r.right().pixel - r0.right().pixel).norm() < 1e-9);
  }
  CHECK(r0.left().pixel.x() == Approx(400).margin(3));
  CHECK(r0.right().pixel.x() == Approx(800).margin(3));
}

TEST_CASE("a spurious circle of a flange's size does not drag a flange's centre", "[flange][candidates]") {
  // Near the right flange but beyond the consistency radius (0.35 · 63.7 = 22 px): dropped.
  const std::vector<CircleCandidate> c = {
      {300, 360, kOuterPx}, {300, 360, kHolePx}, {900, 350, kOuterPx}, {900, 350, kHolePx}, {960, 350, kOuterPx}};
  FlangeCandidateSelector<double> sel;
  const FlangeCandidateResult& r = sel.select(span(c), fixed_params());
  REQUIRE(r.ok());
  CHECK(r.right().pixel.x() == Approx(900));
  CHECK(r.right().dropped + (r.groups > 2 ? 1u : 0u) >= 1);
  CHECK(r.side[4] == -1);
}

TEST_CASE("three equally strong groups are ambiguous; a lone third circle is dropped", "[flange][candidates]") {
  std::vector<CircleCandidate> c = {{200, 360, kOuterPx}, {600, 360, kOuterPx}, {1000, 360, kOuterPx}};
  FlangeCandidateSelector<double> sel;
  CHECK(sel.select(span(c), fixed_params()).status == CandidateStatus::ambiguous);
  c.push_back({200, 360, kHolePx});
  c.push_back({600, 360, kHolePx});
  const FlangeCandidateResult& r = sel.select(span(c), fixed_params());
  REQUIRE(r.ok());
  CHECK(r.left().pixel.x() == Approx(200));
  CHECK(r.right().pixel.x() == Approx(600));
  CHECK(r.side[2] == -1);
}

TEST_CASE("one flange, no candidates, none passing and invalid parameters", "[flange][candidates]") {
  FlangeCandidateSelector<double> sel;
  const std::vector<CircleCandidate> none;
  CHECK(sel.select(span(none), fixed_params()).status == CandidateStatus::no_candidates);

  const std::vector<CircleCandidate> one = {{640, 360, kOuterPx}, {642, 361, kHolePx}, {639, 359, kOuterPx}};
  const FlangeCandidateResult& r1 = sel.select(span(one), fixed_params());
  CHECK(r1.status == CandidateStatus::one_flange);
  CHECK(r1.count == 1);
  CHECK(r1.flanges[0].pixel.x() == Approx((640 + 639 + 0.6 * 642) / 2.6));

  const std::vector<CircleCandidate> single = {{640, 360, kOuterPx}};
  CHECK(sel.select(span(single), fixed_params()).status == CandidateStatus::one_flange);

  const std::vector<CircleCandidate> wrong = {{640, 360, 5.0}, {100, 100, 300.0}};
  CHECK(sel.select(span(wrong), fixed_params()).status == CandidateStatus::none_passed_filter);

  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<CircleCandidate> nans = {{nan, nan, nan}, {nan, 1, kOuterPx}};
  CHECK(sel.select(span(nans), fixed_params()).status == CandidateStatus::none_passed_filter);

  FlangeCandidateParams bad = fixed_params();
  bad.kmeans.k = 3;
  CHECK(sel.select(span(one), bad).status == CandidateStatus::invalid_params);
  bad = fixed_params();
  bad.tolerance = 1.5;
  CHECK(sel.select(span(one), bad).status == CandidateStatus::invalid_params);
  CHECK_FALSE(validate(bad).ok());
  // lidar_depth needs the camera and the projected LiDAR points.
  CHECK(sel.select(span(one), FlangeCandidateParams{}).status == CandidateStatus::invalid_params);
}

TEMPLATE_TEST_CASE("LiDAR-depth radius filter follows the flange over the working range", "[flange][candidates]", float,
                   double) {
  using Scalar = TestType;
  // At 1.0 m and 2.4 m the fixed 0.91 px/mm coefficient is wrong by a factor 1.5 / 1.6; the
  // depth-based filter keeps the flange's circles and rejects a circle of the wrong size.
  sim::FlangeSceneParams sp;
  sp.spurious_mean = 0;
  sp.p_outer = sp.p_hole = 1.0;
  sp.p_duplicate = 0;
  sp.max_yaw_rad = 0.2;
  Rng rng(5);
  sim::Scene scene;
  test::RigFrame f;
  LidarCameraProjector<Scalar> proj;
  for (const double depth : {1.0, 2.4}) {
    sp.min_depth_m = sp.max_depth_m = depth;
    REQUIRE(test::make_rig_frame(sp, 0.02, rng, f, scene));
    const PinholeCamera<Scalar> cam = sp.camera.template cast<Scalar>();
    Rigid3<Scalar> T = Rigid3<Scalar>::Identity();
    T.linear() = sp.T_cam_lidar.linear().template cast<Scalar>();
    T.translation() = sp.T_cam_lidar.translation().template cast<Scalar>();
    REQUIRE(proj.set_camera(cam, T).ok());
    ProjectionParams pw;
    pw.min_depth_m = 0.3;
    pw.max_depth_m = 4.0;
    proj.set_params(pw);
    proj.project(f.lidar.cloud.view());
    const ProjectedPoints<Scalar>& pts = proj.projected();
    std::vector<CircleCandidate> c = f.candidates;
    REQUIRE(c.size() == 4);
    const sim::FlangeTruth& right = f.truth.flanges[1];
    c.push_back({right.outer_image.center.x(), right.outer_image.center.y(), 2.0 * right.outer_image.a});  // wrong size
    FlangeCandidateSelector<Scalar> sel;
    const FlangeCandidateResult& r = sel.select(Span<const CircleCandidate>(c.data(), c.size()), FlangeCandidateParams{}, &cam, &pts);
    INFO("depth " << depth);
    REQUIRE(r.ok());
    CHECK(r.passed == 4);
    CHECK(r.role[4] == CircleRole::rejected);
    CHECK((r.right().pixel - right.outer_image.center).norm() < 4.0);
    CHECK(r.right().depth_m == Approx(right.center_cam.z()).margin(0.1));
    // The paper's fixed coefficient at the same depths loses circles.
    FlangeCandidateSelector<Scalar> fixed;
    const FlangeCandidateResult& rf = fixed.select(Span<const CircleCandidate>(c.data(), c.size()), fixed_params());
    CHECK(rf.passed < 4);
  }
}

TEST_CASE("a hole-only flange and a lone spurious circle are ambiguous, not a wrong pair", "[flange][candidates]") {
  // Left flange: two outer detections; right flange: its hole only (0.6); a lone outer-sized
  // spurious circle (1.0) elsewhere. By weight alone the pair would be {spurious, left} and the
  // left flange would be reported as the right one.
  const std::vector<CircleCandidate> c = {{537, 386, kOuterPx}, {538, 386, kOuterPx}, {888, 379, kHolePx}, {130, 225, kOuterPx}};
  FlangeCandidateSelector<double> sel;
  CHECK(sel.select(span(c), fixed_params()).status == CandidateStatus::ambiguous);
  // With the right flange's outer edge found too, the pair is clear and the spurious one dropped.
  std::vector<CircleCandidate> c2 = c;
  c2.push_back({889, 380, kOuterPx});
  const FlangeCandidateResult& r = sel.select(span(c2), fixed_params());
  REQUIRE(r.ok());
  CHECK(r.right().pixel.x() == Approx((889 + 0.6 * 888) / 1.6));
  CHECK(r.side[3] == -1);
}
