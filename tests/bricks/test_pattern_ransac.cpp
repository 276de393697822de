// RANSAC brick fitting (paper 002 §3.4.1): front and rear views, the start conditions, the
// all-inliers rule, the ambiguity of Fig. 3.4, visibility, bad input.
#include <cmath>
#include <cstdint>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/bricks/brick_types.hpp"
#include "lidarloc/bricks/pattern_ransac.hpp"
#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/rng.hpp"

using namespace lidarloc;

namespace {
/// Face detections of the chosen bricks seen from `side`, in the map frame, with noise.
std::vector<DetectedBrick> faces(const BrickPatternModel& m, const Pose2d& T, PatternSide side, Rng& rng, double sigma,
                                 bool (*keep)(const PatternBrick&)) {
  std::vector<DetectedBrick> out;
  for (const PatternBrick& b : m.bricks) {
    if (!keep(b)) continue;
    DetectedBrick d;
    // (named draws: a call's argument order is unspecified; this is the order g++ used)
    const double noise_y = rng.normal(0, sigma), noise_x = rng.normal(0, sigma);
    d.xy = T * BrickPatternModel::face_point(b, side) + Eigen::Vector2d(noise_x, noise_y);
    d.colour = b.colour;
    d.layer = b.layer;
    out.push_back(d);
    out.push_back(d);  // a second ring on the same face: merged
    out.back().xy += Eigen::Vector2d(0.02, 0.0);
  }
  return out;
}
bool all(const PatternBrick&) { return true; }
bool red_only(const PatternBrick& b) { return b.colour == BrickClass::red; }
bool four_red(const PatternBrick& b) { return b.colour == BrickClass::red && b.layer == 0; }
bool middle_red(const PatternBrick& b) {
  return b.colour == BrickClass::red && (std::abs(b.along_m + 3.1) < 0.01 || std::abs(b.along_m + 2.7) < 0.01);
}
bool green_blue(const PatternBrick& b) { return b.colour == BrickClass::green || b.colour == BrickClass::blue; }
}  // namespace

TEST_CASE("PatternRansac fits the pattern seen from the front and from behind", "[bricks][pattern_ransac]") {
  const BrickPatternModel m = BrickPatternModel::mbzirc2020();
  Rng rng(4);
  PatternRansac fit;
  for (int trial = 0; trial < 20; ++trial) {
    const double yaw = rng.uniform(-3.1, 3.1), ty = rng.uniform(5, 15), tx = rng.uniform(5, 15);
    const Pose2d T(tx, ty, yaw);
    for (const PatternSide side : {PatternSide::front, PatternSide::rear}) {
      const auto d = faces(m, T, side, rng, 0.01, all);
      const double y = side == PatternSide::front ? 3.0 : -3.0;
      const Eigen::Vector2d sensor = T * Eigen::Vector2d(rng.uniform(-2, 2), y);
      fit.set_params(PatternRansacParams{});
      const PatternRansacResult r = fit.fit(d, sensor, m);
      INFO("trial " << trial << " side " << to_string(side) << ": " << to_string(r.status));
      REQUIRE(r.ok());
      CHECK(r.side == side);
      CHECK(r.bricks == 16);
      CHECK(r.inliers == 16);
      CHECK(std::hypot(r.T_map_pattern.x - T.x, r.T_map_pattern.y - T.y) < 0.02);
      CHECK(std::abs(angle_diff(r.T_map_pattern.yaw, T.yaw)) < deg_to_rad(0.5));
      CHECK(r.rms_m < 0.03);
    }
  }
}

