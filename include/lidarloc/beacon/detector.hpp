#pragma once
/// @file
/// BeaconDetector — finds the two-stripe reflective beacon in one 3D LiDAR frame and computes the
/// sensor's 2D pose in the beacon frame (Reflective Fiducials, §III-A segmentation, §III-B
/// localization).
///
/// Pipeline: intensity filter → voxel grid (leaf 0.1·min(h, w)) → Euclidean clustering with
/// distance l = max(h, w) and an intensity-similarity condition → per-cluster planar RANSAC
/// (threshold 2–3× range accuracy) → centroid + covariance eigen-analysis (normal = smallest
/// eigenvector, flipped toward the sensor) → per-cluster shape tests → pair tests (eq. (10),
/// normal angle eq. (7), plane-offset difference eq. (9), plus a height test) → the
/// best-scoring pair → pose (beacon/pose.hpp: eq. (11)–(19), or lidarloc's refined pose; the
/// detection's pose_method_used says which one answered).
///
/// Protocol: parameters at construction (BeaconDetectorParams, validated once); `detect(view)`
/// returns a BeaconDetection by value (status, static reason, pose, covariance, counts); the
/// per-cluster diagnostics are `clusters()` and the reflective indices `reflective_indices()`,
/// valid until the next detect().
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
/// Reference (Reflective Fiducials): "Reflective Fiducials for Localization With 3D Light Detection
///   and Ranging Scanners".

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
#include "lidarloc/beacon/pose.hpp"
#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/core/span.hpp"
#include "lidarloc/filters/intensity_filter.hpp"
#include "lidarloc/filters/range_filter.hpp"
#include "lidarloc/filters/voxel_grid.hpp"
#include "lidarloc/geometry/pca.hpp"
#include "lidarloc/geometry/plane_ransac.hpp"
#include "lidarloc/segmentation/euclidean_cluster.hpp"

namespace lidarloc {

#define LIDARLOC_BEACON_STATUS(X)                                                              \
  X(ok)                                                                                       \
  X(invalid_params)       /* see reason (names the field) */                                 \
  X(empty_input)          /* the cloud has no points */                                       \
  X(missing_intensity)    /* the cloud has no intensity field */                              \
  X(no_reflective_points) /* nothing at or above min_intensity (with finite coordinates) */  \
  X(no_clusters)          /* reflective points, but no cluster of min…max points */          \
  X(no_stripe_clusters)   /* clusters, but none passed the plane and shape tests */          \
  X(no_pair)              /* fewer than two stripe-like clusters */                           \
  X(pair_rejected)        /* stripe-like clusters, but no pair passed every pair test */     \
  X(pose_failed)          /* a pair passed but the pose computation degenerated */
LIDARLOC_ENUM(BeaconStatus, std::uint8_t, LIDARLOC_BEACON_STATUS)

/// Why a cluster is or is not stripe-like (first failing test, in this order).
#define LIDARLOC_STRIPE_VERDICT(X)                                                             \
  X(stripe)                                                                                   \
  X(plane_failed)  /* RANSAC found no plane (degenerate points) */                          \
  X(not_planar)    /* the best plane holds fewer than min_inlier_ratio of the points */      \
  X(not_vertical)  /* the face is tilted more than max_face_tilt_rad from vertical */        \
  X(lambda3_large) /* too much spread along the normal */                                     \
  X(lambda1_small) /* too small in its long direction */                                      \
  X(lambda1_large) /* too large in its long direction */                                      \
  X(lambda2_small) /* too small in its short direction */                                     \
  X(lambda2_large) /* too large in its short direction */                                     \
  X(too_wide)      /* wider across the face than a stripe */                                  \
  X(too_tall)      /* taller than a stripe */
LIDARLOC_ENUM(StripeVerdict, std::uint8_t, LIDARLOC_STRIPE_VERDICT)

/// The pair tests, in the order they are applied: none (every test passed); separation — eq. (10),
/// |c_s − (s + w)| < t_s; height — the centroids' z differ by less than max_height_difference·h;
/// normal_angle — eq. (7), arccos(n1·n2) < t_φ; plane_offset — eq. (8)–(9), o_d = |d1 − d2| < t_od,
/// with both distances d = n̄·c measured along the pair's mean normal n̄ (with each stripe's own
/// noisy normal, as in the paper, d varies by range × normal error and the test rejects true
/// pairs seen obliquely).
#define LIDARLOC_PAIR_TEST(X) X(none) X(separation) X(height) X(normal_angle) X(plane_offset)
LIDARLOC_ENUM(PairTest, std::uint8_t, LIDARLOC_PAIR_TEST)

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
  const char* reason = "no points";  ///< static text; "" when ok

