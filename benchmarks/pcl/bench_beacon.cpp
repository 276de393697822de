// Side by side with PCL (built only when PCL is installed): the same beacon pipeline assembled
// from PCL's PassThrough (intensity), VoxelGrid, ConditionalEuclideanClustering (distance +
// intensity condition) and SACSegmentation (RANSAC plane) + PCA per cluster, then the paper's
// identification tests and pose eq. (11)–(19) — the way the paper's authors built it (paper 000,
// §IV: "The Point Cloud Library provided pre-built implementations"). Same frames, same
// thresholds (taken from BeaconDetectorParams' derived values) as bench_beacon's lidarloc runs.
// Reports per-frame median / p95 and the mean position error of both, and their speed ratio.
#include <chrono>
#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>
#include <pcl/filters/passthrough.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/conditional_euclidean_clustering.h>
#include <pcl/segmentation/sac_segmentation.h>
#include <pcl/common/centroid.h>

#include <Eigen/Eigenvalues>

#include "beacon_bench_data.hpp"
#include "lidarloc/beacon/detector.hpp"

using namespace lidarloc;
using namespace lidarloc::bench;

namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

struct PclStripe {
  Eigen::Vector3d c, n, lambda;
};

/// The PCL pipeline; returns true and the pose when a beacon is found.
class PclBeacon {
 public:
  explicit PclBeacon(const BeaconDetectorParams& p) : p_(p) {}

  bool detect(const pcl::PointCloud<pcl::PointXYZI>::Ptr& in, Pose2d& pose) {
    pcl::PassThrough<pcl::PointXYZI> pass;
    pass.setInputCloud(in);
    pass.setFilterFieldName("intensity");
    pass.setFilterLimits(p_.min_intensity, 1e9f);
    pass.filter(*reflective_);
    if (reflective_->empty()) return false;
    pcl::VoxelGrid<pcl::PointXYZI> voxel;
    voxel.setInputCloud(reflective_);
    const float leaf = float(p_.leaf());
    voxel.setLeafSize(leaf, leaf, leaf);
    voxel.filter(*voxels_);
    const float id = p_.max_intensity_diff;
    pcl::ConditionalEuclideanClustering<pcl::PointXYZI> cec;
    cec.setInputCloud(voxels_);
    cec.setConditionFunction([id](const pcl::PointXYZI& a, const pcl::PointXYZI& b, float) {
      return std::abs(a.intensity - b.intensity) <= id;
    });
    cec.setClusterTolerance(float(p_.link_distance()));
    cec.setMinClusterSize(int(p_.min_cluster_points));
    cec.setMaxClusterSize(int(p_.max_cluster_points));
    clusters_.clear();
    cec.segment(clusters_);
    stripes_.clear();
    for (const pcl::PointIndices& cl : clusters_) {
      pcl::PointIndices::Ptr idx(new pcl::PointIndices(cl));
      pcl::SACSegmentation<pcl::PointXYZI> seg;
      seg.setModelType(pcl::SACMODEL_PLANE);
      seg.setMethodType(pcl::SAC_RANSAC);
      seg.setDistanceThreshold(p_.plane_threshold());
      seg.setMaxIterations(int(p_.ransac_max_iterations));
      seg.setInputCloud(voxels_);
      seg.setIndices(idx);
      pcl::PointIndices inliers;
      pcl::ModelCoefficients coeff;
      seg.segment(inliers, coeff);
      if (inliers.indices.size() < 3 || double(inliers.indices.size()) < p_.min_inlier_ratio * double(cl.indices.size()))
        continue;
      Eigen::Matrix3f cov;
      Eigen::Vector4f centroid;
      pcl::computeMeanAndCovarianceMatrix(*voxels_, inliers.indices, cov, centroid);
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f> es(cov);
      PclStripe s;
      s.c = centroid.head<3>().cast<double>();
      s.lambda = Eigen::Vector3d(es.eigenvalues()[2], es.eigenvalues()[1], es.eigenvalues()[0]);
      s.n = es.eigenvectors().col(0).cast<double>().normalized();
      if (s.n.dot(-s.c) < 0) s.n = -s.n;
      if (std::abs(s.n.z()) > std::sin(p_.max_face_tilt_rad)) continue;
      if (s.lambda[2] > p_.lambda3_max() || s.lambda[0] < p_.lambda1_min() || s.lambda[0] > p_.lambda1_max() ||
          s.lambda[1] < p_.lambda2_min() || s.lambda[1] > p_.lambda2_max())
        continue;
      stripes_.push_back(s);
    }
    // Pair tests (eq. (5)–(10)) and the best-scoring pair, as lidarloc does.
    const double sw = p_.separation();
    double best = 1e300;
    int ba = -1, bb = -1;
    for (std::size_t a = 0; a < stripes_.size(); ++a)
      for (std::size_t b = a + 1; b < stripes_.size(); ++b) {
        const PclStripe &A = stripes_[a], &B = stripes_[b];
        const Eigen::Vector3d cd = B.c - A.c;
        const double sep = std::abs(cd.norm() - sw) / (p_.separation_tolerance * sw);
        const double ang = std::acos(std::clamp(A.n.dot(B.n), -1.0, 1.0)) / p_.max_normal_angle_rad;
        const Eigen::Vector3d nm = (A.n + B.n).normalized();
        const double od = std::abs(nm.dot(A.c) - nm.dot(B.c)) / (p_.offset_tolerance * sw);
        const double h = std::abs(cd.z()) / (p_.max_height_difference * p_.geometry.stripe_height_m);
        if (sep >= 1 || ang >= 1 || od >= 1 || h >= 1) continue;
        const double score = sep * sep + ang * ang + od * od + h * h;
        if (score < best) best = score, ba = int(a), bb = int(b);
      }
    if (ba < 0) return false;
    // Eq. (11)–(19).
    const PclStripe *L = &stripes_[std::size_t(ba)], *R = &stripes_[std::size_t(bb)];
    const Eigen::Vector3d cb = 0.5 * (L->c + R->c);
    if (angle_diff(std::atan2(L->c.y(), L->c.x()), std::atan2(cb.y(), cb.x())) <= 0) std::swap(L, R);
    const Eigen::Vector3d cd = R->c - L->c;
    const Eigen::Vector3d nb = (L->n + R->n).normalized();
    pose = Pose2d(-nb.dot(cb), -cd.dot(cb) / cd.norm(), M_PI / 2 - std::atan2(cd.y(), cd.x()));
    return true;
  }

