// FlangeLocator end to end on the simulated rig (sim/flange_scenes.hpp) and its failure reasons:
// no candidates, one flange, too few ROI points, plane failure, no camera, invalid parameters —
// each a reason, never a wrong centre.
#include <cmath>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include "flange/flange_test_support.hpp"
#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/flange/locator.hpp"
#include "lidarloc/sim/lidar_simulator.hpp"

using namespace lidarloc;
using lidarloc::test::span;

namespace {

/// Candidates with the paper's fixed coefficient radii (0.91 px/mm) at two image positions.
std::vector<CircleCandidate> fixed_pair(double ul, double ur, double v) {
  return {{ul, v, 63.7}, {ul, v, 20.475}, {ur, v, 63.7}, {ur, v, 20.475}};
}
}  // namespace

TEMPLATE_TEST_CASE("the locator finds the right flange of simulated rigs", "[flange][locator]", float, double) {
  using Scalar = TestType;
  sim::FlangeSceneParams sp;
  Rng rng(2024);
  sim::Scene scene;
  test::RigFrame f;
  FlangeLocator<Scalar> loc;
  REQUIRE(loc.set_camera(sp.camera, sp.T_cam_lidar).ok());
  int found = 0, frames = 0;
  double worst = 0;
  for (int k = 0; k < 12; ++k) {
    if (!test::make_rig_frame(sp, 0.02, rng, f, scene)) continue;
    ++frames;
    const FlangeLocation& r = loc.locate(f.lidar.cloud.view(), span(f.candidates));
    if (!r.found()) {
      // Allowed reasons: the data cannot decide; never a silent wrong answer.
      CHECK((r.status == FlangeStatus::ambiguous || r.status == FlangeStatus::poorly_constrained ||
             r.status == FlangeStatus::inconsistent || r.status == FlangeStatus::single_scanline ||
             r.status == FlangeStatus::one_flange || r.status == FlangeStatus::too_few_rim_points));
      continue;
    }
    ++found;
    const sim::FlangeTruth& t = f.truth.flanges[1];
    const double err = (r.center_cam - t.center_cam).norm();
    worst = std::max(worst, err);
    INFO("frame " << k << " depth " << t.center_cam.z() << " yaw " << f.truth.yaw_rad << " err " << err);
    CHECK(err < 0.03);
    CHECK((r.center_lidar - t.center_lidar).norm() == Approx(err).margin(1e-6));
    CHECK(r.normal_cam.dot(t.normal_cam) > std::cos(0.3));
    CHECK(r.roi_points >= 5);
    CHECK(r.inliers > 0);
    CHECK(r.right_px.x() > r.left_px.x());
    CHECK(r.radius_m == Approx(0.07));
  }
  CHECK(frames >= 10);
  CHECK(found >= frames * 2 / 3);
  INFO("found " << found << " / " << frames << ", worst 3D error " << worst << " m");
  CHECK(worst < 0.03);
}

TEST_CASE("the paper's method and the camera-ray method run on the same frames", "[flange][locator]") {
  sim::FlangeSceneParams sp;
  sp.max_yaw_rad = 0.3;
  Rng rng(77);
  sim::Scene scene;
  test::RigFrame f;
  REQUIRE(test::make_rig_frame(sp, 0.02, rng, f, scene));
  for (const FlangeFitMethod m : {FlangeFitMethod::paper, FlangeFitMethod::camera_ray, FlangeFitMethod::rim}) {
    FlangeLocatorParams p;
    p.method = m;
    FlangeLocator<double> loc(p);
    REQUIRE(loc.set_camera(sp.camera, sp.T_cam_lidar).ok());
    const FlangeLocation& r = loc.locate(f.lidar.cloud.view(), span(f.candidates));
    INFO(to_string(m) << ": " << r.reason);
    if (!r.found()) continue;
    CHECK(r.method == m);
    // The paper's fixed-radius fit to annulus points is centimetre-level; the others better.
    CHECK((r.center_cam - f.truth.flanges[1].center_cam).norm() < (m == FlangeFitMethod::paper ? 0.15 : 0.04));
  }
}