  Pose2d pose;  ///< T_beacon_sensor: the sensor's x, y, yaw in the beacon frame
  /// Covariance of (x, y, yaw) propagated from the stripes' point scatter (m², m·rad, rad²).
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  StripeObservation left, right;  ///< the viewer's left (y_b < 0) and right stripes
  Eigen::Vector3d beacon_centre = Eigen::Vector3d::Zero();  ///< in the sensor frame
  Eigen::Vector3d beacon_normal = Eigen::Vector3d::Zero();  ///< x_b in the sensor frame
  double plane_rms_m = 0.0;  ///< refined pose: RMS distance of the stripes' raw points to the joint plane
  /// The method whose pose this is: params.pose_method, except when the refined pose cannot be
  /// computed (a stripe with fewer than 3 raw returns, no finite joint normal, a horizontal
  /// joint plane) — then the paper's pose answers and pose_fallback says why.
  BeaconPoseMethod pose_method_used = BeaconPoseMethod::refined;
  const char* pose_fallback = "";  ///< static text; "" when the requested method answered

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

  bool ok() const { return status == BeaconStatus::ok; }
};

class BeaconDetector {
 public:
  explicit BeaconDetector(const BeaconDetectorParams& params = {}) { set_params(params); }

  /// Replaces and re-validates the parameters; with invalid ones every detect() returns
  /// invalid_params with params.invalid_reason().
  void set_params(const BeaconDetectorParams& params) {
    params_ = params;
    invalid_ = params_.invalid_reason();
    if (invalid_) return;
    IntensityFilterParams fp;
    fp.min_intensity = params_.min_intensity;
    reflective_filter_.set_params(fp);
    RangeFilterParams rp;
    if (params_.max_range_m > 0) rp.max_range_m = params_.max_range_m;
    range_filter_.set_params(rp);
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
    PlaneRansacParams pp;
    pp.ransac.threshold = params_.plane_threshold();
    pp.ransac.max_iterations = params_.ransac_max_iterations;
    pp.ransac.confidence = 0.995;
    plane_ransac_.set_params(pp);
    RefinedBeaconPoseParams rp2;
    rp2.geometry = params_.geometry;
    rp2.azimuth_step_rad = params_.azimuth_step_rad;
    refined_pose_.set_params(rp2);
  }
  const BeaconDetectorParams& params() const { return params_; }

  /// Detects the beacon in one frame (sensor frame, needs an intensity field).
  BeaconDetection detect(const PointView& cloud) {
    BeaconDetection r;
    const double t0 = now();
    r.input_points = cloud.size();
    r.pose_method_used = params_.pose_method;
    clusters_.clear();
    if (invalid_) return fail(r, BeaconStatus::invalid_params, invalid_);
    if (cloud.empty()) return fail(r, BeaconStatus::empty_input, "the cloud has no points");
    if (!cloud.has_intensity()) return fail(r, BeaconStatus::missing_intensity, "the cloud has no intensity field");

    // 1) intensity threshold filter (non-finite points dropped), optional range limit.
    reflective_filter_.apply(cloud);
    if (params_.max_range_m > 0) range_filter_.apply(cloud, reflective_filter_.indices());
    const std::vector<std::uint32_t>& reflective = reflective_indices();
    r.reflective_points = reflective.size();
    const double t1 = now();
    r.times.filter_s = t1 - t0;
    if (reflective.empty()) return finish(r, t0, BeaconStatus::no_reflective_points, "no returns at or above min_intensity");

    // 2) voxel grid.
    voxel_.apply(cloud, IndexSpan(reflective));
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
    const bool ok = locate(cloud, r);
    r.times.pose_s = now() - t5;
    if (!ok) return finish(r, t0, BeaconStatus::pose_failed, "the pose computation degenerated");
    return finish(r, t0, BeaconStatus::ok, "");
  }

  /// Every reflective cluster of the last frame with its verdict (for diagnostics).
  const std::vector<BeaconCluster>& clusters() const { return clusters_; }
  /// The reflective points (indices into the last frame) that passed the intensity filter (and
  /// the range limit, when max_range_m is set).
  const std::vector<std::uint32_t>& reflective_indices() const {
    return params_.max_range_m > 0 ? range_filter_.indices() : reflective_filter_.indices();
  }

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

