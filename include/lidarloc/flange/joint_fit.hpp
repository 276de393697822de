#pragma once
/// @file
/// Joint fit of a flange face — plane and circle centre together — to what the sensors measure:
///  - face points: the range error along each ray, e = n·(p − c)/(n·d) (d = p/|p|), σ = the
///    LiDAR's range noise (the paper's plane, eq. (22), but weighted along the ray: the noise is
///    in the range, not orthogonal to the plane);
///  - rim points (rim.hpp): the edge ray g meets the plane at x = (n·c)/(n·g)·g, which must lie on
///    the circle of the known radius, e = |x − c| − R (R = outer or hole radius by the rim's kind;
///    the paper's radius constraint, eq. (24), applied where the circle is), σ = the step width /√12
///    (uniform position error within a step) ⊕ a floor;
///  - optionally the camera: the detected pixel centre, undistorted to ideal normalized
///    coordinates, must match the image of the circle, e = π(T_cam_lidar c) + Δ − m, σ = σ_px / f.
///    Δ is the perspective offset of the image ellipse's centre from the projected 3D centre
///    (recomputed at every iterate from the current plane; a few pixels at 45° and 1 m).
/// Parameters: c ∈ ℝ³ and the unit normal n (two tangent-space coordinates per step), in the
/// view's (LiDAR) frame with the rays from its origin. Levenberg–Marquardt with Cauchy weights
/// (IRLS) on the whitened residuals; analytic Jacobians (tests/flange check them numerically).
/// The information JᵀWJ at the solution gives the centre's covariance — a first-order error
/// estimate, and the observability test: a single scanline without the camera leaves the tilt
/// about the scanline free, and the fit says so instead of returning a centre.
///
/// Heap: none besides the caller's spans (the fit walks them each iteration).
/// Thread safety: pure function.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lidarloc/camera/circle_pose.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/rigid3.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/flange/rim.hpp"
#include "lidarloc/geometry/fit_status.hpp"
#include "lidarloc/geometry/small_linalg.hpp"
#include "lidarloc/geometry/symmetric_eigen.hpp"

namespace lidarloc {

struct FlangeFitParams {
  double range_sigma_m = 0.02;       ///< LiDAR range noise σ (RoboSense RS-16: ±2 cm)
  double camera_sigma_px = 1.5;      ///< σ of the detected image centre, pixels
  double rim_sigma_floor_m = 0.0015; ///< added in quadrature to each rim point's step σ
  double robust_k = 2.5;             ///< Cauchy scale of the whitened residuals
  std::uint32_t max_iterations = 30;
  double step_tolerance_m = 1e-7;    ///< stop when the step is below this (m; rad for the normal)
  /// > 0: Gaussian prior that the normal is perpendicular to `tilt_prior_axis` (a vertical face
  /// when the axis is the LiDAR's z), residual n·axis / σ. The locator uses it only when a single
  /// scanline crosses the face, whose tilt about that scanline the data barely fix.
  double tilt_prior_sigma_rad = 0.0;
  Eigen::Vector3d tilt_prior_axis = Eigen::Vector3d::UnitZ();

