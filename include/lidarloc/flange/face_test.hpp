#pragma once
/// @file
/// FlangeFaceTest — does the LiDAR see a flange face behind an image circle? A circle of a
/// flange's pixel radius r (outer edge or hole) implies where the face must be: a planar annulus
/// [R_hole, R_outer] round the camera ray through the circle's centre, at the distance where a
/// circle of the known radius R has that image radius. A true flange shows exactly that; a stray
/// circle of the same pixel size (a bolt head or a pipe end at another depth, a Hough artefact on
/// a wall, a box or a pipe) does not. For one circle (a group of the candidate stage):
///  1. disc points: projected LiDAR points within `search_outer_radii` × the outer pixel radius of
///     the centre, camera depth within (1 ± depth_window) × Z₀ ± R_outer, Z₀ = f·R/r (the frontal
///     depth; the face's yaw makes the true depth up to 1 − (1 + cos θ)/2 nearer). Fewer than
///     `min_points` → undecided (the LiDAR cannot tell);
///  2. the face plane, in the frame of the camera ray (depth t along it, lateral u, w):
///     t = a + b·u + c·w with the noise in t (a LiDAR's noise is in the range; a total
///     least-squares line of a 14 cm chord with 2 cm range noise turns toward the rays).
///     Hypotheses from point pairs of one scanline (c = 0: the plane through their line that faces
///     the camera — upright faces, §4.1 — since the tilt about a scanline is what the data fix
///     worst) and from triples across scanlines, scored by inliers − points in front of the plane
///     (the face is the front-most surface: the bore, the pipe, a side wall lie behind it), then
///     least squares on the inliers, three passes; c is kept only when several scanlines bound it
///     better (angle_sigmas · σ) than the upright prior's `max_unobserved_tilt_rad`. No such plane within `max_view_angle_rad` → undecided;
///  3. depth: C = camera ray ∩ plane (camera depth z_C). A circle of radius R at C has the mean
///     image radius r̂(θ) = r̂₀·(1 + cos θ)/2, r̂₀ its frontal image through the camera model (16
///     points, distortion included), θ the view angle. θ is known only to σ_θ (≈ 0.1 rad from one
///     scanline at σ = 2 cm), and a tilt about the scanlines the data do not fix can only make the
///     view more oblique (up to `max_unobserved_tilt_rad`); r outside
///     [r̂(θ_hi) − tol, r̂(θ_lo) + tol], θ_lo/hi = θ ∓ angle_sigmas·σ_θ, tol = max(radius_tolerance·r̂,
///     radius_tolerance_px) → not_flange: the surface behind the circle is not at the depth its
///     pixel radius implies;
///  4. the annulus: near points (within 1.1 × outside_outer_radii outer pixel radii) classified
///     against the plane (band = band_sigmas × σ) —
///     - face: in the band, in-plane radius from C in [R_hole, R_outer] (orthogonal projection);
///     - outside: in the band at [R_outer + outside_margin_m, outside_outer_radii · R_outer]
///       (orthogonal: a side wall stays at R_outer) — the plane goes on: more than
///       max(outside_min_points, outside_max_share × face) → not_flange;
///     - through: behind the band, with a LiDAR ray that crossed the plane at
///       [R_hole + through_margin_m, R_outer − through_margin_m], where a flange is solid — more
///       than max(through_min_points, through_max_share × face) → not_flange (a pipe end, a ring,
///       an artefact over a gap);
///     - hole: in the band, with a ray that met the plane inside R_hole − hole_margin_m where, even
///       θ_hi oblique, a ray through an open hole would reach the bore's wall only deeper than the
///       band (so the bore cannot explain it; at oblique views the test switches itself off) —
///       more than max(hole_min_points, hole_max_share × face) → not_flange (a solid disc);
///     fewer than `min_face_points` face points → undecided; otherwise flange.
/// Only `not_flange` removes a circle from the candidate stage; `flange` and `undecided` leave the
/// weight rule to decide, which refuses (`ambiguous`) when the rest is still more than two flanges.
///
/// Frames: the cloud in the LiDAR frame with the sensor at the origin (the rays of the hole test),
/// p_cam = T_cam_lidar · p_lidar. Metres, pixels of the distorted image.
/// Heap: the test owns its buffers (grow to the largest neighbourhood seen, then none).
/// Thread safety: one test per thread.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lidarloc/camera/pinhole_camera.hpp"
#include "lidarloc/camera/projection.hpp"
#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/core/rigid3.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/flange/flange_geometry.hpp"
#include "lidarloc/geometry/pca.hpp"