TEST_CASE("PatternRansac start conditions, all-inliers rule and ambiguity", "[bricks][pattern_ransac]") {
  const BrickPatternModel m = BrickPatternModel::mbzirc2020();
  Rng rng(5);
  const Pose2d T(10, 10, 0.4);
  const Eigen::Vector2d front = T * Eigen::Vector2d(0, 3), rear = T * Eigen::Vector2d(0, -3);
  PatternRansac fit;
  PatternRansacParams p;
  // Four red bricks: not enough to start (condition (a) needs five).
  auto d = faces(m, T, PatternSide::front, rng, 0.005, four_red);
  fit.set_params(p);
  PatternRansacResult r = fit.fit(d, front, m);
  CHECK(r.status == PatternRansacStatus::not_started);
  CHECK(r.bricks == 4);
  // Eight red bricks from the front: condition (a).
  d = faces(m, T, PatternSide::front, rng, 0.005, red_only);
  fit.set_params(p);
  r = fit.fit(d, front, m);
  CHECK(r.ok());
  CHECK(r.tried_front);
  CHECK(!r.tried_rear);
  // Red only from behind: the rear model needs two colours (condition (c)), and the front model
  // turned by π explains the red pile's rear faces exactly (the pile is symmetric): the thesis's
  // conditions take it for a front view and the pose comes out turned by π ...
  d = faces(m, T, PatternSide::rear, rng, 0.005, red_only);
  fit.set_params(p);
  r = fit.fit(d, rear, m);
  REQUIRE(r.ok());
  CHECK(r.side == PatternSide::front);
  CHECK(std::abs(angle_diff(r.T_map_pattern.yaw, T.yaw + pi_v<double>)) < deg_to_rad(1.0));
  // ... unless a prior direction (the EM cluster fit's) rules the turned pose out.
  const double prior = T.yaw + 0.3;
  fit.set_params(p);
  r = fit.fit(d, rear, m, &prior);
  CHECK(r.status == PatternRansacStatus::no_consensus);
  // Eight red bricks from the front with the prior: found, unambiguous.
  d = faces(m, T, PatternSide::front, rng, 0.005, red_only);
  fit.set_params(p);
  r = fit.fit(d, front, m, &prior);
  CHECK(r.ok());
  // Green and blue from behind: condition (c).
  d = faces(m, T, PatternSide::rear, rng, 0.005, green_blue);
  fit.set_params(p);
  r = fit.fit(d, rear, m);
  REQUIRE(r.ok());
  CHECK(r.side == PatternSide::rear);
  // A false brick (a red detection 0.4 m in front of the pile) breaks the all-inliers rule.
  DetectedBrick fake;
  fake.xy = T * Eigen::Vector2d(-2.9, 0.5);
  fake.colour = BrickClass::red;
  d = faces(m, T, PatternSide::front, rng, 0.005, all);
  d.push_back(fake);
  fit.set_params(p);
  r = fit.fit(d, front, m);
  CHECK(r.status == PatternRansacStatus::no_consensus);
  p.require_all_inliers = false;
  fit.set_params(p);
  r = fit.fit(d, front, m);
  CHECK(r.ok());
  CHECK(r.inliers == 16);
  // Fig. 3.4: the middle two red bricks of both layers fit two poses one brick apart.
  p = PatternRansacParams{};
  p.front_min_red = 4;
  d = faces(m, T, PatternSide::front, rng, 0.005, middle_red);
  fit.set_params(p);
  r = fit.fit(d, front, m);
  CHECK(r.status == PatternRansacStatus::ambiguous);
  p.reject_ambiguous = false;
  fit.set_params(p);
  r = fit.fit(d, front, m);
  CHECK(r.ok());
}

TEST_CASE("PatternRansac: the visibility test picks the side facing the sensor; bad input", "[bricks][pattern_ransac]") {
  const BrickPatternModel m = BrickPatternModel::mbzirc2020();
  Rng rng(6);
  const Pose2d T(3, -4, -1.2);
  auto d = faces(m, T, PatternSide::front, rng, 0.005, all);
  PatternRansac fit;
  PatternRansacParams p;
  p.check_visibility = false;
  const Eigen::Vector2d front = T * Eigen::Vector2d(1, 4);
  // Without the test, front and rear models explain the same faces; the rear fit is 0.2 m off.
  p.try_front = false;
  fit.set_params(p);
  PatternRansacResult r = fit.fit(d, front, m);
  REQUIRE(r.ok());
  CHECK(std::hypot(r.T_map_pattern.x - T.x, r.T_map_pattern.y - T.y) == Approx(0.2).margin(0.02));
  p.check_visibility = true;
  fit.set_params(p);
  r = fit.fit(d, front, m);
  CHECK(r.status == PatternRansacStatus::no_consensus);
  p.try_front = true;
  fit.set_params(p);
  r = fit.fit(d, front, m);
  REQUIRE(r.ok());
  CHECK(r.side == PatternSide::front);
  CHECK(std::hypot(r.T_map_pattern.x - T.x, r.T_map_pattern.y - T.y) < 0.02);

  fit.set_params(p);
  CHECK(fit.fit(Span<const DetectedBrick>{}, front, m).status == PatternRansacStatus::empty_input);
  std::vector<DetectedBrick> nan(3);
  for (auto& b : nan) b.xy = Eigen::Vector2d(std::nan(""), 0);
  fit.set_params(p);
  CHECK(fit.fit(nan, front, m).status == PatternRansacStatus::empty_input);
  p.inlier_distance_m = 0;
  fit.set_params(p);
  CHECK(fit.fit(d, front, m).status == PatternRansacStatus::invalid_params);
}
