// Rim points of a simulated flange face: every rim point lies on its circle within half the step
// it was estimated in; kinds (outer / hole) follow the ring structure; occluders, truncated
// subsets and ring-less clouds are handled.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "flange/flange_test_support.hpp"
#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/flange/rim.hpp"

using namespace lidarloc;

namespace {
const Eigen::Vector3d kCenter(2.0, 0.03, -0.02);
const double kRimOuterRadius = 0.07, kRimHoleRadius = 0.0225;

std::vector<std::uint32_t> near_points(const PointCloud<double>& c, const Eigen::Vector3d& center, double radius) {
  std::vector<std::uint32_t> out;
  for (std::uint32_t i = 0; i < c.size(); ++i)
    if ((c.point(i) - center).norm() <= radius) out.push_back(i);
  return out;
}

/// Points seen within `angle` of the direction of `center` (what the locator's image window
/// selects: everything in front of the sensor along those rays, occluders included).
std::vector<std::uint32_t> cone_points(const PointCloud<double>& c, const Eigen::Vector3d& center, double angle) {
  std::vector<std::uint32_t> out;
  const Eigen::Vector3d d = center.normalized();
  for (std::uint32_t i = 0; i < c.size(); ++i)
    if (c.point(i).normalized().dot(d) >= std::cos(angle)) out.push_back(i);
  return out;
}

template <typename Scalar>
void check_rims_on_circles(const std::vector<RimPoint<Scalar>>& rims, const Eigen::Vector3d& center,
                           const Eigen::Vector3d& normal, double slack) {
  for (const auto& rp : rims) {
    const Eigen::Vector3d p = rp.point.template cast<double>();
    CHECK(std::abs(normal.normalized().dot(p - center)) < 1e-4);  // on the plane
    const double rho = (p - center).norm();
    const double R = rp.kind == RimKind::outer ? kRimOuterRadius : kRimHoleRadius;
    INFO("ring " << rp.ring << " kind " << int(rp.kind) << " rho " << rho << " width " << rp.width_m);
    CHECK(std::abs(rho - R) <= 0.5 * double(rp.width_m) + slack);
    CHECK(rp.width_m > 0);
  }
}
}  // namespace

TEMPLATE_TEST_CASE("rim points of a noise-free flange lie on its circles", "[flange][rim]", float, double) {
  using Scalar = TestType;
  Rng rng(701);
  sim::Scene scene;
  sim::LidarFrame<double> frame;
  for (const Eigen::Vector3d& normal : {Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d(-1, 0.7, 0.1)}) {
    test::single_flange_frame(test::dense_model(0.0), kCenter, normal, kRimOuterRadius, kRimHoleRadius, rng, frame, scene);
    const auto subset = near_points(frame.cloud, kCenter, 0.3);
    const Plane<Scalar> plane = Plane<double>::from_point_normal(kCenter, normal).template cast<Scalar>();
    RimExtractor<Scalar> ex;
    std::vector<RimPoint<Scalar>> rims;
    std::vector<std::uint32_t> face;
    const RimStats st = ex.extract(frame.cloud.view(), subset, plane, RimParams{}, {}, rims, &face);
    REQUIRE(st.ok);
    CHECK(st.rings_with_face >= 7);
    CHECK(st.azimuth_step_rad == Approx(2 * M_PI / 1800).epsilon(1e-3));
    CHECK(st.outer_points == 2 * st.rings_with_face);  // each crossing ring enters and leaves once
    CHECK(st.inner_points >= 4);                        // rings through the hole
    CHECK(st.inner_points % 2 == 0);
    CHECK(st.occluded_ends == 0);
    CHECK(st.truncated_ends == 0);
    CHECK(face.size() == st.face_points);
    check_rims_on_circles(rims, kCenter, normal, std::is_same<Scalar, float>::value ? 2e-4 : 1e-6);
    // Ring-less cloud: rings from the elevation angles give the same rims.
    PointCloud<double> bare = frame.cloud;
    bare.has_ring = false;
    bare.ring.clear();
    std::vector<RimPoint<Scalar>> rims2;
    const RimStats st2 = ex.extract(bare.view(), subset, plane, RimParams{}, {}, rims2);
    CHECK(st2.rings_with_face == st.rings_with_face);
    CHECK(st2.rim_points == st.rim_points);
    std::vector<double> scratch;
    CHECK(count_rings(frame.cloud.view(), IndexSpan(face.data(), face.size()), 0.0035, scratch) == st.rings_with_face);
    CHECK(count_rings(bare.view(), IndexSpan(face.data(), face.size()), 0.0035, scratch) == st.rings_with_face);
  }
}

