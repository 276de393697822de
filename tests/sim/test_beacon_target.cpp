#include <algorithm>
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/sim.hpp"
#include "sim_test_support.hpp"

using namespace lidarloc;
using namespace lidarloc::sim;
using namespace lidarloc::sim::test;
using V = Eigen::Vector3d;

namespace {

/// VLP-16 vertical layout with the paper's θ = 0.4° horizontal resolution (VLP-16 at 20 Hz).
LidarModel vlp16_at_04deg(double first_azimuth_rad) {
  LidarModel m = noise_free(LidarModel::vlp16());
  m.columns = 900;
  m.azimuth_step_rad = deg_to_rad(0.4);
  m.first_azimuth_rad = first_azimuth_rad;
  return m;
}

V centroid_of(const LidarFrame<double>& f, PrimitiveId id) {
  V c = V::Zero();
  std::size_t n = 0;
  for (std::size_t i = 0; i < f.size(); ++i)
    if (f.label[i] == id) {
      c += f.cloud.point(i);
      ++n;
    }
  return n ? V(c / double(n)) : V(V::Constant(std::nan("")));
}

}  // namespace

TEST_CASE("Beacon design equations (1)-(3) give the 6 m VLP-16 design", "[sim][beacon]") {
  const sim::BeaconGeometry g = sim::BeaconGeometry::for_design_range(6.0);
  const sim::BeaconGeometry defaults;
  CHECK(g.stripe_height_m == Approx(2 * 6 * std::tan(deg_to_rad(2.0))));
  CHECK(g.stripe_width_m == Approx(2 * 6 * std::tan(deg_to_rad(0.8))));
  CHECK(g.gap_m == Approx(1.5 * g.stripe_height_m));
  CHECK(g.stripe_height_m == Approx(0.419).margin(5e-4));
  CHECK(g.stripe_width_m == Approx(0.168).margin(5e-4));
  CHECK(g.gap_m == Approx(0.629).margin(5e-4));
  CHECK(defaults.stripe_width_m == Approx(g.stripe_width_m).epsilon(1e-6));
  CHECK(defaults.stripe_height_m == Approx(g.stripe_height_m).epsilon(1e-6));
  CHECK(defaults.gap_m == Approx(g.gap_m).epsilon(1e-6));
  CHECK(g.centre_separation_m() == Approx(g.gap_m + g.stripe_width_m));
  // A farther design range scales linearly; a wide stripe sets s from w instead of h.
  CHECK(sim::BeaconGeometry::for_design_range(12.0).stripe_width_m == Approx(2.0 * g.stripe_width_m));
  const sim::BeaconGeometry wide = sim::BeaconGeometry::for_design_range(6.0, deg_to_rad(0.5), deg_to_rad(1.0));
  CHECK(wide.gap_m == Approx(1.5 * wide.stripe_width_m));
  CHECK(g.invalid_reason() == nullptr);
  sim::BeaconGeometry bad = g;
  bad.gap_m = 0.0;
  CHECK_THAT(validate(bad).message(), Catch::Contains("gap_m"));
}

