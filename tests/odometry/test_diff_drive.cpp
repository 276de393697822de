#include <cmath>
#include <cstdint>

#include <string>

#include <catch2/catch.hpp>

#include "lidarloc/odometry/diff_drive.hpp"
#include "lidarloc/odometry/gyro_odometry.hpp"

using namespace lidarloc;

namespace {
template <typename Scalar>
DiffDriveParams<Scalar> params() {
  // 2048 lines ×4, 0.1524 m wheels (the paper's cart), 0.5 m wheelbase.
  return DiffDriveParams<Scalar>::symmetric(Scalar(8192), Scalar(0.1524), Scalar(0.5));
}
template <typename Scalar>
Scalar tol() {
  return std::is_same<Scalar, float>::value ? Scalar(2e-4) : Scalar(1e-9);
}
}  // namespace

TEMPLATE_TEST_CASE("DiffDriveParams: metres per count (eq. 3.9) and validation", "[odometry][diff_drive]", float,
                   double) {
  const auto p = params<TestType>();
  REQUIRE(p.invalid_reason() == nullptr);
  CHECK(p.metres_per_tick_left() == Approx(M_PI * 0.1524 / 8192).epsilon(1e-6));
  CHECK(p.counts_per_metre_right() == Approx(8192 / (M_PI * 0.1524)).epsilon(1e-6));
  const auto q = DiffDriveParams<TestType>::from_counts_per_metre(TestType(17000), TestType(17100), TestType(0.5), TestType(8192));
  CHECK(q.counts_per_metre_left() == Approx(17000).epsilon(1e-6));
  CHECK(q.counts_per_metre_right() == Approx(17100).epsilon(1e-6));
  auto bad = p;
  bad.wheelbase_m = 0;
  CHECK(validate(bad).message().find("wheelbase_m") != std::string::npos);
  bad = p;
  bad.wheel_diameter_right_m = std::numeric_limits<TestType>::quiet_NaN();
  CHECK(validate(bad).message().find("wheel_diameter_right_m") != std::string::npos);
  bad = p;
  bad.ticks_per_rev = -1;
  CHECK(validate(bad).message().find("ticks_per_rev") != std::string::npos);
}

TEMPLATE_TEST_CASE("Straight line: equal counts move along the heading", "[odometry][diff_drive]", float, double) {
  DiffDriveOdometry<TestType> odo(params<TestType>());
  odo.reset(Pose2<TestType>(TestType(1), TestType(2), TestType(M_PI / 3)));
  const TestType m_per_tick = params<TestType>().metres_per_tick_left();
  for (int k = 0; k < 100; ++k) odo.update_increments(1000, 1000);
  const TestType d = TestType(100000) * m_per_tick;
  CHECK(odo.pose().x == Approx(1 + d * std::cos(M_PI / 3)).margin(tol<TestType>() * 10));
  CHECK(odo.pose().y == Approx(2 + d * std::sin(M_PI / 3)).margin(tol<TestType>() * 10));
  CHECK(odo.pose().yaw == Approx(M_PI / 3).margin(tol<TestType>()));
  CHECK(odo.distance_m() == Approx(d).epsilon(1e-5));
  // Backwards brings it back.
  for (int k = 0; k < 100; ++k) odo.update_increments(-1000, -1000);
  CHECK(odo.pose().x == Approx(1).margin(tol<TestType>() * 10));
  CHECK(odo.pose().y == Approx(2).margin(tol<TestType>() * 10));
}

TEMPLATE_TEST_CASE("Circle: constant unequal counts follow the closed-form arc", "[odometry][diff_drive]", float,
                   double) {
  const auto p = params<TestType>();
  DiffDriveOdometry<TestType> odo(p);
  const std::int64_t nl = 300, nr = 500;  // left turn
  const double dl = double(nl) * double(p.metres_per_tick_left()), dr = double(nr) * double(p.metres_per_tick_right());
  const double R = 0.5 * double(p.wheelbase_m) * (dr + dl) / (dr - dl);  // radius of the axle midpoint
  const double dth = (dr - dl) / double(p.wheelbase_m);
  int n = 0;
  for (; n < 2000; ++n) {
    odo.update_increments(nl, nr);
    const double th = dth * (n + 1);
    // Closed form of eq. (3.6)–(3.8) for constant v, ω from the origin: x = R sin θ, y = R (1 − cos θ).
    REQUIRE(double(odo.pose().x) == Approx(R * std::sin(th)).margin(double(tol<TestType>()) * 20 * (1 + n / 100)));
    REQUIRE(double(odo.pose().y) == Approx(R * (1 - std::cos(th))).margin(double(tol<TestType>()) * 20 * (1 + n / 100)));
  }
  // Right turn is the mirror image.
  DiffDriveOdometry<TestType> mirror(p);
  for (int k = 0; k < 500; ++k) mirror.update_increments(nr, nl);
  const double th = dth * 500;
  CHECK(double(mirror.pose().x) == Approx(R * std::sin(th)).margin(double(tol<TestType>()) * 200));
  CHECK(double(mirror.pose().y) == Approx(-R * (1 - std::cos(th))).margin(double(tol<TestType>()) * 200));
  CHECK(double(mirror.pose().yaw) == Approx(wrap_angle(-th)).margin(double(tol<TestType>()) * 200));
}

