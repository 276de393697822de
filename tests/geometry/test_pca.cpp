#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/LU>
#include <catch2/catch.hpp>

#include "geometry_test_util.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/geometry/pca.hpp"

using namespace lidarloc;
using lidarloc::test::brute_moments;
using lidarloc::test::planar_patch;

namespace {
template <typename Scalar>
double tol() {
  return std::is_same<Scalar, float>::value ? 2e-5 : 1e-12;
}
}  // namespace

TEMPLATE_TEST_CASE("compute_pca matches brute-force moments", "[geometry][pca]", float, double) {
  using Scalar = TestType;
  Rng rng(11);
  PointCloud<Scalar> c;
  for (int i = 0; i < 500; ++i) {
    // (named draws: a call's argument order is unspecified; this is the order g++ used)
    const double z = rng.uniform(0, 0.2), y = rng.normal(1, 0.5), x = rng.uniform(-2, 3);
    c.push_back(Scalar(x), Scalar(y), Scalar(z));
  }
  const bool sample = GENERATE(false, true);
  PcaParams params;
  params.normalization = sample ? CovarianceNormalization::sample : CovarianceNormalization::population;
  const PcaResult<Scalar> r = compute_pca<Scalar>(c.view(), params);
  REQUIRE(r.ok());
  CHECK(r.n_used == 500);
  Eigen::Vector3d mean;
  Eigen::Matrix3d cov;
  brute_moments(c, nullptr, mean, cov, sample);
  CHECK((r.centroid.template cast<double>() - mean).norm() < tol<Scalar>() * 10);
  CHECK((r.covariance.template cast<double>() - cov).norm() < tol<Scalar>() * cov.norm());
  // Eigenpairs of the covariance.
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d v = r.eigenvectors.col(i).template cast<double>();
    CHECK((cov * v - double(r.eigenvalues[i]) * v).norm() < 10 * tol<Scalar>() * cov.norm());
  }
  CHECK(r.eigenvalues[0] >= r.eigenvalues[1]);
  CHECK(r.eigenvalues[1] >= r.eigenvalues[2]);
  CHECK(r.surface_variation() == Approx(double(r.eigenvalues[2] / r.eigenvalues.sum())));
}

TEMPLATE_TEST_CASE("compute_pca keeps float precision far from the origin", "[geometry][pca]", float, double) {
  using Scalar = TestType;
  Rng rng(12);
  // A 0.4 m × 0.17 m stripe with 5 mm noise, 12 km from the origin.
  const Eigen::Vector3d origin(12000.0, -7000.0, 35.0);
  const Eigen::Vector3d u = Eigen::Vector3d(0.3, 1, 0).normalized(), v = Eigen::Vector3d::UnitZ();
  const PointCloud<Scalar> c = planar_patch<Scalar>(rng, 300, origin, u, v, 0.085, 0.21, 0.005);
  const PcaResult<Scalar> r = compute_pca<Scalar>(c.view());
  REQUIRE(r.ok());
  Eigen::Vector3d mean;
  Eigen::Matrix3d cov;
  brute_moments(c, nullptr, mean, cov);  // exact moments of the same (rounded) coordinates
  // Without the reference shift a float sum of x² near 1.4e8 m² would lose everything below
  // ~10 m²; here the covariance (entries ~1e-2 … 1e-5 m²) is accurate to float rounding.
  CHECK((r.covariance.template cast<double>() - cov).norm() < 1e-4 * cov.norm());
  const Eigen::Vector3d n_true = u.cross(v).normalized();
  CHECK(std::abs(r.normal().template cast<double>().dot(n_true)) > 0.999);
  CHECK(std::sqrt(double(r.eigenvalues[2])) == Approx(0.005).epsilon(0.15));
}

TEMPLATE_TEST_CASE("compute_pca over an IndexSpan equals PCA of the copied subset", "[geometry][pca]", float,
                   double) {
  using Scalar = TestType;
  Rng rng(13);
  PointCloud<Scalar> c;
  for (int i = 0; i < 100; ++i) {
    const double z = rng.normal(), y = rng.normal(), x = rng.normal();  // (g++'s order)
    c.push_back(Scalar(x), Scalar(y), Scalar(z));
  }
  const std::vector<std::uint32_t> subset = {3, 17, 4, 99, 50, 51, 52, 8, 0};
  PointCloud<Scalar> copy;
  for (const auto i : subset) copy.push_back(c.x[i], c.y[i], c.z[i]);
  const auto a = compute_pca<Scalar>(c.view(), IndexSpan(subset));
  const auto b = compute_pca<Scalar>(copy.view());
  REQUIRE(a.ok());
  CHECK(a.n_used == subset.size());
  CHECK(a.centroid.isApprox(b.centroid));
  CHECK(a.covariance.isApprox(b.covariance));
  const auto centroid = compute_centroid<Scalar>(c.view(), IndexSpan(subset));
  CHECK(centroid.isApprox(b.centroid));
}

