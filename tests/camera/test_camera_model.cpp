// Camera model: distortion Jacobian, projection ↔ undistortion round trips, back-projection,
// validation, extrinsics helpers.
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <catch2/catch.hpp>

#include "lidarloc/camera/distortion.hpp"
#include "lidarloc/camera/extrinsics.hpp"
#include "lidarloc/camera/pinhole_camera.hpp"
#include "lidarloc/core/rng.hpp"

using namespace lidarloc;

namespace {
template <typename Scalar>
double tol_px() {
  return std::is_same<Scalar, float>::value ? 2e-3 : 1e-7;
}

/// Distortion sets: none, the mild barrel of a webcam, strong barrel with k3, pincushion with
/// tangential terms.
template <typename Scalar>
std::vector<BrownConrady<Scalar>> lens_set() {
  return {BrownConrady<Scalar>{},
          BrownConrady<Scalar>{Scalar(-0.08), Scalar(0.12), Scalar(0.001), Scalar(-0.0015), Scalar(0)},
          BrownConrady<Scalar>{Scalar(-0.32), Scalar(0.11), Scalar(0.0007), Scalar(0.0004), Scalar(-0.015)},
          BrownConrady<Scalar>{Scalar(0.18), Scalar(-0.05), Scalar(-0.002), Scalar(0.003), Scalar(0.01)}};
}

template <typename Scalar>
PinholeCamera<Scalar> camera_with(const BrownConrady<Scalar>& d) {
  PinholeCamera<Scalar> c = PinholeCamera<Scalar>::paper_c270();
  c.distortion = d;
  return c;
}
}  // namespace

TEMPLATE_TEST_CASE("Brown-Conrady Jacobian matches central differences", "[camera]", double) {
  using Scalar = TestType;
  Rng rng(601);
  for (const auto& d : lens_set<Scalar>()) {
    for (int k = 0; k < 200; ++k) {
      // (named draws: a call's argument order is unspecified; this is the order g++ used)
      const double py = rng.uniform(-0.4, 0.4), px = rng.uniform(-0.6, 0.6);
      const Eigen::Matrix<Scalar, 2, 1> x{Scalar(px), Scalar(py)};
      const auto j = d.jacobian(x);
      const Scalar h = Scalar(1e-6);
      for (int c = 0; c < 2; ++c) {
        Eigen::Matrix<Scalar, 2, 1> dx = Eigen::Matrix<Scalar, 2, 1>::Zero();
        dx[c] = h;
        const Eigen::Matrix<Scalar, 2, 1> num = (d.distort(x + dx) - d.distort(x - dx)) / (2 * h);
        CHECK((num - j.col(c)).norm() < 1e-7);
      }
      CHECK(std::abs(j(0, 1) - j(1, 0)) < 1e-12);  // the model is a gradient field
    }
  }
}

TEMPLATE_TEST_CASE("projection and undistortion are inverse over the whole image", "[camera]", float, double) {
  using Scalar = TestType;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec3 = Eigen::Matrix<Scalar, 3, 1>;
  for (const auto& d : lens_set<Scalar>()) {
    const PinholeCamera<Scalar> cam = camera_with(d);
    REQUIRE(cam.invalid_reason() == nullptr);
    double worst_px = 0, worst_point = 0;
    std::uint32_t worst_it = 0;
    for (int iu = 0; iu <= 32; ++iu) {
      for (int iv = 0; iv <= 18; ++iv) {
        const Vec2 px(Scalar(iu * 40.0), Scalar(iv * 40.0));
        UndistortParams up;
        up.tolerance_px = 1e-9;  // clamped to the Scalar's resolution for float
        const UndistortResult<Scalar> u = cam.undistort(px, up);
        REQUIRE(u.converged);
        worst_it = std::max(worst_it, u.iterations);
        // pixel → normalized → pixel
        worst_px = std::max(worst_px, double((cam.pixel_from_normalized(u.normalized) - px).norm()));
        // pixel → 3D point at depth 1.7 m → pixel
        Vec3 p = Vec3::Zero();
        REQUIRE(cam.back_project(px, Scalar(1.7), p, up));
        CHECK(double(p.z()) == Approx(1.7));
        Vec2 back = Vec2::Zero();
        REQUIRE(cam.project(p, back));
        worst_point = std::max(worst_point, double((back - px).norm()));
        Vec3 ray = Vec3::Zero();
        REQUIRE(cam.ray(px, ray, up));
        CHECK(double(ray.norm()) == Approx(1.0).margin(1e-6));
        CHECK(double(ray.cross(p.normalized()).norm()) < 1e-5);
      }
    }
    CHECK(worst_px < tol_px<Scalar>());
    CHECK(worst_point < tol_px<Scalar>());
    CHECK(worst_it <= 8);  // Newton: a handful of iterations even for the strong barrel lens
  }
}

