// The reflective-beacon detector against simulated ground truth: the paper's accuracy study
// (paper 000, §IV-A), occlusion, negatives with every distractor, the ±180° seam, bad input.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <limits>
#include <vector>

#include <Eigen/Cholesky>
#include <catch2/catch.hpp>

#include "beacon_test_support.hpp"
#include "lidarloc/beacon/detector.hpp"

using namespace lidarloc;
using namespace lidarloc::test;

namespace {

struct Study {
  int frames = 0, found = 0, wrong = 0;
  double sum_error = 0, max_error = 0, max_yaw_deg = 0;
  double mean() const { return found ? sum_error / found : std::numeric_limits<double>::infinity(); }
};

/// Runs the detector over a grid of sensor positions (range × viewing angle) with random yaw,
/// roll/pitch up to 2° and height ±0.3 m. A detection farther than 0.5 m from the truth counts as
/// a wrong identification. With `max_stripe_range_m` > 0, positions from which the farther stripe
/// is beyond it are skipped (the design equations guarantee two scanlines only up to the design
/// range, measured to the stripe).
Study run_grid(BeaconDetector& det, const std::vector<double>& ranges, const std::vector<double>& views_deg,
               std::uint64_t seed, double max_stripe_range_m = 0.0) {
  Study s;
  Rng rng(seed);
  const double half_sep = 0.5 * default_beacon_geometry().centre_separation_m();
  for (double r : ranges)
    for (double v : views_deg) {
      const double a = deg_to_rad(v);
      const double far_stripe = std::hypot(r * std::cos(a), std::abs(r * std::sin(a)) + half_sep);
      if (max_stripe_range_m > 0 && far_stripe > max_stripe_range_m) continue;
      const Pose2d T(r * std::cos(a), r * std::sin(a), rng.uniform(-M_PI, M_PI));
      // (named draws: a call's argument order is unspecified; this is the order g++ used)
      const double pitch = rng.uniform(-0.035, 0.035), roll = rng.uniform(-0.035, 0.035), dz = rng.uniform(-0.3, 0.3);
      const BeaconFrame f = bare_beacon_frame(T, rng, dz, roll, pitch);
      const BeaconDetection d = det.detect(f.frame.cloud.view());
      ++s.frames;
      if (!d.ok()) continue;
      const double e = position_error(d, f.truth.T_beacon_sensor);
      if (e > 0.5) {
        ++s.wrong;
        continue;
      }
      ++s.found;
      s.sum_error += e;
      s.max_error = std::max(s.max_error, e);
      s.max_yaw_deg = std::max(s.max_yaw_deg, yaw_error_deg(d, f.truth.T_beacon_sensor));
    }
  return s;
}

std::vector<double> steps(double from, double to, double step) {
  std::vector<double> v;
  for (double x = from; x <= to + 1e-9; x += step) v.push_back(x);
  return v;
}

}  // namespace

TEST_CASE("accuracy study within the 6 m design range meets the paper's figures", "[beacon][detector]") {
  BeaconDetector det;
  // 11 ranges × 11 viewing angles = 121 positions, less those whose farther stripe is beyond 6 m
  // (the paper used 92 positions).
  const Study s = run_grid(det, steps(1.0, 6.0, 0.5), steps(-40, 40, 8), 11, 6.0);
  INFO("found " << s.found << "/" << s.frames << ", mean " << s.mean() << " m, max " << s.max_error
                << " m, max yaw " << s.max_yaw_deg << " deg");
  REQUIRE(s.frames >= 92);
  CHECK(s.wrong == 0);
  CHECK(double(s.found) >= 0.99 * s.frames);
  CHECK(s.mean() <= 0.03);
  CHECK(s.max_error <= 0.127);
  CHECK(s.max_yaw_deg <= 4.13);
}

