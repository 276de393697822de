// The LiDAR face test (flange/face_test.hpp): true flanges of the simulated rig are never ruled
// out; stray circles of a flange's pixel radius — a bolt head or a pipe end at another depth, a
// solid disc of the flange's size, an artefact on a wall — are; few returns leave it undecided.
// The locator with stray circles: decided by the LiDAR where the weight rule alone refused,
// refusing where the LiDAR cannot tell (a third real flange, too few returns to judge), never a
// wrong flange.
#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "flange/flange_test_support.hpp"
#include "lidarloc/flange/locator.hpp"

using namespace lidarloc;
using lidarloc::test::span;

namespace {

/// A projected frame of `scene` for the face test, seen by `model` from the rig's LiDAR.
struct JudgedFrame {
  sim::LidarFrame<float> lidar;
  ProjectedPoints<float> projected;
  FlangeFaceTest<float> test;

  JudgedFrame(const sim::Scene& scene, const sim::LidarModel& model, const sim::FlangeSceneParams& sp, Rng& rng) {
    sim::LidarSimulator(model).simulate(scene, Rigid3d::Identity(), rng, lidar);
    LidarCameraProjector<float> proj;
    Rigid3<float> T = Rigid3<float>::Identity();
    T.linear() = sp.T_cam_lidar.linear().cast<float>();
    T.translation() = sp.T_cam_lidar.translation().cast<float>();
    REQUIRE(proj.set_camera(sp.camera.cast<float>(), T).ok());
    ProjectionParams pw;
    pw.min_depth_m = 0.2;
    pw.max_depth_m = 6.0;
    proj.project(lidar.cloud.view(), pw, projected);
    test.set_camera(sp.camera, sp.T_cam_lidar);
    test.set_frame(lidar.cloud.view(), projected);
  }
};

/// A round object facing the camera at camera depth `depth_m` on the camera ray through `pixel`:
/// a disc of `radius_m` (hole `hole_m`, 0 = solid) with a side wall `deep_m` long (a bore too for
/// a hole), a wall 2 m behind. Returns its image circle (centre, mean semi-axis).
CircleCandidate round_object(const sim::FlangeSceneParams& sp, const Eigen::Vector2d& pixel, double depth_m, double radius_m,
                             double hole_m, double deep_m, sim::Scene& scene) {
  Eigen::Vector3d c_cam = Eigen::Vector3d::Zero();
  REQUIRE(sp.camera.back_project(pixel, depth_m, c_cam));
  const Eigen::Vector3d n_cam = -c_cam.normalized();
  Ellipse2<double> image;
  REQUIRE(sim::detail::image_ellipse(sp.camera, c_cam, n_cam, radius_m, image));
  const Rigid3d T_lc = sp.T_cam_lidar.inverse();
  const Eigen::Vector3d c = T_lc * c_cam, n = T_lc.linear() * n_cam;
  scene.add(sim::Disc{c, n, radius_m, hole_m}, sim::Surface{50.f});
  scene.add(sim::detail::open_tube(c - deep_m * n, n, radius_m, deep_m), sim::Surface{40.f});
  if (hole_m > 0.0) {
    scene.add(sim::detail::open_tube(c - deep_m * n, n, hole_m, deep_m), sim::Surface{30.f});
    scene.add(sim::Disc{c - deep_m * n, n, hole_m, 0.0}, sim::Surface{30.f});
  }
  scene.add(sim::Plane{Eigen::Vector3d::UnitX(), c.x() + 2.0}, sim::Surface{55.f});
  return {image.center.x(), image.center.y(), 0.5 * (image.a + image.b)};
}

/// A near-frontal rig with every flange circle detected once and no spurious circles, its
/// candidates, and the truth.
struct CleanRig {
  sim::FlangeSceneParams sp;
  sim::Scene scene;
  sim::FlangeSceneTruth t;
  std::vector<CircleCandidate> circles;