TEST_CASE("undistortion does not cross the fold of a strong barrel lens", "[camera]") {
  PinholeCamera<double> cam = PinholeCamera<double>::paper_c270();
  cam.distortion.k1 = -0.5;  // fold at r² = 1/1.5: x_d peaks at r ≈ 0.816 with r_d ≈ 0.544
  const double fold2 = cam.distortion.fold_radius2();
  CHECK(fold2 == Approx(1.0 / 1.5).epsilon(1e-6));
  // A distorted radius beyond the model's maximum has no inverse.
  const double rd_max = std::sqrt(fold2) * (1 - 0.5 * fold2);
  const Eigen::Vector2d px(cam.cx + cam.fx * rd_max * 1.05, cam.cy);
  const auto u = cam.undistort(px);
  CHECK_FALSE(u.converged);
  CHECK(u.normalized.squaredNorm() < fold2);
  // Inside the range it inverts to a point before the fold.
  const Eigen::Vector2d px2(cam.cx + cam.fx * rd_max * 0.9, cam.cy);
  const auto u2 = cam.undistort(px2);
  REQUIRE(u2.converged);
  CHECK(u2.normalized.squaredNorm() < fold2);
  // Projection refuses points past the fold (they would wrap back into the image).
  Eigen::Vector2d out = Eigen::Vector2d::Zero();
  CHECK_FALSE(cam.project(Eigen::Vector3d(1.2, 0, 1), out));
  CHECK(cam.project(Eigen::Vector3d(0.5, 0, 1), out));
  CHECK_FALSE(cam.project(Eigen::Vector3d(0.1, 0, -1), out));  // behind the camera
  CHECK_FALSE(cam.project(Eigen::Vector3d(0.1, 0, 0), out));
  CHECK(BrownConrady<double>{0.1, 0.01, 0, 0, 0}.fold_radius2() == std::numeric_limits<double>::infinity());
}

TEST_CASE("camera validation names the bad field", "[camera]") {
  PinholeCamera<double> c = PinholeCamera<double>::paper_c270();
  CHECK(c.invalid_reason() == nullptr);
  c.fx = 0;
  CHECK(validate(c).message().find("fx") != std::string::npos);
  c = PinholeCamera<double>::paper_c270();
  c.width = 0;
  CHECK(validate(c).message().find("width") != std::string::npos);
  c = PinholeCamera<double>::paper_c270();
  c.distortion.k2 = std::numeric_limits<double>::quiet_NaN();
  CHECK(validate(c).message().find("distortion") != std::string::npos);
  UndistortParams up;
  up.max_iterations = 0;
  CHECK(up.invalid_reason() != nullptr);
  // NaN pixels undistort to "not converged", never crash.
  CHECK_FALSE(PinholeCamera<double>::paper_c270().undistort(Eigen::Vector2d(NAN, 3)).converged);
}

