#pragma once
/// @file
/// BeaconDetector — finds the two-stripe reflective beacon in one 3D LiDAR frame and computes the
/// sensor's 2D pose in the beacon frame (paper 000, §III-A segmentation, §III-B localization).
///
/// Pipeline: intensity filter → voxel grid (leaf 0.1·min(h, w)) → Euclidean clustering with
/// distance l = max(h, w) and an intensity-similarity condition → per-cluster planar RANSAC
/// (threshold 2–3× range accuracy) → centroid + covariance eigen-analysis (normal = smallest
/// eigenvector, flipped toward the sensor) → per-cluster shape tests → pair tests (eq. (10),
/// normal angle eq. (7), plane-offset difference eq. (9), plus a height test) → the
/// best-scoring pair → pose (eq. (11)–(19), or lidarloc's refined pose: see BeaconPoseMethod).
///
/// Frames: input points in the sensor frame (REP-103). Output pose: the sensor in the beacon
/// frame — origin at the beacon centre, x_b = face normal toward the viewer, z_b up,
/// y_b = z_b × x_b (the viewer's right).
///
/// Never reports a beacon that is not there: every test must pass, and the result says which
/// test rejected the best candidate pair when none does.
///
/// Heap: the detector owns every buffer; after a frame, frames with no more points, clusters and
/// stripe points allocate nothing (tests/beacon/test_detector_allocation.cpp proves it).
/// Thread safety: one detector per thread (two detectors on two cores process two streams).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lidarloc/beacon/detector_params.hpp"
#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/filters/intensity_filter.hpp"
#include "lidarloc/filters/voxel_grid.hpp"
#include "lidarloc/geometry/pca.hpp"
#include "lidarloc/geometry/plane_ransac.hpp"
#include "lidarloc/segmentation/euclidean_cluster.hpp"

