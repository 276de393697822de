#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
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

/// Column of a point from its azimuth (model with first_azimuth 0, clockwise, no beam offsets).
std::uint32_t column_of(const LidarModel& m, double x, double y) {
  const double u = -std::atan2(y, x) / m.azimuth_step_rad;
  const auto c = static_cast<long>(std::lround(u));
  return static_cast<std::uint32_t>(((c % long(m.columns)) + long(m.columns)) % long(m.columns));
}

}  // namespace

TEMPLATE_TEST_CASE("Ground plane: every downward ray returns at H / sin(-elevation)", "[sim][simulator]", float,
                   double) {
  const double H = 1.5;
  Scene scene;
  const PrimitiveId ground = add_ground(scene);
  LidarSimulator sim(noise_free(LidarModel::vlp16()));
  Rng rng(1);
  LidarFrame<TestType> f;
  const LidarSimResult res = sim.simulate(scene, pose(0.3, -0.2, H, 0, 0, 0.7), rng, f);
  REQUIRE(res.ok());
  CHECK(res.rays == 28800);
  // The 8 lower rings (−15°…−1°) all reach the ground within 100 m (1.5 / sin 1° = 86 m).
  CHECK(res.returns == 8 * 1800);
  CHECK(res.no_hit == 8 * 1800);
  REQUIRE(f.size() == 8 * 1800);
  const double tol = std::is_same<TestType, float>::value ? 2e-4 : 1e-9;
  for (std::size_t i = 0; i < f.size(); ++i) {
    const V p = f.cloud.point(i).template cast<double>();
    const double el = deg_to_rad(-15.0 + 2.0 * f.cloud.ring[i]);
    REQUIRE(f.label[i] == ground);
    CHECK(p.z() == Approx(-H).margin(tol * 10));
    CHECK(p.norm() == Approx(H / std::sin(-el)).epsilon(tol));
    CHECK(f.true_range_m[i] == Approx(H / std::sin(-el)).epsilon(1e-6));
    CHECK(f.cloud.intensity[i] == 20.f);
  }
}

TEST_CASE("Rings, elevations and per-point time", "[sim][simulator]") {
  Scene scene;
  add_room(scene, RoomSpec{-8, 8, -8, 8, 0.0, 6.0, 0.1, {60.f}, true, {20.f}, true, {70.f}});
  const LidarModel model = noise_free(LidarModel::vlp16());
  LidarSimulator sim(model);
  Rng rng(2);
  LidarFrame<double> f;
  REQUIRE(sim.simulate(scene, pose(0.5, 0.5, 1.0), rng, f).ok());
  REQUIRE(f.size() == 28800);  // a closed room: every ray returns
  REQUIRE(f.cloud.has_ring);
  REQUIRE(f.cloud.has_time);
  std::vector<int> per_ring(16, 0);
  for (std::size_t i = 0; i < f.size(); ++i) {
    const V p = f.cloud.point(i);
    const int ring = f.cloud.ring[i];
    ++per_ring[std::size_t(ring)];
    CHECK(rad_to_deg(std::asin(p.z() / p.norm())) == Approx(-15.0 + 2.0 * ring).margin(1e-9));
    // time = column time + the laser's firing delay (laser id from the ring: even ids below 0°).
    const int laser_id = ring < 8 ? 2 * ring : 2 * (ring - 8) + 1;
    const std::uint32_t c = column_of(model, p.x(), p.y());
    CHECK(f.cloud.time[i] == Approx(c * 0.1 / 1800.0 + laser_id * 2.304e-6).margin(1e-12));
  }
  for (int r = 0; r < 16; ++r) CHECK(per_ring[std::size_t(r)] == 1800);
  // Unorganised order: column by column, lasers in firing order within a column.
  CHECK(f.cloud.ring[0] == 0);
  CHECK(f.cloud.ring[1] == 8);
  CHECK(f.cloud.ring[2] == 1);
  CHECK(f.cloud.time[16] == Approx(0.1 / 1800.0));

  SECTION("ring and time fields are optional") {
    LidarModel m = model;
    m.with_ring = false;
    m.with_time = false;
    LidarSimulator s2(m);
    LidarFrame<float> g;
    REQUIRE(s2.simulate(scene, pose(0.5, 0.5, 1.0), rng, g).ok());
    CHECK(g.size() == 28800);
    CHECK_FALSE(g.cloud.has_ring);
    CHECK_FALSE(g.cloud.has_time);
    CHECK(g.cloud.view().has_intensity());
    CHECK_FALSE(g.cloud.view().has_ring());
  }
}

