// The joint plane + circle fit: analytic gradient vs central differences, exact recovery,
// robustness to outliers, observability (single scanline with and without the camera), and
// covariance consistency (NEES) by Monte Carlo.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/camera/extrinsics.hpp"
#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/flange/joint_fit.hpp"

using namespace lidarloc;

namespace {
const double kRo = 0.07, kRh = 0.0225;

/// A synthetic measurement set of a flange at (c, n) in the LiDAR frame: face points on `lines`
/// horizontal scanlines (elevations), exact rim rays of both circles on those lines, optional
/// range noise and rim jitter within `width`.
struct Synthetic {
  PointCloud<double> cloud;
  std::vector<std::uint32_t> face;
  std::vector<RimPoint<double>> rims;
};

/// In-plane point where the ray of elevation el, azimuth az meets the plane (c, n).
Eigen::Vector3d ray_point(const Eigen::Vector3d& c, const Eigen::Vector3d& n, double el, double az) {
  const Eigen::Vector3d d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  return (n.dot(c) / n.dot(d)) * d;
}

Synthetic make_synthetic(const Eigen::Vector3d& c, const Eigen::Vector3d& n, const std::vector<double>& line_offsets,
                         double sigma, double width, Rng& rng) {
  Synthetic s;
  const double step = 2 * M_PI / 1800;
  const double az0 = std::atan2(c.y(), c.x());
  for (const double off : line_offsets) {
    const double el = std::atan2(c.z() + off, std::hypot(c.x(), c.y()));
    double prev_rho = -1;
    bool prev_face = false;
    Eigen::Vector3d prev_dir = Eigen::Vector3d::Zero();
    for (double az = az0 - 0.08; az <= az0 + 0.08; az += step) {
      const Eigen::Vector3d p = ray_point(c, n, el, az);
      const double rho = (p - c).norm();
      const bool on_face = rho <= kRo && rho >= kRh;
      const Eigen::Vector3d dir = p.normalized();
      if (prev_rho >= 0 && on_face != prev_face) {
        // A crossing between the previous ray and this one: exact crossing by bisection.
        double a0 = az - step, a1 = az;
        const double R = (prev_rho > kRo || rho > kRo) ? kRo : kRh;
        for (int it = 0; it < 60; ++it) {
          const double am = 0.5 * (a0 + a1);
          const double rm = (ray_point(c, n, el, am) - c).norm();
          ((rm > R) == ((ray_point(c, n, el, a0) - c).norm() > R) ? a0 : a1) = am;
        }
        const double a = 0.5 * (a0 + a1) + (width > 0 ? rng.uniform(-0.5, 0.5) * width / (p.norm()) : 0.0);
        RimPoint<double> rp;
        rp.direction = ray_point(c, n, el, a).normalized();
        rp.point = ray_point(c, n, el, a);
        rp.width_m = width > 0 ? width : 1e-4;
        rp.kind = R == kRo ? RimKind::outer : RimKind::inner;
        s.rims.push_back(rp);
      }
      if (on_face) {
        const Eigen::Vector3d q = p + (sigma > 0 ? rng.normal(0, sigma) : 0.0) * dir;
        s.face.push_back(std::uint32_t(s.cloud.size()));
        s.cloud.push_back(q.x(), q.y(), q.z());
      }
      prev_rho = rho;
      prev_face = on_face;
      prev_dir = dir;
    }
  }
  return s;
}

FlangeCameraObservation exact_camera(const Eigen::Vector3d& c, const Eigen::Vector3d& n, const Rigid3d& T) {
  FlangeCameraObservation o;
  o.present = true;
  o.T_cam_lidar = T;
  o.outer_share = 1.0;
  CirclePose3<double> circ;
  circ.center = T * c;
  circ.normal = T.linear() * n;
  circ.radius = kRo;
  Eigen::Vector2d m = Eigen::Vector2d::Zero();
  REQUIRE(image_center_of_circle(circ, m));
  o.center_normalized = m;
  o.sigma_normalized = 1.0 / 1430.0;
  return o;
}

FlangeFitProblem<double> problem(const Synthetic& s, const FlangeCameraObservation* cam) {
  FlangeFitProblem<double> pb;
  pb.view = s.cloud.view();
  pb.face = Span<const std::uint32_t>(s.face.data(), s.face.size());
  pb.rims = Span<const RimPoint<double>>(s.rims.data(), s.rims.size());
  pb.outer_radius_m = kRo;
  pb.hole_radius_m = kRh;
  if (cam) pb.camera = *cam;
  return pb;
}
}  // namespace

