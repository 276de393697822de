#pragma once
/// @file
/// The sensor's 2D pose in the beacon frame from the two identified stripes (Reflective Fiducials,
/// §III-B): the paper's closed form (eq. 11–19) and lidarloc's refined pose, each with the
/// covariance of (x, y, yaw) propagated from the stripes' point scatter.
///
/// Frames: the stripes are measured in the sensor frame (REP-103). The beacon frame has its
/// origin at the beacon centre, x_b = the face normal toward the viewer, z_b up, y_b = z_b × x_b
/// (the viewer's right). The pose is T_beacon_sensor: x = −n·c, y = −y_b·c, yaw = atan2(y_b,x, n_x)
/// for the centre c and the frame (n, y_b). Units: metres, radians; covariances m², m·rad, rad².
///
/// Paper pose (eq. 11–19), from the two stripes' centroids c_l, c_r and plane normals n_l, n_r:
///   c_b = (c_l + c_r)/2 (11), c_d = c_r − c_l (15), n_b = (n_l + n_r)/|n_l + n_r| (16),
///   x = −n_b·c_b (17), y = −c_d·c_b/|c_d| (18), yaw = π/2 − atan2(c_d,y, c_d,x) (19).
/// Refined pose: one plane fitted to both stripes' raw returns (each stripe weighted equally: a
/// 0.8 m lever arm instead of each stripe's 0.17 m width, so a far better normal), an orthonormal
/// beacon frame from it (z_b = the sensor's z made orthogonal to the normal), and the centre along
/// the face from the four stripe edges (the median of the four edge-implied centres; each ring's
/// outermost return lies on average half a point spacing inside the true edge, which is added
/// back), robust to a partly occluded stripe. It needs ≥ 3 raw returns per stripe and a
/// non-horizontal face; otherwise it answers too_few_points or degenerate and the caller decides
/// (BeaconDetector then answers with the paper's pose and says so in the detection).
///
/// Heap: RefinedBeaconPose keeps one buffer of per-ring extents (grows to the rings seen, then no
/// allocation); the paper pose is a pure function. Thread safety: one RefinedBeaconPose per
/// thread; the free functions are pure.
/// Reference (Reflective Fiducials): "Reflective Fiducials for Localization With 3D Light Detection
///   and Ranging Scanners".

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lidarloc/beacon/design.hpp"
#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/enum.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/geometry/pca.hpp"
#include "lidarloc/geometry/plane.hpp"
#include "lidarloc/geometry/symmetric_eigen.hpp"

namespace lidarloc {

/// How the pose is computed from the identified stripe pair: paper — eq. (11)–(19); refined —
/// the joint plane and the stripes' edges (the default; see the file comment).
#define LIDARLOC_BEACON_POSE_METHOD(X) X(paper) X(refined)
LIDARLOC_ENUM(BeaconPoseMethod, std::uint8_t, LIDARLOC_BEACON_POSE_METHOD)

#define LIDARLOC_BEACON_POSE_STATUS(X)                                                        \
  X(ok)                                                                                       \
  X(invalid_params) /* the RefinedBeaconPoseParams are invalid (the reason names the field) */ \
  X(too_few_points) /* a stripe has fewer than 3 raw returns */                              \
  X(degenerate)     /* the stripes do not define a frame (coincident, no normal, flat face) */ \
  X(not_finite)     /* the pose came out NaN/inf */
LIDARLOC_ENUM(BeaconPoseStatus, std::uint8_t, LIDARLOC_BEACON_POSE_STATUS)

/// One stripe as the pose needs it: its plane fit (sensor frame).
struct StripePlane {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();       ///< unit, toward the sensor
  Eigen::Vector3d eigenvalues = Eigen::Vector3d::Zero();  ///< λ1 ≥ λ2 ≥ λ3 (m²), 1/n covariance
  std::uint32_t inlier_count = 0;                          ///< points in the fit
};

/// One stripe's raw returns (sensor frame) and their rings (−1: no ring field).
struct StripePoints {
  Span<const Eigen::Vector3d> points;
  Span<const std::int32_t> rings;  ///< same size as points
};

struct BeaconPoseResult {
  BeaconPoseStatus status = BeaconPoseStatus::degenerate;
  const char* reason = "no pose computed";  ///< static text; "" when ok
  Pose2d pose;                              ///< T_beacon_sensor
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  ///< of (x, y, yaw)
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();      ///< beacon centre, sensor frame
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();      ///< x_b in the sensor frame
  double plane_rms_m = 0.0;  ///< refined: RMS distance of the raw returns to the joint plane
  BeaconPoseMethod method = BeaconPoseMethod::paper;