  void analyse_cluster(const PointView& voxels, IndexSpan members) {
    BeaconCluster c;
    c.voxel_count = static_cast<std::uint32_t>(members.size());
    Rng rng(params_.seed + clusters_.size());
    const PlaneRansacResult<double> pr = plane_ransac_.fit(voxels, members, rng);
    const std::vector<std::uint32_t>& inliers = plane_ransac_.inliers();
    c.inlier_begin = static_cast<std::uint32_t>(inliers_store_.size());
    if (pr.status != RansacStatus::ok && pr.status != RansacStatus::too_few_inliers) {
      c.verdict = StripeVerdict::plane_failed;
      clusters_.push_back(c);
      return;
    }
    c.inlier_count = static_cast<std::uint32_t>(inliers.size());
    inliers_store_.insert(inliers_store_.end(), inliers.begin(), inliers.end());
    const PcaResult<double> pca = compute_pca<double>(voxels, IndexSpan(inliers));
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
    beacon_face_axes(c.normal, h_axis, v_axis);
    // The voxel centroids are the grid's own float cloud: read its arrays directly (a
    // PointView::point() per inlier is a type switch per coordinate).
    const PointCloud<float>& vc = voxel_.cloud();
    double hmin = 1e300, hmax = -1e300, vmin = 1e300, vmax = -1e300, isum = 0;
    for (const std::uint32_t i : inliers) {
      const Vec3 p(double(vc.x[i]), double(vc.y[i]), double(vc.z[i]));
      const double u = h_axis.dot(p), v = v_axis.dot(p);
      hmin = std::min(hmin, u), hmax = std::max(hmax, u);
      vmin = std::min(vmin, v), vmax = std::max(vmax, v);
      isum += vc.intensity[i];
    }
    c.width_m = hmax - hmin;
    c.height_m = vmax - vmin;
    c.mean_intensity = float(isum / double(inliers.size()));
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

  static StripePlane stripe_plane(const BeaconCluster& c) {
    StripePlane s;
    s.centroid = c.centroid;
    s.normal = c.normal;
    s.eigenvalues = c.eigenvalues;
    s.inlier_count = c.inlier_count;
    return s;
  }

  /// The pose of the winning pair (beacon/pose.hpp): the stripes ordered as (left, right) by eq.
  /// (12)–(14), then the requested method; the refined pose falls back to the paper's when it
  /// cannot be computed, and the detection says so.
  bool locate(const PointView& cloud, BeaconDetection& r) {
    const bool a_left = first_stripe_is_left(clusters_[std::size_t(r.pair.cluster_a)].centroid,
                                             clusters_[std::size_t(r.pair.cluster_b)].centroid);
    const int li = a_left ? r.pair.cluster_a : r.pair.cluster_b;
    const int ri = a_left ? r.pair.cluster_b : r.pair.cluster_a;
    fill_stripes(r, li, ri);
    const BeaconCluster& L = clusters_[std::size_t(li)];
    const BeaconCluster& R = clusters_[std::size_t(ri)];
    BeaconPoseResult pose;
    if (params_.pose_method == BeaconPoseMethod::refined) {
      raw_.clear();
      raw_index_.clear();
      std::size_t nl = 0, nr = 0;
      gather_raw(cloud, L, nl);
      gather_raw(cloud, R, nr);
      gather_rings(cloud, 0, nl + nr);
      r.left.raw_point_count = static_cast<std::uint32_t>(nl);
      r.right.raw_point_count = static_cast<std::uint32_t>(nr);
      const StripePoints lp{{raw_.data(), nl}, {raw_ring_.data(), nl}};
      const StripePoints rp{{raw_.data() + nl, nr}, {raw_ring_.data() + nl, nr}};
      pose = refined_pose_.locate(lp, rp);
      if (pose.status == BeaconPoseStatus::too_few_points || pose.status == BeaconPoseStatus::degenerate) {
        r.pose_fallback = pose.reason;
        pose = paper_beacon_pose(stripe_plane(L), stripe_plane(R));
      }
    } else {
      pose = paper_beacon_pose(stripe_plane(L), stripe_plane(R));
    }
    r.pose_method_used = pose.method;
    if (pose.status == BeaconPoseStatus::degenerate) return false;
    r.pose = pose.pose;
    r.covariance = pose.covariance;
    r.beacon_centre = pose.centre;
    r.beacon_normal = pose.normal;
    r.plane_rms_m = pose.plane_rms_m;
    return pose.ok();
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

  BeaconDetectorParams params_;
  const char* invalid_ = nullptr;  // params_.invalid_reason()
  IntensityFilter reflective_filter_;
  RangeFilter range_filter_;
  VoxelGrid voxel_;
  EuclideanCluster<float> cluster_;
  PlaneRansac<double> plane_ransac_;
  RefinedBeaconPose refined_pose_;
  std::vector<std::uint32_t> inliers_store_;
  std::vector<BeaconCluster> clusters_;
  std::vector<Vec3> raw_;
  std::vector<std::uint32_t> raw_index_;  // view index of raw_[k]
  std::vector<std::int32_t> raw_ring_;
};

}  // namespace lidarloc