TEST_CASE("joint fit: analytic gradient equals central differences of the robust cost", "[flange][joint_fit]") {
  Rng rng(711);
  const Rigid3d T = paper_extrinsics<double>();
  const Eigen::Vector3d c(2.3, 0.05, -0.1), n = Eigen::Vector3d(-1, 0.4, 0.1).normalized();
  Synthetic s = make_synthetic(c, n, {-0.03, 0.025}, 0.02, 0.006, rng);
  const FlangeCameraObservation cam = exact_camera(c, n, T);
  FlangeFitProblem<double> pb = problem(s, &cam);
  FlangeFitParams prm;
  prm.tilt_prior_sigma_rad = 0.2;
  for (int trial = 0; trial < 20; ++trial) {
    // (named draws: a call's argument order is unspecified; this is the order g++ used)
    const double cz = rng.normal(0, 0.01), cy = rng.normal(0, 0.01), cx = rng.normal(0, 0.01);
    const Eigen::Vector3d c1 = c + Eigen::Vector3d(cx, cy, cz);
    const double nz = rng.normal(0, 0.1), ny = rng.normal(0, 0.1), nx = rng.normal(0, 0.1);
    const Eigen::Vector3d n1 = (n + Eigen::Vector3d(nx, ny, nz)).normalized();
    const Eigen::Vector3d b1 = n1.unitOrthogonal(), b2 = n1.cross(b1);
    const double dv = rng.normal(0, 1e-3), du = rng.normal(0, 1e-3);
    const Eigen::Vector2d delta(du, dv);
    const detail::FlangeFitEval ev = detail::flange_fit_eval(pb, c1, n1, b1, b2, delta, prm);
    Eigen::Matrix<double, 5, 1> num;
    const double h = 1e-6;
    for (int k = 0; k < 5; ++k) {
      Eigen::Matrix<double, 5, 1> d = Eigen::Matrix<double, 5, 1>::Zero();
      d[k] = h;
      auto cost = [&](double sgn) {
        const Eigen::Vector3d cc = c1 + sgn * d.head<3>();
        const Eigen::Vector3d nn = (n1 + sgn * (d[3] * b1 + d[4] * b2)).normalized();
        return detail::flange_fit_eval(pb, cc, nn, b1, b2, delta, prm).cost;
      };
      num[k] = (cost(1) - cost(-1)) / (2 * h);
    }
    INFO("analytic " << ev.jtr.transpose() << "\nnumeric  " << num.transpose());
    CHECK((ev.jtr - num).norm() <= 1e-4 * (1.0 + num.norm()));
  }
}

TEST_CASE("joint fit: exact data are recovered from a perturbed start", "[flange][joint_fit]") {
  Rng rng(712);
  const Rigid3d T = paper_extrinsics<double>();
  for (int trial = 0; trial < 30; ++trial) {
    const double cz = rng.uniform(-0.2, 0.1), cy = rng.uniform(-0.3, 0.3), cx = rng.uniform(1.8, 3.2);  // (g++'s order)
    const Eigen::Vector3d c(cx, cy, cz);
    const double yaw = rng.uniform(-0.8, 0.8), pitch = rng.uniform(-0.1, 0.1);
    const Eigen::Vector3d n = Eigen::Vector3d(-std::cos(yaw), std::sin(yaw), pitch).normalized();
    Synthetic s = make_synthetic(c, n, {-0.035, 0.0, 0.04}, 0.0, 0.0, rng);
    REQUIRE(s.rims.size() >= 6);
    const FlangeCameraObservation cam = exact_camera(c, n, T);
    for (const bool with_camera : {false, true}) {
      const FlangeFitProblem<double> pb = problem(s, with_camera ? &cam : nullptr);
      const Eigen::Vector3d c0 = c + Eigen::Vector3d(0.01, -0.01, 0.008);
      const Eigen::Vector3d n0 = (n + Eigen::Vector3d(0.05, 0.1, -0.05)).normalized();
      const FlangeFitResult r = fit_flange(pb, c0, n0);
      REQUIRE(r.ok());
      CHECK((r.center - c).norm() < 1e-5);
      CHECK((r.normal - n).norm() < 1e-4);
      CHECK(r.rim_rms_m < 1e-5);
      CHECK(r.face_rms_m < 1e-6);
      CHECK(r.normal.dot(r.center) < 0);  // faces the sensor
    }
  }
}