namespace lidarloc {

enum class BeaconStatus {
  found = 0,
  invalid_params,        ///< see reason (names the field)
  empty_input,           ///< the cloud has no points
  missing_intensity,     ///< the cloud has no intensity field
  no_reflective_points,  ///< nothing at or above min_intensity (with finite coordinates)
  no_clusters,           ///< reflective points, but no cluster of min…max points
  no_stripe_clusters,    ///< clusters, but none passed the plane and shape tests
  no_pair,               ///< fewer than two stripe-like clusters
  pair_rejected,         ///< stripe-like clusters, but no pair passed every pair test
  pose_failed,           ///< a pair passed but the pose computation degenerated
};

inline const char* to_string(BeaconStatus s) {
  switch (s) {
    case BeaconStatus::found: return "found";
    case BeaconStatus::invalid_params: return "invalid_params";
    case BeaconStatus::empty_input: return "empty_input";
    case BeaconStatus::missing_intensity: return "missing_intensity";
    case BeaconStatus::no_reflective_points: return "no_reflective_points";
    case BeaconStatus::no_clusters: return "no_clusters";
    case BeaconStatus::no_stripe_clusters: return "no_stripe_clusters";
    case BeaconStatus::no_pair: return "no_pair";
    case BeaconStatus::pair_rejected: return "pair_rejected";
    case BeaconStatus::pose_failed: return "pose_failed";
  }
  return "unknown";
}

/// Why a cluster is or is not stripe-like (first failing test, in this order).
enum class StripeVerdict {
  stripe = 0,
  plane_failed,      ///< RANSAC found no plane (degenerate points)
  not_planar,        ///< the best plane holds fewer than min_inlier_ratio of the points
  not_vertical,      ///< the face is tilted more than max_face_tilt_rad from vertical
  lambda3_large,     ///< too much spread along the normal
  lambda1_small,     ///< too small in its long direction
  lambda1_large,     ///< too large in its long direction
  lambda2_small,     ///< too small in its short direction
  lambda2_large,     ///< too large in its short direction
  too_wide,          ///< wider across the face than a stripe
  too_tall,          ///< taller than a stripe
};

inline const char* to_string(StripeVerdict v) {
  switch (v) {
    case StripeVerdict::stripe: return "stripe";
    case StripeVerdict::plane_failed: return "plane_failed";
    case StripeVerdict::not_planar: return "not_planar";
    case StripeVerdict::not_vertical: return "not_vertical";
    case StripeVerdict::lambda3_large: return "lambda3_large";
    case StripeVerdict::lambda1_small: return "lambda1_small";
    case StripeVerdict::lambda1_large: return "lambda1_large";
    case StripeVerdict::lambda2_small: return "lambda2_small";
    case StripeVerdict::lambda2_large: return "lambda2_large";
    case StripeVerdict::too_wide: return "too_wide";
    case StripeVerdict::too_tall: return "too_tall";
  }
  return "unknown";
}

/// The pair tests, in the order they are applied.
enum class PairTest {
  none = 0,        ///< every test passed
  separation,      ///< eq. (10): |c_s − (s + w)| < t_s
  height,          ///< the centroids' z differ by less than max_height_difference·h
  normal_angle,    ///< eq. (7): arccos(n1·n2) < t_φ
  /// eq. (8)–(9): o_d = |d1 − d2| < t_od, with both distances d = n̄·c measured along the pair's
  /// mean normal n̄ — with each stripe's own (noisy) normal, as in the paper, d varies by
  /// range × normal error and the test rejects true pairs seen obliquely.
  plane_offset,
};

inline const char* to_string(PairTest t) {
  switch (t) {
    case PairTest::none: return "none";
    case PairTest::separation: return "separation";
    case PairTest::height: return "height";
    case PairTest::normal_angle: return "normal_angle";
    case PairTest::plane_offset: return "plane_offset";
  }
  return "unknown";
}

/// One reflective cluster and what the detector made of it (sensor frame).
struct BeaconCluster {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  ///< of the plane inliers
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();    ///< unit, toward the sensor
  Eigen::Vector3d eigenvalues = Eigen::Vector3d::Zero();  ///< λ1 ≥ λ2 ≥ λ3 (m²), 1/n covariance
  double plane_distance_m = 0.0;  ///< d = |n·c|, eq. (8)
  double width_m = 0.0;           ///< extent across the face, horizontally (voxel centroids)
  double height_m = 0.0;          ///< extent across the face, vertically
  float mean_intensity = 0.f;
  std::uint32_t voxel_count = 0;  ///< points after the voxel grid
  std::uint32_t inlier_count = 0; ///< voxels on the RANSAC plane
  StripeVerdict verdict = StripeVerdict::plane_failed;
  // Where its inlier voxel indices are kept (detector-internal storage).
  std::uint32_t inlier_begin = 0;
};

/// The pair evaluation that came closest (or the winner).
struct BeaconPairReport {
  int cluster_a = -1, cluster_b = -1;  ///< indices into BeaconDetector::clusters()
  PairTest failed_test = PairTest::none;
  double value = 0.0;  ///< the failing test's measured value (m or rad)
  double limit = 0.0;  ///< its limit
  int tests_failed = 0;
  double score = std::numeric_limits<double>::infinity();  ///< lower is better (sum of squared normalised deviations)
  double separation_m = 0.0;
  double normal_angle_rad = 0.0;
  double offset_difference_m = 0.0;
};

/// One identified stripe in the result (sensor frame).
struct StripeObservation {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  Eigen::Vector3d eigenvalues = Eigen::Vector3d::Zero();
  std::uint32_t voxel_count = 0;
  std::uint32_t inlier_count = 0;
  std::uint32_t raw_point_count = 0;  ///< raw returns used by the refined pose
  double width_m = 0.0, height_m = 0.0;
};

struct BeaconStageTimes {
  double filter_s = 0, voxel_s = 0, cluster_s = 0, planes_s = 0, pairs_s = 0, pose_s = 0, total_s = 0;
};

struct BeaconDetection {
  BeaconStatus status = BeaconStatus::empty_input;
  const char* reason = "no points";  ///< static text

  Pose2d pose;  ///< T_beacon_sensor: the sensor's x, y, yaw in the beacon frame
  /// Covariance of (x, y, yaw) propagated from the stripes' point scatter (m², m·rad, rad²).
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  StripeObservation left, right;  ///< the viewer's left (y_b < 0) and right stripes
  Eigen::Vector3d beacon_centre = Eigen::Vector3d::Zero();  ///< in the sensor frame
  Eigen::Vector3d beacon_normal = Eigen::Vector3d::Zero();  ///< x_b in the sensor frame
  double plane_rms_m = 0.0;  ///< refined pose: RMS distance of the stripes' raw points to the joint plane