TEST_CASE("locator failure reasons", "[flange][locator]") {
  sim::FlangeSceneParams sp;
  sp.max_yaw_rad = 0.2;
  sp.spurious_mean = 0;
  Rng rng(31);
  sim::Scene scene;
  test::RigFrame f;
  REQUIRE(test::make_rig_frame(sp, 0.02, rng, f, scene));
  FlangeLocator<float> loc;

  SECTION("no camera") {
    CHECK(loc.locate(f.lidar.cloud.view(), span(f.candidates)).status == FlangeStatus::no_camera);
  }
  REQUIRE(loc.set_camera(sp.camera, sp.T_cam_lidar).ok());

  SECTION("no candidates") {
    const std::vector<CircleCandidate> none;
    const FlangeLocation& r = loc.locate(f.lidar.cloud.view(), span(none));
    CHECK(r.status == FlangeStatus::no_candidates);
    CHECK_FALSE(r.found());
    CHECK(std::string(r.reason).size() > 0);
  }
  SECTION("only one flange in view") {
    std::vector<CircleCandidate> right;
    for (const CircleCandidate& c : f.candidates)
      if (std::abs(c.u - f.truth.flanges[1].outer_image.center.x()) < 30) right.push_back(c);
    REQUIRE(!right.empty());
    const FlangeLocation& r = loc.locate(f.lidar.cloud.view(), span(right));
    CHECK(r.status == FlangeStatus::one_flange);
    CHECK(r.center_cam.isZero());
  }
  SECTION("circles without LiDAR support") {
    PointCloud<float> empty;
    CHECK(loc.locate(empty.view(), span(f.candidates)).status == FlangeStatus::no_flange_circle);
  }
  SECTION("too few ROI points (fixed-scale filter, empty or all-NaN cloud)") {
    FlangeLocatorParams p;
    p.candidates.radius_filter = RadiusFilter::fixed_scale;
    REQUIRE(loc.set_params(p).ok());
    const auto c = fixed_pair(400, 900, 360);
    PointCloud<float> empty;
    CHECK(loc.locate(empty.view(), span(c)).status == FlangeStatus::too_few_roi_points);
    PointCloud<float> nans;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (int i = 0; i < 100; ++i) nans.push_back(nan, nan, nan);
    const FlangeLocation& r = loc.locate(nans.view(), span(c));
    CHECK(r.status == FlangeStatus::too_few_roi_points);
    CHECK(r.roi_points == 0);
  }
  SECTION("plane failure: the ROI points are all on one line") {
    FlangeLocatorParams p;
    p.candidates.radius_filter = RadiusFilter::fixed_scale;
    REQUIRE(loc.set_params(p).ok());
    // Points on the camera ray through pixel (900, 360) at depths 1.2 … 2.2 m: they project to
    // one pixel, inside the ROI, and span a line only.
    Eigen::Vector3d ray = Eigen::Vector3d::Zero();
    REQUIRE(sp.camera.back_project(Eigen::Vector2d(900, 360), 1.0, ray));
    const Rigid3d T_lc = sp.T_cam_lidar.inverse();
    PointCloud<float> line;
    for (int i = 0; i < 40; ++i) {
      const Eigen::Vector3d q = T_lc * (ray * (1.2 + 0.025 * i));
      line.push_back(float(q.x()), float(q.y()), float(q.z()));
    }
    const FlangeLocation& r = loc.locate(line.view(), span(fixed_pair(400, 900, 360)));
    CHECK(r.status == FlangeStatus::plane_failed);
    CHECK(r.roi_points == 40);
    CHECK(r.center_cam.isZero());
  }
  SECTION("invalid parameters") {
    FlangeLocatorParams p;
    p.roi_radius_px = -1;
    CHECK_FALSE(loc.set_params(p).ok());
    CHECK(loc.locate(f.lidar.cloud.view(), span(f.candidates)).status == FlangeStatus::invalid_params);
    p = FlangeLocatorParams{};
    p.candidates.kmeans.k = 3;
    CHECK_FALSE(p.validate().ok());
  }
  SECTION("the target is the right flange, or the left one when asked") {
    const FlangeLocation& r = loc.locate(f.lidar.cloud.view(), span(f.candidates));
    REQUIRE(r.found());
    CHECK((r.center_cam - f.truth.flanges[1].center_cam).norm() < 0.03);
    FlangeLocatorParams p;
    p.target = FlangeTarget::left;
    REQUIRE(loc.set_params(p).ok());
    const FlangeLocation& l = loc.locate(f.lidar.cloud.view(), span(f.candidates));
    if (l.found()) CHECK((l.center_cam - f.truth.flanges[0].center_cam).norm() < 0.03);
  }
  for (const char* s : {to_string(FlangeStatus::ok), to_string(FlangeStatus::plane_failed), to_string(FlangeFitMethod::fused)})
    CHECK(std::string(s) != "unknown");
}