TEST_CASE("Range to a vertical plane at a known angle and to a cylinder", "[sim][simulator]") {
  const LidarModel model = noise_free(LidarModel::vlp16());
  LidarSimulator sim(model);
  Rng rng(3);
  LidarFrame<double> f;
  SECTION("plane") {
    const double beta = deg_to_rad(25.0), D = 4.0;
    Scene scene;
    const V n(std::cos(beta), std::sin(beta), 0.0);
    scene.add(Plane{n, D});
    REQUIRE(sim.simulate(scene, pose(0, 0, 0), rng, f).ok());
    REQUIRE(f.size() > 10000);
    for (std::size_t i = 0; i < f.size(); ++i) {
      const V p = f.cloud.point(i);
      const V d = p.normalized();
      // t = D / (n·d) = D / (cos e · cos(a − β)).
      CHECK(p.norm() == Approx(D / n.dot(d)).epsilon(1e-9));
      const double e = std::asin(d.z()), a = std::atan2(d.y(), d.x());
      CHECK(p.norm() == Approx(D / (std::cos(e) * std::cos(a - beta))).epsilon(1e-9));
    }
    // Exactly the rays with n·d > D / max_range return.
    std::size_t expected = 0;
    for (std::uint32_t c = 0; c < model.columns; ++c)
      for (std::size_t b = 0; b < 16; ++b) expected += n.dot(sim.ray_direction(b, c)) * model.max_range_m >= D ? 1u : 0u;
    CHECK(f.size() == expected);
  }
  SECTION("cylinder") {
    const double D = 6.0, R = 0.5;
    Scene scene;
    const PrimitiveId cyl = scene.add(Cylinder::vertical(D, 0.0, -1.0, R, 2.0), {40.f});
    REQUIRE(sim.simulate(scene, pose(0, 0, 0), rng, f).ok());
    std::size_t predicted = 0;
    for (std::uint32_t c = 0; c < model.columns; ++c) {
      const double a = model.column_azimuth_rad(c);
      if (std::cos(a) <= 0.0 || std::abs(D * std::sin(a)) > R) continue;
      const double t_h = D * std::cos(a) - std::sqrt(R * R - D * D * std::sin(a) * std::sin(a));
      for (std::size_t b = 0; b < 16; ++b) {
        const double e = model.beams[b].elevation_rad;
        if (std::abs(t_h * std::tan(e)) <= 1.0) ++predicted;  // within the 2 m height round z = 0
      }
    }
    CHECK(count_label(f, cyl) == predicted);
    CHECK(f.size() == predicted);
    for (std::size_t i = 0; i < f.size(); ++i) {
      const V p = f.cloud.point(i);
      const double a = std::atan2(p.y(), p.x()), e = std::asin(p.z() / p.norm());
      const double t_h = D * std::cos(a) - std::sqrt(R * R - D * D * std::sin(a) * std::sin(a));
      CHECK(p.norm() == Approx(t_h / std::cos(e)).epsilon(1e-9));
      CHECK(std::hypot(p.x() - D, p.y()) == Approx(R).epsilon(1e-9));
    }
  }
}