  CleanRig(std::uint64_t seed, double max_yaw_rad, double min_depth_m, double max_depth_m) {
    sp.spurious_mean = 0;
    sp.max_yaw_rad = max_yaw_rad;
    sp.min_depth_m = min_depth_m;
    sp.max_depth_m = max_depth_m;
    sp.p_outer = sp.p_hole = 1.0;
    sp.p_duplicate = 0;
    Rng rng(seed);
    t = sim::make_flange_scene(sp, rng, scene);
    REQUIRE(t.ok);
    sim::simulate_flange_candidates(t, sp, rng, circles);
  }
};

}  // namespace

TEST_CASE("face test: the rig's true flanges are never ruled out", "[flange][face_test]") {
  sim::FlangeSceneParams sp;
  Rng rng(404);
  sim::Scene scene;
  FlangeFaceTestParams fp;
  int judged = 0, confirmed = 0;
  for (int k = 0; k < 30; ++k) {
    const sim::FlangeSceneTruth t = sim::make_flange_scene(sp, rng, scene);
    if (!t.ok) continue;
    JudgedFrame f(scene, sim::rs16_model(0.02), sp, rng);
    for (const sim::FlangeTruth& fl : t.flanges) {
      for (const bool outer : {true, false}) {
        const Ellipse2<double>& e = outer ? fl.outer_image : fl.hole_image;
        const FlangeFaceEvidence& ev = f.test.judge(e.center, 0.5 * (e.a + e.b) + rng.normal(0.0, 1.0), outer, sp.geometry, fp);
        INFO("frame " << k << " depth " << fl.center_cam.z() << " yaw " << t.yaw_rad << ": " << to_string(ev.verdict) << " "
                      << ev.reason);
        CHECK(ev.verdict != FaceVerdict::not_flange);
        ++judged;
        confirmed += ev.verdict == FaceVerdict::flange;
        if (ev.verdict == FaceVerdict::flange) CHECK(std::abs(ev.depth_m - fl.center_cam.z()) < 0.05);
      }
    }
  }
  CHECK(judged >= 100);
  CHECK(confirmed >= judged * 9 / 10);
}

TEST_CASE("face test: stray circles of a flange's pixel size are ruled out", "[flange][face_test]") {
  const sim::FlangeSceneParams sp;
  const double ro = sp.geometry.outer_radius_m(), rh = sp.geometry.hole_radius_m();
  const Eigen::Vector2d px(700, 380);
  const FlangeFaceTestParams fp;
  Rng rng(12);
  auto judge = [&](double depth, double radius, double hole, double deep, const sim::LidarModel& model, bool outer = true) {
    sim::Scene scene;
    const CircleCandidate c = round_object(sp, px, depth, radius, hole, deep, scene);
    JudgedFrame f(scene, model, sp, rng);
    const double r = outer ? c.r : c.r * (hole > 0 ? hole / radius : rh / ro);
    const FlangeFaceEvidence e = f.test.judge(Eigen::Vector2d(c.u, c.v), r, outer, sp.geometry, fp);
    UNSCOPED_INFO(to_string(e.verdict) << ": " << e.reason << " (disc " << e.disc_points << ", rings " << e.rings << ", face "
                                       << e.face_points << ", outside " << e.outside_points << ", through " << e.through_points
                                       << ", hole " << e.hole_points << ", depth " << e.depth_m << " implied " << e.implied_depth_m
                                       << ", view " << e.view_angle_rad << ", r " << r << " predicted " << e.predicted_radius_px << ")");
    return e.verdict;
  };
  const sim::LidarModel rs16 = sim::rs16_model(0.02), dense = test::dense_model(0.02);
  SECTION("a flange at 1.6 m is one") { CHECK(judge(1.6, ro, rh, 0.6, rs16) == FaceVerdict::flange); }
  SECTION("its hole circle alone too") { CHECK(judge(1.6, ro, rh, 0.6, rs16, false) == FaceVerdict::flange); }
  SECTION("a bolt head 15 % farther and 15 % larger: not at the implied depth") {
    CHECK(judge(1.15 * 1.6, 1.15 * ro, 0.0, 0.04, rs16) == FaceVerdict::not_flange);
  }
  SECTION("a bolt head 20 % nearer and smaller (one scanline: the yaw is known to ~0.17 rad, 15 % is within it)") {
    CHECK(judge(0.8 * 1.6, 0.8 * ro, 0.0, 0.04, rs16) == FaceVerdict::not_flange);
  }
  SECTION("a ring of the flange's size at its depth (a pipe end): rays pass through where the face would be") {
    CHECK(judge(1.6, ro, 0.7 * ro, 0.6, rs16) == FaceVerdict::not_flange);
  }
  SECTION("a solid disc of the flange's size at its depth: returns inside the hole (64 lines)") {
    CHECK(judge(1.6, ro, 0.0, 0.04, dense) == FaceVerdict::not_flange);
  }
}