namespace lidarloc {

namespace detail {
/// Mean radius (px) of the image of the circle of radius r at c_cam with normal n_cam (camera
/// frame): 16 points through the camera model (distortion included), mean distance to their
/// centroid — what a circle detector reports for the ellipse (≈ (a + b)/2). False when a point
/// leaves the image model.
inline bool mean_image_radius(const PinholeCamera<double>& camera, const Eigen::Vector3d& c_cam, const Eigen::Vector3d& n_cam,
                              double r, double& out) {
  const Eigen::Vector3d e1 = n_cam.unitOrthogonal(), e2 = n_cam.cross(e1);
  Eigen::Vector2d px[16];
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (int k = 0; k < 16; ++k) {
    const double a = 2.0 * pi_v<double> * k / 16.0;
    if (!camera.project(c_cam + r * (std::cos(a) * e1 + std::sin(a) * e2), px[k])) return false;
    mean += px[k] / 16.0;
  }
  out = 0;
  for (const Eigen::Vector2d& q : px) out += (q - mean).norm() / 16.0;
  return out > 0.0;
}
}  // namespace detail

enum class FaceVerdict : std::uint8_t {
  undecided,   ///< too few returns, no plane: the LiDAR cannot tell (or the test was not run)
  flange,      ///< a planar annulus at the implied depth, ending at the outer edge, open hole
  not_flange,  ///< the LiDAR contradicts a flange face behind the circle
};

inline const char* to_string(FaceVerdict v) {
  switch (v) {
    case FaceVerdict::undecided: return "undecided";
    case FaceVerdict::flange: return "flange";
    case FaceVerdict::not_flange: return "not_flange";
  }
  return "unknown";
}

struct FlangeFaceTestParams {
  bool enabled = true;                ///< false: the candidate stage's weight rule alone (no LiDAR test)
  /// LiDAR range noise σ (m). FlangeLocator overwrites it with its fit.range_sigma_m.
  double range_sigma_m = 0.02;
  double band_sigmas = 3.0;           ///< face band: |distance to the plane| ≤ this × σ
  double plane_sigmas = 2.0;          ///< face-plane inliers: within this × σ
  std::size_t pair_hypotheses = 200;  ///< face-plane hypotheses from point pairs of one scanline (all when fewer)
  std::size_t triple_hypotheses = 60;   ///< … and from random point triples across scanlines
  double angle_sigmas = 3.0;          ///< view angles allowed: the fitted one ± this × its σ
  double max_unobserved_tilt_rad = 0.26;  ///< 15°: tilt about the scanlines allowed when the data do not fix it (upright faces, §4.1)
  double ring_gap_rad = 0.0035;       ///< without a ring field: elevation gap that starts a new scanline (FlangeLocator: its rim.ring_gap_rad)
  double depth_window = 0.2;          ///< disc points: camera depth in (1 ± this) · f·R/r ± R_outer (the radius filter's δ)
  double search_outer_radii = 1.0;    ///< disc points: within this × the outer pixel radius (the face's own image)
  std::size_t min_points = 4;         ///< fewer disc points → undecided
  double max_view_angle_rad = 1.22;   ///< 70°: a face plane seen more grazing than this is not trusted → undecided
  double radius_tolerance = 0.05;     ///< relative: the model's error ((1 + cos θ)/2 for the mean semi-axis, the distortion)
  double radius_tolerance_px = 3.0;   ///< absolute: 3σ of a 1 px detector radius noise
  std::size_t min_face_points = 3;    ///< fewer face-band points on the annulus → undecided
  double outside_margin_m = 0.025;    ///< as FlangeLocatorParams: beyond the side wall's reach at 45°
  double outside_outer_radii = 2.0;
  /// Outside points: more than max(this, outside_max_share × face points) → not_flange. A plane that
  /// goes on (a wall, a board, a box face) gives ≈ 2.4 × the face points (the area ratio of the two
  /// annuli); a neighbouring object at the face's depth beside a true flange gives fewer.
  std::size_t outside_min_points = 4;
  double outside_max_share = 1.0;
  double through_margin_m = 0.01;     ///< rays through the face: crossing the plane in [R_hole + this, R_outer − this]
  std::size_t through_min_points = 2; ///< … more than max(this, through_max_share × face points) → not_flange
  double through_max_share = 0.2;
  double hole_margin_m = 0.005;       ///< hole zone: ray ∩ plane within R_hole − this of the centre
  std::size_t hole_min_points = 2;    ///< hole returns: more than max(this, hole_max_share × face) → not_flange
  /// A solid disc gives ≈ 7 % of its face points in the hole zone (the area ratio), a flange none.
  double hole_max_share = 0.03;
  std::uint64_t seed = 0xFACE7E57ULL; ///< hypothesis sampling (deterministic: the same frame gives the same verdict)