  // Diagnostics: the work done.
  std::size_t input_points = 0;
  std::size_t reflective_points = 0;
  std::size_t voxels = 0;
  std::size_t clusters = 0;          ///< accepted by size
  std::size_t rejected_clusters = 0; ///< too small or too large
  std::size_t stripe_clusters = 0;
  std::size_t pairs_tested = 0;
  std::size_t pairs_passed = 0;
  BeaconPairReport pair;  ///< the winner, or the closest rejected pair
  BeaconStageTimes times; ///< filled when params.clock is set

  bool found() const { return status == BeaconStatus::found; }
};

class BeaconDetector {
 public:
  BeaconDetector() { set_params(BeaconDetectorParams{}); }
  explicit BeaconDetector(const BeaconDetectorParams& params) { set_params(params); }

  /// Sets the parameters; check params_status() (detect() also reports invalid parameters).
  void set_params(const BeaconDetectorParams& params) {
    params_ = params;
    params_status_ = params_.validate();
    if (!params_status_.ok()) return;
    VoxelGridParams vp;
    vp.leaf_size_m = params_.leaf();
    vp.keep_source_indices = true;
    voxel_.set_params(vp);
    EuclideanClusterParams cp;
    cp.cluster_tolerance_m = params_.link_distance();
    cp.min_cluster_size = params_.min_cluster_points;
    cp.max_cluster_size = params_.max_cluster_points;
    cp.max_intensity_diff = params_.max_intensity_diff;
    cluster_.set_params(cp);
    plane_params_ = PlaneRansacParams{};
    plane_params_.ransac.threshold = params_.plane_threshold();
    plane_params_.ransac.max_iterations = params_.ransac_max_iterations;
    plane_params_.ransac.confidence = 0.995;
  }
  const BeaconDetectorParams& params() const { return params_; }
  const Status& params_status() const { return params_status_; }

  /// Detects the beacon in one frame (sensor frame, needs an intensity field).
  BeaconDetection detect(const PointView& cloud) {
    BeaconDetection r;
    const double t0 = now();
    r.input_points = cloud.size();
    clusters_.clear();
    if (!params_status_.ok()) return fail(r, BeaconStatus::invalid_params, "invalid BeaconDetectorParams (see params_status())");
    if (cloud.empty()) return fail(r, BeaconStatus::empty_input, "the cloud has no points");
    if (!cloud.has_intensity()) return fail(r, BeaconStatus::missing_intensity, "the cloud has no intensity field");

    // 1) intensity threshold filter (non-finite points dropped), optional range limit.
    IntensityFilterParams fp;
    fp.min_intensity = params_.min_intensity;
    intensity_filter(cloud, fp, reflective_);
    if (params_.max_range_m > 0) limit_range(cloud);
    r.reflective_points = reflective_.size();
    const double t1 = now();
    r.times.filter_s = t1 - t0;
    if (reflective_.empty()) return finish(r, t0, BeaconStatus::no_reflective_points, "no returns at or above min_intensity");

    // 2) voxel grid.
    voxel_.downsample(cloud, IndexSpan(reflective_));
    const PointView voxels = voxel_.cloud().view();
    r.voxels = voxels.size();
    const double t2 = now();
    r.times.voxel_s = t2 - t1;

    // 3) Euclidean clustering with the intensity condition.
    const EuclideanClusterResult cr = cluster_.extract(voxels);
    r.clusters = cr.cluster_count;
    r.rejected_clusters = cr.rejected_small_count + cr.rejected_large_count;
    const double t3 = now();
    r.times.cluster_s = t3 - t2;
    if (!cr.ok() || cr.cluster_count == 0) return finish(r, t0, BeaconStatus::no_clusters, "no cluster of min..max points");

    // 4–5) per-cluster plane, PCA and shape tests.
    inliers_store_.clear();
    for (std::size_t k = 0; k < cluster_.clusters().size(); ++k) analyse_cluster(voxels, cluster_.clusters()[k]);
    for (const BeaconCluster& c : clusters_) r.stripe_clusters += c.verdict == StripeVerdict::stripe ? 1 : 0;
    const double t4 = now();
    r.times.planes_s = t4 - t3;
    if (r.stripe_clusters == 0) return finish(r, t0, BeaconStatus::no_stripe_clusters, "no cluster passed the plane and shape tests");
    if (r.stripe_clusters == 1) return finish(r, t0, BeaconStatus::no_pair, "only one stripe-like cluster");

    // 6) pair selection.
    select_pair(r);
    const double t5 = now();
    r.times.pairs_s = t5 - t4;
    if (r.pairs_passed == 0) return finish(r, t0, BeaconStatus::pair_rejected, "no cluster pair passed every pair test");

    // 7) pose.
    const bool ok = params_.pose_method == BeaconPoseMethod::paper ? paper_pose(r) : refined_pose(cloud, r);
    r.times.pose_s = now() - t5;
    if (!ok) return finish(r, t0, BeaconStatus::pose_failed, "the pose computation degenerated");
    return finish(r, t0, BeaconStatus::found, "");
  }

