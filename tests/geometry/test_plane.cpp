#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/LU>
#include <catch2/catch.hpp>

#include "geometry_test_util.hpp"
#include "lidarloc/geometry/plane.hpp"
#include "lidarloc/geometry/plane_ransac.hpp"
#include "geometry/ransac_test_support.hpp"

using namespace lidarloc;
using lidarloc_test::fit_into;
using lidarloc::test::planar_patch;

TEMPLATE_TEST_CASE("Plane basics: distance, projection, orientation", "[geometry][plane]", float, double) {
  using Scalar = TestType;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  const Plane<Scalar> pl = Plane<Scalar>::from_point_normal(Vec3(0, 0, 2), Vec3(0, 0, 5));
  CHECK(pl.normal.isApprox(Vec3::UnitZ()));
  CHECK(pl.offset == Approx(-2));
  CHECK(pl.signed_distance(Vec3(1, 1, 5)) == Approx(3));
  CHECK(pl.distance(Vec3(1, 1, -1)) == Approx(3));
  CHECK(pl.project(Vec3(1, 1, 5)).isApprox(Vec3(1, 1, 2)));
  CHECK(pl.closest_point_to_origin().isApprox(Vec3(0, 0, 2)));
  // Paper 000: normals flipped to face the sensor at the origin.
  const Plane<Scalar> toward = pl.oriented_toward(Vec3::Zero());
  CHECK(toward.normal.isApprox(-Vec3::UnitZ()));
  CHECK(toward.signed_distance(Vec3::Zero()) > 0);
  CHECK(pl.oriented_toward(Vec3(0, 0, 9)).normal.isApprox(Vec3::UnitZ()));
  CHECK(orient_toward<Scalar>(Vec3::UnitX(), Vec3(3, 0, 0), Vec3::Zero()).isApprox(-Vec3::UnitX()));
  const Plane<double> pd = pl.template cast<double>();
  CHECK(pd.offset == Approx(-2));
}

TEMPLATE_TEST_CASE("plane_through_points rejects collinear and coincident samples", "[geometry][plane]", float,
                   double) {
  using Scalar = TestType;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  Plane<Scalar> pl;
  REQUIRE(plane_through_points<Scalar>(Vec3(0, 0, 1), Vec3(1, 0, 1), Vec3(0, 1, 1), pl));
  CHECK(pl.normal.isApprox(Vec3::UnitZ()));
  CHECK(pl.offset == Approx(-1));
  CHECK_FALSE(plane_through_points<Scalar>(Vec3(0, 0, 0), Vec3(1, 1, 1), Vec3(2, 2, 2), pl));
  CHECK_FALSE(plane_through_points<Scalar>(Vec3(1, 2, 3), Vec3(1, 2, 3), Vec3(0, 1, 1), pl));
  CHECK_FALSE(plane_through_points<Scalar>(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, Scalar(1e-6), 0), pl,
                                           Scalar(1e-3)));
}

TEMPLATE_TEST_CASE("PlaneFrame maps to 2D and back (paper 003 eq. 23, 25)", "[geometry][plane]", float, double) {
  using Scalar = TestType;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  // Normal along x (a flange facing a forward-looking sensor): the paper's n × x̂ would vanish.
  for (const Vec3& n : {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1), Vec3(Vec3(1, 2, -3).normalized())}) {
    const Plane<Scalar> pl = Plane<Scalar>::from_point_normal(Vec3(2, 1, 0), n);
    const PlaneFrame<Scalar> f = make_plane_frame(pl, Vec3(5, 5, 5));
    CHECK(std::abs(pl.signed_distance(f.origin)) < 1e-5);
    CHECK(f.u.norm() == Approx(1));
    CHECK(std::abs(f.u.dot(f.normal)) < 1e-6);
    CHECK(f.u.cross(f.v).isApprox(f.normal, Scalar(1e-5)));
    const Vec3 p = pl.project(Vec3(3, -2, 4));
    CHECK(f.from_plane(f.to_plane(p)).isApprox(p, Scalar(1e-5)));
  }
}