TEST_CASE("Rotated rectangle, annulus and triangle: hit sets from their closed forms", "[sim][simulator]") {
  const LidarModel model = noise_free(LidarModel::vlp16());
  LidarSimulator sim(model);
  Rng rng(4);
  LidarFrame<double> f;
  Scene scene;
  const V centre(3.0, 1.0, 0.2);
  const Rectangle rect = Rectangle::vertical(centre, pi_v<double> + 0.6, 1.3, 0.9);
  const PrimitiveId rid = scene.add(rect, {30.f});
  const Disc flange{V(-2.0, 0.3, 0.05), V(1.0, -0.2, 0.1), 0.35, 0.12};
  const PrimitiveId did = scene.add(flange, {45.f});
  const Triangle tri{V(0.5, -3.0, -0.4), V(-0.7, -2.5, 0.6), V(1.2, -2.8, 0.9)};
  const PrimitiveId tid = scene.add(tri, {55.f});
  REQUIRE(sim.simulate_organized(scene, pose(0, 0, 0), rng, f).ok());
  REQUIRE(f.cloud.width == model.columns);
  REQUIRE(f.cloud.height == 16);
  const V n = rect.normal(), u = rect.axis_u.normalized(), v = rect.axis_v.normalized();
  const V nd = flange.normal.normalized();
  std::size_t hits_r = 0, hits_d = 0, hits_t = 0;
  for (std::uint32_t c = 0; c < model.columns; ++c) {
    for (std::size_t b = 0; b < 16; ++b) {
      const V d = sim.ray_direction(b, c);
      const std::size_t idx = std::size_t(sim.ring_of_beam(b)) * model.columns + c;
      // Rectangle: t = n·c / n·d; inside iff |(t d − c)·u| ≤ w/2 and |·v| ≤ h/2.
      const double tr = n.dot(centre) / n.dot(d);
      const V qr = tr * d - centre;
      const bool expect_r = tr > 0 && std::abs(qr.dot(u)) <= 0.65 && std::abs(qr.dot(v)) <= 0.45;
      // Annulus: t on the plane, radius of the hit from the centre in [inner, outer].
      const double td = nd.dot(flange.center) / nd.dot(d);
      const double rho = (td * d - flange.center).norm();
      const bool expect_d = td > 0 && rho >= 0.12 && rho <= 0.35;
      // Triangle: barycentric coordinates of the plane hit.
      const V e1 = tri.b - tri.a, e2 = tri.c - tri.a, nt = e1.cross(e2);
      const double tt = nt.dot(tri.a) / nt.dot(d);
      const V q = tt * d - tri.a;
      Eigen::Matrix<double, 3, 2> E;
      E << e1, e2;
      const Eigen::Vector2d bc = (E.transpose() * E).ldlt().solve(E.transpose() * q);
      const bool expect_t = tt > 0 && bc.x() >= 0 && bc.y() >= 0 && bc.sum() <= 1;
      REQUIRE(int(expect_r) + int(expect_d) + int(expect_t) <= 1);  // the three do not overlap
      const PrimitiveId expected = expect_r ? rid : expect_d ? did : expect_t ? tid : kNoHit;
      CHECK(f.label[idx] == expected);
      if (expected == kNoHit) {
        CHECK(std::isnan(f.cloud.x[idx]));
        continue;
      }
      const double t = expect_r ? tr : expect_d ? td : tt;
      CHECK(f.true_range_m[idx] == Approx(t).epsilon(1e-6));
      hits_r += expect_r;
      hits_d += expect_d;
      hits_t += expect_t;
    }
  }
  CHECK(hits_r > 50);
  CHECK(hits_d > 10);
  CHECK(hits_t > 50);
}

TEST_CASE("Inside a box every ray returns at min_i(h_i / |d_i|)", "[sim][simulator]") {
  Scene scene;
  const Box room = Box::oriented(V(0.4, -0.3, 1.0), V(9.0, 6.0, 3.0), 0.35);
  const PrimitiveId id = scene.add(room, {60.f});
  const LidarModel model = noise_free(LidarModel::vlp16());
  LidarSimulator sim(model);
  Rng rng(5);
  LidarFrame<double> f;
  const Rigid3d T = pose(0.4, -0.3, 1.0, 0.0, 0.0, 0.35);  // at the centre, aligned with the box
  REQUIRE(sim.simulate(scene, T, rng, f).ok());
  REQUIRE(f.size() == 28800);
  for (std::size_t i = 0; i < f.size(); ++i) {
    CHECK(f.label[i] == id);
    const V p = f.cloud.point(i);
    const V d = p.normalized();
    const double t = std::min({4.5 / std::abs(d.x()), 3.0 / std::abs(d.y()), 1.5 / std::abs(d.z())});
    CHECK(p.norm() == Approx(t).epsilon(1e-9));
  }
}

