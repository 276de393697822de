// Brick classes by segment length (paper 002 §3.2), the ground filter on flat and sloped
// simulated ground against the fixed-z baseline (§4.2), and the fast atan2 used for binning.
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/bricks/brick_types.hpp"
#include "lidarloc/bricks/classify.hpp"
#include "lidarloc/core/detail/fast_math.hpp"
#include "lidarloc/segmentation/ground_filter.hpp"
#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/sim.hpp"

using namespace lidarloc;

TEST_CASE("brick classes by length, straightness, points and height", "[bricks][classify]") {
  BrickClassifyParams p;
  p.correct_for_spacing = false;
  CHECK(classify_length(0.30, p) == BrickClass::red);
  CHECK(classify_length(0.339, p) == BrickClass::red);
  CHECK(classify_length(0.341, p) == BrickClass::none);
  CHECK(classify_length(0.62, p) == BrickClass::green);
  CHECK(classify_length(1.17, p) == BrickClass::blue);
  CHECK(classify_length(1.83, p) == BrickClass::orange);
  CHECK(classify_length(4.2, p) == BrickClass::wall);
  CHECK(classify_length(0.45, p) == BrickClass::none);
  double err = 0;
  CHECK(classify_length(0.58, p, &err) == BrickClass::green);
  CHECK(err == Approx(-0.02));
  p.enabled[index_of(BrickClass::wall)] = false;
  CHECK(classify_length(4.0, p) == BrickClass::none);

  BrickClassifyParams q;
  // 11 points spanning 0.27 m: the end points lie inside the face; corrected 0.27·11/10 = 0.297.
  BrickClassification c = classify_segment(0.27, 11, 0.005, 0.1, q);
  CHECK(c.cls == BrickClass::red);
  CHECK(c.length_m == Approx(0.297));
  CHECK(c.layer == 0);
  q.correct_for_spacing = false;
  CHECK(classify_segment(0.255, 11, 0.005, 0.1, q).cls == BrickClass::none);
  CHECK(classify_segment(0.30, 3, 0.005, 0.1, q).rejection == BrickRejection::too_few_points);
  CHECK(classify_segment(0.30, 10, 0.05, 0.1, q).rejection == BrickRejection::not_straight);
  CHECK(classify_segment(0.30, 10, 0.005, 1.2, q).rejection == BrickRejection::bad_height);
  CHECK(classify_segment(0.30, 10, 0.005, 0.01, q).rejection == BrickRejection::bad_height);
  CHECK(classify_segment(0.30, 10, 0.005, 0.31, q).layer == 1);
  CHECK(classify_segment(4.0, 40, 0.01, 1.0, q).cls == BrickClass::wall);
  CHECK(classify_segment(4.0, 40, 0.01, 0.05, q).rejection == BrickRejection::bad_height);
  q.max_rms_m = 0;
  CHECK(q.validate().message().find("max_rms_m") != std::string::npos);
  CHECK(std::string(to_string(BrickClass::orange)) == "orange");
  CHECK(brick_class_from_string("blue") == BrickClass::blue);
  CHECK(brick_class_from_string("purple") == BrickClass::none);
}

TEST_CASE("the reconstructed MBZIRC pile pattern follows the thesis's constraints", "[bricks][pattern]") {
  const BrickPatternModel m = BrickPatternModel::mbzirc2020();
  REQUIRE(m.bricks.size() == 16);
  // Piles centred at k_pile, bricks of one colour 0.1 m apart, 0.5 m between neighbouring piles.
  std::array<double, 4> lo{9, 9, 9, 9}, hi{-9, -9, -9, -9};
  for (const PatternBrick& b : m.bricks) {
    const std::size_t c = index_of(b.colour);
    lo[c] = std::min(lo[c], b.along_m - 0.5 * b.length_m);
    hi[c] = std::max(hi[c], b.along_m + 0.5 * b.length_m);
    CHECK(b.layer <= 1);
  }
  for (std::size_t c = 0; c < 4; ++c) CHECK(0.5 * (lo[c] + hi[c]) == Approx(kPileOffsetsM[c]).margin(1e-12));
  for (std::size_t c = 0; c + 1 < 4; ++c) CHECK(lo[c + 1] - hi[c] == Approx(0.5).margin(1e-9));
  const Pose2d T(3, 4, 0.5);
  const Eigen::Vector2d pc = m.pile_center(T, BrickClass::blue);
  CHECK(pc.x() == Approx(3 + 0.75 * std::cos(0.5)));
  CHECK(BrickPatternModel::face_point(m.bricks[0], PatternSide::front).y() == Approx(0.1));
  CHECK(BrickPatternModel::face_point(m.bricks[0], PatternSide::rear).y() == Approx(-0.1));
  const auto w = wall_segments_pattern_frame();
  for (int k = 0; k < 4; ++k) CHECK((w[std::size_t(k)][1] - w[std::size_t(k)][0]).norm() == Approx(4.0));
  for (int k = 0; k < 3; ++k) CHECK((w[std::size_t(k)][1] - w[std::size_t(k) + 1][0]).norm() < 1e-9);
}