  bool ok() const { return status == BeaconPoseStatus::ok; }
};

/// Eq. (12)–(14): true when stripe a is the viewer's left one (θ_a − θ_b > 0, θ the bearing of
/// the centroid and θ_b that of the pair's midpoint).
inline bool first_stripe_is_left(const Eigen::Vector3d& centroid_a, const Eigen::Vector3d& centroid_b) {
  const Eigen::Vector3d cb = 0.5 * (centroid_a + centroid_b);          // eq. (11)
  const double theta_b = std::atan2(cb.y(), cb.x());                   // eq. (12)
  const double theta_a = std::atan2(centroid_a.y(), centroid_a.x());   // eq. (13)
  return angle_diff(theta_a, theta_b) > 0;
}

/// Horizontal and vertical unit axes in the face of a plane with normal n (the sensor's z is up).
inline void beacon_face_axes(const Eigen::Vector3d& n, Eigen::Vector3d& horizontal, Eigen::Vector3d& vertical) {
  Eigen::Vector3d h = Eigen::Vector3d::UnitZ().cross(n);
  if (h.squaredNorm() < 1e-12) h = Eigen::Vector3d::UnitY();  // a horizontal face: any axis will do
  horizontal = h.normalized();
  vertical = n.cross(horizontal).normalized();
}

namespace detail {
/// Covariance of (x, y, yaw) from the variances of the frame's rotation about z (var_a, rad²),
/// the plane's offset along the normal (var_d, m²) and the centre along the face (var_u, m²), by
/// central differences of the pose as a function of those three perturbations.
inline Eigen::Matrix3d beacon_pose_covariance(const Eigen::Vector3d& n, const Eigen::Vector3d& y_axis,
                                              const Eigen::Vector3d& centre, double var_a, double var_d, double var_u) {
  using Vec3 = Eigen::Vector3d;
  auto pose_of = [&](double da, double dd, double du) {
    const Eigen::Matrix3d rot = Eigen::AngleAxisd(da, Vec3::UnitZ()).toRotationMatrix();
    const Vec3 n2 = rot * n, y2 = rot * y_axis;
    const Vec3 c2 = centre + dd * n2 + du * y2;
    return Eigen::Vector3d(-n2.dot(c2), -y2.dot(c2), std::atan2(y2.x(), n2.x()));
  };
  const double eps = 1e-6;
  Eigen::Matrix3d J;
  for (int k = 0; k < 3; ++k) {
    const double d[3] = {k == 0 ? eps : 0, k == 1 ? eps : 0, k == 2 ? eps : 0};
    Eigen::Vector3d diff = pose_of(d[0], d[1], d[2]) - pose_of(-d[0], -d[1], -d[2]);
    diff[2] = wrap_angle(diff[2]);
    J.col(k) = diff / (2 * eps);
  }
  const Eigen::Vector3d var(var_a, var_d, var_u);
  return J * var.asDiagonal() * J.transpose();
}

inline BeaconPoseResult& pose_failure(BeaconPoseResult& r, BeaconPoseStatus s, const char* why) {
  r.status = s;
  r.reason = why;
  return r;
}

/// Variance of a stripe normal's tilt about the vertical: σ² ≈ λ3 / (n·λ_horizontal), the
/// horizontal spread being the smaller in-plane eigenvalue (a stripe is taller than wide).
inline double stripe_normal_variance(const StripePlane& s) {
  const double spread = std::max(s.eigenvalues[1], 1e-12);
  return s.eigenvalues[2] / (double(std::max<std::uint32_t>(s.inlier_count, 1)) * spread);
}
}  // namespace detail

/// The paper's pose, eq. (11)–(19), from the viewer's left and right stripes. Uncertainty: each
/// stripe normal from its own scatter, the centroids' standard errors.
inline BeaconPoseResult paper_beacon_pose(const StripePlane& left, const StripePlane& right) {
  using Vec3 = Eigen::Vector3d;
  BeaconPoseResult r;
  r.method = BeaconPoseMethod::paper;
  const Vec3 cb = 0.5 * (left.centroid + right.centroid);  // eq. (11)
  const Vec3 cd = right.centroid - left.centroid;          // eq. (15)
  Vec3 nb = left.normal + right.normal;                    // eq. (16)
  if (nb.norm() < 1e-9 || cd.norm() < 1e-9)
    return detail::pose_failure(r, BeaconPoseStatus::degenerate, "the stripes coincide or face opposite ways");
  nb.normalize();
  const double x = -nb.dot(cb);                                    // eq. (17)
  const double y = -cd.dot(cb) / cd.norm();                        // eq. (18)
  const double yaw = pi_v<double> / 2 - std::atan2(cd.y(), cd.x());  // eq. (19)
  r.pose = Pose2d(x, y, yaw);
  r.centre = cb;
  r.normal = nb;
  const double var_a = 0.5 * (detail::stripe_normal_variance(left) + detail::stripe_normal_variance(right));
  const double var_d = 0.25 * (left.eigenvalues[2] / left.inlier_count + right.eigenvalues[2] / right.inlier_count);
  const double var_u = 0.25 * (left.eigenvalues[1] / left.inlier_count + right.eigenvalues[1] / right.inlier_count);
  Vec3 yb, zb;
  beacon_face_axes(nb, yb, zb);
  r.covariance = detail::beacon_pose_covariance(nb, yb, cb, var_a, var_d, var_u);
  if (!r.pose.is_finite()) return detail::pose_failure(r, BeaconPoseStatus::not_finite, "the paper's pose is not finite");
  return detail::pose_failure(r, BeaconPoseStatus::ok, "");
}

struct RefinedBeaconPoseParams {
  BeaconGeometry geometry = default_beacon_geometry();  ///< s and w place the centre between the edges
  /// rad, the sensor's azimuth step (VLP-16 at 10 Hz: 0.2°): each ring's outermost return lies on
  /// average half a point spacing (range · step / cos incidence) inside the stripe's edge.
  double azimuth_step_rad = deg_to_rad(0.2);