  /// Every reflective cluster of the last frame with its verdict (for diagnostics).
  const std::vector<BeaconCluster>& clusters() const { return clusters_; }
  /// The reflective points (indices into the last frame) that passed the intensity filter.
  const std::vector<std::uint32_t>& reflective_indices() const { return reflective_; }

 private:
  using Vec3 = Eigen::Vector3d;

  double now() const { return params_.clock ? params_.clock() : 0.0; }

  static BeaconDetection& fail(BeaconDetection& r, BeaconStatus s, const char* why) {
    r.status = s;
    r.reason = why;
    return r;
  }
  BeaconDetection finish(BeaconDetection& r, double t0, BeaconStatus s, const char* why) const {
    r.times.total_s = now() - t0;
    return fail(r, s, why);
  }

  void limit_range(const PointView& cloud) {
    const double r2 = params_.max_range_m * params_.max_range_m;
    std::size_t kept = 0;
    for (const std::uint32_t i : reflective_)
      if (cloud.point<double>(i).squaredNorm() <= r2) reflective_[kept++] = i;
    reflective_.resize(kept);
  }

  /// Horizontal and vertical unit axes in the face of a plane with normal n (sensor z is "up").
  static void face_axes(const Vec3& n, Vec3& horizontal, Vec3& vertical) {
    Vec3 h = Vec3::UnitZ().cross(n);
    if (h.squaredNorm() < 1e-12) h = Vec3::UnitY();  // a horizontal face: any axis will do
    horizontal = h.normalized();
    vertical = n.cross(horizontal).normalized();
  }

  void analyse_cluster(const PointView& voxels, IndexSpan members) {
    BeaconCluster c;
    c.voxel_count = static_cast<std::uint32_t>(members.size());
    Rng rng(params_.seed + clusters_.size());
    const PlaneRansacResult<double> pr = fit_plane_ransac<double>(voxels, members, plane_params_, rng, plane_ws_, inliers_);
    c.inlier_begin = static_cast<std::uint32_t>(inliers_store_.size());
    if (pr.status != RansacStatus::ok && pr.status != RansacStatus::too_few_inliers) {
      c.verdict = StripeVerdict::plane_failed;
      clusters_.push_back(c);
      return;
    }
    c.inlier_count = static_cast<std::uint32_t>(inliers_.size());
    inliers_store_.insert(inliers_store_.end(), inliers_.begin(), inliers_.end());
    const PcaResult<double> pca = compute_pca<double>(voxels, IndexSpan(inliers_));
    if (!pca.ok()) {
      c.verdict = StripeVerdict::plane_failed;
      clusters_.push_back(c);
      return;
    }
    c.centroid = pca.centroid;
    c.eigenvalues = pca.eigenvalues;
    c.normal = orient_toward<double>(pca.normal(), c.centroid, Vec3::Zero()).normalized();
    c.plane_distance_m = std::abs(c.normal.dot(c.centroid));  // eq. (8)
    Vec3 h_axis, v_axis;
    face_axes(c.normal, h_axis, v_axis);
    // The voxel centroids are the grid's own float cloud: read its arrays directly (a
    // PointView::point() per inlier is a type switch per coordinate).
    const PointCloud<float>& vc = voxel_.cloud();
    double hmin = 1e300, hmax = -1e300, vmin = 1e300, vmax = -1e300, isum = 0;
    for (const std::uint32_t i : inliers_) {
      const Vec3 p(double(vc.x[i]), double(vc.y[i]), double(vc.z[i]));
      const double u = h_axis.dot(p), v = v_axis.dot(p);
      hmin = std::min(hmin, u), hmax = std::max(hmax, u);
      vmin = std::min(vmin, v), vmax = std::max(vmax, v);
      isum += vc.intensity[i];
    }
    c.width_m = hmax - hmin;
    c.height_m = vmax - vmin;
    c.mean_intensity = float(isum / double(inliers_.size()));
    c.verdict = stripe_verdict(c, pr);
    clusters_.push_back(c);
  }