TEST_CASE("face test: an artefact on a wall, few returns, bad input", "[flange][face_test]") {
  const sim::FlangeSceneParams sp;
  const FlangeFaceTestParams fp;
  Rng rng(5);
  sim::Scene wall;
  wall.add(sim::Plane{Eigen::Vector3d::UnitX(), 2.3}, sim::Surface{50.f});
  JudgedFrame f(wall, sim::rs16_model(0.02), sp, rng);
  // A circle whose pixel radius implies the wall's depth: the plane goes on beyond the outer edge.
  const Eigen::Vector2d px(640, 360);
  const UndistortResult<double> u = sp.camera.undistort(px);
  REQUIRE(u.converged);
  const Rigid3d T_lc = sp.T_cam_lidar.inverse();
  const Eigen::Vector3d o = T_lc.translation(), d = T_lc.linear() * Eigen::Vector3d(u.normalized.x(), u.normalized.y(), 1.0);
  const double z = (2.3 - o.x()) / d.x();
  const FlangeFaceEvidence& e = f.test.judge(px, sp.camera.fx * 0.07 / z, true, sp.geometry, fp);
  INFO(e.reason);
  CHECK(e.verdict == FaceVerdict::not_flange);
  CHECK(e.outside_points > e.face_points);
  // The same circle with a radius for a depth where nothing is: undecided, not ruled out.
  CHECK(f.test.judge(px, sp.camera.fx * 0.07 / 1.0, true, sp.geometry, fp).verdict == FaceVerdict::undecided);
  // Degenerate circles and an unset frame.
  CHECK(f.test.judge(px, 0.0, true, sp.geometry, fp).verdict == FaceVerdict::undecided);
  CHECK(f.test.judge(Eigen::Vector2d(std::nan(""), 0), 40.0, true, sp.geometry, fp).verdict == FaceVerdict::undecided);
  FlangeFaceTest<float> unset;
  CHECK(unset.judge(px, 40.0, true, sp.geometry, fp).verdict == FaceVerdict::undecided);
  FlangeFaceTestParams bad;
  bad.range_sigma_m = 0;
  CHECK(std::string(bad.first_invalid_field()).find("range_sigma_m") != std::string::npos);
  bad = FlangeFaceTestParams{};
  bad.max_view_angle_rad = 2.0;
  CHECK_FALSE(bad.validate().ok());
  FlangeCandidateParams cp;
  cp.face_test.depth_window = 1.5;
  CHECK(std::string(cp.first_invalid_field()).find("depth_window") != std::string::npos);
  for (const FaceVerdict v : {FaceVerdict::undecided, FaceVerdict::flange, FaceVerdict::not_flange}) CHECK(std::string(to_string(v)) != "unknown");
}