TEST_CASE("rim extraction: occluders, truncated subsets, gates and bad input", "[flange][rim]") {
  Rng rng(702);
  sim::Scene scene;
  sim::LidarFrame<double> frame;
  const Eigen::Vector3d normal(-1, 0, 0);
  test::single_flange_frame(test::dense_model(0.0), kCenter, normal, kRimOuterRadius, kRimHoleRadius, rng, frame, scene);
  // A thin pole in front of the left half of the face.
  scene.add(sim::Cylinder::vertical(1.6, 0.06, -1.0, 0.01, 2.0), sim::Surface{30.f});
  sim::LidarSimulator lidar(test::dense_model(0.0));
  lidar.simulate(scene, Rigid3d::Identity(), rng, frame);
  const Plane<double> plane = Plane<double>::from_point_normal(kCenter, normal);
  RimExtractor<double> ex;
  std::vector<RimPoint<double>> rims;
  const auto subset = cone_points(frame.cloud, kCenter, 0.08);
  const RimStats st = ex.extract(frame.cloud.view(), subset, plane, RimParams{}, {}, rims);
  CHECK(st.occluded_ends > 0);
  check_rims_on_circles(rims, kCenter, normal, 1e-6);  // no rim at the occluder's shadow

  // A subset that cuts the face: ends at the subset border are not rims unless marked interior.
  test::single_flange_frame(test::dense_model(0.0), kCenter, normal, kRimOuterRadius, kRimHoleRadius, rng, frame, scene);
  const auto cut = near_points(frame.cloud, kCenter, 0.05);
  const std::vector<std::uint8_t> none(cut.size(), 0);
  const RimStats sc = ex.extract(frame.cloud.view(), cut, plane, RimParams{}, none, rims);
  CHECK(sc.truncated_ends > 0);
  for (const auto& rp : rims) CHECK(rp.kind == RimKind::inner);  // only the hole's edges are inside the cut
  check_rims_on_circles(rims, kCenter, normal, 1e-6);

  // An in-plane gate smaller than the face moves the rims onto the gate.
  RimGate<double> gate;
  gate.center = kCenter;
  gate.r_min = 0.0;
  gate.r_max = 0.05;
  const RimStats sg = ex.extract(frame.cloud.view(), subset, plane, RimParams{}, {}, rims, nullptr, &gate);
  REQUIRE(sg.rim_points > 0);
  for (const auto& rp : rims)
    if (rp.kind == RimKind::outer) CHECK((rp.point - kCenter).norm() < 0.05 + rp.width_m);

  // Bad input: invalid params, a non-finite plane, interior flags of the wrong size.
  RimParams bad;
  bad.gap_steps = 0.5;
  CHECK_FALSE(validate(bad).ok());
  CHECK_FALSE(ex.extract(frame.cloud.view(), subset, plane, bad, {}, rims).ok);
  Plane<double> nan_plane;
  nan_plane.offset = NAN;
  CHECK_FALSE(ex.extract(frame.cloud.view(), subset, nan_plane, RimParams{}, {}, rims).ok);
  const std::vector<std::uint8_t> wrong(3, 1);
  CHECK_FALSE(ex.extract(frame.cloud.view(), subset, plane, RimParams{}, wrong, rims).ok);
  // Empty and all-NaN subsets: nothing, no crash.
  CHECK(ex.extract(frame.cloud.view(), IndexSpan(), plane, RimParams{}, {}, rims).rim_points == 0);
  PointCloudd nans;
  for (int i = 0; i < 5; ++i) nans.push_back(NAN, NAN, NAN);
  const std::vector<std::uint32_t> all{0, 1, 2, 3, 4};
  const RimStats sn = ex.extract(nans.view(), all, plane, RimParams{}, {}, rims);
  CHECK(sn.candidates == 0);
  CHECK(rims.empty());
}