TEST_CASE("extrinsics: the paper's printed R is accepted and orthonormalized", "[camera]") {
  const Rigid3d T = paper_extrinsics<double>();
  CHECK(validate_extrinsics(T, 1e-9).ok());
  CHECK(T.linear().determinant() == Approx(1.0).epsilon(1e-12));
  // The camera looks along the LiDAR's forward axis: camera z ≈ LiDAR x.
  CHECK(T.linear()(2, 0) > 0.99);
  Eigen::Matrix3d r;
  r << 0.1060, -0.9941, 0.0216, -0.0240, -0.0242, -0.994, 0.9941, 0.1054, -0.0264;
  const auto m = make_extrinsics<double>(r, Eigen::Vector3d(0.0563, -0.1091, -0.7796));
  REQUIRE(m.ok());
  CHECK((m->linear() - T.linear()).norm() < 1e-12);
  // A matrix far from a rotation is refused with a reason.
  r(0, 0) = 0.6;
  const auto bad = make_extrinsics<double>(r, Eigen::Vector3d::Zero());
  CHECK_FALSE(bad.ok());
  CHECK(bad.error_message().find("not a rotation") != std::string::npos);
  CHECK_FALSE(make_extrinsics<double>(Eigen::Matrix3d::Constant(NAN), Eigen::Vector3d::Zero()).ok());
  Rigid3d mirror = Rigid3d::Identity();
  mirror.linear()(0, 0) = -1;
  CHECK_FALSE(validate_extrinsics(mirror).ok());
  // The REP-103 → optical rotation maps forward to +z, left to −x, up to −y.
  const Eigen::Matrix3d o = rotation_optical_from_rep103<double>();
  CHECK((o * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitZ()).norm() < 1e-15);
  CHECK((o * Eigen::Vector3d::UnitY() + Eigen::Vector3d::UnitX()).norm() < 1e-15);
  CHECK((o * Eigen::Vector3d::UnitZ() + Eigen::Vector3d::UnitY()).norm() < 1e-15);
}

TEST_CASE("nearest_rotation matches the SVD's polar factor, reflections and rank 2 included", "[camera]") {
  lidarloc::Rng rng(99);
  auto svd_oracle = [](const Eigen::Matrix3d& m) {
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d u = svd.matrixU();
    if ((u * svd.matrixV().transpose()).determinant() < 0) u.col(2) = -u.col(2);
    return Eigen::Matrix3d(u * svd.matrixV().transpose());
  };
  for (int rep = 0; rep < 200; ++rep) {
    const double az = rng.normal(), ay = rng.normal(), ax = rng.normal();
    const Eigen::Vector3d axis = Eigen::Vector3d(ax, ay, az).normalized();
    const Eigen::Matrix3d r = Eigen::AngleAxisd(rng.uniform(-3.1, 3.1), axis).toRotationMatrix();
    Eigen::Matrix3d m = r;
    for (int i = 0; i < 9; ++i) m(i / 3, i % 3) += 0.05 * rng.normal();
    if (rep % 4 == 1) m *= 3.0;                   // scaled
    if (rep % 4 == 2) m.col(1) = -m.col(1);       // a reflection (det < 0)
    double dev = -1;
    const Eigen::Matrix3d got = lidarloc::nearest_rotation(m, &dev);
    CHECK((got - svd_oracle(m)).cwiseAbs().maxCoeff() < 1e-9);
    CHECK(got.determinant() == Approx(1.0).margin(1e-12));
    CHECK(dev == Approx((m - got).norm()));
    // An exact rotation comes back unchanged.
    CHECK((lidarloc::nearest_rotation(r) - r).cwiseAbs().maxCoeff() < 1e-12);
  }
  // Rank 2: still a proper rotation that matches the oracle.
  Eigen::Matrix3d m2 = Eigen::Matrix3d::Identity();
  m2(2, 2) = 0;
  const Eigen::Matrix3d g2 = lidarloc::nearest_rotation(m2);
  CHECK((g2 - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-12);
  // Zero: no information, the identity; non-finite: NaN.
  CHECK(lidarloc::nearest_rotation(Eigen::Matrix3d::Zero().eval()).isIdentity());
  Eigen::Matrix3d bad = Eigen::Matrix3d::Identity();
  bad(0, 1) = std::numeric_limits<double>::infinity();
  CHECK(std::isnan(lidarloc::nearest_rotation(bad)(0, 0)));
}