TEST_CASE("joint fit: outliers, observability and invalid input", "[flange][joint_fit]") {
  Rng rng(713);
  const Rigid3d T = paper_extrinsics<double>();
  const Eigen::Vector3d c(2.4, 0.1, -0.12), n = Eigen::Vector3d(-1, -0.3, 0).normalized();
  // 25 % of the face points are another surface 0.2–0.5 m behind (bore, pipe, background).
  Synthetic s = make_synthetic(c, n, {-0.03, 0.03}, 0.01, 0.005, rng);
  const std::size_t clean = s.face.size();
  for (std::size_t k = 0; k < clean / 3; ++k) {
    const Eigen::Vector3d p = s.cloud.point(s.face[k * 3]);
    const Eigen::Vector3d q = p + rng.uniform(0.2, 0.5) * p.normalized();
    s.face.push_back(std::uint32_t(s.cloud.size()));
    s.cloud.push_back(q.x(), q.y(), q.z());
  }
  const FlangeCameraObservation cam = exact_camera(c, n, T);
  const FlangeFitResult r = fit_flange(problem(s, &cam), c + Eigen::Vector3d(0.01, 0, 0), n);
  REQUIRE(r.ok());
  CHECK((r.center - c).norm() < 0.006);
  CHECK(r.face_downweighted >= clean / 3);

  // One scanline: without the camera the tilt about it is free → degenerate; with the camera
  // the fit is determined (the locator still checks the mirror ambiguity).
  Synthetic one = make_synthetic(c, n, {0.02}, 0.0, 0.0, rng);
  const FlangeFitResult free_tilt = fit_flange(problem(one, nullptr), c, n);
  CHECK(free_tilt.status == FitStatus::degenerate);
  const FlangeFitResult pinned = fit_flange(problem(one, &cam), c + Eigen::Vector3d(0.003, 0.002, 0), n);
  CHECK(pinned.ok());
  CHECK((pinned.center - c).norm() < 1e-4);

  FlangeFitParams bad;
  bad.range_sigma_m = 0;
  CHECK(fit_flange(problem(s, &cam), c, n, bad).status == FitStatus::invalid_params);
  CHECK(fit_flange(problem(s, &cam), Eigen::Vector3d(NAN, 0, 0), n).status == FitStatus::invalid_params);
  Synthetic empty;
  CHECK(fit_flange(problem(empty, nullptr), c, n).status == FitStatus::too_few_points);
}

TEST_CASE("joint fit: the covariance predicts the error (NEES)", "[flange][joint_fit]") {
  Rng rng(714);
  const Rigid3d T = paper_extrinsics<double>();
  const Eigen::Vector3d c(2.2, -0.05, -0.08), n = Eigen::Vector3d(-1, 0.5, 0.05).normalized();
  double nees = 0;
  const int trials = 300;
  for (int k = 0; k < trials; ++k) {
    // Range noise 2 cm, rim positions uniform within their 6 mm step, camera centre noise 1.5 px.
    Synthetic s = make_synthetic(c, n, {-0.04, 0.01, 0.045}, 0.02, 0.006, rng);
    FlangeCameraObservation cam = exact_camera(c, n, T);
    const double pv = rng.normal(0, 1.5), pu = rng.normal(0, 1.5);  // (g++'s order)
    cam.center_normalized += Eigen::Vector2d(pu, pv) / 1430.0;
    cam.sigma_normalized = 1.5 / 1430.0;
    FlangeFitParams prm;
    prm.rim_sigma_floor_m = 1e-5;  // the simulated rims have no error beyond the step
    const FlangeFitResult r = fit_flange(problem(s, &cam), c, n, prm);
    REQUIRE(r.ok());
    const Eigen::Vector3d e = r.center - c;
    nees += e.dot(r.center_covariance.inverse() * e);
  }
  nees /= trials;
  CHECK(nees > 2.0);
  CHECK(nees < 4.5);  // 3 for a consistent 3D estimate
}