TEST_CASE("locator with stray circles: the LiDAR decides, never a wrong flange", "[flange][face_test][locator]") {
  sim::FlangeSceneParams sp;
  sp.stray_object_mean = 1.0;
  sp.stray_artefact_mean = 1.0;
  Rng rng(2026);
  sim::Scene scene;
  test::RigFrame f;
  FlangeLocatorParams off_p;
  off_p.candidates.face_test.enabled = false;
  FlangeLocator<float> on, off(off_p);
  REQUIRE(on.set_camera(sp.camera, sp.T_cam_lidar).ok());
  REQUIRE(off.set_camera(sp.camera, sp.T_cam_lidar).ok());
  int frames = 0, found_on = 0, found_off = 0, ambiguous_on = 0, ambiguous_off = 0, decided = 0, strays = 0;
  for (int k = 0; k < 150; ++k) {
    if (!test::make_rig_frame(sp, 0.02, rng, f, scene)) continue;
    ++frames;
    strays += int(f.truth.strays.size());
    const FlangeLocation& a = off.locate(f.lidar.cloud.view(), span(f.candidates));
    const bool was_ambiguous = a.status == FlangeStatus::ambiguous;
    found_off += a.found();
    ambiguous_off += was_ambiguous;
    const FlangeLocation& r = on.locate(f.lidar.cloud.view(), span(f.candidates));
    ambiguous_on += r.status == FlangeStatus::ambiguous;
    if (!r.found()) continue;
    ++found_on;
    const double err = (r.center_cam - f.truth.flanges[1].center_cam).norm();
    INFO("frame " << k << " err " << err);
    CHECK(err < 0.05);  // never the wrong flange
    decided += was_ambiguous && err < 0.03;
  }
  INFO("frames " << frames << " strays " << strays << ": found " << found_off << " -> " << found_on << ", ambiguous "
                 << ambiguous_off << " -> " << ambiguous_on << ", decided by the LiDAR " << decided);
  CHECK(frames >= 145);
  CHECK(strays >= 150);
  CHECK(ambiguous_off >= 15);
  CHECK(ambiguous_on < ambiguous_off);
  CHECK(found_on >= found_off);
  CHECK(decided >= 1);
}

TEST_CASE("locator with stray circles: a bolt head 20 % farther is ruled out, the flange is found", "[flange][face_test][locator]") {
  CleanRig rig(8, 0.15, 1.2, 1.6);
  const sim::FlangeSceneParams& sp = rig.sp;
  const sim::FlangeSceneTruth& t = rig.t;
  std::vector<CircleCandidate>& circles = rig.circles;
  Rng rng(9);
  // The right flange seen by its outer edge only (a lone circle, weight 1.0) ...
  const sim::FlangeTruth& right = t.flanges[1];
  circles.erase(std::remove_if(circles.begin(), circles.end(),
                               [&](const CircleCandidate& c) {
                                 return (Eigen::Vector2d(c.u, c.v) - right.hole_image.center).norm() < 5.0 && c.r < 0.6 * right.outer_image.a;
                               }),
                circles.end());
  REQUIRE(circles.size() == 3);
  // ... and a bolt head 20 % farther and larger below the pair, with the same pixel radius: two
  // lone circles of equal weight, so the weight rule alone cannot choose (ambiguous).
  const double r_px = 0.5 * (right.outer_image.a + right.outer_image.b);
  const Eigen::Vector2d below = right.outer_image.center + Eigen::Vector2d(-120.0, 3.2 * r_px);
  sim::Scene with_bolt = rig.scene;
  const CircleCandidate bolt = round_object(sp, below, 1.2 * right.center_cam.z(), 1.2 * sp.geometry.outer_radius_m(), 0.0, 0.04, with_bolt);
  circles.push_back(bolt);
  sim::LidarFrame<float> frame;
  sim::LidarSimulator(sim::rs16_model(0.02)).simulate(with_bolt, Rigid3d::Identity(), rng, frame);
  FlangeLocatorParams off;
  off.candidates.face_test.enabled = false;
  FlangeLocator<float> before(off), after;
  REQUIRE(before.set_camera(sp.camera, sp.T_cam_lidar).ok());
  REQUIRE(after.set_camera(sp.camera, sp.T_cam_lidar).ok());
  CHECK(before.locate(frame.cloud.view(), span(circles)).status == FlangeStatus::ambiguous);
  const FlangeLocation& r = after.locate(frame.cloud.view(), span(circles));
  INFO(to_string(r.status) << ": " << r.reason << "; ruled out " << after.candidates().lidar_rejected << " ("
                           << after.candidates().lidar_reason << ")");
  CHECK(after.candidates().lidar_rejected == 1);
  REQUIRE(r.found());
  CHECK((r.center_cam - right.center_cam).norm() < 0.03);
}