  const char* first_invalid_field() const {
    if (!(range_sigma_m > 0.0) || !std::isfinite(range_sigma_m)) return "FlangeFaceTestParams::range_sigma_m must be > 0";
    if (!(band_sigmas > 0.0) || !(plane_sigmas > 0.0)) return "FlangeFaceTestParams::band_sigmas / plane_sigmas must be > 0";
    if (pair_hypotheses + triple_hypotheses < 1) return "FlangeFaceTestParams::pair_hypotheses + triple_hypotheses must be >= 1";
    if (!(angle_sigmas >= 0.0) || !(max_unobserved_tilt_rad >= 0.0 && max_unobserved_tilt_rad < 1.5))
      return "FlangeFaceTestParams::angle_sigmas must be >= 0, max_unobserved_tilt_rad in [0, 1.5)";
    if (!(ring_gap_rad > 0.0)) return "FlangeFaceTestParams::ring_gap_rad must be > 0";
    if (!(depth_window > 0.0 && depth_window < 1.0)) return "FlangeFaceTestParams::depth_window must be in (0, 1)";
    if (!(search_outer_radii > 0.0)) return "FlangeFaceTestParams::search_outer_radii must be > 0";
    if (min_points < 3) return "FlangeFaceTestParams::min_points must be >= 3";
    if (!(max_view_angle_rad > 0.0 && max_view_angle_rad < 1.5707963267948966))
      return "FlangeFaceTestParams::max_view_angle_rad must be in (0, pi/2)";
    if (!(radius_tolerance >= 0.0) || !(radius_tolerance_px >= 0.0) || !(radius_tolerance + radius_tolerance_px > 0.0))
      return "FlangeFaceTestParams::radius_tolerance / radius_tolerance_px must be >= 0, not both 0";
    if (min_face_points < 1) return "FlangeFaceTestParams::min_face_points must be >= 1";
    if (!(outside_margin_m >= 0.0) || !(outside_outer_radii > 1.0) || !(outside_max_share >= 0.0))
      return "FlangeFaceTestParams::outside_margin_m / outside_max_share must be >= 0, outside_outer_radii > 1";
    if (!(hole_margin_m >= 0.0) || !(hole_max_share >= 0.0)) return "FlangeFaceTestParams::hole_margin_m / hole_max_share must be >= 0";
    if (!(through_margin_m >= 0.0) || !(through_max_share >= 0.0)) return "FlangeFaceTestParams::through_margin_m / through_max_share must be >= 0";
    return nullptr;
  }
  Status validate() const {
    const char* bad = first_invalid_field();
    return bad ? Status(ErrorCode::invalid_argument, bad) : Status::success();
  }
};

/// What the LiDAR shows behind one circle.
struct FlangeFaceEvidence {
  FaceVerdict verdict = FaceVerdict::undecided;
  const char* reason = "not tested";
  std::size_t disc_points = 0;     ///< returns in the circle at the implied depth window
  std::size_t rings = 0;           ///< scanlines among the face plane's inliers
  std::size_t plane_inliers = 0;   ///< disc points on the face plane
  std::size_t face_points = 0, outside_points = 0, hole_points = 0;
  std::size_t through_points = 0;  ///< returns behind the plane whose rays crossed it on the annulus
  double implied_depth_m = 0;      ///< f·R/r (frontal)
  double depth_m = 0;              ///< camera z of the face centre C (when a plane was found)
  double predicted_radius_px = 0;  ///< r̂ of the circle at C on the plane, at the fitted view angle
  /// The pixel radii a flange face at C allows (view-angle uncertainty and tolerance included); a
  /// narrow interval is a precise depth test, a wide one cannot tell a stray a little nearer or
  /// farther from a flange.
  double radius_min_px = 0, radius_max_px = 0;
  double view_angle_rad = 0;       ///< between the camera ray and the plane's normal
};

template <typename Scalar>
class FlangeFaceTest {
 public:
  /// The camera (intrinsics, distortion) and p_cam = T_cam_lidar · p_lidar.
  void set_camera(const PinholeCamera<double>& camera, const Rigid3d& T_cam_lidar) {
    camera_ = camera;
    T_cam_lidar_ = T_cam_lidar;
    T_lidar_cam_ = T_cam_lidar.inverse();
  }
  /// The frame circles are judged against: the cloud and its points projected into the camera
  /// (indices into `cloud`). Views: both must outlive the judge() calls.
  void set_frame(const PointView& cloud, const ProjectedPoints<Scalar>& projected) {
    cloud_ = cloud;
    projected_ = &projected;
  }