  StripeVerdict stripe_verdict(const BeaconCluster& c, const PlaneRansacResult<double>& pr) const {
    const auto& p = params_;
    if (double(c.inlier_count) < p.min_inlier_ratio * double(c.voxel_count) || c.inlier_count < 3 ||
        pr.status != RansacStatus::ok)
      return StripeVerdict::not_planar;
    // The beacon stands upright: its face normal is horizontal up to the sensor's tilt. A single
    // scanline on a curved reflector (a vest seen from afar) fits the scan cone, a near-horizontal
    // "plane", and fails here.
    if (std::abs(c.normal.z()) > std::sin(p.max_face_tilt_rad)) return StripeVerdict::not_vertical;
    const Vec3& l = c.eigenvalues;
    if (l[2] > p.lambda3_max()) return StripeVerdict::lambda3_large;
    if (l[0] < p.lambda1_min()) return StripeVerdict::lambda1_small;
    if (l[0] > p.lambda1_max()) return StripeVerdict::lambda1_large;
    if (l[1] < p.lambda2_min()) return StripeVerdict::lambda2_small;
    if (l[1] > p.lambda2_max()) return StripeVerdict::lambda2_large;
    // Extents are between voxel centroids; allow one point spacing (at this range) plus a leaf.
    const double spacing = c.centroid.norm() * p.azimuth_step_rad + p.leaf();
    const double excess = 1.0 + p.max_width_excess;
    if (c.width_m > p.geometry.stripe_width_m * excess + spacing) return StripeVerdict::too_wide;
    if (c.height_m > p.geometry.stripe_height_m * excess + spacing) return StripeVerdict::too_tall;
    return StripeVerdict::stripe;
  }

  /// Evaluates every pair of stripe-like clusters; keeps the best-scoring passing pair in r.pair,
  /// or the closest rejected one.
  void select_pair(BeaconDetection& r) const {
    const auto& p = params_;
    const double sw = p.separation();
    const double t_s = p.separation_tolerance * sw;
    const double t_od = p.offset_tolerance * sw;
    const double t_h = p.max_height_difference * p.geometry.stripe_height_m;
    const double t_phi = p.max_normal_angle_rad;
    BeaconPairReport best_pass, best_fail;
    best_fail.tests_failed = 1000;
    for (std::size_t a = 0; a < clusters_.size(); ++a) {
      if (clusters_[a].verdict != StripeVerdict::stripe) continue;
      for (std::size_t b = a + 1; b < clusters_.size(); ++b) {
        if (clusters_[b].verdict != StripeVerdict::stripe) continue;
        const BeaconCluster& A = clusters_[a];
        const BeaconCluster& B = clusters_[b];
        ++r.pairs_tested;
        BeaconPairReport e;
        e.cluster_a = int(a);
        e.cluster_b = int(b);
        const Vec3 cd = B.centroid - A.centroid;
        e.separation_m = cd.norm();                                                       // eq. (5)
        e.normal_angle_rad = std::acos(std::clamp(A.normal.dot(B.normal), -1.0, 1.0));    // eq. (7)
        const Vec3 nm = (A.normal + B.normal).normalized();
        e.offset_difference_m = std::abs(nm.dot(A.centroid) - nm.dot(B.centroid));       // eq. (8)-(9)
        const double height = std::abs(cd.z());
        const double sep_err = std::abs(e.separation_m - sw);
        struct Check { PairTest test; double value, limit; };
        const Check checks[] = {{PairTest::separation, sep_err, t_s},  // eq. (10)
                                {PairTest::height, height, t_h},
                                {PairTest::normal_angle, e.normal_angle_rad, t_phi},
                                {PairTest::plane_offset, e.offset_difference_m, t_od}};
        e.score = 0;
        for (const Check& k : checks) {
          e.score += (k.value / k.limit) * (k.value / k.limit);
          if (!(k.value < k.limit)) {
            if (e.tests_failed++ == 0) {
              e.failed_test = k.test;
              e.value = k.value;
              e.limit = k.limit;
            }
          }
        }
        if (e.tests_failed == 0) {
          ++r.pairs_passed;
          if (e.score < best_pass.score) best_pass = e;
        } else if (e.tests_failed < best_fail.tests_failed ||
                   (e.tests_failed == best_fail.tests_failed && e.score < best_fail.score)) {
          best_fail = e;
        }
      }
    }
    r.pair = r.pairs_passed > 0 ? best_pass : best_fail;
  }