TEST_CASE("Sensor roll and pitch: points land on the ground where the tilted rays meet it", "[sim][simulator]") {
  const double H = 0.8;
  Scene scene;
  add_ground(scene);
  const LidarModel model = noise_free(LidarModel::vlp16());
  LidarSimulator sim(model);
  Rng rng(6);
  const std::pair<double, double> roll_pitch[] = {{0.0, 0.2}, {0.15, -0.1}, {-0.3, 0.25}};
  for (const auto& rp : roll_pitch) {
    const Rigid3d T = pose(1.0, 2.0, H, rp.first, rp.second, -1.2);
    LidarFrame<double> f;
    REQUIRE(sim.simulate(scene, T, rng, f).ok());
    std::size_t expected = 0;
    for (std::uint32_t c = 0; c < model.columns; ++c)
      for (std::size_t b = 0; b < 16; ++b) {
        const double dz = (T.linear() * sim.ray_direction(b, c)).z();
        expected += (dz < 0.0 && H / -dz <= model.max_range_m) ? 1u : 0u;
      }
    CHECK(f.size() == expected);
    for (std::size_t i = 0; i < f.size(); ++i) {
      const V p_world = T * f.cloud.point(i);
      CHECK(p_world.z() == Approx(0.0).margin(1e-9));
      const double dz = (T.linear() * f.cloud.point(i).normalized()).z();
      CHECK(f.cloud.point(i).norm() == Approx(H / -dz).epsilon(1e-9));
    }
  }
  // Pitching the nose down (positive pitch, REP-103) sends more of the rays into the ground.
  LidarFrame<double> level, pitched;
  REQUIRE(sim.simulate(scene, pose(0, 0, H), rng, level).ok());
  REQUIRE(sim.simulate(scene, pose(0, 0, H, 0, 0.2, 0), rng, pitched).ok());
  std::size_t ahead_level = 0, ahead_pitched = 0;
  for (std::size_t i = 0; i < level.size(); ++i) ahead_level += level.cloud.x[i] > 0 ? 1u : 0u;
  for (std::size_t i = 0; i < pitched.size(); ++i) ahead_pitched += pitched.cloud.x[i] > 0 ? 1u : 0u;
  CHECK(ahead_pitched > ahead_level);
}

TEST_CASE("Occlusion: a nearer object hides a farther one", "[sim][simulator]") {
  Scene scene;
  const PrimitiveId wall = scene.add(Rectangle::vertical(V(8, 0, 0), pi_v<double>, 10.0, 6.0), {60.f});
  const PrimitiveId box = add_box(scene, V(3, 0, 0), V(0.6, 0.8, 0.6), 0.0, {30.f});
  const PrimitiveId pole = add_pole(scene, 5.0, 1.5, 0.2, 4.0, {25.f}, -2.0);
  const LidarModel model = noise_free(LidarModel::vlp16());
  LidarSimulator sim(model);
  Rng rng(7);
  LidarFrame<double> f;
  REQUIRE(sim.simulate(scene, pose(0, 0, 0), rng, f).ok());
  REQUIRE(count_label(f, box) > 30);
  REQUIRE(count_label(f, pole) > 30);
  REQUIRE(count_label(f, wall) > 1000);
  const Box box_shape = scene.boxes()[0];
  const Cylinder pole_shape = scene.cylinders()[0];
  std::size_t behind = 0;
  for (std::size_t i = 0; i < f.size(); ++i) {
    if (f.label[i] != wall) continue;
    // No wall point's ray passes through the box or the pole on its way.
    const V d = f.cloud.point(i).normalized();
    if (intersect(box_shape, V::Zero(), d).hit()) ++behind;
    if (intersect(pole_shape, V::Zero(), d).hit()) ++behind;
  }
  CHECK(behind == 0);
  // And the rays that hit the box would have reached the wall without it.
  for (std::size_t i = 0; i < f.size(); ++i)
    if (f.label[i] == box) CHECK(intersect(scene.rectangles()[0], V::Zero(), f.cloud.point(i).normalized()).hit());
}