TEMPLATE_TEST_CASE("fit_plane recovers a noisy plane", "[geometry][plane]", float, double) {
  using Scalar = TestType;
  Rng rng(21);
  const Eigen::Vector3d u = Eigen::Vector3d(1, 1, 0).normalized(), v = Eigen::Vector3d(0, 0.2, 1).normalized();
  const auto c = planar_patch<Scalar>(rng, 400, Eigen::Vector3d(4, -1, 0.5), u, v, 0.5, 0.3, 0.002);
  const auto r = fit_plane<Scalar>(c.view());
  REQUIRE(r.ok());
  const Eigen::Vector3d n_true = u.cross(v).normalized();
  CHECK(std::abs(r.plane.normal.template cast<double>().dot(n_true)) > 0.9999);
  CHECK(std::abs(double(r.plane.signed_distance(Eigen::Matrix<Scalar, 3, 1>(4, -1, 0.5)))) < 1e-3);
  CHECK(double(r.rms) == Approx(0.002).epsilon(0.15));
  // rms equals the brute-force RMS distance to the fitted plane.
  double sse = 0;
  for (std::size_t i = 0; i < c.size(); ++i) sse += std::pow(double(r.plane.signed_distance(c.point(i))), 2);
  // (float: λ3 carries an absolute error of ~ε·λ1, a few 1e-3 of λ3 here)
  CHECK(double(r.rms) == Approx(std::sqrt(sse / double(c.size()))).epsilon(std::is_same<Scalar, float>::value ? 5e-3 : 1e-6));
}

TEMPLATE_TEST_CASE("fit_plane degenerate input", "[geometry][plane]", float, double) {
  using Scalar = TestType;
  PointCloud<Scalar> line;
  for (int i = 0; i < 10; ++i) line.push_back(Scalar(i), Scalar(2 * i), Scalar(1));
  CHECK(fit_plane<Scalar>(line.view()).status == FitStatus::degenerate);
  PointCloud<Scalar> same;
  for (int i = 0; i < 10; ++i) same.push_back(1, 2, 3);
  const auto r = fit_plane<Scalar>(same.view());
  CHECK(r.status == FitStatus::degenerate);
  CHECK(std::string(r.reason) == "all points coincide");
  PointCloud<Scalar> two;
  two.push_back(0, 0, 0);
  two.push_back(1, 0, 0);
  CHECK(fit_plane<Scalar>(two.view()).status == FitStatus::too_few_points);
  CHECK(fit_plane<Scalar>(PointView{}).status == FitStatus::empty_input);
}

namespace {
/// 200-point stripe (0.17 m × 0.42 m, as the beacon's) with 3 mm noise and 10 % outliers.
template <typename Scalar>
PointCloud<Scalar> stripe_with_outliers(Rng& rng, std::size_t n, double outlier_fraction,
                                        std::vector<bool>& is_outlier, const Eigen::Vector3d& origin) {
  const Eigen::Vector3d u = Eigen::Vector3d(-0.6, 0.8, 0).normalized(), v = Eigen::Vector3d::UnitZ();
  PointCloud<Scalar> c = planar_patch<Scalar>(rng, n, origin, u, v, 0.085, 0.21, 0.003);
  is_outlier.assign(n, false);
  const Eigen::Vector3d nrm = u.cross(v);
  for (std::size_t i = 0; i < n; ++i) {
    if (rng.uniform01() >= outlier_fraction) continue;
    is_outlier[i] = true;
    // Off the plane by 0.1–0.5 m on either side: obstructions fused with the cluster.
    const double mag = rng.uniform(0.1, 0.5), off = mag * (rng.uniform01() < 0.5 ? -1 : 1);
    c.x[i] = Scalar(double(c.x[i]) + off * nrm.x() + rng.uniform(-0.1, 0.1));
    c.y[i] = Scalar(double(c.y[i]) + off * nrm.y() + rng.uniform(-0.1, 0.1));
    c.z[i] = Scalar(double(c.z[i]) + rng.uniform(-0.1, 0.1));
  }
  return c;
}
}  // namespace