TEST_CASE("fast_atan2 is within 1e-5 rad of std::atan2 and wraps to (-pi, pi]", "[bricks][detail]") {
  double worst = 0;
  for (int i = 0; i < 3600; ++i) {
    const double a = -3.14159 + i * 0.001745;
    for (const double r : {1e-3, 1.0, 50.0}) {
      const double y = r * std::sin(a), x = r * std::cos(a);
      worst = std::max(worst, std::abs(angle_diff(detail::fast_atan2(y, x), std::atan2(y, x))));
    }
  }
  CHECK(worst < 1e-5);
  CHECK(detail::fast_atan2(0.0, -1.0) == Approx(pi_v<double>));
  CHECK(detail::fast_atan2(0.0, 0.0) == 0.0);
  CHECK(std::abs(detail::fast_atan2(0.5f, 0.5f) - 0.7853982f) < 2e-5f);
}

namespace {

/// A VLP-16 frame of a scene from a sensor pose; ground = primitive ids < n_ground.
template <typename Scalar>
sim::LidarFrame<Scalar> frame_of(const sim::Scene& scene, const Rigid3d& T, std::uint64_t seed) {
  sim::LidarSimulator lidar(sim::LidarModel::vlp16());
  Rng rng(seed);
  sim::LidarFrame<Scalar> f;
  lidar.simulate(scene, T, rng, f);
  return f;
}

struct GroundScore {
  std::size_t ground = 0, ground_removed = 0, objects = 0, objects_removed = 0;
  double ground_removed_ratio() const { return ground ? double(ground_removed) / double(ground) : 1.0; }
};

/// Ground points removed, and object points removed among those clearly above their ground
/// (`ground_z(x)`: the world height of the ground at world x; objects' feet are ground-level).
template <typename Scalar, typename GroundZ>
GroundScore score(const sim::LidarFrame<Scalar>& f, const GroundFilter<Scalar>& g, sim::PrimitiveId n_ground,
                  GroundZ ground_z) {
  GroundScore s;
  for (std::size_t i = 0; i < f.size(); ++i) {
    const bool is_ground = f.label[i] < n_ground;
    const Eigen::Vector3d w = f.T_world_sensor * f.cloud.point(i).template cast<double>();
    if (!is_ground && w.z() - ground_z(w.x()) < 0.08) continue;
    (is_ground ? s.ground : s.objects) += 1;
    if (g.is_ground(i)) (is_ground ? s.ground_removed : s.objects_removed) += 1;
  }
  return s;
}

}  // namespace

TEMPLATE_TEST_CASE("local ground planes on flat ground: ground removed, object heights right", "[bricks][ground]",
                   float, double) {
  sim::Scene scene;
  sim::add_ground(scene, 0.0);
  // Bricks and a person around the sensor.
  const sim::PrimitiveId brick = sim::add_box_on_ground(scene, 4.0, 1.0, Eigen::Vector3d(0.2, 0.6, 0.2));
  sim::add_box_on_ground(scene, -3.0, -2.0, Eigen::Vector3d(0.3, 1.8, 0.4));
  sim::add_person(scene, 2.0, -4.0);
  const auto f = frame_of<TestType>(scene, rigid_from_xyz_rpy<double>(0, 0, 0.45, 0, 0, 0), 1);
  GroundFilter<TestType> g;
  const GroundFilterResult r = g.apply(f.cloud.view(), GroundFilterParams{});
  REQUIRE(r.ok());
  CHECK(r.points == f.size());
  const GroundScore s = score(f, g, 1, [](double) { return 0.0; });
  CHECK(s.ground_removed_ratio() > 0.995);
  CHECK(s.objects_removed < s.objects / 50);
  CHECK(r.cells_fitted > r.cells_inherited);
  CHECK(r.max_fitted_slope_rad < deg_to_rad(3.0));
  // Heights of the brick's points equal their true z (the sensor is 0.45 m above z = 0).
  double worst = 0;
  for (std::size_t i = 0; i < f.size(); ++i)
    if (f.label[i] == brick) worst = std::max(worst, std::abs(double(g.heights()[i]) - (double(f.cloud.z[i]) + 0.45)));
  CHECK(worst < 0.03);
  // height_of for any point agrees with the per-point heights.
  for (std::size_t i = 0; i < f.size(); i += 97)
    CHECK(double(g.height_of(f.cloud.point(i))) == Approx(double(g.heights()[i])).margin(1e-5));
}