TEST_CASE("Culled ray caster equals brute force over random scenes and poses", "[sim][simulator][oracle]") {
  Rng gen(2024);
  std::size_t compared = 0, hits = 0;
  for (int trial = 0; trial < 12; ++trial) {
    Scene scene;
    // Named draws: a call's argument order is unspecified (g++ and clang++ would build other
    // scenes from one seed); the order kept is the one g++ used (arguments right to left,
    // braced lists left to right).
    if (trial % 3 != 2) {
      const double ny = gen.uniform(-0.1, 0.1), nx = gen.uniform(-0.1, 0.1), off = gen.uniform(-1.5, -0.5);
      scene.add(Plane{V(nx, ny, 1.0), off}, {20.f});
    }
    auto rv = [&](double a) {
      const double z = gen.uniform(-a, a), y = gen.uniform(-a, a), x = gen.uniform(-a, a);
      return V(x, y, z);
    };
    for (int k = 0; k < 6; ++k) {
      {
        const auto box_intensity = float(gen.uniform(0, 100));
        const V box_center = rv(6.0);
        const V box_axis = rv(1).normalized();
        const double box_angle = gen.uniform(-3, 3);
        const double hz = gen.uniform(0.1, 2), hy = gen.uniform(0.1, 2), hx = gen.uniform(0.1, 2);
        scene.add(Box{box_center, Eigen::AngleAxisd(box_angle, box_axis).toRotationMatrix(), V(hx, hy, hz)},
                  {box_intensity});
      }
      Rectangle r;
      r.center = rv(6.0);
      r.axis_u = rv(1).normalized();
      r.axis_v = r.axis_u.cross(rv(1)).normalized();
      r.half_u_m = gen.uniform(0.05, 2);
      r.half_v_m = gen.uniform(0.05, 2);
      scene.add(r, {float(gen.uniform(101, 255))});
      Cylinder c;
      c.base_center = rv(6.0);
      c.axis = (k % 2) ? V::UnitZ() : rv(1).normalized();
      c.radius_m = gen.uniform(0.05, 1.0);
      c.height_m = gen.uniform(0.2, 3.0);
      c.capped = k % 3 != 0;
      scene.add(c, {40.f});
      scene.add(Disc{rv(6.0), rv(1), gen.uniform(0.2, 1.0), gen.uniform(0.0, 0.15)}, {45.f});
      scene.add(Triangle{rv(6.0), rv(6.0), rv(6.0)}, {50.f});
    }
    // A primitive round the sensor and one right above it exercise the "all columns" paths.
    scene.add(Cylinder::vertical(0.0, 0.0, -1.0, 9.0, 5.0), {35.f});
    scene.add(Disc{V(0.1, -0.1, 3.0), V(0, 0, 1), 1.0, 0.2}, {35.f});
    REQUIRE(scene.validate().ok());

    LidarModel model = noise_free(trial % 2 ? LidarModel::vlp16() : LidarModel::uniform(24, -0.6, 0.5, 700));
    if (trial % 2) apply_firing_azimuth_shift(model);
    if (trial % 4 == 0) {  // a partial, counter-clockwise field of view
      model.clockwise = false;
      model.columns = 400;
      model.first_azimuth_rad = gen.uniform(-3.1, 3.1);
    }
    model.max_range_m = trial % 3 == 1 ? 7.0 : 100.0;
    model.min_range_m = 0.3;
    LidarSimulator sim(model);
    const double a6 = gen.uniform(-3, 3), a5 = gen.uniform(-0.5, 0.5), a4 = gen.uniform(-0.5, 0.5);
    const double a3 = gen.uniform(-0.3, 0.8), a2 = gen.uniform(-1, 1), a1 = gen.uniform(-1, 1);
    const Rigid3d T = pose(a1, a2, a3, a4, a5, a6);
    Rng rng(9);
    LidarFrame<double> f;
    const LidarSimResult res = sim.simulate_organized(scene, T, rng, f);
    REQUIRE(res.ok());
    std::size_t mismatches = 0;
    for (std::uint32_t c = 0; c < model.columns; ++c) {
      for (std::size_t b = 0; b < model.beams.size(); ++b) {
        const V d_world = T.linear() * sim.ray_direction(b, c);
        const RayHit h = scene.cast_ray(T.translation(), d_world, model.max_range_m);
        const bool expect = h.hit() && h.range_m >= model.min_range_m;
        const std::size_t idx = std::size_t(sim.ring_of_beam(b)) * model.columns + c;
        const PrimitiveId got = f.label[idx];
        ++compared;
        if (got != (expect ? h.id : kNoHit)) {
          ++mismatches;
          continue;
        }
        if (expect) {
          ++hits;
          CHECK(double(f.true_range_m[idx]) == Approx(h.range_m).epsilon(1e-6));
        }
      }
    }
    CHECK(mismatches == 0);
    // Culling did its work: far fewer tests than rays × primitives.
    CHECK(res.intersection_tests < res.rays * scene.size() / 2);
  }
  CHECK(compared > 200000);
  CHECK(hits > 50000);
}

TEMPLATE_TEST_CASE("Same seed, same frame; another seed, another frame", "[sim][simulator]", float, double) {
  Scene scene;
  add_room(scene, RoomSpec{});
  Rng layout(11);
  ClutterSpec clutter;
  clutter.keep_out.push_back(V(0, 0, 1.0));
  add_clutter(scene, clutter, layout);
  LidarModel model = LidarModel::vlp16();
  model.dropout_probability = 0.05;
  LidarSimulator sim_a(model), sim_b(model);
  const Rigid3d T = pose(0.2, 0.1, 0.7, 0.02, -0.03, 0.4);
  auto frame = [&](LidarSimulator& s, std::uint64_t seed) {
    Rng rng(seed);
    LidarFrame<TestType> f;
    REQUIRE(s.simulate(scene, T, rng, f).ok());
    return f;
  };
  const LidarFrame<TestType> a = frame(sim_a, 77), b = frame(sim_b, 77), c = frame(sim_a, 78);
  REQUIRE(a.size() == b.size());
  CHECK(a.cloud.x == b.cloud.x);
  CHECK(a.cloud.y == b.cloud.y);
  CHECK(a.cloud.z == b.cloud.z);
  CHECK(a.cloud.intensity == b.cloud.intensity);
  CHECK(a.cloud.ring == b.cloud.ring);
  CHECK(a.cloud.time == b.cloud.time);
  CHECK(a.label == b.label);
  CHECK(a.size() < 28800);  // dropout removed some
  CHECK((a.size() != c.size() || a.cloud.x != c.cloud.x));
  // The simulator reused for another frame with the same seed reproduces it too.
  const LidarFrame<TestType> a2 = frame(sim_a, 77);
  CHECK(a2.cloud.x == a.cloud.x);
}