 private:
  BeaconDetectorParams p_;
  pcl::PointCloud<pcl::PointXYZI>::Ptr reflective_{new pcl::PointCloud<pcl::PointXYZI>};
  pcl::PointCloud<pcl::PointXYZI>::Ptr voxels_{new pcl::PointCloud<pcl::PointXYZI>};
  std::vector<pcl::PointIndices> clusters_;
  std::vector<PclStripe> stripes_;
};

pcl::PointCloud<pcl::PointXYZI>::Ptr to_pcl(const PointCloudf& c) {
  pcl::PointCloud<pcl::PointXYZI>::Ptr out(new pcl::PointCloud<pcl::PointXYZI>);
  out->resize(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) {
    auto& p = (*out)[i];
    p.x = c.x[i];
    p.y = c.y[i];
    p.z = c.z[i];
    p.intensity = c.intensity[i];
  }
  return out;
}

template <typename Detect>
void run(benchmark::State& state, const std::vector<TruthFrame>& frames, Detect&& detect) {
  std::vector<double> us;
  us.reserve(1 << 16);
  std::size_t k = 0, found = 0, scored = 0;
  double err = 0;
  for (auto _ : state) {
    const std::size_t i = k++ % frames.size();
    Pose2d pose;
    const double t0 = now_s();
    const bool ok = detect(i, pose);
    const double t1 = now_s();
    if (us.size() < us.capacity()) us.push_back((t1 - t0) * 1e6);
    found += ok ? 1 : 0;
    const sim::BeaconSceneTruth& t = frames[i].truth;
    if (ok && t.has_beacon && k <= frames.size()) {
      err += std::hypot(pose.x - t.T_beacon_sensor.x, pose.y - t.T_beacon_sensor.y);
      ++scored;
    }
  }
  state.counters["median_us"] = percentile(us, 0.5);
  state.counters["p95_us"] = percentile(us, 0.95);
  state.counters["found_ratio"] = double(found) / double(state.iterations());
  state.counters["mean_error_m"] = scored ? err / double(scored) : 0.0;
}

void BM_PclBeacon(benchmark::State& state, const std::vector<TruthFrame>* frames) {
  std::vector<pcl::PointCloud<pcl::PointXYZI>::Ptr> clouds;
  for (const auto& f : *frames) clouds.push_back(to_pcl(f.cloud));
  PclBeacon pcl_detector{BeaconDetectorParams{}};
  run(state, *frames, [&](std::size_t i, Pose2d& pose) { return pcl_detector.detect(clouds[i], pose); });
}

void BM_LidarlocBeacon(benchmark::State& state, const std::vector<TruthFrame>* frames, BeaconPoseMethod m) {
  BeaconDetectorParams p;
  p.pose_method = m;
  BeaconDetector det(p);
  for (const auto& f : *frames) det.detect(f.cloud.view());  // warm-up
  run(state, *frames, [&](std::size_t i, Pose2d& pose) {
    const BeaconDetection d = det.detect((*frames)[i].cloud.view());
    pose = d.pose;
    return d.ok();
  });
}

}  // namespace

BENCHMARK_CAPTURE(BM_PclBeacon, vlp16, &vlp16_frames())->MinTime(1.0);
BENCHMARK_CAPTURE(BM_LidarlocBeacon, vlp16_refined, &vlp16_frames(), BeaconPoseMethod::refined)->MinTime(1.0);
BENCHMARK_CAPTURE(BM_LidarlocBeacon, vlp16_paper, &vlp16_frames(), BeaconPoseMethod::paper)->MinTime(1.0);
BENCHMARK_CAPTURE(BM_PclBeacon, close_range, &close_frames())->MinTime(1.0);
BENCHMARK_CAPTURE(BM_LidarlocBeacon, close_range_refined, &close_frames(), BeaconPoseMethod::refined)->MinTime(1.0);
BENCHMARK_MAIN();