  const char* invalid_reason() const {
    if (!(range_sigma_m > 0.0) || !std::isfinite(range_sigma_m)) return "FlangeFitParams::range_sigma_m must be > 0";
    if (!(camera_sigma_px > 0.0) || !std::isfinite(camera_sigma_px)) return "FlangeFitParams::camera_sigma_px must be > 0";
    if (!(rim_sigma_floor_m > 0.0)) return "FlangeFitParams::rim_sigma_floor_m must be > 0";
    if (!(robust_k > 0.0)) return "FlangeFitParams::robust_k must be > 0";
    if (max_iterations < 1) return "FlangeFitParams::max_iterations must be >= 1";
    if (!(step_tolerance_m > 0.0)) return "FlangeFitParams::step_tolerance_m must be > 0";
    if (!(tilt_prior_sigma_rad >= 0.0)) return "FlangeFitParams::tilt_prior_sigma_rad must be >= 0";
    if (tilt_prior_sigma_rad > 0.0 && !(tilt_prior_axis.norm() > 0.0)) return "FlangeFitParams::tilt_prior_axis must be non-zero";
    return nullptr;
  }
};

/// The camera's measurement of the flange centre.
struct FlangeCameraObservation {
  bool present = false;
  Eigen::Vector2d center_normalized = Eigen::Vector2d::Zero();  ///< ideal (undistorted) X/Z, Y/Z
  double sigma_normalized = 1e-3;                               ///< σ_px / f
  Rigid3d T_cam_lidar = Rigid3d::Identity();
  /// The detected centre is a weighted mean of outer-edge and hole circles (eq. (20)); this is
  /// the outer circles' share of the weight, for the perspective model.
  double outer_share = 1.0;
  bool perspective_correction = true;
};

template <typename Scalar>
struct FlangeFitProblem {
  PointView view;                           ///< the LiDAR frame (sensor at the origin)
  Span<const std::uint32_t> face;           ///< view indices of the face points
  Span<const RimPoint<Scalar>> rims;
  double outer_radius_m = 0.07;
  double hole_radius_m = 0.0225;
  FlangeCameraObservation camera;
};

struct FlangeFitResult {
  FitStatus status = FitStatus::empty_input;
  const char* reason = "no data";
  Eigen::Vector3d center = Eigen::Vector3d::Zero();     ///< view (LiDAR) frame
  Eigen::Vector3d normal = -Eigen::Vector3d::UnitX();   ///< unit, toward the sensor
  Eigen::Matrix3d center_covariance = Eigen::Matrix3d::Zero();
  Eigen::Matrix<double, 5, 5> information = Eigen::Matrix<double, 5, 5>::Zero();
  double face_rms_m = 0, rim_rms_m = 0, camera_rms = 0;  ///< unwhitened RMS (camera: normalized units)
  double face_nrms = 0, rim_nrms = 0;  ///< whitened RMS (≈ 1 when the noise model holds)
  double cost = 0;                 ///< robust cost at the solution
  std::uint32_t iterations = 0;
  bool converged = false;
  std::size_t face_used = 0, rim_used = 0;
  std::size_t face_downweighted = 0, rim_downweighted = 0;  ///< whitened residual beyond robust_k