TEST_CASE("a flat wall seen through flange-sized circles is not a flange", "[flange][locator]") {
  // The detector's circles fall on a wall (the flanges were missed): the plane goes on beyond the
  // outer radius, so the annulus gate's rims at exactly R must not make it a flange. The LiDAR
  // face test of the candidate stage rules the circles out; without it, the locator's own check
  // (the plane must end at the outer radius) does.
  const sim::FlangeSceneParams sp;
  sim::Scene scene;
  scene.add(sim::Plane{Eigen::Vector3d::UnitX(), 2.0}, sim::Surface{50.f});
  sim::LidarSimulator lidar(sim::rs16_model(0.02));
  sim::LidarFrame<float> frame;
  Rng rng(4);
  lidar.simulate(scene, Rigid3d::Identity(), rng, frame);
  const Rigid3d T_lc = sp.T_cam_lidar.inverse();
  std::vector<CircleCandidate> c;
  for (const double u : {450.0, 850.0}) {
    Eigen::Vector3d ray = Eigen::Vector3d::Zero();
    REQUIRE(sp.camera.back_project(Eigen::Vector2d(u, 360), 1.0, ray));
    // Camera depth where the ray meets the wall x = 2 (LiDAR frame).
    const Eigen::Vector3d o = T_lc.translation(), d = T_lc.linear() * ray;
    const double z = (2.0 - o.x()) / d.x();
    c.push_back({u, 360, sp.camera.fx * 0.07 / z});
    c.push_back({u + 1, 359, sp.camera.fx * 0.0225 / z});
  }
  for (const FlangeFitMethod m : {FlangeFitMethod::fused, FlangeFitMethod::rim, FlangeFitMethod::camera_ray}) {
    FlangeLocatorParams p;
    p.method = m;
    p.candidates.face_test.enabled = false;
    FlangeLocator<float> loc(p);
    REQUIRE(loc.set_camera(sp.camera, sp.T_cam_lidar).ok());
    const FlangeLocation& r = loc.locate(frame.cloud.view(), span(c));
    INFO(to_string(m) << ": " << to_string(r.status) << " " << r.reason);
    CHECK(loc.candidates().ok());
    CHECK_FALSE(r.found());
  }
  FlangeLocator<float> loc;
  REQUIRE(loc.set_camera(sp.camera, sp.T_cam_lidar).ok());
  const FlangeLocation& r = loc.locate(frame.cloud.view(), span(c));
  CHECK(r.status == FlangeStatus::no_flange_circle);
  CHECK(loc.candidates().lidar_rejected == 2);
  CHECK(std::string(loc.candidates().lidar_reason).find("continues beyond") != std::string::npos);
}