TEMPLATE_TEST_CASE("compute_pca skips NaN points and reports empty / small input", "[geometry][pca]", float,
                   double) {
  using Scalar = TestType;
  const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  PointCloud<Scalar> c;
  c.push_back(nan, 0, 0);
  c.push_back(1, 2, 3);
  c.push_back(2, 2, 3);
  c.push_back(0, std::numeric_limits<Scalar>::infinity(), 0);
  c.push_back(1, 5, 3);
  c.push_back(1, 2, nan);

  SECTION("NaN and inf points do not poison the sums") {
    const auto r = compute_pca<Scalar>(c.view());
    REQUIRE(r.ok());
    CHECK(r.n_used == 3);
    CHECK(r.n_skipped == 3);
    CHECK(r.centroid.template cast<double>().isApprox(Eigen::Vector3d(4.0 / 3, 3, 3), 1e-6));
    CHECK(r.covariance.allFinite());
    CHECK(r.eigenvalues.allFinite());
  }
  SECTION("all non-finite → empty_input") {
    PointCloud<Scalar> bad;
    bad.push_back(nan, nan, nan);
    bad.push_back(nan, 1, 1);
    const auto r = compute_pca<Scalar>(bad.view());
    CHECK(r.status == FitStatus::empty_input);
    CHECK(r.n_skipped == 2);
    CHECK(std::string(r.reason) == "every point is non-finite");
  }
  SECTION("empty view and empty subset → empty_input") {
    CHECK(compute_pca<Scalar>(PointView{}).status == FitStatus::empty_input);
    CHECK(compute_pca<Scalar>(c.view(), IndexSpan{}).status == FitStatus::empty_input);
  }
  SECTION("one or two points → too_few_points, centroid still given") {
    const std::vector<std::uint32_t> two = {1, 2};
    const auto r = compute_pca<Scalar>(c.view(), IndexSpan(two));
    CHECK(r.status == FitStatus::too_few_points);
    CHECK(r.n_used == 2);
    CHECK(r.centroid.template cast<double>().isApprox(Eigen::Vector3d(1.5, 2, 3), 1e-6));
    CHECK(std::string(to_string(r.status)) == "too_few_points");
  }
  SECTION("invalid parameters are reported by name") {
    PcaParams p;
    p.min_points = 0;
    CHECK(p.invalid_reason() != nullptr);
    CHECK(validate(p).message().find("min_points") != std::string::npos);
    CHECK(compute_pca<Scalar>(c.view(), p).status == FitStatus::invalid_params);
  }
}

TEMPLATE_TEST_CASE("compute_pca on degenerate clouds", "[geometry][pca]", float, double) {
  using Scalar = TestType;
  const Eigen3Method method = GENERATE(Eigen3Method::jacobi, Eigen3Method::closed_form);
  PcaParams params;
  params.eigen_method = method;
  SECTION("collinear points: λ2 = λ3 = 0, v1 along the line") {
    PointCloud<Scalar> c;
    const Eigen::Vector3d d = Eigen::Vector3d(1, -2, 0.5).normalized();
    for (int i = 0; i < 20; ++i) {
      const Eigen::Vector3d p = Eigen::Vector3d(5, 6, 7) + 0.1 * i * d;
      c.push_back(Scalar(p.x()), Scalar(p.y()), Scalar(p.z()));
    }
    const auto r = compute_pca<Scalar>(c.view(), params);
    REQUIRE(r.ok());
    CHECK(std::abs(double(r.eigenvalues[1])) < 1e-5 * double(r.eigenvalues[0]));
    CHECK(std::abs(double(r.eigenvalues[2])) < 1e-5 * double(r.eigenvalues[0]));
    CHECK(std::abs(r.major_axis().template cast<double>().dot(d)) == Approx(1).epsilon(1e-5));
    CHECK(r.eigenvectors.determinant() == Approx(1).epsilon(1e-5));
  }
  SECTION("identical points: every eigenvalue 0, orthonormal basis") {
    PointCloud<Scalar> c;
    for (int i = 0; i < 10; ++i) c.push_back(Scalar(3.3), Scalar(-1.7), Scalar(1000.1));
    const auto r = compute_pca<Scalar>(c.view(), params);
    REQUIRE(r.ok());
    CHECK(r.eigenvalues.isZero());
    CHECK(r.covariance.isZero());
    CHECK((r.eigenvectors.transpose() * r.eigenvectors).isApprox(Eigen::Matrix<Scalar, 3, 3>::Identity()));
    CHECK(r.surface_variation() == 0);
  }
  SECTION("exactly planar points: λ3 = 0, normal exact") {
    PointCloud<Scalar> c;
    for (int i = 0; i < 5; ++i)
      for (int j = 0; j < 4; ++j) c.push_back(Scalar(i), Scalar(j), Scalar(2));
    const auto r = compute_pca<Scalar>(c.view(), params);
    REQUIRE(r.ok());
    CHECK(std::abs(double(r.eigenvalues[2])) < 1e-6);
    CHECK(std::abs(double(r.normal().z())) == Approx(1).epsilon(1e-6));
    CHECK(double(r.eigenvalues[0]) == Approx(2.0));    // var of 0..4
    CHECK(double(r.eigenvalues[1]) == Approx(1.25));   // var of 0..3
  }
}

TEST_CASE("MomentAccumulator3 incremental moments", "[geometry][pca]") {
  MomentAccumulator3<double> acc;
  CHECK(acc.count() == 0);
  CHECK(acc.mean().isZero());
  CHECK(acc.covariance().isZero());
  acc.add({1, 0, 0});
  acc.add({3, 0, 0});
  CHECK(acc.mean().isApprox(Eigen::Vector3d(2, 0, 0)));
  CHECK(acc.covariance()(0, 0) == Approx(1.0));
  CHECK(acc.covariance(CovarianceNormalization::sample)(0, 0) == Approx(2.0));
  acc.reset();
  CHECK(acc.count() == 0);
}