TEMPLATE_TEST_CASE("PlaneRansac rejects outliers", "[geometry][plane][ransac]", float, double) {
  using Scalar = TestType;
  Rng data_rng(31);
  std::vector<bool> is_outlier;
  const Eigen::Vector3d origin = GENERATE(Eigen::Vector3d(4, 3, 0.2), Eigen::Vector3d(8000, -6000, 40));
  const auto c = stripe_with_outliers<Scalar>(data_rng, 200, 0.1, is_outlier, origin);
  PlaneRansacParams params;
  params.ransac.threshold = 0.015;  // ~3× the 3 mm noise... and 5× here
  PlaneRansac<Scalar> fitter(params);
  const auto r = fitter.fit(c.view());
  const std::vector<std::uint32_t> inliers = fitter.inliers();
  REQUIRE(r.ok());
  CHECK(r.refitted);
  CHECK(r.inlier_count == inliers.size());
  CHECK(r.candidates == 200);
  const Eigen::Vector3d n_true = Eigen::Vector3d(-0.6, 0.8, 0).normalized().cross(Eigen::Vector3d::UnitZ());
  CHECK(std::abs(r.plane.normal.template cast<double>().dot(n_true)) > 0.9995);
  // Every true inlier found, no outlier accepted (outliers are ≥ 0.1 m off).
  std::size_t n_true_inliers = 0, wrong = 0;
  for (std::size_t i = 0; i < is_outlier.size(); ++i) n_true_inliers += is_outlier[i] ? 0 : 1;
  for (const auto i : inliers) wrong += is_outlier[i] ? 1 : 0;
  CHECK(wrong == 0);
  CHECK(inliers.size() == n_true_inliers);
  CHECK(std::is_sorted(inliers.begin(), inliers.end()));
  // The returned inliers are exactly the points within threshold of the returned plane.
  // (A float plane 10 km out stores its offset to ~1 mm, hence the band.)
  const double band = origin.norm() > 1000 && std::is_same<Scalar, float>::value ? 3e-3 : 1e-5;
  std::vector<bool> is_inlier(c.size(), false);
  for (const auto i : inliers) is_inlier[i] = true;
  std::size_t misplaced = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d p = c.point(i).template cast<double>();
    const double d = std::abs(r.plane.template cast<double>().signed_distance(p));
    if ((d < 0.015 - band && !is_inlier[i]) || (d > 0.015 + band && is_inlier[i])) ++misplaced;
  }
  CHECK(misplaced == 0);
  CHECK(double(r.rms) < 0.005);
  CHECK(r.iterations < 50);  // adaptive: w ≈ 0.9 needs a handful of samples

  SECTION("same seed, same answer; the object's buffers are reused") {
    const auto r2 = fitter.fit(c.view());
    CHECK(fitter.inliers() == inliers);
    CHECK(r2.plane.normal == r.plane.normal);
    const auto* data_before = fitter.inliers().data();
    fitter.fit(c.view());
    CHECK(fitter.inliers().data() == data_before);
    CHECK(fitter.inliers() == inliers);
  }
}