TEST_CASE("6-10 m: degrades gracefully and never identifies a wrong object", "[beacon][detector]") {
  BeaconDetector det;
  const Study s = run_grid(det, steps(6.5, 10.0, 0.5), steps(-30, 30, 10), 12);
  INFO("found " << s.found << "/" << s.frames << ", mean " << s.mean() << " m, max " << s.max_error << " m");
  // Beyond the design range a stripe often gets a single scanline (no plane): fewer frames are
  // found, and those that are stay accurate; none is a wrong object.
  CHECK(s.wrong == 0);
  CHECK(double(s.found) >= 0.3 * s.frames);
  CHECK(s.mean() <= 0.1);
}

TEST_CASE("the refined pose beats the paper's equations (11)-(19)", "[beacon][detector]") {
  BeaconDetectorParams paper;
  paper.pose_method = BeaconPoseMethod::paper;
  BeaconDetector refined_det, paper_det(paper);
  const auto ranges = steps(2.0, 6.0, 1.0);
  const auto views = steps(-40, 40, 20);
  const Study r = run_grid(refined_det, ranges, views, 21);
  const Study p = run_grid(paper_det, ranges, views, 21);  // same seed: the same frames
  INFO("refined mean " << r.mean() << " max " << r.max_error << "; paper mean " << p.mean() << " max " << p.max_error);
  REQUIRE(r.found == p.found);
  CHECK(r.mean() < 0.6 * p.mean());
  CHECK(r.max_error < p.max_error);
}

TEST_CASE("the detection says which pose method answered, and the refined pose falls back to the paper's",
          "[beacon][detector][pose]") {
  // A synthetic face at x = 3.01 m: two stripes of four voxels each, every voxel holding two
  // returns 5 mm in front of and behind the face. The voxel centroids lie on the face (so the
  // clusters pass every stripe and pair test), but with a 4 mm plane threshold no raw return lies
  // on the face: the refined pose has no points and the paper's pose answers.
  PointCloudf c;
  c.has_intensity = true;
  for (const double yc : {0.40, -0.40})
    for (const auto& yz : {std::pair<double, double>{-0.03, -0.15}, {0.03, -0.05}, {-0.03, 0.05}, {0.03, 0.15}})
      for (const double dx : {-0.005, 0.005})
        c.push_back(float(3.01 + dx), float(yc + yz.first), float(yz.second), 200.f);
  BeaconDetectorParams p;
  p.voxel_leaf_m = 0.02;  // cells [k·0.02, (k+1)·0.02): both returns of a pair share one
  p.ransac_threshold_m = 0.004;
  BeaconDetector refined(p);
  const BeaconDetection d = refined.detect(c.view());
  INFO(to_string(d.status) << ": " << d.reason);
  REQUIRE(d.ok());
  CHECK(d.left.raw_point_count + d.right.raw_point_count == 0);
  CHECK(d.pose_method_used == BeaconPoseMethod::paper);
  CHECK(std::string(d.pose_fallback).find("fewer than 3 raw returns") != std::string::npos);
  p.pose_method = BeaconPoseMethod::paper;
  BeaconDetector paper(p);
  const BeaconDetection dp = paper.detect(c.view());
  REQUIRE(dp.ok());
  CHECK(dp.pose_method_used == BeaconPoseMethod::paper);
  CHECK(std::string(dp.pose_fallback).empty());
  CHECK(d.pose.x == dp.pose.x);  // the fallback is exactly the paper's pose
  CHECK(d.pose.y == dp.pose.y);
  CHECK(d.pose.yaw == dp.pose.yaw);
  CHECK(d.pose.x == Approx(3.01).margin(1e-5));
  CHECK(d.pose.y == Approx(0.0).margin(1e-5));

  // An ordinary frame: the refined pose answers itself.
  Rng rng(9);
  const BeaconFrame f = bare_beacon_frame(Pose2d(4.0, 0.5, M_PI), rng);
  BeaconDetector det;
  const BeaconDetection dr = det.detect(f.frame.cloud.view());
  REQUIRE(dr.ok());
  CHECK(dr.pose_method_used == BeaconPoseMethod::refined);
  CHECK(std::string(dr.pose_fallback).empty());
  CHECK(std::string(to_string(dr.pose_method_used)) == "refined");
}