  /// nullptr when every field is valid, else static text naming the first bad field.
  const char* invalid_reason() const {
    if (const char* why = geometry.invalid_reason()) return why;
    if (!std::isfinite(azimuth_step_rad) || azimuth_step_rad < 0 || azimuth_step_rad > 0.2)
      return "RefinedBeaconPoseParams.azimuth_step_rad must be in [0, 0.2] rad";
    return nullptr;
  }
};

/// lidarloc's refined pose (see the file comment).
class RefinedBeaconPose {
 public:
  explicit RefinedBeaconPose(const RefinedBeaconPoseParams& params = {}) { set_params(params); }
  /// Replaces and re-validates the parameters.
  void set_params(const RefinedBeaconPoseParams& params) {
    params_ = params;
    invalid_ = params_.invalid_reason();
  }
  const RefinedBeaconPoseParams& params() const { return params_; }

  /// The pose from the raw returns of the viewer's left and right stripes (sensor frame).
  BeaconPoseResult locate(const StripePoints& left, const StripePoints& right) {
    using Vec3 = Eigen::Vector3d;
    BeaconPoseResult r;
    r.method = BeaconPoseMethod::refined;
    if (invalid_) return detail::pose_failure(r, BeaconPoseStatus::invalid_params, invalid_);
    const std::size_t nl = left.points.size(), nr = right.points.size();
    if (nl < 3 || nr < 3) return detail::pose_failure(r, BeaconPoseStatus::too_few_points, "a stripe has fewer than 3 raw returns");

    // Joint plane: each stripe weighted equally (an occluded stripe must not lose its say).
    MomentAccumulator3<double> acc_l, acc_r;
    for (const Vec3& p : left.points) acc_l.add(p);
    for (const Vec3& p : right.points) acc_r.add(p);
    const Vec3 ml = acc_l.mean(), mr = acc_r.mean();
    const Vec3 centroid = 0.5 * (ml + mr);
    Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
    const auto add_scatter = [&](Span<const Vec3> pts, double w) {
      for (const Vec3& p : pts) {
        const Vec3 q = p - centroid;
        scatter += w * (q * q.transpose());
      }
    };
    add_scatter(left.points, 1.0 / double(nl));
    add_scatter(right.points, 1.0 / double(nr));
    scatter *= 0.5;
    const SymmetricEigen3<double> eig = symmetric_eigen3(scatter, Eigen3Method::jacobi);
    const Vec3 n = orient_toward<double>(eig.vectors.col(2), centroid, Vec3::Zero()).normalized();
    if (!n.allFinite()) return detail::pose_failure(r, BeaconPoseStatus::degenerate, "the joint plane has no finite normal");

    // Beacon frame in the sensor frame: x_b = n, z_b = sensor z made orthogonal to n, y_b = z_b × x_b.
    Vec3 zb = Vec3::UnitZ() - Vec3::UnitZ().dot(n) * n;
    if (zb.norm() < 1e-6) return detail::pose_failure(r, BeaconPoseStatus::degenerate, "the joint plane is horizontal");
    zb.normalize();
    const Vec3 yb = zb.cross(n);

    // Centre along the face from the four stripe edges, each moved out by half a point spacing.
    double l_lo, l_hi, r_lo, r_hi;
    ring_extremes(left, yb, l_lo, l_hi);
    ring_extremes(right, yb, r_lo, r_hi);
    auto half_spacing = [&](const Vec3& m) {
      const double range = m.norm();
      const double cos_inc = std::max(0.25, std::abs(n.dot(m)) / std::max(range, 1e-9));
      return 0.5 * range * params_.azimuth_step_rad / cos_inc;
    };
    const double hl = half_spacing(ml), hr = half_spacing(mr);
    const double s = params_.geometry.gap_m, w = params_.geometry.stripe_width_m;
    std::array<double, 4> centres = {(l_lo - hl) + 0.5 * s + w, (l_hi + hl) + 0.5 * s, (r_lo - hr) - 0.5 * s,
                                     (r_hi + hr) - 0.5 * s - w};
    std::sort(centres.begin(), centres.end());
    const double u_centre = 0.5 * (centres[1] + centres[2]);

    // Beacon centre: on the joint plane, at u_centre along the face, at the stripes' mean height.
    const Vec3 centre = centroid + (u_centre - yb.dot(centroid)) * yb;
    r.centre = centre;
    r.normal = n;
    r.pose = Pose2d(-n.dot(centre), -yb.dot(centre), std::atan2(yb.x(), n.x()));

    // Uncertainty from the point scatter: normal tilt about z from the residual variance over the
    // horizontal spread; plane offset from the residual variance; centre from the edge spacing.
    const double n_total = double(nl + nr);
    const double lambda3 = std::max(eig.values[2], 0.0);
    double spread_u = 0;
    for (const StripePoints* sp : {&left, &right})
      for (const Vec3& p : sp->points) {
        const double u = yb.dot(p - centroid);
        spread_u += u * u;
      }
    spread_u = std::max(spread_u / n_total, 1e-12);
    const double var_a = lambda3 / (n_total * spread_u);
    const double var_d = lambda3 / n_total;
    const double var_u = ((hl * hl + hr * hr) / 3.0 + lambda3) / 4.0;  // edge quantisation of 2 edges
    r.covariance = detail::beacon_pose_covariance(n, yb, centre, var_a, var_d, var_u);
    r.plane_rms_m = std::sqrt(lambda3);
    if (!r.pose.is_finite()) return detail::pose_failure(r, BeaconPoseStatus::not_finite, "the refined pose is not finite");
    return detail::pose_failure(r, BeaconPoseStatus::ok, "");
  }