  void fill_stripes(BeaconDetection& r, int left, int right) const {
    auto fill = [](StripeObservation& o, const BeaconCluster& c) {
      o.centroid = c.centroid;
      o.normal = c.normal;
      o.eigenvalues = c.eigenvalues;
      o.voxel_count = c.voxel_count;
      o.inlier_count = c.inlier_count;
      o.width_m = c.width_m;
      o.height_m = c.height_m;
    };
    fill(r.left, clusters_[std::size_t(left)]);
    fill(r.right, clusters_[std::size_t(right)]);
  }

  /// Orders the pair as (left, right) by eq. (12)–(14): c_1 is left when θ_1 − θ_b > 0.
  void order_pair(const BeaconDetection& r, int& left, int& right) const {
    const Vec3& c1 = clusters_[std::size_t(r.pair.cluster_a)].centroid;
    const Vec3& c2 = clusters_[std::size_t(r.pair.cluster_b)].centroid;
    const Vec3 cb = 0.5 * (c1 + c2);                                   // eq. (11)
    const double theta_b = std::atan2(cb.y(), cb.x());                 // eq. (12)
    const double theta_1 = std::atan2(c1.y(), c1.x());                 // eq. (13)
    const bool first_is_left = angle_diff(theta_1, theta_b) > 0;
    left = first_is_left ? r.pair.cluster_a : r.pair.cluster_b;
    right = first_is_left ? r.pair.cluster_b : r.pair.cluster_a;
  }

  /// The paper's eq. (11)–(19).
  bool paper_pose(BeaconDetection& r) const {
    int li, ri;
    order_pair(r, li, ri);
    fill_stripes(r, li, ri);
    const BeaconCluster& L = clusters_[std::size_t(li)];
    const BeaconCluster& R = clusters_[std::size_t(ri)];
    const Vec3 cb = 0.5 * (L.centroid + R.centroid);  // eq. (11)
    const Vec3 cd = R.centroid - L.centroid;          // eq. (15)
    Vec3 nb = L.normal + R.normal;                    // eq. (16)
    if (nb.norm() < 1e-9 || cd.norm() < 1e-9) return false;
    nb.normalize();
    const double x = -nb.dot(cb);                                   // eq. (17)
    const double y = -cd.dot(cb) / cd.norm();                       // eq. (18)
    const double yaw = pi_v<double> / 2 - std::atan2(cd.y(), cd.x());       // eq. (19)
    r.pose = Pose2d(x, y, yaw);
    r.beacon_centre = cb;
    r.beacon_normal = nb;
    // Uncertainty: each stripe normal from its own scatter; the centroids' standard errors.
    const double var_a = 0.5 * (normal_angle_variance(L) + normal_angle_variance(R));
    const double var_d = 0.25 * (L.eigenvalues[2] / L.inlier_count + R.eigenvalues[2] / R.inlier_count);
    const double var_u = 0.25 * (L.eigenvalues[1] / L.inlier_count + R.eigenvalues[1] / R.inlier_count);
    Vec3 yb, zb;
    face_axes(nb, yb, zb);
    r.covariance = propagate(nb, yb, cb, var_a, var_d, var_u);
    return r.pose.is_finite();
  }