TEST_CASE("Exact arcs: one long step equals many short ones at constant curvature", "[odometry][diff_drive]") {
  const auto p = params<double>();
  DiffDriveOdometry<double> fine(p), coarse(p);
  for (int k = 0; k < 1000; ++k) fine.update_increments(7, 13);
  coarse.update_increments(7000, 13000);
  CHECK(coarse.pose().x == Approx(fine.pose().x).margin(1e-12));
  CHECK(coarse.pose().y == Approx(fine.pose().y).margin(1e-12));
  CHECK(coarse.pose().yaw == Approx(fine.pose().yaw).margin(1e-12));
}

TEMPLATE_TEST_CASE("In-place turn: opposite counts rotate without translating", "[odometry][diff_drive]", float,
                   double) {
  const auto p = params<TestType>();
  DiffDriveOdometry<TestType> odo(p);
  // A quarter turn: each wheel rolls L·(π/2)/2 on the circle of diameter L.
  const double arc = double(p.wheelbase_m) * M_PI / 4;
  const std::int64_t n = std::llround(arc / double(p.metres_per_tick_right()));
  odo.update_increments(-n, n);
  CHECK(double(odo.pose().x) == Approx(0).margin(1e-9));
  CHECK(double(odo.pose().y) == Approx(0).margin(1e-9));
  CHECK(double(odo.pose().yaw) == Approx(M_PI / 2).margin(1e-3));  // quantised to whole counts
  // Ten full turns in 40 quarter steps stay at the origin and wrap the yaw into (−π, π].
  for (int k = 0; k < 39; ++k) odo.update_increments(-n, n);
  CHECK(double(odo.pose().x) == Approx(0).margin(1e-9));
  CHECK(double(odo.pose().yaw) > -M_PI);
  CHECK(double(odo.pose().yaw) <= M_PI);
  CHECK(odo.distance_m() == TestType(0));
}

TEMPLATE_TEST_CASE("Straight-line limit: no blow-up as the turn rate goes to zero", "[odometry][diff_drive]", float,
                   double) {
  const auto p = params<TestType>();
  const TestType ds = TestType(0.7);
  const Pose2<TestType> start(TestType(0.5), TestType(-1), TestType(2.0));
  for (TestType dth : {TestType(0), TestType(1e-30), TestType(1e-12), TestType(1e-7), TestType(-1e-5), TestType(1e-3),
                       TestType(9.99e-3), TestType(1.001e-2)}) {
    const Pose2<TestType> q = advance_arc(start, ds, dth);
    REQUIRE(q.is_finite());
    // Reference in long double from the unsimplified chord formula (away from 0) or the line.
    const long double h = (long double)dth / 2;
    const long double chord = std::abs((long double)dth) > 1e-12L ? 2 * (ds / (long double)dth) * std::sin(h) : ds;
    const long double ex = 0.5L + chord * std::cos(2.0L + h), ey = -1.0L + chord * std::sin(2.0L + h);
    CHECK(double(q.x) == Approx(double(ex)).margin(double(tol<TestType>())));
    CHECK(double(q.y) == Approx(double(ey)).margin(double(tol<TestType>())));
  }
  (void)p;
}

TEST_CASE("update_counts across a 16-bit wrap equals update_increments", "[odometry][diff_drive]") {
  const auto p = params<double>();
  DiffDriveOdometry<double> cumulative(p, 16), incremental(p);
  std::uint16_t left = 65000, right = 100;
  cumulative.update_counts(left, right);  // reference
  for (int k = 0; k < 3000; ++k) {
    const int dl = 40 + k % 5, dr = 60 - k % 3;
    left = std::uint16_t(left + dl);
    right = std::uint16_t(right - dr);  // right wheel backwards: a spin
    cumulative.update_counts(left, right);
    incremental.update_increments(dl, -dr);
  }
  CHECK(cumulative.pose().x == Approx(incremental.pose().x).margin(1e-12));
  CHECK(cumulative.pose().y == Approx(incremental.pose().y).margin(1e-12));
  CHECK(cumulative.pose().yaw == Approx(incremental.pose().yaw).margin(1e-12));
  // Zero counts move nothing; reset restarts the reference.
  const Pose2d before = cumulative.pose();
  cumulative.update_counts(left, right);
  CHECK(cumulative.pose().x == before.x);
  cumulative.reset();
  cumulative.update_counts(12345, 54321);
  CHECK(cumulative.pose().x == 0.0);
  CHECK(cumulative.pose().yaw == 0.0);
}

TEST_CASE("odometry with invalid parameters answers invalid_params naming the field", "[odometry][params]") {
  DiffDriveParams<double> bad = DiffDriveParams<double>::symmetric(2048, 0.1, 0.4);
  bad.wheelbase_m = -1;
  DiffDriveOdometry<double> odo(bad);
  const DiffDriveStep<double> s = odo.update_increments(100, 100);
  CHECK(s.status == OdometryStatus::invalid_params);
  CHECK(std::string(s.reason).find("DiffDriveParams.wheelbase_m") != std::string::npos);
  CHECK(odo.pose().x == 0.0);  // nothing moved
  odo.set_params(DiffDriveParams<double>::symmetric(2048, 0.1, 0.4));
  CHECK(odo.update_increments(100, 100).ok());
  CHECK(odo.pose().x > 0.0);

  GyroOdometryParams<double> gp;
  gp.gyro_noise_rad_s = 0;
  GyroOdometry<double> gyro(DiffDriveParams<double>::symmetric(2048, 0.1, 0.4), gp);
  const GyroOdometryStep<double> g = gyro.update(10, 10, 0.0, 0.01);
  CHECK(g.status == OdometryStatus::invalid_params);
  CHECK(std::string(g.reason).find("GyroOdometryParams.gyro_noise_rad_s") != std::string::npos);
}