 private:
  struct RingExtent {
    std::int32_t ring;
    double lo, hi;
    int n;
  };

  /// Mean over rings of each ring's extreme face coordinates along `axis` (all points when there
  /// is no ring). Rings with a single return say little about the edges: used only if nothing else.
  void ring_extremes(const StripePoints& sp, const Eigen::Vector3d& axis, double& lo, double& hi) {
    ring_lo_.clear();
    for (std::size_t k = 0; k < sp.points.size(); ++k) {
      const double u = axis.dot(sp.points[k]);
      const std::int32_t ring = sp.rings[k];
      // Rings 0…255 (every sensor lidarloc knows) find their entry through a slot table, not a
      // linear search per return.
      const bool small = ring >= 0 && ring < std::int32_t(kRingSlots);
      RingExtent* e = nullptr;
      if (small) {
        if (ring_slot_[std::size_t(ring)] >= 0) e = &ring_lo_[std::size_t(ring_slot_[std::size_t(ring)])];
      } else {
        auto it = std::find_if(ring_lo_.begin(), ring_lo_.end(), [&](const RingExtent& x) { return x.ring == ring; });
        if (it != ring_lo_.end()) e = &*it;
      }
      if (e == nullptr) {
        if (small) ring_slot_[std::size_t(ring)] = static_cast<std::int16_t>(ring_lo_.size());
        ring_lo_.push_back({ring, u, u, 1});
      } else {
        e->lo = std::min(e->lo, u);
        e->hi = std::max(e->hi, u);
        ++e->n;
      }
    }
    for (const RingExtent& x : ring_lo_)
      if (x.ring >= 0 && x.ring < std::int32_t(kRingSlots)) ring_slot_[std::size_t(x.ring)] = -1;
    double slo = 0, shi = 0;
    int used = 0;
    for (int pass = 0; pass < 2 && used == 0; ++pass)
      for (const RingExtent& e : ring_lo_)
        if (e.n >= 2 || pass == 1) {
          slo += e.lo;
          shi += e.hi;
          ++used;
        }
    lo = used ? slo / used : 0.0;
    hi = used ? shi / used : 0.0;
  }

  static constexpr std::size_t kRingSlots = 256;
  static std::array<std::int16_t, kRingSlots> filled_slots() {
    std::array<std::int16_t, kRingSlots> a{};
    a.fill(-1);
    return a;
  }

  RefinedBeaconPoseParams params_;
  const char* invalid_ = nullptr;  // params_.invalid_reason()
  std::vector<RingExtent> ring_lo_;
  std::array<std::int16_t, kRingSlots> ring_slot_ = filled_slots();  // ring → index in ring_lo_, −1: none
};

}  // namespace lidarloc