TEST_CASE("Organised and unorganised frames agree point for point", "[sim][simulator]") {
  Scene scene;
  add_ground(scene);
  add_beacon(scene, sim::BeaconGeometry{}, Pose2d(5.0, 0.5, pi_v<double>), 0.5);
  add_person(scene, 3.0, -2.0, PersonSpec{});
  LidarModel model = LidarModel::vlp16();
  model.dropout_probability = 0.1;
  LidarSimulator sim(model);
  const Rigid3d T = pose(0, 0, 0.5, 0.0, 0.05, 0.1);
  LidarFrame<float> flat, org;
  Rng r1(5), r2(5);
  const LidarSimResult a = sim.simulate(scene, T, r1, flat);
  const LidarSimResult b = sim.simulate_organized(scene, T, r2, org);
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  CHECK(a.returns == b.returns);
  CHECK(a.dropped == b.dropped);
  REQUIRE(org.size() == 28800);
  CHECK(org.cloud.width == 1800);
  CHECK(org.cloud.height == 16);
  std::size_t k = 0;
  for (std::uint32_t c = 0; c < 1800; ++c) {
    for (std::size_t bm = 0; bm < 16; ++bm) {
      const std::size_t idx = std::size_t(sim.ring_of_beam(bm)) * 1800 + c;
      CHECK(org.cloud.ring[idx] == sim.ring_of_beam(bm));
      if (!std::isfinite(org.cloud.x[idx])) {
        CHECK(org.label[idx] == kNoHit);
        continue;
      }
      REQUIRE(k < flat.size());
      CHECK(flat.cloud.x[k] == org.cloud.x[idx]);
      CHECK(flat.cloud.z[k] == org.cloud.z[idx]);
      CHECK(flat.cloud.intensity[k] == org.cloud.intensity[idx]);
      CHECK(flat.cloud.time[k] == org.cloud.time[idx]);
      CHECK(flat.label[k] == org.label[idx]);
      ++k;
    }
  }
  CHECK(k == flat.size());
  // The organised cloud is a valid view with NaN points in place.
  const PointView v = org.cloud.view();
  CHECK(v.size() == 28800);
  CHECK(v.has_ring());
}

TEST_CASE("Range noise, quantisation, min range and dropout", "[sim][simulator]") {
  Scene scene;
  scene.add(Rectangle::vertical(V(5, 0, 0), pi_v<double>, 20.0, 10.0), {50.f});
  LidarModel model = LidarModel::vlp16();
  model.range_noise_sigma_m = 0.02;
  model.range_resolution_m = 0.0;
  LidarSimulator sim(model);
  Rng rng(13);
  LidarFrame<double> f;
  double sum = 0, sum2 = 0;
  std::size_t n = 0;
  for (int frame = 0; frame < 4; ++frame) {
    REQUIRE(sim.simulate(scene, pose(0, 0, 0), rng, f).ok());
    for (std::size_t i = 0; i < f.size(); ++i) {
      const double e = f.cloud.point(i).norm() - f.true_range_m[i];
      sum += e;
      sum2 += e * e;
      ++n;
    }
  }
  REQUIRE(n > 10000);
  const double mean = sum / double(n), sd = std::sqrt(sum2 / double(n) - mean * mean);
  CHECK(std::abs(mean) < 4.0 * 0.02 / std::sqrt(double(n)));
  CHECK(sd == Approx(0.02).epsilon(0.03));

  SECTION("quantised ranges are multiples of the resolution") {
    model.range_resolution_m = 0.002;
    LidarSimulator q(model);
    REQUIRE(q.simulate(scene, pose(0, 0, 0), rng, f).ok());
    for (std::size_t i = 0; i < f.size(); ++i) {
      const double r = f.cloud.point(i).norm() / 0.002;
      CHECK(std::abs(r - std::round(r)) < 1e-6);
    }
  }
  SECTION("a surface nearer than min_range gives no return and still occludes") {
    Scene s2 = scene;
    s2.add(Cylinder::vertical(0.0, 0.0, -5.0, 0.2, 10.0), {40.f});  // round the sensor, inside min range
    LidarSimulator q(noise_free(LidarModel::vlp16()));
    const LidarSimResult res = q.simulate(s2, pose(0, 0, 0), rng, f);
    REQUIRE(res.ok());
    CHECK(f.size() == 0);
    CHECK(res.too_close == 28800);
  }
  SECTION("dropout removes about the given fraction") {
    LidarModel m = noise_free(LidarModel::vlp16());
    m.dropout_probability = 0.25;
    LidarSimulator q(m);
    LidarFrame<double> all;
    Rng r0(1);
    REQUIRE(LidarSimulator(noise_free(LidarModel::vlp16())).simulate(scene, pose(0, 0, 0), r0, all).ok());
    const LidarSimResult res = q.simulate(scene, pose(0, 0, 0), rng, f);
    CHECK(res.dropped + res.returns == all.size());
    CHECK(double(res.dropped) / double(all.size()) == Approx(0.25).margin(0.02));
  }
}