TEMPLATE_TEST_CASE("on a slope the local planes remove the ground the fixed z threshold keeps", "[bricks][ground]",
                   float, double) {
  // Flat up to x = 3 m, then a 10° ramp rising towards +x (the arena's slope), a brick on it.
  sim::Scene scene;
  const double slope = deg_to_rad(10.0);
  sim::add_ground(scene, 0.0);  // id 0, under the ramp
  sim::Rectangle ramp;
  ramp.center = Eigen::Vector3d(3.0 + 10.0 * std::cos(slope), 0.0, 10.0 * std::sin(slope));
  ramp.axis_u = Eigen::Vector3d(std::cos(slope), 0.0, std::sin(slope));
  ramp.axis_v = Eigen::Vector3d::UnitY();
  ramp.half_u_m = 10.0;
  ramp.half_v_m = 30.0;
  scene.add(ramp, sim::Surface{20.f});  // id 1
  // The brick's face at x = 5 m: ring +1° crosses it 0.19 m above the ramp, or ring −5° 0.1 m
  // above it with the sensor pitched 5° up.
  const double bx = 5.1, bz = (bx - 3.0) * std::tan(slope);
  const sim::PrimitiveId brick = scene.add(sim::Box::oriented(Eigen::Vector3d(bx, 0.5, bz + 0.1), Eigen::Vector3d(0.2, 0.6, 0.2), 0.0));
  for (const double pitch : {0.0, -deg_to_rad(5.0)}) {
    const auto f = frame_of<TestType>(scene, rigid_from_xyz_rpy<double>(0, 0, 0.45, 0, pitch, 0), 2);
    GroundFilter<TestType> g;
    GroundFilterParams fixed;
    fixed.method = GroundMethod::fixed_z;
    REQUIRE(g.apply(f.cloud.view(), fixed).ok());
    auto ramp_z = [&](double x) { return x > 3.0 ? (x - 3.0) * std::tan(slope) : 0.0; };
    const GroundScore sf = score(f, g, 2, ramp_z);
    const GroundFilterResult r = g.apply(f.cloud.view(), GroundFilterParams{});
    REQUIRE(r.ok());
    const GroundScore sl = score(f, g, 2, ramp_z);
    INFO("pitch " << pitch << ": fixed z removes " << sf.ground_removed_ratio() << ", local planes " << sl.ground_removed_ratio());
    CHECK(sf.ground_removed_ratio() < 0.8);  // the ramp beyond ~3 m rises above z = −0.4
    CHECK(sl.ground_removed_ratio() > 0.98);
    CHECK(sl.objects_removed <= sl.objects / 20);
    CHECK(r.max_fitted_slope_rad > deg_to_rad(4.0));  // 10° in the world, 5° or 10° for the sensor
    // The brick's points: heights above the ramp (its face spans 0–0.2 m above the ramp at x = 5).
    std::size_t n = 0;
    for (std::size_t i = 0; i < f.size(); ++i)
      if (f.label[i] == brick && !g.is_ground(i)) {
        ++n;
        CHECK(double(g.heights()[i]) > -0.03);
        CHECK(double(g.heights()[i]) < 0.26);
      }
    CHECK(n >= 5);
  }
}

TEST_CASE("GroundFilter on empty, all-NaN input and bad parameters", "[bricks][ground]") {
  GroundFilter<float> g;
  CHECK(g.apply(PointView{}, GroundFilterParams{}).status == GroundFilterStatus::empty_input);
  PointCloudf c;
  for (int i = 0; i < 4; ++i) c.push_back(std::nanf(""), 0.f, 0.f);
  const GroundFilterResult r = g.apply(c.view(), GroundFilterParams{});
  CHECK(r.status == GroundFilterStatus::empty_input);
  CHECK(r.n_non_finite == 4);
  CHECK(std::isnan(g.heights()[0]));
  GroundFilterParams bad;
  bad.range_edges_m[3] = 1.0;  // not increasing
  const GroundFilterResult rb = g.apply(c.view(), bad);
  CHECK(rb.status == GroundFilterStatus::invalid_params);
  CHECK(std::string(rb.reason).find("range_edges_m") != std::string::npos);
  bad = GroundFilterParams{};
  bad.sectors = 0;
  CHECK(bad.validate().message().find("sectors") != std::string::npos);
  // A few isolated points: every cell inherits the plane under the robot.
  PointCloudf few;
  few.push_back(3.f, 0.f, -0.45f);
  few.push_back(3.f, 0.f, 0.0f);
  const GroundFilterResult rf = g.apply(few.view(), GroundFilterParams{});
  REQUIRE(rf.ok());
  CHECK(rf.cells_fitted == 0);
  CHECK(g.is_ground(0));
  CHECK(!g.is_ground(1));
  CHECK(g.heights()[1] == Approx(0.45f));
}