TEST_CASE("locator with stray circles: where the LiDAR cannot tell, it still refuses", "[flange][face_test][locator]") {
  CleanRig rig(31, 0.2, 1.0, 2.5);
  const sim::FlangeSceneParams& sp = rig.sp;
  const sim::FlangeSceneTruth& t = rig.t;
  std::vector<CircleCandidate>& circles = rig.circles;
  sim::Scene& scene = rig.scene;
  Rng rng(32);
  const Rigid3d T_lc = sp.T_cam_lidar.inverse();
  // A circle of the right flange's size above the pair, at the right flange's depth.
  const sim::FlangeTruth& right = t.flanges[1];
  const Eigen::Vector2d above = right.outer_image.center + Eigen::Vector2d(-150.0, -170.0);
  Eigen::Vector3d c_cam = Eigen::Vector3d::Zero();
  REQUIRE(sp.camera.back_project(above, right.center_cam.z(), c_cam));
  SECTION("a third real flange: three flange faces, ambiguous") {
    sim::add_flange(scene, T_lc * c_cam, T_lc.linear() * right.normal_cam, sp.geometry.outer_radius_m(), sp.geometry.hole_radius_m());
    Ellipse2<double> outer, hole;
    REQUIRE(sim::detail::image_ellipse(sp.camera, c_cam, right.normal_cam, sp.geometry.outer_radius_m(), outer));
    REQUIRE(sim::detail::image_ellipse(sp.camera, c_cam, right.normal_cam, sp.geometry.hole_radius_m(), hole));
    circles.push_back({outer.center.x(), outer.center.y(), 0.5 * (outer.a + outer.b)});
    circles.push_back({hole.center.x(), hole.center.y(), 0.5 * (hole.a + hole.b)});
  }
  FlangeLocatorParams p;
  SECTION("a solid plate of the flange's size where the returns are too few to judge: ambiguous") {
    // As with a sparser sensor: more returns asked for than the 16 lines give on a 14 cm face.
    p.candidates.face_test.min_points = 200;
    sim::add_flange(scene, T_lc * c_cam, T_lc.linear() * right.normal_cam, sp.geometry.outer_radius_m(), 0.0);
    circles.push_back({above.x(), above.y(), 0.5 * (right.outer_image.a + right.outer_image.b)});
    circles.push_back({above.x() + 1.0, above.y(), 0.5 * (right.hole_image.a + right.hole_image.b)});  // as heavy as a flange
  }
  sim::LidarSimulator lidar(sim::rs16_model(0.02));
  sim::LidarFrame<float> frame;
  lidar.simulate(scene, Rigid3d::Identity(), rng, frame);
  FlangeLocator<float> loc(p);
  REQUIRE(loc.set_camera(sp.camera, sp.T_cam_lidar).ok());
  const FlangeLocation& r = loc.locate(frame.cloud.view(), span(circles));
  INFO(to_string(r.status) << ": " << r.reason << "; groups " << loc.candidates().groups << ", ruled out "
                           << loc.candidates().lidar_rejected);
  std::ostringstream os;
  for (std::size_t i = 0; i < circles.size(); ++i)
    os << "circle " << circles[i].u << " " << circles[i].v << " r " << circles[i].r << " role " << to_string(loc.candidates().role[i])
       << " side " << int(loc.candidates().side[i]) << " face " << to_string(loc.candidates().face[i]) << "\n";
  INFO(os.str());
  CHECK(loc.candidates().groups == 3);
  CHECK(loc.candidates().lidar_rejected == 0);
  CHECK(r.status == FlangeStatus::ambiguous);
  CHECK_FALSE(r.found());
}