TEST_CASE("Intensity: retro in [101, 255], diffuse ≤ 100 saturating at exactly 100", "[sim][simulator]") {
  Scene scene;
  const PrimitiveId retro = scene.add(Rectangle::vertical(V(4, -1.5, 0), pi_v<double>, 1.0, 2.0), {240.f});
  const PrimitiveId bright = scene.add(Rectangle::vertical(V(4, 0.0, 0), pi_v<double>, 1.0, 2.0), {100.f});
  const PrimitiveId brighter = scene.add(Rectangle::vertical(V(4, 1.5, 0), pi_v<double>, 1.0, 2.0), Surface::diffuse(200.f));
  const PrimitiveId matte = scene.add(Rectangle::vertical(V(4, 3.0, 0), pi_v<double>, 1.0, 2.0), {8.f});
  const PrimitiveId weak_retro = scene.add(Rectangle::vertical(V(4, -3.0, 0), pi_v<double>, 1.0, 2.0), Surface::retro(20.f));
  LidarModel model = LidarModel::vlp16();
  model.intensity_noise_sigma = 12.0;
  LidarSimulator sim(model);
  Rng rng(17);
  LidarFrame<float> f;
  REQUIRE(sim.simulate(scene, pose(0, 0, 0), rng, f).ok());
  std::size_t n_bright = 0, n_bright_100 = 0, n_retro = 0, n_retro_255 = 0;
  for (std::size_t i = 0; i < f.size(); ++i) {
    const float v = f.cloud.intensity[i];
    CHECK(v == std::round(v));  // integer reflectivities by default
    const PrimitiveId l = f.label[i];
    if (l == retro || l == weak_retro) {
      CHECK(v >= 101.f);
      CHECK(v <= 255.f);
    } else {
      CHECK(v <= 100.f);
      CHECK(v >= 0.f);
    }
    if (l == retro) {
      ++n_retro;
      n_retro_255 += v == 255.f ? 1u : 0u;
    }
    if (l == bright) {
      ++n_bright;
      n_bright_100 += v == 100.f ? 1u : 0u;
    }
    if (l == brighter) CHECK(v == 100.f);  // saturated whatever the noise
    if (l == weak_retro) CHECK(v == 101.f);
    if (l == matte) CHECK(v < 60.f);
  }
  REQUIRE(n_bright > 50);
  REQUIRE(n_retro > 50);
  CHECK(double(n_bright_100) / double(n_bright) > 0.4);  // half the draws are clamped at 100
  CHECK(n_retro_255 > 0);

  SECTION("incidence falloff scales diffuse reflectivity by cos(incidence)") {
    Scene tilted;
    const V n(std::cos(0.9), std::sin(0.9), 0.0);
    tilted.add(Plane{n, 3.0}, {80.f});
    LidarModel m = noise_free(LidarModel::vlp16());
    m.diffuse_incidence_falloff = true;
    LidarSimulator s(m);
    REQUIRE(s.simulate(tilted, pose(0, 0, 0), rng, f).ok());
    REQUIRE(f.size() > 1000);
    for (std::size_t i = 0; i < f.size(); ++i)
      CHECK(f.cloud.intensity[i] == Approx(80.0 * std::abs(n.dot(f.cloud.point(i).cast<double>().normalized()))).epsilon(1e-5));
  }
  SECTION("range falloff") {
    LidarModel m = noise_free(LidarModel::vlp16());
    m.diffuse_range_falloff_m = 2.0;
    LidarSimulator s(m);
    REQUIRE(s.simulate(scene, pose(0, 0, 0), rng, f).ok());
    for (std::size_t i = 0; i < f.size(); ++i) {
      const double r = f.true_range_m[i];
      if (f.label[i] == matte) CHECK(f.cloud.intensity[i] == Approx(8.0 * 4.0 / (r * r)).epsilon(1e-5));
      if (f.label[i] == retro) CHECK(f.cloud.intensity[i] == 240.f);  // retro-reflection is not attenuated
    }
  }
}