TEST_CASE("localizes with half a stripe and all of the matte centre occluded", "[beacon][detector][occlusion]") {
  sim::BeaconSceneParams sp;
  sp.max_range_m = 6.0;
  sp.max_view_angle_rad = deg_to_rad(40.0);
  sp.beacon_probability = 1.0;
  sp.occlusion_probability = 1.0;
  sp.distractor_probability = 0.0;
  Rng rng(5);
  BeaconDetector det;
  int found = 0, n = 0;
  double max_error = 0;
  for (int k = 0; k < 40; ++k) {
    const BeaconFrame f = simulate_beacon_frame(sp, rng);
    REQUIRE(f.truth.occluded);
    const BeaconDetection d = det.detect(f.frame.cloud.view());
    ++n;
    if (d.ok()) {
      ++found;
      max_error = std::max(max_error, position_error(d, f.truth.T_beacon_sensor));
    }
  }
  INFO("found " << found << "/" << n << ", max error " << max_error);
  CHECK(found >= n * 9 / 10);
  CHECK(max_error <= 0.127);
}

TEST_CASE("never reports a beacon in frames without one, whatever the distractors", "[beacon][detector][negative]") {
  sim::BeaconSceneParams sp;
  sp.beacon_probability = 0.0;
  sp.distractor_probability = 1.0;  // every distractor kind in every frame
  Rng rng(99);
  BeaconDetector det;
  int reflective_frames = 0;
  for (int k = 0; k < 60; ++k) {
    const BeaconFrame f = simulate_beacon_frame(sp, rng);
    const BeaconDetection d = det.detect(f.frame.cloud.view());
    reflective_frames += d.reflective_points > 0 ? 1 : 0;
    INFO("frame " << k << ": " << to_string(d.status));
    CHECK_FALSE(d.ok());
  }
  CHECK(reflective_frames == 60);  // the distractors did put reflective points in every frame
}

TEST_CASE("each distractor kind alone is rejected", "[beacon][detector][negative]") {
  const std::uint32_t kinds[] = {sim::distractor_sign, sim::distractor_wrong_pair, sim::distractor_corner_pair,
                                 sim::distractor_vests, sim::distractor_twin_vests, sim::distractor_bright_diffuse};
  for (std::uint32_t kind : kinds) {
    sim::BeaconSceneParams sp;
    sp.beacon_probability = 0.0;
    sp.distractor_probability = 1.0;
    Rng rng(1234 + kind);
    BeaconDetector det;
    int with_kind = 0;
    for (int k = 0; k < 60 && with_kind < 12; ++k) {
      const BeaconFrame f = simulate_beacon_frame(sp, rng);
      if (!(f.truth.distractors & kind)) continue;
      ++with_kind;
      CHECK_FALSE(det.detect(f.frame.cloud.view()).ok());
    }
    INFO(sim::distractor_name(kind));
    CHECK(with_kind > 0);
  }
}

TEST_CASE("full random scenes: found within range, never a false identification", "[beacon][detector]") {
  sim::BeaconSceneParams sp;
  sp.max_range_m = 6.0;
  sp.max_view_angle_rad = deg_to_rad(45.0);
  Rng rng(2024);
  BeaconDetector det;
  int beacons = 0, found = 0, false_positive = 0, wrong = 0;
  for (int k = 0; k < 120; ++k) {
    const BeaconFrame f = simulate_beacon_frame(sp, rng);
    const BeaconDetection d = det.detect(f.frame.cloud.view());
    if (!f.truth.has_beacon) {
      false_positive += d.ok() ? 1 : 0;
      continue;
    }
    ++beacons;
    if (d.ok()) {
      ++found;
      wrong += position_error(d, f.truth.T_beacon_sensor) > 0.3 ? 1 : 0;
    }
  }
  INFO("found " << found << "/" << beacons);
  CHECK(false_positive == 0);
  CHECK(wrong == 0);
  CHECK(found >= beacons * 95 / 100);
}