TEST_CASE("Beacon frame: stripes, board, and the sensor's ground-truth pose", "[sim][beacon]") {
  Scene scene;
  const sim::BeaconGeometry g;
  const PlacedBeacon b = add_beacon(scene, g, Pose2d(3.0, 2.0, 0.7), 0.8);
  REQUIRE(scene.size() == 3);
  REQUIRE(scene.validate().ok());
  CHECK(scene.kind(b.board) == PrimitiveKind::rectangle);
  CHECK(scene.surface(b.stripe_left).is_retro());
  CHECK_FALSE(scene.surface(b.board).is_retro());
  // Beacon frame axes: x_b along yaw 0.7, z_b up, y_b = z_b × x_b.
  const Eigen::Matrix3d R = b.T_world_beacon.linear();
  CHECK(R.col(0).isApprox(V(std::cos(0.7), std::sin(0.7), 0.0)));
  CHECK(R.col(2).isApprox(V::UnitZ()));
  CHECK(R.col(1).isApprox(V::UnitZ().cross(R.col(0))));
  CHECK(b.T_world_beacon.translation().isApprox(V(3.0, 2.0, 0.8)));
  // Stripe faces on the plane x_b = 0, centres ∓(s + w)/2 along y_b; their normal is x_b.
  const Rectangle& left = scene.rectangles()[scene.entry(b.stripe_left).index];
  const Rectangle& right = scene.rectangles()[scene.entry(b.stripe_right).index];
  const Rectangle& board = scene.rectangles()[scene.entry(b.board).index];
  CHECK((b.T_world_beacon.inverse() * left.center).isApprox(V(0, -0.5 * g.centre_separation_m(), 0), 1e-12));
  CHECK((b.T_world_beacon.inverse() * right.center).isApprox(V(0, 0.5 * g.centre_separation_m(), 0), 1e-12));
  CHECK(left.normal().isApprox(R.col(0)));
  CHECK(left.half_u_m == Approx(0.5 * g.stripe_width_m));
  CHECK(left.half_v_m == Approx(0.5 * g.stripe_height_m));
  CHECK((b.T_world_beacon.inverse() * board.center).x() == Approx(-g.board_offset_m));
  CHECK(2.0 * board.half_u_m == Approx(2 * g.stripe_width_m + g.gap_m + 2 * g.board_margin_m));
  // Inside edges of the stripes are s apart.
  CHECK((right.center - left.center).norm() - 2.0 * left.half_u_m == Approx(g.gap_m));

  // Round trip of the ground-truth sensor pose, tilted sensor included.
  const Pose2d truth(6.0, 0.5, pi_v<double> + 0.1);
  const Rigid3d T_ws = b.sensor_world_pose(truth, -0.2, 0.03, -0.02);
  const Pose2d back = b.sensor_pose_2d(T_ws);
  CHECK(back.x == Approx(truth.x));
  CHECK(back.y == Approx(truth.y));
  CHECK(angle_diff(back.yaw, truth.yaw) == Approx(0.0).margin(1e-12));
  CHECK(b.T_beacon_sensor(T_ws).translation().z() == Approx(-0.2));

  const Pose2d facing = beacon_pose_facing(Eigen::Vector2d(1, 1), Eigen::Vector2d(1, 5));
  CHECK(facing.yaw == Approx(pi_v<double> / 2));
}

TEST_CASE("Simulated beacon: the paper's eq. (11)-(19) on the stripe centroids recover the true pose",
          "[sim][beacon]") {
  Scene scene;
  add_ground(scene);
  const PlacedBeacon b = add_beacon(scene, sim::BeaconGeometry{}, Pose2d(-1.0, 4.0, -1.2), 0.7);
  LidarSimulator sim(noise_free(LidarModel::vlp16()));
  const Pose2d truths[] = {{5.0, 0.0, pi_v<double>}, {4.0, 1.2, pi_v<double> - 0.4}, {3.0, -1.0, 2.5}, {6.0, 0.3, -2.9}};
  for (const Pose2d& truth : truths) {
    const Rigid3d T_ws = b.sensor_world_pose(truth, 0.05);
    Rng rng(3);
    LidarFrame<double> f;
    REQUIRE(sim.simulate(scene, T_ws, rng, f).ok());
    REQUIRE(count_label(f, b.stripe_left) >= 8);
    REQUIRE(count_label(f, b.stripe_right) >= 8);
    const V c_left = centroid_of(f, b.stripe_left), c_right = centroid_of(f, b.stripe_right);
    // The paper's left/right test: θ_1 − θ_b > 0 → c_1 is the left stripe.
    const V c_b = 0.5 * (c_left + c_right);                                           // (11)
    const double theta_b = std::atan2(c_b.y(), c_b.x());                              // (12)
    CHECK(angle_diff(std::atan2(c_left.y(), c_left.x()), theta_b) > 0.0);             // (13)–(14)
    const V n_b = b.T_beacon_sensor(T_ws).linear().transpose() * V::UnitX();         // face normal, sensor frame
    const V c_d = c_right - c_left;                                                   // (15)
    const double x = -n_b.dot(c_b);                                                   // (17)
    const double y = -c_d.dot(c_b) / c_d.norm();                                      // (18)
    const double yaw = pi_v<double> / 2 - std::atan2(c_d.y(), c_d.x());               // (19)
    const Pose2d gt = b.sensor_pose_2d(T_ws);
    CHECK(gt.x == Approx(truth.x));
    CHECK(x == Approx(gt.x).margin(0.02));
    CHECK(y == Approx(gt.y).margin(0.03));
    CHECK(angle_diff(yaw, gt.yaw) == Approx(0.0).margin(deg_to_rad(2.0)));
    // Seen from its front the stripes are retro-reflective and the board is matte.
    for (std::size_t i = 0; i < f.size(); ++i) {
      if (f.label[i] == b.stripe_left || f.label[i] == b.stripe_right) CHECK(f.cloud.intensity[i] > 100.f);
      if (f.label[i] == b.board) CHECK(f.cloud.intensity[i] <= 100.f);
    }
  }
  // From behind, the board hides the stripes.
  Rng rng(4);
  LidarFrame<double> behind;
  REQUIRE(sim.simulate(scene, b.sensor_world_pose(Pose2d(-4.0, 0.0, 0.0)), rng, behind).ok());
  CHECK(count_label(behind, b.board) > 20);
  CHECK(count_label(behind, b.stripe_left) == 0);
  CHECK(count_label(behind, b.stripe_right) == 0);
}

