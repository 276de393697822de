#pragma once
// Test-only: every field of a BeaconDetection and of the detector's clusters (and the kept
// reflective indices) as text, numbers with %.17g — two detections are identical exactly when
// their dumps are equal. Used to prove that the uint8-reflectivity layout (Vlp16Frame) gives the
// same results as the float cloud, bit for bit.
#include <cstdio>
#include <string>

#include "lidarloc/beacon/detector.hpp"

namespace lidarloc::test {

namespace beacon_dump_detail {
inline void num(std::string& s, const char* key, double v) {
  char b[64];
  std::snprintf(b, sizeof b, " %s=%.17g", key, v);
  s += b;
}
inline void vec(std::string& s, const char* key, const Eigen::Vector3d& v) {
  char b[128];
  std::snprintf(b, sizeof b, " %s=(%.17g,%.17g,%.17g)", key, v.x(), v.y(), v.z());
  s += b;
}
inline void stripe(std::string& s, const char* key, const StripeObservation& o) {
  s += std::string(" ") + key + "{";
  vec(s, "c", o.centroid);
  vec(s, "n", o.normal);
  vec(s, "ev", o.eigenvalues);
  num(s, "voxels", o.voxel_count);
  num(s, "inliers", o.inlier_count);
  num(s, "raw", o.raw_point_count);
  num(s, "w", o.width_m);
  num(s, "h", o.height_m);
  s += " }";
}
}  // namespace beacon_dump_detail

/// The detection `d` just returned by `det.detect(...)`, with det's clusters and kept indices.
inline std::string dump_beacon_detection(const BeaconDetector& det, const BeaconDetection& d) {
  using namespace beacon_dump_detail;
  std::string s = std::string("status=") + to_string(d.status) + " reason=" + d.reason;
  num(s, "x", d.pose.x);
  num(s, "y", d.pose.y);
  num(s, "yaw", d.pose.yaw);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) num(s, "cov", d.covariance(r, c));
  stripe(s, "left", d.left);
  stripe(s, "right", d.right);
  vec(s, "centre", d.beacon_centre);
  vec(s, "normal", d.beacon_normal);
  num(s, "rms", d.plane_rms_m);
  num(s, "input", double(d.input_points));
  num(s, "reflective", double(d.reflective_points));
  num(s, "voxels", double(d.voxels));
  num(s, "clusters", double(d.clusters));
  num(s, "rejected", double(d.rejected_clusters));
  num(s, "stripes", double(d.stripe_clusters));
  num(s, "pairs_tested", double(d.pairs_tested));
  num(s, "pairs_passed", double(d.pairs_passed));
  const BeaconPairReport& p = d.pair;
  num(s, "pa", p.cluster_a);
  num(s, "pb", p.cluster_b);
  s += std::string(" failed=") + to_string(p.failed_test);
  num(s, "value", p.value);
  num(s, "limit", p.limit);
  num(s, "tests_failed", p.tests_failed);
  num(s, "score", p.score);
  num(s, "sep", p.separation_m);
  num(s, "angle", p.normal_angle_rad);
  num(s, "offset", p.offset_difference_m);
  for (const BeaconCluster& c : det.clusters()) {
    s += "\n cluster";
    vec(s, "c", c.centroid);
    vec(s, "n", c.normal);
    vec(s, "ev", c.eigenvalues);
    num(s, "d", c.plane_distance_m);
    num(s, "w", c.width_m);
    num(s, "h", c.height_m);
    num(s, "i", double(c.mean_intensity));
    num(s, "voxels", c.voxel_count);
    num(s, "inliers", c.inlier_count);
    num(s, "begin", c.inlier_begin);
    s += std::string(" verdict=") + to_string(c.verdict);
  }
  s += "\n kept";
  for (const std::uint32_t i : det.reflective_indices()) s += " " + std::to_string(i);
  return s;
}

}  // namespace lidarloc::test