TEST_CASE("the beacon on the sensor's ±180° azimuth seam", "[beacon][detector]") {
  BeaconDetector det;
  Rng rng(8);
  for (double view : {-20.0, 0.0, 25.0})
    for (double eps : {-0.6, 0.0, 0.6}) {
      const double a = deg_to_rad(view);
      const Eigen::Vector2d p(4.0 * std::cos(a), 4.0 * std::sin(a));
      // Heading such that the beacon is at bearing ±180° (+ eps degrees) in the sensor frame.
      const double yaw = std::atan2(-p.y(), -p.x()) - M_PI + deg_to_rad(eps);
      const BeaconFrame f = bare_beacon_frame(Pose2d(p.x(), p.y(), yaw), rng);
      const BeaconDetection d = det.detect(f.frame.cloud.view());
      REQUIRE(d.ok());
      CHECK(position_error(d, f.truth.T_beacon_sensor) < 0.05);
    }
}

TEST_CASE("the covariance is consistent with the observed errors", "[beacon][detector]") {
  BeaconDetector det;
  Rng rng(77);
  double nees = 0;
  int n = 0;
  for (int k = 0; k < 60; ++k) {
    const double r = rng.uniform(2.0, 6.0), a = rng.uniform(-0.6, 0.6);
    const BeaconFrame f = bare_beacon_frame(Pose2d(r * std::cos(a), r * std::sin(a), rng.uniform(-3, 3)), rng);
    const BeaconDetection d = det.detect(f.frame.cloud.view());
    if (!d.ok()) continue;
    REQUIRE(d.covariance.allFinite());
    Eigen::Vector3d e(d.pose.x - f.truth.T_beacon_sensor.x, d.pose.y - f.truth.T_beacon_sensor.y,
                      angle_diff(d.pose.yaw, f.truth.T_beacon_sensor.yaw));
    const Eigen::Matrix3d c = d.covariance + 1e-10 * Eigen::Matrix3d::Identity();
    nees += e.dot(c.ldlt().solve(e));
    ++n;
  }
  REQUIRE(n > 40);
  const double mean_nees = nees / n;  // 3 for a consistent estimator
  INFO("mean NEES " << mean_nees);
  CHECK(mean_nees > 0.3);
  CHECK(mean_nees < 30.0);
}

TEST_CASE("deterministic: the same frame gives the same pose", "[beacon][detector]") {
  Rng rng(3);
  const BeaconFrame f = bare_beacon_frame(Pose2d(3.0, 1.0, 2.0), rng);
  BeaconDetector a, b;
  const BeaconDetection da = a.detect(f.frame.cloud.view());
  const BeaconDetection db = b.detect(f.frame.cloud.view());
  const BeaconDetection da2 = a.detect(f.frame.cloud.view());
  REQUIRE(da.ok());
  CHECK(da.pose.x == db.pose.x);
  CHECK(da.pose.y == db.pose.y);
  CHECK(da.pose.yaw == da2.pose.yaw);
}