TEST_CASE("A design-size stripe at the design range: h = 2r·tanφ, w = 2r·tan2θ give >= 2 scanlines of >= 4 points",
          "[sim][beacon][design]") {
  // One stripe of the 6 m design (φ = 2°, θ = 0.4°) straight ahead at 6 m, face-on: it subtends
  // 2φ vertically and 4θ horizontally, so it holds ≥ 2 of the 2°-spaced scanlines and ≥ 4 of the
  // 0.4°-spaced returns per scanline whatever the phase of the beams relative to its edges.
  const sim::BeaconGeometry g = sim::BeaconGeometry::for_design_range(6.0);
  Rng gen(99);
  std::size_t min_lines = 99, min_points = 99;
  for (int trial = 0; trial < 40; ++trial) {
    const double phase = gen.uniform(0.0, deg_to_rad(0.4));
    const double delta = deg_to_rad(gen.uniform(-0.9, 0.9));  // stripe centre elevation
    const double zc = 6.0 * std::tan(delta);
    Scene scene;
    const PrimitiveId stripe = scene.add(Rectangle::vertical(V(6.0, 0.0, zc), pi_v<double>, g.stripe_width_m, g.stripe_height_m), {230.f});
    const LidarModel m = vlp16_at_04deg(phase);
    LidarSimulator sim(m);
    Rng rng(1);
    LidarFrame<double> f;
    REQUIRE(sim.simulate(scene, pose(0, 0, 0), rng, f).ok());
    // Closed-form count: ray (e, a) meets the plane x = 6 at y = 6 tan a, z = 6 tan e / cos a.
    std::size_t predicted = 0;
    for (std::uint32_t c = 0; c < m.columns; ++c) {
      const double a = m.column_azimuth_rad(c);
      if (std::cos(a) <= 0.0) continue;
      for (const LidarBeam& beam : m.beams) {
        const double y = 6.0 * std::tan(a), z = 6.0 * std::tan(beam.elevation_rad) / std::cos(a);
        predicted += (std::abs(y) <= 0.5 * g.stripe_width_m && std::abs(z - zc) <= 0.5 * g.stripe_height_m) ? 1u : 0u;
      }
    }
    CHECK(count_label(f, stripe) == predicted);
    const auto per_ring = count_label_per_ring(f, stripe, 16);
    std::size_t lines = 0, fewest = 99;
    for (const std::size_t n : per_ring)
      if (n > 0) {
        ++lines;
        fewest = std::min(fewest, n);
      }
    min_lines = std::min(min_lines, lines);
    min_points = std::min(min_points, fewest);
  }
  CHECK(min_lines >= 2);
  CHECK(min_points >= 4);
}