  /// Judges the circle at `center_px` of pixel radius `radius_px`, an outer edge (`is_outer`) or a
  /// hole of a flange of `geometry`.
  const FlangeFaceEvidence& judge(const Eigen::Vector2d& center_px, double radius_px, bool is_outer, const FlangeGeometry& geometry,
                                  const FlangeFaceTestParams& p) {
    FlangeFaceEvidence& e = evidence_;
    e = FlangeFaceEvidence{};
    if (projected_ == nullptr) return undecided("no LiDAR frame");
    const double ro = geometry.outer_radius_m(), rh = geometry.hole_radius_m();
    const double r_role = is_outer ? ro : rh;
    if (!(radius_px > 0.0) || !(r_role > 0.0) || !center_px.allFinite()) return undecided("no circle");
    const double outer_px = radius_px * ro / r_role;
    const double f = camera_.mean_focal();
    e.implied_depth_m = f * r_role / radius_px;
    const UndistortResult<double> und = camera_.undistort(center_px);
    if (!und.converged) return undecided("the circle's centre does not undistort");
    const Eigen::Vector3d ray_cam = Eigen::Vector3d(und.normalized.x(), und.normalized.y(), 1.0).normalized();
    const Eigen::Vector3d origin = T_lidar_cam_.translation(), ray = T_lidar_cam_.linear() * ray_cam;

    // 1. Disc points and the wider neighbourhood of the outside count.
    const double z0 = (1.0 - p.depth_window) * e.implied_depth_m - ro, z1 = (1.0 + p.depth_window) * e.implied_depth_m + ro;
    const double disc_r2 = std::pow(p.search_outer_radii * outer_px, 2);
    const double near_r2 = std::pow(1.1 * p.outside_outer_radii * outer_px, 2);
    disc_.clear();
    near_.clear();
    const ProjectedPoints<Scalar>& pr = *projected_;
    for (std::size_t k = 0; k < pr.size(); ++k) {
      const double du = double(pr.pixel[k].x()) - center_px.x(), dv = double(pr.pixel[k].y()) - center_px.y();
      const double d2 = du * du + dv * dv;
      if (d2 > near_r2) continue;
      const std::uint32_t i = pr.index[k];
      if (!cloud_.is_finite(i)) continue;
      near_.push_back(i);
      const double z = double(pr.p_cam[k].z());
      if (d2 <= disc_r2 && z >= z0 && z <= z1) disc_.push_back(i);
    }
    e.disc_points = disc_.size();
    if (disc_.size() < p.min_points) return undecided("too few LiDAR returns in the circle at the depth its radius implies");

    // 2–4 for two face-plane hypotheses: the front-most plane (a flange's own bore and pipe lie
    // behind its face) and the best-supported one (an object in front of the face — a pipe
    // passing by — must not hide it). The LiDAR contradicts a flange only when neither plane is
    // a flange face; the more favourable verdict is kept (flange, then undecided).
    sort_into_rings(p);
    const FlangeFaceEvidence base = e;
    FlangeFaceEvidence best;
    auto rank = [](FaceVerdict v) { return v == FaceVerdict::flange ? 2 : v == FaceVerdict::undecided ? 1 : 0; };
    for (const bool front_most : {true, false}) {
      evidence_ = base;
      evaluate(front_most, origin, ray, ray_cam, radius_px, r_role, ro, rh, p);
      if (front_most || rank(evidence_.verdict) > rank(best.verdict)) best = evidence_;
      if (best.verdict == FaceVerdict::flange) break;
    }
    evidence_ = best;
    return evidence_;
  }