  static double normal_angle_variance(const BeaconCluster& c) {
    // Plane-fit normal tilt about the vertical: σ² ≈ λ3 / (n·λ_horizontal); the horizontal spread of
    // a stripe is its smaller in-plane eigenvalue (the stripe is taller than wide).
    const double spread = std::max(c.eigenvalues[1], 1e-12);
    return c.eigenvalues[2] / (double(std::max<std::uint32_t>(c.inlier_count, 1)) * spread);
  }

  /// Covariance of (x, y, yaw) from the variances of the frame's rotation about z (var_a, rad²),
  /// the plane's offset along the normal (var_d, m²) and the centre along the face (var_u, m²),
  /// by central differences of the pose as a function of those three perturbations.
  static Eigen::Matrix3d propagate(const Vec3& n, const Vec3& y_axis, const Vec3& centre, double var_a,
                                   double var_d, double var_u) {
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

  /// Collects the raw returns of a stripe: the frame points of its inlier voxels that lie within
  /// the RANSAC threshold of its plane. Appends to raw_.
  void gather_raw(const PointView& cloud, const BeaconCluster& c, std::size_t& count) {
    count = 0;
    const double thr = params_.plane_threshold();
    const double d = -c.normal.dot(c.centroid);
    // One dispatch on the stored coordinate type per stripe, not a type switch per point.
    visit_xyz(cloud, [&](const auto& acc) {
      for (std::uint32_t k = 0; k < c.inlier_count; ++k) {
        const std::uint32_t voxel = inliers_store_[c.inlier_begin + k];
        for (const std::uint32_t i : voxel_.source_indices(voxel)) {
          const Vec3 p = acc.template operator[]<double>(i);
          if (std::abs(c.normal.dot(p) + d) > thr) continue;
          raw_.push_back(p);
          raw_index_.push_back(i);
          ++count;
        }
      }
    });
  }

  /// The rings of raw_[begin, end) (their view indices in raw_index_), −1 without a ring field.
  void gather_rings(const PointView& cloud, std::size_t begin, std::size_t end) {
    raw_ring_.resize(end);
    if (!cloud.has_ring()) {
      for (std::size_t k = begin; k < end; ++k) raw_ring_[k] = -1;
      return;
    }
    visit_field(cloud.ring, [&](const auto& f) {
      for (std::size_t k = begin; k < end; ++k)
        raw_ring_[k] = static_cast<std::int32_t>(static_cast<std::uint32_t>(f[raw_index_[k]]));
    });
  }

  /// Mean over rings of each ring's extreme face coordinates (all points when there is no ring).
  void ring_extremes(std::size_t begin, std::size_t end, const Vec3& axis, double& lo, double& hi) {
    ring_lo_.clear();
    for (std::size_t k = begin; k < end; ++k) {
      const double u = axis.dot(raw_[k]);
      const std::int32_t ring = raw_ring_[k];
      // Rings 0…255 (every sensor lidarloc knows) find their entry through a slot table; a
      // linear search per return was a loop exit the predictor missed on every point.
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
    // Rings with a single return say little about the edges; use them only if nothing else.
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

  /// lidarloc's refined pose: joint plane of both stripes' raw returns, orthonormal beacon frame,
  /// beacon centre along the face from the stripes' edges.
  bool refined_pose(const PointView& cloud, BeaconDetection& r) {
    int li, ri;
    order_pair(r, li, ri);
    fill_stripes(r, li, ri);
    const BeaconCluster& L = clusters_[std::size_t(li)];
    const BeaconCluster& R = clusters_[std::size_t(ri)];
    raw_.clear();
    raw_index_.clear();
    std::size_t nl = 0, nr = 0;
    gather_raw(cloud, L, nl);
    gather_raw(cloud, R, nr);
    gather_rings(cloud, 0, nl + nr);
    r.left.raw_point_count = static_cast<std::uint32_t>(nl);
    r.right.raw_point_count = static_cast<std::uint32_t>(nr);
    if (nl < 3 || nr < 3) return paper_pose(r);

    // Joint plane: each stripe weighted equally (an occluded stripe must not lose its say).
    MomentAccumulator3<double> acc_l, acc_r;
    for (std::size_t k = 0; k < nl; ++k) acc_l.add(raw_[k]);
    for (std::size_t k = nl; k < nl + nr; ++k) acc_r.add(raw_[k]);
    const Vec3 ml = acc_l.mean(), mr = acc_r.mean();
    const Vec3 centroid = 0.5 * (ml + mr);
    Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
    for (std::size_t k = 0; k < nl + nr; ++k) {
      const Vec3 q = raw_[k] - centroid;
      scatter += (k < nl ? 1.0 / double(nl) : 1.0 / double(nr)) * (q * q.transpose());
    }
    scatter *= 0.5;
    const SymmetricEigen3<double> eig = symmetric_eigen3(scatter, Eigen3Method::jacobi);
    Vec3 n = orient_toward<double>(eig.vectors.col(2), centroid, Vec3::Zero()).normalized();
    if (!n.allFinite()) return paper_pose(r);

    // Beacon frame in the sensor frame: x_b = n, z_b = sensor z made orthogonal to n, y_b = z_b × x_b.
    Vec3 zb = Vec3::UnitZ() - Vec3::UnitZ().dot(n) * n;
    if (zb.norm() < 1e-6) return paper_pose(r);
    zb.normalize();
    const Vec3 yb = zb.cross(n);

    // Centre along the face from the four stripe edges. Each ring's outermost return lies on
    // average half a point spacing inside the true edge; correct for it.
    double l_lo, l_hi, r_lo, r_hi;
    ring_extremes(0, nl, yb, l_lo, l_hi);
    ring_extremes(nl, nl + nr, yb, r_lo, r_hi);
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
    r.beacon_centre = centre;
    r.beacon_normal = n;
    r.pose = Pose2d(-n.dot(centre), -yb.dot(centre), std::atan2(yb.x(), n.x()));

    // Uncertainty from the point scatter: normal tilt about z from the residual variance over the
    // horizontal spread; plane offset from the residual variance; centre from the edge spacing.
    const double n_total = double(nl + nr);
    const double lambda3 = std::max(eig.values[2], 0.0);
    double spread_u = 0;
    for (std::size_t k = 0; k < nl + nr; ++k) {
      const double u = yb.dot(raw_[k] - centroid);
      spread_u += u * u;
    }
    spread_u = std::max(spread_u / n_total, 1e-12);
    const double var_a = lambda3 / (n_total * spread_u);
    const double var_d = lambda3 / n_total;
    const double var_u = ((hl * hl + hr * hr) / 3.0 + lambda3) / 4.0;  // edge quantisation of 2 edges
    r.covariance = propagate(n, yb, centre, var_a, var_d, var_u);
    r.plane_rms_m = std::sqrt(lambda3);
    return r.pose.is_finite();
  }

  struct RingExtent {
    std::int32_t ring;
    double lo, hi;
    int n;
  };

  BeaconDetectorParams params_;
  Status params_status_;
  PlaneRansacParams plane_params_;
  VoxelGrid<float> voxel_;
  EuclideanCluster<float> cluster_;
  PlaneRansacWorkspace<double> plane_ws_;
  std::vector<std::uint32_t> reflective_;
  std::vector<std::uint32_t> inliers_;
  std::vector<std::uint32_t> inliers_store_;
  std::vector<BeaconCluster> clusters_;
  std::vector<Vec3> raw_;
  std::vector<std::uint32_t> raw_index_;  // view index of raw_[k]
  std::vector<std::int32_t> raw_ring_;
  std::vector<RingExtent> ring_lo_;
  static constexpr std::size_t kRingSlots = 256;
  std::array<std::int16_t, kRingSlots> ring_slot_ = filled_slots();  // ring → index in ring_lo_, −1: none

  static std::array<std::int16_t, kRingSlots> filled_slots() {
    std::array<std::int16_t, kRingSlots> a{};
    a.fill(-1);
    return a;
  }
};

}  // namespace lidarloc