  bool ok() const { return status == FitStatus::ok; }
  /// √ of the largest eigenvalue of the centre covariance (m).
  double center_sigma_max() const {
    const double l = symmetric_eigen3(center_covariance).values(0);
    return l > 0 ? std::sqrt(l) : 0.0;
  }
};

namespace detail {

using Mat5 = Eigen::Matrix<double, 5, 5>;
using Vec5 = Eigen::Matrix<double, 5, 1>;

struct FlangeFitEval {
  double cost = 0;
  Mat5 jtj = Mat5::Zero();
  Vec5 jtr = Vec5::Zero();
  double face_sse = 0, rim_sse = 0, cam_sse = 0;
  double face_wsse = 0, rim_wsse = 0;  // whitened
  std::size_t face_n = 0, rim_n = 0, cam_n = 0, face_out = 0, rim_out = 0;
};

/// Cauchy (Lorentzian) IRLS: ρ(r) = k²/2 · log(1 + (r/k)²), weight 1/(1 + (r/k)²). Redescending,
/// so a stray point of another surface 10σ off barely pulls (Huber's linear tail would).
inline void robust_accumulate(FlangeFitEval& ev, double r, const Vec5& j, double k, bool& outlier) {
  const double q = (r / k) * (r / k);
  ev.cost += 0.5 * k * k * std::log1p(q);
  const double w = 1.0 / (1.0 + q);
  outlier = std::abs(r) > k;
  ev.jtj.noalias() += w * j * j.transpose();
  ev.jtr.noalias() += w * r * j;
}

/// Perspective offset Δ of the detected centre: image-ellipse centre (mix of outer and hole
/// circle) minus the projection of the 3D centre, in ideal normalized coordinates.
inline Eigen::Vector2d perspective_offset(const FlangeCameraObservation& cam, const Eigen::Vector3d& c_l,
                                          const Eigen::Vector3d& n_l, double r_outer, double r_hole) {
  if (!cam.present || !cam.perspective_correction) return Eigen::Vector2d::Zero();
  CirclePose3<double> circle;
  circle.center = cam.T_cam_lidar * c_l;
  circle.normal = cam.T_cam_lidar.linear() * n_l;
  if (!(circle.center.z() > 0.0)) return Eigen::Vector2d::Zero();
  const Eigen::Vector2d proj(circle.center.x() / circle.center.z(), circle.center.y() / circle.center.z());
  Eigen::Vector2d eo = proj, eh = proj;
  circle.radius = r_outer;
  if (!image_center_of_circle(circle, eo)) return Eigen::Vector2d::Zero();
  if (cam.outer_share < 1.0 && r_hole > 0.0) {
    circle.radius = r_hole;
    if (!image_center_of_circle(circle, eh)) eh = proj;
  }
  return cam.outer_share * eo + (1.0 - cam.outer_share) * eh - proj;
}

template <typename Scalar>
FlangeFitEval flange_fit_eval(const FlangeFitProblem<Scalar>& pb, const Eigen::Vector3d& c, const Eigen::Vector3d& n,
                              const Eigen::Vector3d& b1, const Eigen::Vector3d& b2, const Eigen::Vector2d& delta,
                              const FlangeFitParams& prm) {
  FlangeFitEval ev;
  const double k = prm.robust_k;
  Eigen::Matrix<double, 3, 2> B;
  B.col(0) = b1;
  B.col(1) = b2;
  // Face points: e = n·(p − c)/(n·d) / σ_r.
  const double inv_sr = 1.0 / prm.range_sigma_m;
  for (const std::uint32_t i : pb.face) {
    const Eigen::Vector3d p = pb.view.template point<double>(i);
    const double range = p.norm();
    if (!(range > 0.0) || !p.allFinite()) continue;
    const Eigen::Vector3d d = p / range;
    const double nd = n.dot(d);
    if (!(std::abs(nd) > 1e-3)) continue;
    const Eigen::Vector3d w = p - c;
    const double nw = n.dot(w);
    const double e = nw / nd;
    Vec5 j;
    j.head<3>() = -n / nd * inv_sr;
    const Eigen::Vector3d dn = (w / nd - nw * d / (nd * nd)) * inv_sr;
    j.tail<2>() = B.transpose() * dn;
    bool out = false;
    robust_accumulate(ev, e * inv_sr, j, k, out);
    ev.face_sse += e * e;
    ev.face_wsse += e * e * inv_sr * inv_sr;
    ++ev.face_n;
    ev.face_out += out;
  }
  // Rim points: x = (n·c)/(n·g) g, e = (|x − c| − R)/σ.
  const double nc = n.dot(c);
  for (const RimPoint<Scalar>& rp : pb.rims) {
    const Eigen::Vector3d g = rp.direction.template cast<double>().normalized();
    const double ng = n.dot(g);
    if (!(std::abs(ng) > 1e-3)) continue;
    const Eigen::Vector3d x = (nc / ng) * g;
    const Eigen::Vector3d w = x - c;
    const double rho = w.norm();
    if (!(rho > 1e-9)) continue;
    const Eigen::Vector3d u = w / rho;
    const double R = rp.kind == RimKind::outer ? pb.outer_radius_m : pb.hole_radius_m;
    const double q = double(rp.width_m) / std::sqrt(12.0);
    const double sigma = std::sqrt(q * q + prm.rim_sigma_floor_m * prm.rim_sigma_floor_m);
    const double e = rho - R;
    const double ug = u.dot(g);
    Vec5 j;
    j.head<3>() = (ug / ng * n - u) / sigma;                            // ∂ρ/∂c
    const Eigen::Vector3d dn = ug * (c * ng - nc * g) / (ng * ng) / sigma;  // ∂ρ/∂n
    j.tail<2>() = B.transpose() * dn;
    bool out = false;
    robust_accumulate(ev, e / sigma, j, k, out);
    ev.rim_sse += e * e;
    ev.rim_wsse += e * e / (sigma * sigma);
    ++ev.rim_n;
    ev.rim_out += out;
  }
  // Tilt prior: e = n·a / σ (a quadratic term: never down-weighted).
  if (prm.tilt_prior_sigma_rad > 0.0) {
    const Eigen::Vector3d a = prm.tilt_prior_axis.normalized();
    const double e = n.dot(a) / prm.tilt_prior_sigma_rad;
    Vec5 j = Vec5::Zero();
    j.tail<2>() = B.transpose() * a / prm.tilt_prior_sigma_rad;
    ev.cost += 0.5 * e * e;
    ev.jtj.noalias() += j * j.transpose();
    ev.jtr.noalias() += e * j;
  }
  // Camera: e = (π(R c + t) + Δ − m)/σ.
  if (pb.camera.present) {
    const Eigen::Matrix3d R = pb.camera.T_cam_lidar.linear();
    const Eigen::Vector3d pc = pb.camera.T_cam_lidar * c;
    if (pc.z() > 1e-6) {
      const double iz = 1.0 / pc.z();
      const Eigen::Vector2d m(pc.x() * iz, pc.y() * iz);
      Eigen::Matrix<double, 2, 3> dpi;
      dpi << iz, 0, -pc.x() * iz * iz, 0, iz, -pc.y() * iz * iz;
      const Eigen::Matrix<double, 2, 3> jc = dpi * R / pb.camera.sigma_normalized;
      const Eigen::Vector2d e = m + delta - pb.camera.center_normalized;
      for (int a = 0; a < 2; ++a) {
        Vec5 j = Vec5::Zero();
        j.head<3>() = jc.row(a).transpose();
        bool out = false;
        robust_accumulate(ev, e[a] / pb.camera.sigma_normalized, j, k, out);
      }
      ev.cam_sse += e.squaredNorm();
      ev.cam_n = 1;
    }
  }
  return ev;
}

}  // namespace detail

/// Fits centre and normal from the initial guess (c0 on the face plane, n0 its normal), both in
/// the view's frame. Status: invalid_params, too_few_points (no face point or no rim point and no
/// camera), degenerate (the information matrix is singular: the data do not fix the pose),
/// not_converged (iteration limit; the answer is the last iterate), ok.
template <typename Scalar>
FlangeFitResult fit_flange(const FlangeFitProblem<Scalar>& pb, const Eigen::Vector3d& c0, const Eigen::Vector3d& n0,
                           const FlangeFitParams& prm = {}) {
  using detail::Mat5;
  using detail::Vec5;
  FlangeFitResult res;
  if (const char* bad = prm.invalid_reason()) {
    res.status = FitStatus::invalid_params;
    res.reason = bad;
    return res;
  }
  if (!(pb.outer_radius_m > 0.0) || !(pb.hole_radius_m >= 0.0)) {
    res.status = FitStatus::invalid_params;
    res.reason = "the flange radii must be positive";
    return res;
  }
  if (!c0.allFinite() || !n0.allFinite() || !(n0.norm() > 0.0)) {
    res.status = FitStatus::invalid_params;
    res.reason = "the initial centre and normal must be finite";
    return res;
  }
  if (pb.face.empty() || (pb.rims.empty() && !pb.camera.present)) {
    res.status = FitStatus::too_few_points;
    res.reason = pb.face.empty() ? "no face points" : "no rim points and no camera centre";
    return res;
  }
  Eigen::Vector3d c = c0, n = n0.normalized();
  if (n.dot(c) > 0.0) n = -n;
  auto basis = [](const Eigen::Vector3d& v, Eigen::Vector3d& b1, Eigen::Vector3d& b2) {
    b1 = v.unitOrthogonal();
    b2 = v.cross(b1);
  };
  Eigen::Vector3d b1, b2;
  basis(n, b1, b2);
  Eigen::Vector2d delta = detail::perspective_offset(pb.camera, c, n, pb.outer_radius_m, pb.hole_radius_m);
  detail::FlangeFitEval ev = detail::flange_fit_eval(pb, c, n, b1, b2, delta, prm);
  double lambda = 1e-3;
  for (std::uint32_t it = 0; it < prm.max_iterations; ++it) {
    res.iterations = it + 1;
    bool accepted = false;
    for (int attempt = 0; attempt < 10 && !accepted; ++attempt) {
      Mat5 a = ev.jtj;
      for (int i = 0; i < 5; ++i) a(i, i) += lambda * (ev.jtj(i, i) > 0 ? ev.jtj(i, i) : 1.0) + 1e-12;
      Vec5 s;
      if (!cholesky_solve<double, 5>(a, -ev.jtr, s)) {  // not positive definite yet: damp more
        lambda *= 10;
        continue;
      }
      const Eigen::Vector3d c1 = c + s.head<3>();
      Eigen::Vector3d n1 = (n + s(3) * b1 + s(4) * b2).normalized();
      if (n1.dot(c1) > 0.0) n1 = -n1;
      Eigen::Vector3d nb1, nb2;
      basis(n1, nb1, nb2);
      const Eigen::Vector2d delta1 = detail::perspective_offset(pb.camera, c1, n1, pb.outer_radius_m, pb.hole_radius_m);
      const detail::FlangeFitEval ev1 = detail::flange_fit_eval(pb, c1, n1, nb1, nb2, delta1, prm);
      if (ev1.cost <= ev.cost) {
        const bool small = s.norm() <= prm.step_tolerance_m;
        c = c1;
        n = n1;
        b1 = nb1;
        b2 = nb2;
        delta = delta1;
        const double decrease = ev.cost - ev1.cost;
        ev = ev1;
        accepted = true;
        lambda = std::max(lambda * 0.1, 1e-12);
        if (small || decrease <= 1e-14 * (1.0 + ev.cost)) res.converged = true;
      } else {
        if (s.norm() <= prm.step_tolerance_m) {
          res.converged = true;
          break;
        }
        lambda *= 10;
      }
    }
    if (res.converged || !accepted) {
      res.converged = res.converged || !accepted;  // no damped step improves: a minimum
      break;
    }
  }
  res.center = c;
  res.normal = n;
  res.information = ev.jtj;
  res.cost = ev.cost;
  res.face_used = ev.face_n;
  res.rim_used = ev.rim_n;
  res.face_downweighted = ev.face_out;
  res.rim_downweighted = ev.rim_out;
  res.face_rms_m = ev.face_n ? std::sqrt(ev.face_sse / double(ev.face_n)) : 0.0;
  res.rim_rms_m = ev.rim_n ? std::sqrt(ev.rim_sse / double(ev.rim_n)) : 0.0;
  res.camera_rms = ev.cam_n ? std::sqrt(ev.cam_sse / 2.0) : 0.0;
  res.face_nrms = ev.face_n ? std::sqrt(ev.face_wsse / double(ev.face_n)) : 0.0;
  res.rim_nrms = ev.rim_n ? std::sqrt(ev.rim_wsse / double(ev.rim_n)) : 0.0;
  // Observability: all five directions must be informed (relative to the best one).
  const SymmetricEigenN<double, 5> es = symmetric_eigen_jacobi<double, 5>(ev.jtj);
  const double lmax = es.values(0), lmin = es.values(4);
  if (!es.converged || !(lmax > 0.0) || !(lmin > 1e-10 * lmax)) {
    res.status = FitStatus::degenerate;
    res.reason = "the data do not determine the flange pose (a single scanline without the camera?)";
    return res;
  }
  const Mat5 cov = es.vectors * es.values.cwiseInverse().asDiagonal() * es.vectors.transpose();
  res.center_covariance = cov.topLeftCorner<3, 3>();
  if (!res.center.allFinite()) {
    res.status = FitStatus::degenerate;
    res.reason = "the fit diverged";
    return res;
  }
  res.status = res.converged ? FitStatus::ok : FitStatus::not_converged;
  res.reason = res.converged ? "" : "iteration limit reached";
  return res;
}

}  // namespace lidarloc