TEST_CASE("bad input gives a clear reason, never a crash", "[beacon][detector][input]") {
  BeaconDetector det;
  SECTION("empty cloud") {
    PointCloudf empty;
    empty.has_intensity = true;
    const BeaconDetection d = det.detect(empty.view());
    CHECK(d.status == BeaconStatus::empty_input);
  }
  SECTION("all-NaN cloud") {
    PointCloudf c;
    c.has_intensity = true;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (int i = 0; i < 1000; ++i) c.push_back(nan, nan, nan, 200.f);
    const BeaconDetection d = det.detect(c.view());
    CHECK(d.status == BeaconStatus::no_reflective_points);
  }
  SECTION("NaN intensities") {
    PointCloudf c;
    c.has_intensity = true;
    for (int i = 0; i < 100; ++i) c.push_back(1.f, float(i) * 0.01f, 0.f, std::numeric_limits<float>::quiet_NaN());
    CHECK(det.detect(c.view()).status == BeaconStatus::no_reflective_points);
  }
  SECTION("no intensity field") {
    PointCloudf c;
    for (int i = 0; i < 10; ++i) c.push_back(1.f, 0.f, 0.f);
    CHECK(det.detect(c.view()).status == BeaconStatus::missing_intensity);
  }
  SECTION("an intensity threshold of 0 keeps every point, and the stripes still stand out") {
    Rng rng(4);
    const BeaconFrame f = bare_beacon_frame(Pose2d(3.0, 0.0, M_PI), rng);
    BeaconDetectorParams p;
    p.min_intensity = 0.f;  // the intensity condition of the clustering still separates the tape
    BeaconDetector everything(p);
    const BeaconDetection d = everything.detect(f.frame.cloud.view());
    CHECK(d.reflective_points == f.frame.cloud.size());
    if (d.ok()) CHECK(position_error(d, f.truth.T_beacon_sensor) < 0.1);
  }
  SECTION("absurd parameters are reported, and detect() refuses them") {
    BeaconDetectorParams p;
    p.geometry.stripe_width_m = -1;
    CHECK(p.invalid_reason() != nullptr);
    p = {};
    p.range_accuracy_m = 0;
    CHECK(p.invalid_reason() != nullptr);
    p = {};
    p.voxel_leaf_m = 5.0;  // larger than the cluster distance
    CHECK(p.invalid_reason() != nullptr);
    p = {};
    p.max_cluster_points = 1;
    CHECK(p.invalid_reason() != nullptr);
    p = {};
    p.max_normal_angle_rad = 3.0;
    CHECK(p.invalid_reason() != nullptr);
    p.geometry.gap_m = std::nan("");
    BeaconDetector bad(p);
    CHECK(bad.params().invalid_reason() != nullptr);
    Rng rng(4);
    const BeaconFrame f = bare_beacon_frame(Pose2d(3.0, 0.0, M_PI), rng);
    const BeaconDetection d = bad.detect(f.frame.cloud.view());
    CHECK(d.status == BeaconStatus::invalid_params);
    CHECK(std::string(d.reason).find("BeaconGeometry.gap_m") != std::string::npos);  // names the field
  }
}

TEST_CASE("derived thresholds follow the paper's prescriptions", "[beacon][params]") {
  const BeaconDetectorParams p;
  const BeaconGeometry& g = p.geometry;
  CHECK(p.leaf() == Approx(0.1 * std::min(g.stripe_width_m, g.stripe_height_m)));
  CHECK(p.link_distance() == Approx(std::max(g.stripe_width_m, g.stripe_height_m)));  // eq. (4)
  CHECK(p.plane_threshold() == Approx(2.5 * p.range_accuracy_m));                    // 2–3×
  CHECK(p.separation_tolerance >= 0.2);
  CHECK(p.separation_tolerance <= 0.4);
  CHECK(p.max_normal_angle_rad >= deg_to_rad(20.0));
  CHECK(p.max_normal_angle_rad <= deg_to_rad(30.0));
  CHECK(p.offset_tolerance >= 0.4);
  CHECK(p.offset_tolerance <= 0.6);
  // A uniform stripe's variances lie within the eigenvalue bounds.
  const double var_h = g.stripe_height_m * g.stripe_height_m / 12, var_w = g.stripe_width_m * g.stripe_width_m / 12;
  CHECK(var_h > p.lambda1_min());
  CHECK(var_h < p.lambda1_max());
  CHECK(var_w > p.lambda2_min());
  CHECK(var_w < p.lambda2_max());
  CHECK(p.invalid_reason() == nullptr);
}