  const FlangeFaceEvidence& evidence() const { return evidence_; }

 private:
  /// Steps 2–4 of the file comment for one face-plane hypothesis (front_most: its scoring).
  const FlangeFaceEvidence& evaluate(bool front_most, const Eigen::Vector3d& origin, const Eigen::Vector3d& ray,
                                     const Eigen::Vector3d& ray_cam, double radius_px, double r_role, double ro, double rh,
                                     const FlangeFaceTestParams& p) {
    // 2. The face plane.
    FlangeFaceEvidence& e = evidence_;
    const double sigma = p.range_sigma_m;
    if (!face_plane(front_most, origin, ray, p, ro)) return undecided("the returns in the circle span no face facing the camera");
    e.rings = rings_;
    e.plane_inliers = inlier_k_.size();
    e.view_angle_rad = std::acos(std::min(1.0, std::abs(face_normal_.dot(ray))));
    if (!(face_a_ > 0.0)) return undecided("the face plane is behind the camera");
    const Eigen::Vector3d c = face_point_, n = face_normal_;

    // 3. Depth: the image radius of a circle of the known radius at C, over the view angles the
    // data allow (the face's yaw from a 14 cm scanline chord is uncertain to ~0.1 rad at σ = 2 cm;
    // a tilt about the scanlines that the data do not fix can only make the view more oblique).
    const Eigen::Vector3d c_cam = T_cam_lidar_ * c;
    e.depth_m = c_cam.z();
    if (!detail::mean_image_radius(camera_, c_cam, -ray_cam, r_role, e.predicted_radius_px)) return undecided("the circle on the plane leaves the image");
    const double spread = p.angle_sigmas * direction_sigma_;
    const double th_lo = std::max(0.0, e.view_angle_rad - spread);
    const double th_hi = std::min(p.max_view_angle_rad, std::acos(std::cos(std::min(1.5, e.view_angle_rad + spread)) *
                                                                    std::cos(tilt_fixed_ ? 0.0 : p.max_unobserved_tilt_rad)));
    const double r_hi = e.predicted_radius_px * 0.5 * (1.0 + std::cos(th_lo)), r_lo = e.predicted_radius_px * 0.5 * (1.0 + std::cos(th_hi));
    const double tol_hi = std::max(p.radius_tolerance * r_hi, p.radius_tolerance_px), tol_lo = std::max(p.radius_tolerance * r_lo, p.radius_tolerance_px);
    e.predicted_radius_px = e.predicted_radius_px * 0.5 * (1.0 + std::cos(e.view_angle_rad));
    e.radius_min_px = r_lo - tol_lo;
    e.radius_max_px = r_hi + tol_hi;
    if (radius_px > e.radius_max_px || radius_px < e.radius_min_px)
      return decide(FaceVerdict::not_flange, "the surface behind the circle is not at the depth its pixel radius implies");

    // 4. The annulus, the plane beyond it, rays through the face and through the hole.
    const double band = p.band_sigmas * sigma, r_out0 = ro + p.outside_margin_m, r_out1 = p.outside_outer_radii * ro;
    const double r_hole = rh - p.hole_margin_m, t0 = rh + p.through_margin_m, t1 = ro - p.through_margin_m;
    for (const std::uint32_t i : near_) {
      const Eigen::Vector3d q = cloud_.point<double>(i);
      const double h = n.dot(q - c);
      if (h < -band) {
        // Behind the plane: did its ray cross the plane where a flange's face is solid?
        const double rho = ray_on_plane(q, c, n).norm();
        e.through_points += rho >= t0 && rho <= t1;
        continue;
      }
      if (h > band) continue;
      const double rho = ((q - c) - h * n).norm();
      e.face_points += rho >= rh && rho <= ro;
      e.outside_points += rho >= r_out0 && rho <= r_out1;
      if (r_hole > 0.0) e.hole_points += through_open_hole(q, c, n, rh, r_hole, band, th_hi - e.view_angle_rad);
    }
    auto over = [](std::size_t count, std::size_t min_points, double share, std::size_t face) {
      return double(count) > std::max(double(min_points), share * double(face));
    };
    if (over(e.outside_points, p.outside_min_points, p.outside_max_share, e.face_points))
      return decide(FaceVerdict::not_flange, "the plane behind the circle continues beyond a flange's outer edge");
    if (over(e.through_points, p.through_min_points, p.through_max_share, e.face_points))
      return decide(FaceVerdict::not_flange, "LiDAR rays pass through where a flange's face would be");
    if (over(e.hole_points, p.hole_min_points, p.hole_max_share, e.face_points))
      return decide(FaceVerdict::not_flange, "LiDAR returns on the face plane inside the hole: a solid disc, not a flange");
    if (e.face_points < p.min_face_points) return undecided("too few LiDAR returns on the annulus of the face");
    return decide(FaceVerdict::flange, "a planar annulus at the implied depth");
  }