TEMPLATE_TEST_CASE("PlaneRansac on a subset, with NaN, and degenerate input", "[geometry][plane][ransac]",
                   float, double) {
  using Scalar = TestType;
  const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  PlaneRansacParams params;
  params.ransac.threshold = 0.01;
  std::vector<std::uint32_t> inliers;

  SECTION("IndexSpan subset: other points are ignored, indices refer to the view") {
    PointCloud<Scalar> c;
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) c.push_back(Scalar(i) * Scalar(0.1), Scalar(j) * Scalar(0.1), Scalar(1));  // z = 1
    for (int i = 0; i < 36; ++i) c.push_back(Scalar(i % 6) * Scalar(0.1), Scalar(5), Scalar(i / 6) * Scalar(0.1));
    std::vector<std::uint32_t> subset;
    for (std::uint32_t i = 36; i < 72; ++i) subset.push_back(i);  // the y = 5 plane only
    const auto r = fit_into(PlaneRansac<Scalar>(params), inliers, c.view(), IndexSpan(subset));
    REQUIRE(r.ok());
    CHECK(std::abs(double(r.plane.normal.y())) == Approx(1).epsilon(1e-6));
    CHECK(std::abs(double(r.plane.signed_distance(Eigen::Matrix<Scalar, 3, 1>(0, 5, 0)))) < 1e-5);
    CHECK(inliers == subset);
    CHECK(fit_into(PlaneRansac<Scalar>(params), inliers, c.view(), IndexSpan{}).status == RansacStatus::empty_input);
  }
  SECTION("NaN points are skipped and never inliers") {
    PointCloud<Scalar> c;
    for (int i = 0; i < 30; ++i) {
      c.push_back(Scalar(i % 5), Scalar(i / 5), Scalar(0));
      c.push_back(nan, Scalar(i), Scalar(0));
    }
    const auto r = fit_into(PlaneRansac<Scalar>(params), inliers, c.view());
    REQUIRE(r.ok());
    CHECK(r.n_skipped == 30);
    CHECK(r.inlier_count == 30);
    for (const auto i : inliers) CHECK(i % 2 == 0);
    PointCloud<Scalar> all_nan;
    for (int i = 0; i < 5; ++i) all_nan.push_back(nan, nan, nan);
    CHECK(fit_into(PlaneRansac<Scalar>(params), inliers, all_nan.view()).status == RansacStatus::empty_input);
  }
  SECTION("collinear or identical points → no_valid_sample; n < 3 → too_few_points") {
    PointCloud<Scalar> line;
    for (int i = 0; i < 40; ++i) line.push_back(Scalar(i), Scalar(2 * i), Scalar(-i));
    params.ransac.max_iterations = 200;
    const auto r = fit_into(PlaneRansac<Scalar>(params), inliers, line.view());
    CHECK(r.status == RansacStatus::no_valid_sample);
    CHECK(r.iterations == 200);
    CHECK(r.degenerate_samples == 200);
    CHECK(inliers.empty());
    PointCloud<Scalar> same;
    for (int i = 0; i < 10; ++i) same.push_back(1, 1, 1);
    CHECK(fit_into(PlaneRansac<Scalar>(params), inliers, same.view()).status == RansacStatus::no_valid_sample);
    PointCloud<Scalar> two;
    two.push_back(0, 0, 0);
    two.push_back(1, 0, 0);
    CHECK(fit_into(PlaneRansac<Scalar>(params), inliers, two.view()).status == RansacStatus::too_few_points);
    CHECK(fit_into(PlaneRansac<Scalar>(params), inliers, PointView{}).status == RansacStatus::empty_input);
  }
  SECTION("min_inliers not reached → too_few_inliers with the model still given") {
    Rng rng(5);
    PointCloud<Scalar> c;
    for (int i = 0; i < 50; ++i) {
      // (named draws: a call's argument order is unspecified; this is the order g++ used)
      const double z = rng.uniform(-1, 1), y = rng.uniform(-1, 1), x = rng.uniform(-1, 1);
      c.push_back(Scalar(x), Scalar(y), Scalar(z));
    }
    params.ransac.min_inliers = 40;
    const auto r = fit_into(PlaneRansac<Scalar>(params), inliers, c.view());
    CHECK(r.status == RansacStatus::too_few_inliers);
    CHECK(r.inlier_count >= 3);
    CHECK(r.inlier_count < 40);
  }
  SECTION("invalid parameters") {
    params.ransac.threshold = -1;
    PointCloud<Scalar> c;
    c.push_back(0, 0, 0);
    const auto r = fit_into(PlaneRansac<Scalar>(params), inliers, c.view());
    CHECK(r.status == RansacStatus::invalid_params);
    CHECK(std::string(r.reason).find("threshold") != std::string::npos);
    CHECK(params.invalid_reason() != nullptr);
  }
}
