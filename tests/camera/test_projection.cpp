// LidarCameraProjector against a brute-force per-point oracle (PinholeCamera::project + the
// paper's filters), with NaN points, subsets and the field-of-view box.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/camera/extrinsics.hpp"
#include "lidarloc/camera/projection.hpp"
#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/core/rng.hpp"

using namespace lidarloc;

namespace {
/// Random points all round the sensor, dense in front of the camera.
template <typename Scalar>
PointCloud<Scalar> random_cloud(Rng& rng, std::size_t n) {
  PointCloud<Scalar> c;
  for (std::size_t i = 0; i < n; ++i) {
    const double az = i % 3 == 0 ? rng.uniform(-3.14159, 3.14159) : rng.uniform(-0.6, 0.6);
    const double el = rng.uniform(-0.4, 0.4);
    const double r = rng.uniform(0.3, 5.0);
    c.push_back(Scalar(r * std::cos(el) * std::cos(az)), Scalar(r * std::cos(el) * std::sin(az)), Scalar(r * std::sin(el)));
  }
  return c;
}
}  // namespace

TEMPLATE_TEST_CASE("projector equals the per-point oracle", "[camera][projection]", float, double) {
  using Scalar = TestType;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  Rng rng(611);
  PointCloud<Scalar> cloud = random_cloud<Scalar>(rng, 20000);
  cloud.x[5] = std::numeric_limits<Scalar>::quiet_NaN();
  cloud.z[77] = std::numeric_limits<Scalar>::infinity();
  PinholeCamera<Scalar> cam = PinholeCamera<Scalar>::paper_c270();
  cam.distortion = {Scalar(-0.3), Scalar(0.1), Scalar(0.001), Scalar(-0.001), Scalar(-0.01)};
  const Rigid3<Scalar> T = paper_extrinsics<Scalar>();
  LidarCameraProjector<Scalar> proj(cam, T);
  REQUIRE(proj.status().ok());
  for (const ProjectionParams params : {ProjectionParams{}, ProjectionParams{0.2, 6.0, true, 0.0},
                                        ProjectionParams{1.0, 2.5, true, 25.0}, ProjectionParams{0.5, 4.0, false, 0}}) {
    proj.set_params(params);
    const ProjectionResult st = proj.project(cloud.view());
    const ProjectedPoints<Scalar>& out = proj.projected();
    REQUIRE(st.ok());
    CHECK(st.input == cloud.size());
    CHECK(st.non_finite == 2);
    CHECK(st.non_finite + st.outside_depth + st.outside_image + st.projected == st.input);
    // Oracle: every point through PinholeCamera::project and the filters.
    std::vector<std::uint32_t> expect;
    for (std::uint32_t i = 0; i < cloud.size(); ++i) {
      const Vec3 p = cloud.point(i);
      if (!p.allFinite()) continue;
      const Vec3 pc = T.linear() * p + T.translation();
      if (pc.z() < Scalar(params.min_depth_m) || pc.z() > Scalar(params.max_depth_m)) continue;
      Vec2 px = Vec2::Zero();
      if (!cam.project(pc, px, cam.distortion.fold_radius2())) continue;
      if (params.image_bounds && !cam.in_image(px, Scalar(params.image_margin_px))) continue;
      expect.push_back(i);
    }
    if (!params.image_bounds) {
      // Without bounds the oracle keeps every point in the window that projects at all.
      CHECK(out.size() == expect.size());
      continue;
    }
    REQUIRE(out.size() == expect.size());
    for (std::size_t k = 0; k < out.size(); ++k) {
      REQUIRE(out.index[k] == expect[k]);
      Vec2 px = Vec2::Zero();
      REQUIRE(proj.project_point(cloud.point(out.index[k]), px));
      CHECK((px - out.pixel[k]).norm() < 1e-3);
      CHECK(out.p_cam[k].z() >= Scalar(params.min_depth_m));
    }
  }
  // Subset: the same as the oracle restricted to the subset, in subset order.
  std::vector<std::uint32_t> subset;
  for (std::uint32_t i = cloud.size(); i-- > 0;)
    if (i % 7 == 0) subset.push_back(i);
  proj.set_params(ProjectionParams{});
  proj.project(cloud.view());
  const ProjectedPoints<Scalar> all = proj.projected();
  const ProjectionResult ss = proj.project(cloud.view(), IndexSpan(subset.data(), subset.size()));
  const ProjectedPoints<Scalar>& sub = proj.projected();
  CHECK(ss.input == subset.size());
  std::size_t expected = 0;
  for (std::uint32_t i : all.index) expected += i % 7 == 0;
  CHECK(sub.size() == expected);
  for (std::size_t k = 1; k < sub.size(); ++k) CHECK(sub.index[k] < sub.index[k - 1]);
}

TEST_CASE("projector: empty, all-NaN, invalid camera and reuse without allocation growth", "[camera][projection]") {
  LidarCameraProjector<float> none;
  PointCloudf cloud;
  cloud.push_back(2, 0, 0);
  const ProjectionResult st = none.project(cloud.view());
  CHECK(st.status == ProjectionStatus::no_camera);
  CHECK(none.projected().empty());
  PinholeCamera<float> bad = PinholeCamera<float>::paper_c270();
  bad.fy = -1;
  CHECK_FALSE(none.set_camera(bad, Rigid3f::Identity()).ok());
  LidarCameraProjector<float> proj(PinholeCamera<float>::paper_c270(), paper_extrinsics<float>());
  REQUIRE(proj.status().ok());
  PointCloudf empty;
  const ProjectedPoints<float>& out = proj.projected();
  CHECK(proj.project(empty.view()).projected == 0);
  PointCloudf nans;
  for (int i = 0; i < 10; ++i) nans.push_back(NAN, NAN, NAN);
  const ProjectionResult sn = proj.project(nans.view());
  CHECK(sn.non_finite == 10);
  CHECK(sn.projected == 0);
  ProjectionParams p;
  p.max_depth_m = 0.5;  // below min: invalid
  CHECK(p.invalid_reason() != nullptr);
  proj.set_params(p);
  const ProjectionResult bad_params = proj.project(cloud.view());
  CHECK(bad_params.status == ProjectionStatus::invalid_params);
  CHECK(std::string(bad_params.reason).find("max_depth_m") != std::string::npos);
  proj.set_params(ProjectionParams{});
  // A point straight ahead of the camera at 2 m lands near the principal point.
  PointCloudf one;
  const Eigen::Vector3f p_lidar = paper_extrinsics<float>().inverse() * Eigen::Vector3f(0, 0, 2);
  one.push_back(p_lidar.x(), p_lidar.y(), p_lidar.z());
  REQUIRE(proj.project(one.view()).projected == 1);
  CHECK(out.pixel[0].x() == Approx(641.6).margin(1e-2));
  CHECK(out.pixel[0].y() == Approx(346.85).margin(1e-2));
}