TEST_CASE("The full 6 m beacon face-on: each stripe >= 2 scanlines; >= 4 points per scanline in most phases",
          "[sim][beacon][design]") {
  // The stripes sit (s + w)/2 = 0.40 m off the beacon axis, 3.8° off the sensor's line of sight,
  // so perspective shrinks their angular width to 0.996·4θ: in ~1.6 % of the beam phases a
  // scanline gets 3 points instead of 4 (the paper's equations assume a stripe on the line of
  // sight). Vertically the 2 scanlines hold for stripe centres within ±0.99° of a beam gap.
  const sim::BeaconGeometry g = sim::BeaconGeometry::for_design_range(6.0);
  Rng gen(7);
  std::size_t lines_min = 99, points_min = 99, scanlines = 0, scanlines_with_4 = 0;
  for (int trial = 0; trial < 150; ++trial) {
    const double phase = gen.uniform(0.0, deg_to_rad(0.4));
    const double delta = deg_to_rad(gen.uniform(-0.9, 0.9));
    Scene scene;
    const PlacedBeacon b = add_beacon(scene, g, Pose2d(0.0, 0.0, 0.0), 0.0);
    LidarSimulator sim(vlp16_at_04deg(phase));
    Rng rng(1);
    LidarFrame<double> f;
    // Sensor on the beacon's axis 6 m out, facing it, the beacon centre at elevation delta.
    REQUIRE(sim.simulate(scene, b.sensor_world_pose(Pose2d(6.0, 0.0, pi_v<double>), -6.0 * std::tan(delta)), rng, f).ok());
    for (const PrimitiveId stripe : {b.stripe_left, b.stripe_right}) {
      const auto per_ring = count_label_per_ring(f, stripe, 16);
      std::size_t lines = 0;
      for (const std::size_t n : per_ring) {
        if (n == 0) continue;
        ++lines;
        ++scanlines;
        scanlines_with_4 += n >= 4 ? 1u : 0u;
        points_min = std::min(points_min, n);
      }
      lines_min = std::min(lines_min, lines);
    }
  }
  CHECK(lines_min >= 2);
  CHECK(points_min >= 3);
  CHECK(double(scanlines_with_4) / double(scanlines) >= 0.95);
  WARN("6 m beacon face-on, theta = 0.4 deg: " << scanlines_with_4 << " of " << scanlines
                                                << " stripe scanlines have >= 4 points");
}

TEST_CASE("Beacon in a cluttered room: labels and the retro-reflective intensity filter", "[sim][beacon]") {
  Scene scene;
  add_room(scene, RoomSpec{-7, 7, -5, 5});
  const PlacedBeacon b = add_beacon(scene, sim::BeaconGeometry{}, Pose2d(6.5, 0.0, pi_v<double>), 0.6);
  Rng layout(21);
  ClutterSpec clutter;
  clutter.min_x_m = -6.5;
  clutter.max_x_m = 6.0;
  for (double x = 0.0; x <= 6.6; x += 0.65) clutter.keep_out.push_back(V(x, 0.0, 1.0));  // a clear line of sight
  add_clutter(scene, clutter, layout);
  LidarSimulator sim(LidarModel::vlp16());  // with noise, 10 Hz
  Rng rng(5);
  LidarFrame<float> f;
  const Rigid3d T_ws = b.sensor_world_pose(Pose2d(6.0, 0.2, pi_v<double> + 0.05), 0.0);
  REQUIRE(sim.simulate(scene, T_ws, rng, f).ok());
  std::size_t retro = 0, retro_on_stripes = 0;
  for (std::size_t i = 0; i < f.size(); ++i) {
    if (f.cloud.intensity[i] < 101.f) continue;
    ++retro;
    retro_on_stripes += (f.label[i] == b.stripe_left || f.label[i] == b.stripe_right) ? 1u : 0u;
  }
  CHECK(retro == retro_on_stripes);  // the filter keeps exactly the stripes
  CHECK(retro == count_label(f, b.stripe_left) + count_label(f, b.stripe_right));
  for (const PrimitiveId stripe : {b.stripe_left, b.stripe_right}) {
    const auto per_ring = count_label_per_ring(f, stripe, 16);
    std::size_t lines = 0;
    for (const std::size_t n : per_ring) {
      if (n == 0) continue;
      ++lines;
      CHECK(n >= 7);  // 10 Hz: 0.2° columns, twice the paper's θ
    }
    CHECK(lines >= 2);
  }
}