  /// Ring (scanline) number of every disc point, disc_ sorted by it; rings_ = their count.
  void sort_into_rings(const FlangeFaceTestParams& p) {
    keyed_.clear();
    for (const std::uint32_t i : disc_) {
      double key;
      if (cloud_.has_ring()) {
        key = double(cloud_.ring_at(i));
      } else {
        const Eigen::Vector3d q = cloud_.point<double>(i);
        key = std::atan2(q.z(), std::hypot(q.x(), q.y()));
      }
      keyed_.emplace_back(key, i);
    }
    std::sort(keyed_.begin(), keyed_.end());
    const double gap = cloud_.has_ring() ? 0.5 : p.ring_gap_rad;
    ring_id_.assign(keyed_.size(), 0u);
    rings_ = keyed_.empty() ? 0 : 1;
    for (std::size_t k = 0; k < keyed_.size(); ++k) {
      if (k > 0 && keyed_[k].first - keyed_[k - 1].first > gap) ++rings_;
      ring_id_[k] = std::uint32_t(rings_ - 1);
      disc_[k] = keyed_[k].second;
    }
  }

  /// The face plane in the frame of the camera ray through the circle's centre: depth t along
  /// the ray from the camera, lateral u (horizontal, LiDAR z × ray) and w (up): t = a + b·u + c·w,
  /// fitted with the noise in t (a LiDAR's noise is in the range, and its rays are within a few
  /// degrees of the camera's here; a total least-squares fit of a 14 cm chord with 2 cm range noise
  /// turns toward the rays). Hypotheses: pairs of points of one scanline at least R/2 apart (c = 0:
  /// the plane through their line that faces the camera — the rig's faces are upright, and the tilt
  /// about a scanline is what the data fix worst) and triples across scanlines; score = inliers
  /// (|residual| ≤ plane_sigmas × σ) − points in front of the plane (the face is the front-most
  /// surface: the bore, the pipe, the side wall lie behind it). The winner is refitted by least
  /// squares on its inliers, c only when several scanlines bound it better than the upright prior.
  /// Fills face_a_, face_b_, face_c_, direction_sigma_, tilt_fixed_, rings_.
  bool face_plane(bool front_most, const Eigen::Vector3d& origin, const Eigen::Vector3d& ray, const FlangeFaceTestParams& p, double ro) {
    const std::size_t n = disc_.size();
    Eigen::Vector3d u_axis = Eigen::Vector3d::UnitZ().cross(ray);
    if (!(u_axis.norm() > 1e-6)) u_axis = Eigen::Vector3d::UnitY();
    u_axis.normalize();
    const Eigen::Vector3d w_axis = ray.cross(u_axis);
    uwt_.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d q = cloud_.point<double>(disc_[k]) - origin;
      uwt_[k] = Eigen::Vector3d(q.dot(u_axis), q.dot(w_axis), q.dot(ray));
    }
    const double thr = p.plane_sigmas * p.range_sigma_m, tan_view2 = std::pow(std::tan(p.max_view_angle_rad), 2);
    Rng rng(p.seed);
    long best_score = std::numeric_limits<long>::min();
    double ba = 0, bb = 0, bc = 0;
    auto consider = [&](double a, double b, double c) {
      if (!std::isfinite(a) || !(b * b + c * c <= tan_view2)) return;
      long score = 0;
      for (const Eigen::Vector3d& q : uwt_) {
        const double res = q.z() - (a + b * q.x() + c * q.y());
        score += std::abs(res) <= thr ? 1 : (front_most && res < -thr ? -1 : 0);
      }
      if (score > best_score) {
        best_score = score;
        ba = a;
        bb = b;
        bc = c;
      }
    };
    // Pairs within a ring (ring_id_ is sorted: each ring is one run): all of them when there are
    // at most pair_hypotheses, else that many drawn at random.
    auto pair = [&](std::size_t i, std::size_t j) {
      const double du = uwt_[j].x() - uwt_[i].x();
      if (!(std::abs(du) >= 0.5 * ro)) return;
      const double b = (uwt_[j].z() - uwt_[i].z()) / du;
      consider(uwt_[i].z() - b * uwt_[i].x(), b, 0.0);
    };
    std::size_t pairs = 0;
    for (std::size_t lo = 0, hi = 0; lo < n; lo = hi) {
      while (hi < n && ring_id_[hi] == ring_id_[lo]) ++hi;
      pairs += (hi - lo) * (hi - lo - 1) / 2;
    }
    if (pairs <= p.pair_hypotheses) {
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = i + 1; j < n && ring_id_[j] == ring_id_[i]; ++j) pair(i, j);
    } else {
      for (std::size_t t = 0; t < p.pair_hypotheses; ++t) {
        const std::size_t i = rng.uniform_index(std::uint32_t(n));
        std::size_t lo = i, hi = i + 1;
        while (lo > 0 && ring_id_[lo - 1] == ring_id_[i]) --lo;
        while (hi < n && ring_id_[hi] == ring_id_[i]) ++hi;
        pair(i, lo + rng.uniform_index(std::uint32_t(hi - lo)));
      }
    }
    for (std::size_t t = 0; t < p.triple_hypotheses && rings_ >= 2; ++t) {
      const std::size_t i = rng.uniform_index(std::uint32_t(n)), j = rng.uniform_index(std::uint32_t(n)),
                        k = rng.uniform_index(std::uint32_t(n));
      if (ring_id_[i] == ring_id_[j] && ring_id_[i] == ring_id_[k]) continue;
      Eigen::Matrix3d A;
      A << 1, uwt_[i].x(), uwt_[i].y(), 1, uwt_[j].x(), uwt_[j].y(), 1, uwt_[k].x(), uwt_[k].y();
      if (!(std::abs(A.determinant()) > 1e-6)) continue;
      const Eigen::Vector3d abc = A.inverse() * Eigen::Vector3d(uwt_[i].z(), uwt_[j].z(), uwt_[k].z());
      consider(abc.x(), abc.y(), abc.z());
    }
    if (best_score == std::numeric_limits<long>::min()) return false;
    // Least squares on the inliers, t = a + b·u (+ c·w) in centred coordinates; the inliers are
    // collected again round each refit (the hypothesis' gate truncates a yawed face's ends, which
    // would bias its slope toward the camera-facing one).
    face_a_ = ba;
    face_b_ = bb;
    face_c_ = bc;
    const double sigma = p.range_sigma_m;
    for (int pass = 0; pass < 3; ++pass) {
      inlier_k_.clear();
      rings_ = 0;
      for (std::size_t k = 0; k < n; ++k) {
        if (std::abs(uwt_[k].z() - (face_a_ + face_b_ * uwt_[k].x() + face_c_ * uwt_[k].y())) > thr) continue;
        rings_ += inlier_k_.empty() || ring_id_[k] != ring_id_[inlier_k_.back()];  // sorted by ring
        inlier_k_.push_back(std::uint32_t(k));
      }
      if (inlier_k_.size() < p.min_points) return false;
      const double nn = double(inlier_k_.size());
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (const std::uint32_t k : inlier_k_) mean += uwt_[k] / nn;
      double suu = 0, sww = 0, suw = 0, sut = 0, swt = 0;
      for (const std::uint32_t k : inlier_k_) {
        const Eigen::Vector3d d = uwt_[k] - mean;
        suu += d.x() * d.x();
        sww += d.y() * d.y();
        suw += d.x() * d.y();
        sut += d.x() * d.z();
        swt += d.y() * d.z();
      }
      if (!(suu > 0.0)) return false;
      const double det = suu * sww - suw * suw;
      // σ of the slopes: (JᵀJ)⁻¹ σ²; a slope's σ is the σ of the face's angle about that axis (near 0).
      const double tilt_sigma = det > 0.0 ? sigma * std::sqrt(suu / det) : 1e9;
      // The fitted tilt when the data bound it better than the upright prior does.
      tilt_fixed_ = rings_ >= 2 && p.angle_sigmas * tilt_sigma <= p.max_unobserved_tilt_rad;
      if (tilt_fixed_) {
        face_b_ = (sww * sut - suw * swt) / det;
        face_c_ = (suu * swt - suw * sut) / det;
        direction_sigma_ = std::hypot(sigma * std::sqrt(sww / det), tilt_sigma);
      } else {
        face_b_ = sut / suu;
        face_c_ = 0.0;
        direction_sigma_ = sigma / std::sqrt(suu);
      }
      face_a_ = mean.z() - face_b_ * mean.x() - face_c_ * mean.y();
      if (!(face_b_ * face_b_ + face_c_ * face_c_ <= tan_view2)) return false;
    }
    // Back to the LiDAR frame: normal ∝ ray − b·u − c·w (toward the camera: flipped).
    face_normal_ = -(ray - face_b_ * u_axis - face_c_ * w_axis).normalized();
    face_point_ = origin + face_a_ * ray;
    return true;
  }

  const FlangeFaceEvidence& decide(FaceVerdict v, const char* why) {
    evidence_.verdict = v;
    evidence_.reason = why;
    return evidence_;
  }
  const FlangeFaceEvidence& undecided(const char* why) { return decide(FaceVerdict::undecided, why); }

  /// Where the LiDAR ray of q (from the sensor at the origin) meets the plane (c, n), relative to c
  /// (far away when the ray is parallel to the plane).
  static Eigen::Vector3d ray_on_plane(const Eigen::Vector3d& q, const Eigen::Vector3d& c, const Eigen::Vector3d& n) {
    const double qn = n.dot(q);
    if (!(std::abs(qn) > 1e-9)) return Eigen::Vector3d::Constant(1e9);
    return (n.dot(c) / qn) * q - c;
  }

  /// The LiDAR ray of q (from the sensor at the origin) meets the plane (c, n) within r_zone of c,
  /// and through an open hole of radius rh it would reach the bore's wall only deeper than `band`
  /// behind the plane, even `extra_angle_rad` more oblique than the plane says: a return there
  /// within the band is a surface inside the hole.
  static bool through_open_hole(const Eigen::Vector3d& q, const Eigen::Vector3d& c, const Eigen::Vector3d& n, double rh,
                                double r_zone, double band, double extra_angle_rad) {
    const double qn = q.norm();
    if (!(qn > 0.0)) return false;
    const Eigen::Vector3d g = q / qn;
    const double gn = g.dot(n);
    if (!(std::abs(gn) > 1e-6)) return false;
    const Eigen::Vector3d x = ray_on_plane(q, c, n);
    if (x.squaredNorm() >= r_zone * r_zone) return false;
    const Eigen::Vector3d w = g - gn * n;  // in-plane direction of the ray
    const double wn = w.norm();
    const double alpha = std::atan2(wn, std::abs(gn)) + std::max(0.0, extra_angle_rad);  // ray vs normal
    if (!(alpha < 1.5)) return false;
    if (!(wn > 1e-9)) return rh - x.norm() > band * std::tan(alpha);  // along the axis: the nearest wall
    const Eigen::Vector3d u = w / wn;
    const double b = x.dot(u);
    const double s = -b + std::sqrt(std::max(0.0, b * b - x.squaredNorm() + rh * rh));  // in-plane run to the wall
    return s > band * std::tan(alpha);  // the wall is met deeper than the band
  }

  PointView cloud_;
  const ProjectedPoints<Scalar>* projected_ = nullptr;
  PinholeCamera<double> camera_;
  Rigid3d T_cam_lidar_ = Rigid3d::Identity(), T_lidar_cam_ = Rigid3d::Identity();
  FlangeFaceEvidence evidence_;
  std::vector<std::uint32_t> disc_, near_, ring_id_;
  std::vector<std::pair<double, std::uint32_t>> keyed_;
  std::size_t rings_ = 0;
  double direction_sigma_ = 0;  ///< σ of the face normal's direction (rad)
  bool tilt_fixed_ = false;      ///< the tilt about the scanlines was fitted (else: the camera-facing plane)
  double face_a_ = 0, face_b_ = 0, face_c_ = 0;  ///< face: t = a + b·u + c·w in the camera ray's frame
  std::vector<Eigen::Vector3d> uwt_;             ///< disc points in that frame (u, w, t)
  std::vector<std::uint32_t> inlier_k_;
  Eigen::Vector3d face_point_ = Eigen::Vector3d::Zero(), face_normal_ = -Eigen::Vector3d::UnitX();
};

}  // namespace lidarloc
