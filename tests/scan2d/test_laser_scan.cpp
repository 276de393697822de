#include <cmath>
#include <limits>

#include <catch2/catch.hpp>

#include "lidarloc/core/laser_scan.hpp"

using namespace lidarloc;

TEST_CASE("LaserScan converts valid beams to points in angular order", "[scan2d][laser_scan]") {
  LaserScan s;
  s.angle_min = -float(M_PI) / 2;
  s.angle_increment = float(M_PI) / 2;
  s.range_min = 0.1f;
  s.range_max = 10.f;
  s.ranges = {1.f, std::numeric_limits<float>::quiet_NaN(), 2.f, 0.05f, 20.f};
  REQUIRE(s.validate().ok());
  CHECK(s.valid_count() == 2);
  std::vector<Eigen::Vector2d> pts;
  std::vector<int> beams;
  scan_to_points(s, pts, &beams);
  REQUIRE(pts.size() == 2);
  CHECK(beams == std::vector<int>{0, 2});
  CHECK(pts[0].x() == Approx(0).margin(1e-6));
  CHECK(pts[0].y() == Approx(-1));
  CHECK(pts[1].x() == Approx(0).margin(1e-6));
  CHECK(pts[1].y() == Approx(2));
  std::vector<Eigen::Vector2d> moved;
  scan_to_points(s, Pose2d(1.0, 0.0, M_PI / 2), moved);
  CHECK(moved[0].x() == Approx(2));
  CHECK(moved[0].y() == Approx(0).margin(1e-6));
}

TEST_CASE("LaserScan validate rejects absurd metadata", "[scan2d][laser_scan]") {
  LaserScan s;
  s.angle_increment = 0.01f;
  s.range_max = 10.f;
  CHECK(s.validate().ok());
  s.angle_increment = 0.f;
  CHECK_FALSE(s.validate().ok());
  s.angle_increment = 0.01f;
  s.range_min = 20.f;
  CHECK_FALSE(s.validate().ok());
  s.range_min = 0.f;
  s.intensities = {1.f};
  s.ranges = {1.f, 2.f};
  CHECK_FALSE(s.validate().ok());
}