TEST_CASE("Cylinder band: a reflective vest on a person", "[sim][simulator]") {
  Scene scene;
  add_ground(scene);
  PersonSpec spec;
  spec.reflective_vest = true;
  const PrimitiveId person = add_person(scene, 4.0, 0.0, spec);
  LidarSimulator sim(noise_free(LidarModel::vlp16()));
  Rng rng(19);
  LidarFrame<double> f;
  const Rigid3d T = pose(0, 0, 1.0);
  REQUIRE(sim.simulate(scene, T, rng, f).ok());
  std::size_t vest = 0, body = 0;
  for (std::size_t i = 0; i < f.size(); ++i) {
    if (f.label[i] != person) continue;
    const double z = (T * f.cloud.point(i)).z();
    const bool in_band = z >= 1.0 && z <= 1.45;
    CHECK(f.cloud.intensity[i] == (in_band ? 200.f : 35.f));
    (in_band ? vest : body) += 1;
  }
  CHECK(vest > 10);
  CHECK(body > 10);
}

TEST_CASE("Bad inputs are reported, not crashed on", "[sim][simulator]") {
  Scene scene;
  add_ground(scene);
  Rng rng(1);
  LidarFrame<float> f;
  SECTION("invalid model") {
    LidarModel m = LidarModel::vlp16();
    m.columns = 0;
    LidarSimulator sim(m);
    CHECK_FALSE(sim.model_status().ok());
    const LidarSimResult r = sim.simulate(scene, pose(0, 0, 1), rng, f);
    CHECK(r.status == LidarSimStatus::invalid_model);
    CHECK_THAT(r.reason, Catch::Contains("columns"));
    CHECK(std::string(to_string(r.status)) == "invalid_model");
  }
  SECTION("non-finite or non-rigid pose") {
    LidarSimulator sim;
    Rigid3d T = pose(0, 0, 1);
    T.translation().x() = std::numeric_limits<double>::quiet_NaN();
    CHECK(sim.simulate(scene, T, rng, f).status == LidarSimStatus::invalid_pose);
    Rigid3d S = pose(0, 0, 1);
    S.linear() *= 2.0;
    CHECK(sim.simulate_organized(scene, S, rng, f).status == LidarSimStatus::invalid_pose);
  }
  SECTION("invalid scene") {
    Rectangle r;
    r.half_u_m = -1.0;
    scene.add(r);
    LidarSimulator sim;
    const LidarSimResult res = sim.simulate(scene, pose(0, 0, 1), rng, f);
    CHECK(res.status == LidarSimStatus::invalid_scene);
    CHECK_THAT(res.reason, Catch::Contains("primitive 1"));
  }
  SECTION("empty scene: a frame of no points") {
    LidarSimulator sim;
    const LidarSimResult res = sim.simulate(Scene{}, pose(0, 0, 1), rng, f);
    REQUIRE(res.ok());
    CHECK(f.size() == 0);
    CHECK(res.no_hit == 28800);
    LidarFrame<float> o;
    REQUIRE(sim.simulate_organized(Scene{}, pose(0, 0, 1), rng, o).ok());
    CHECK(o.size() == 28800);
    CHECK(std::all_of(o.cloud.x.begin(), o.cloud.x.end(), [](float x) { return std::isnan(x); }));
  }
  SECTION("everything beyond max range") {
    LidarModel m = LidarModel::vlp16();
    m.max_range_m = 5.0;
    LidarSimulator sim(m);
    Scene far;
    far.add(Rectangle::vertical(V(50, 0, 0), pi_v<double>, 10, 10), {50.f});
    CHECK(sim.simulate(far, pose(0, 0, 0), rng, f).returns == 0);
  }
}
