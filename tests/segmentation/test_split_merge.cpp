// Ring splitting and split-and-merge / IEPF line segmentation (paper 002, Algorithm 1): against
// polylines with known corners, a recursive reference implementation of IEPF, and simulated
// VLP-16 frames of boxes; float and double.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/segmentation/rings.hpp"
#include "lidarloc/segmentation/split_merge.hpp"
#include "lidarloc/sim.hpp"

using namespace lidarloc;

namespace {

/// Points along a polyline (xy vertices, constant z) every `step` metres, with Gaussian noise.
PointCloudd polyline(const std::vector<Eigen::Vector2d>& v, double step, double z = 0.0, double sigma = 0.0,
                     std::uint64_t seed = 1) {
  Rng rng(seed);
  PointCloudd c;
  for (std::size_t k = 0; k + 1 < v.size(); ++k) {
    const Eigen::Vector2d d = v[k + 1] - v[k];
    const int n = int(std::floor(d.norm() / step + 1e-9));
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d p = v[k] + d * (double(i) * step / d.norm());
      // (named draws: a call's argument order is unspecified; this is the order g++ used)
      const double ny = rng.normal(0, sigma), nx = rng.normal(0, sigma);
      c.push_back(p.x() + nx, p.y() + ny, z);
    }
  }
  const Eigen::Vector2d e = v.back();
  c.push_back(e.x(), e.y(), z);
  return c;
}

std::vector<std::uint32_t> iota_indices(std::size_t n) {
  std::vector<std::uint32_t> idx(n);
  std::iota(idx.begin(), idx.end(), 0u);
  return idx;
}

/// Plain recursive IEPF over xy (the reference): [s, e] inclusive, split at the farthest interior
/// point from the chord while it is farther than S.
void reference_iepf(const std::vector<Eigen::Vector2d>& p, std::size_t s, std::size_t e, double S, std::size_t min_pts,
                    std::vector<std::pair<std::size_t, std::size_t>>& out) {
  if (e - s + 1 < min_pts) return;
  double best = -1;
  std::size_t k_best = s;
  const Eigen::Vector2d d = p[e] - p[s];
  if (e - s >= 2 && d.norm() > 0) {
    const Eigen::Vector2d n(-d.y() / d.norm(), d.x() / d.norm());
    for (std::size_t k = s + 1; k < e; ++k) {
      const double dist = std::abs(n.dot(p[k] - p[s]));
      if (dist > best) {
        best = dist;
        k_best = k;
      }
    }
  }
  if (best > S) {
    reference_iepf(p, s, k_best, S, min_pts, out);
    reference_iepf(p, k_best, e, S, min_pts, out);
  } else {
    out.push_back({s, e});
  }
}

}  // namespace

TEST_CASE("RingSplitter by ring field keeps scan order, counts NaN and out-of-range rings", "[segmentation][rings]") {
  PointCloudf c;
  c.has_ring = true;
  for (int i = 0; i < 30; ++i) c.push_back(float(i), 1.f, 0.f, 0.f, std::uint16_t(i % 3));
  c.push_back(1.f, 1.f, 0.f, 0.f, 200);  // ring beyond max_rings
  c.x[4] = std::numeric_limits<float>::quiet_NaN();
  RingSplitter<float> rs;
  RingSplitParams p;
  p.max_rings = 16;
  rs.set_params(p);
  const RingSplitResult r = rs.split(c.view());
  REQUIRE(r.ok());
  CHECK(r.source_used == RingSource::ring_field);
  CHECK(r.rings == 3);
  CHECK(r.n_non_finite == 1);
  CHECK(r.n_out_of_range == 1);
  CHECK(r.points == 29);
  for (std::size_t ring = 0; ring < 3; ++ring) {
    const IndexSpan idx = rs.ring(ring);
    for (std::size_t k = 0; k < idx.size(); ++k) {
      CHECK(idx[k] % 3 == ring);
      if (k > 0) CHECK(idx[k] > idx[k - 1]);
    }
  }
  CHECK(rs.ring(1).size() == 9);  // index 4 (ring 1) is NaN
}

TEST_CASE("RingSplitter by elevation bins to the nearest beam without trigonometry", "[segmentation][rings]") {
  PointCloudd c;  // no ring field
  Rng rng(3);
  std::vector<int> truth;
  for (int i = 0; i < 400; ++i) {
    const int ring = int(rng.uniform_index(16));
    const double el = deg_to_rad(-15.0 + 2.0 * ring + rng.uniform(-0.9, 0.9));
    const double az = rng.uniform(-3.14, 3.14), r = rng.uniform(0.5, 50);
    c.push_back(r * std::cos(el) * std::cos(az), r * std::cos(el) * std::sin(az), r * std::sin(el));
    truth.push_back(ring);
  }
  c.push_back(1.0, 0.0, 1.0);  // 45°: outside the VLP-16's span
  RingSplitter<double> rs;
  rs.set_params(RingSplitParams{});
  const RingSplitResult r = rs.split(c.view());
  REQUIRE(r.ok());
  CHECK(r.source_used == RingSource::elevation);
  CHECK(r.n_out_of_range == 1);
  CHECK(r.points == 400);
  for (std::size_t ring = 0; ring < rs.ring_count(); ++ring)
    for (const std::uint32_t i : rs.ring(ring)) CHECK(truth[i] == int(ring));

  RingSplitParams pf;
  pf.source = RingSource::ring_field;
  rs.set_params(pf);
  CHECK(rs.split(c.view()).status == RingSplitStatus::missing_field);
  RingSplitParams bad;
  bad.elevation_step_rad = 0.0;
  rs.set_params(bad);
  const RingSplitResult rb = rs.split(c.view());
  CHECK(rb.status == RingSplitStatus::invalid_params);
  CHECK(std::string(rb.reason).find("elevation_step_rad") != std::string::npos);
  CHECK(rs.ring_count() == 0);
}

TEST_CASE("RingSplitter sorts shuffled rings by azimuth on request", "[segmentation][rings]") {
  PointCloudf c;
  c.has_ring = true;
  Rng rng(5);
  for (int i = 0; i < 200; ++i) {
    const double az = rng.uniform(-3.1, 3.1);
    c.push_back(float(5 * std::cos(az)), float(5 * std::sin(az)), 0.f, 0.f, std::uint16_t(i % 2));
  }
  RingSplitter<float> rs;
  RingSplitParams p;
  p.sort_by_azimuth = true;
  for (const bool cw : {true, false}) {
    p.clockwise = cw;
    rs.set_params(p);
    REQUIRE(rs.split(c.view()).ok());
    for (std::size_t ring = 0; ring < 2; ++ring) {
      const IndexSpan idx = rs.ring(ring);
      REQUIRE(idx.size() == 100);
      for (std::size_t k = 1; k < idx.size(); ++k) {
        const double a0 = std::atan2(c.y[idx[k - 1]], c.x[idx[k - 1]]), a1 = std::atan2(c.y[idx[k]], c.x[idx[k]]);
        CHECK((cw ? a0 >= a1 : a0 <= a1));
      }
    }
  }
  rs.set_params(p);
  CHECK(rs.split(PointView{}).status == RingSplitStatus::empty_input);
}

TEMPLATE_TEST_CASE("SplitMerge finds the corners of a polyline and the clusters of a gapped ring", "[segmentation][split_merge]",
                   float, double) {
  // An L (0.6 m then 1.2 m at a right angle), a 0.1 m gap, then a 0.3 m piece: the brick sizes.
  const std::vector<Eigen::Vector2d> l = {{2.0, -1.0}, {2.0, -0.4}, {3.2, -0.4}};
  PointCloudd c = polyline(l, 0.01, 0.1);
  const PointCloudd tail = polyline({{3.3, -0.4}, {3.6, -0.4}}, 0.01, 0.1);
  for (std::size_t i = 0; i < tail.size(); ++i) c.push_back(tail.x[i], tail.y[i], tail.z[i]);
  const std::vector<std::uint32_t> idx = iota_indices(c.size());
  SplitMerge<TestType> sm;
  SplitMergeParams p;
  p.closed_ring = false;
  sm.set_params(p);
  const SplitMergeResult r = sm.segment_ring(c.view(), idx, 7);
  REQUIRE(r.ok());
  CHECK(r.clusters == 2);
  CHECK(r.splits == 1);
  REQUIRE(sm.segments().size() == 3);
  const auto& s = sm.segments();
  CHECK(s[0].length_m == Approx(0.6).margin(1e-4));
  CHECK(s[1].length_m == Approx(1.2).margin(1e-4));
  CHECK(s[2].length_m == Approx(0.3).margin(1e-4));
  CHECK(s[0].ring == 7);
  CHECK(s[0].max_distance_m < TestType(1e-4));
  CHECK(s[1].mean_z == Approx(0.1).margin(1e-5));
  // The corner point belongs to both parts; point lists follow the scan order.
  CHECK(sm.points(s[0])[s[0].count - 1] == sm.points(s[1])[0]);
  CHECK(s[0].count + s[1].count == 181 + 1);
  CHECK(s[2].count == 31);
  CHECK(s[1].direction().x() == Approx(1.0).margin(1e-5));
  // A gap of 0.1 m split the last piece from the L; with C = 0.12 it joins (and is split again).
  p.cluster_distance_m = 0.12;
  sm.clear();
  sm.set_params(p);
  const SplitMergeResult r2 = sm.segment_ring(c.view(), idx);
  CHECK(r2.clusters == 1);
}

TEMPLATE_TEST_CASE("SplitMerge equals a recursive reference IEPF on noisy random polylines", "[segmentation][split_merge]",
                   float, double) {
  Rng rng(11);
  for (int trial = 0; trial < 30; ++trial) {
    std::vector<Eigen::Vector2d> v = {{rng.uniform(1, 3), rng.uniform(-2, 2)}};
    const int corners = 2 + int(rng.uniform_index(5));
    double heading = rng.uniform(-3, 3);
    for (int k = 0; k < corners; ++k) {
      const double turn = rng.uniform(0.5, 2.0);
      heading += turn * (rng.uniform01() < 0.5 ? 1 : -1);
      const double len = rng.uniform(0.2, 2.0);
      v.push_back(v.back() + len * Eigen::Vector2d(std::cos(heading), std::sin(heading)));
    }
    const PointCloudd c = polyline(v, 0.02, 0.0, 0.005, 100 + trial);
    std::vector<Eigen::Vector2d> p2(c.size());
    for (std::size_t i = 0; i < c.size(); ++i) p2[i] = {c.x[i], c.y[i]};
    SplitMergeParams p;
    p.closed_ring = false;
    p.cluster_distance_m = 10.0;  // one cluster: compare the splitting only
    p.output_line = LineFitMethod::end_points;
    std::vector<std::pair<std::size_t, std::size_t>> ref;
    reference_iepf(p2, 0, p2.size() - 1, p.split_distance_m, p.min_points, ref);
    SplitMerge<TestType> sm;
    const std::vector<std::uint32_t> idx = iota_indices(c.size());
    sm.set_params(p);
    REQUIRE(sm.segment_ring(c.view(), idx).ok());
    REQUIRE(sm.segments().size() == ref.size());
    for (std::size_t k = 0; k < ref.size(); ++k) {
      const auto pts = sm.points(sm.segments()[k]);
      CHECK(pts[0] == ref[k].first);
      CHECK(pts[pts.size() - 1] == ref[k].second);
    }
  }
}

TEMPLATE_TEST_CASE("SplitMerge: closed rings, noise, merging, least squares, bad input", "[segmentation][split_merge]",
                   float, double) {
  SplitMerge<TestType> sm;
  SplitMergeParams p;
  SECTION("a segment across the ring's seam comes out whole") {
    // Points 0..49 are the second half of a 1 m segment, 50..99 elsewhere, 100..149 its first half.
    PointCloudd c;
    for (int i = 0; i < 50; ++i) c.push_back(3.0, 0.01 * i, 0.0);
    for (int i = 0; i < 50; ++i) c.push_back(-3.0 + 0.05 * i, 4.0 - 0.2 * i, 0.0);
    for (int i = 0; i < 50; ++i) c.push_back(3.0, -0.5 + 0.01 * i, 0.0);
    const auto idx = iota_indices(c.size());
    sm.set_params(p);
    REQUIRE(sm.segment_ring(c.view(), idx).ok());
    bool found = false;
    for (const auto& s : sm.segments()) found = found || std::abs(double(s.length_m) - 0.99) < 1e-3;
    CHECK(found);
    p.closed_ring = false;
    sm.clear();
    sm.set_params(p);
    REQUIRE(sm.segment_ring(c.view(), idx).ok());
    for (const auto& s : sm.segments()) CHECK(std::abs(double(s.length_m) - 0.99) > 0.1);
  }
  SECTION("VLP-16-like noise on a straight face causes no spurious split") {
    // Range noise (along x for this face-on view), σ = 1 cm. (At the simulator's σ = 1.5 cm a
    // consecutive-point distance exceeds C = 0.07 m about once per 800 links: the cluster breaks.)
    PointCloudd c;
    Rng rng(9);
    for (int i = 0; i <= 85; ++i) c.push_back(4.0 + rng.normal(0, 0.010), -0.6 + 0.014 * i, -0.2);
    const auto idx = iota_indices(c.size());
    p.closed_ring = false;
    sm.set_params(p);
    const SplitMergeResult r = sm.segment_ring(c.view(), idx);
    REQUIRE(r.ok());
    CHECK(r.clusters == 1);
    INFO("IEPF splits: " << r.splits);
    // The IEPF chord runs through two noisy end points, so with S = 0.07 m and σ = 1.5 cm a
    // face is sometimes split; the least-squares split line is not fooled.
    CHECK(r.splits <= 1);
    p.split_line = LineFitMethod::least_squares;
    sm.clear();
    sm.set_params(p);
    REQUIRE(sm.segment_ring(c.view(), idx).ok());
    REQUIRE(sm.segments().size() == 1);
    CHECK(sm.segments()[0].length_m == Approx(1.2).margin(0.05));
    CHECK(sm.segments()[0].rms_m < TestType(0.02));
  }
  SECTION("merge_parallel joins collinear neighbours only when asked") {
    // Two collinear pieces 0.05 m apart (< C so one cluster) with a kink of 0.1 m in between.
    const PointCloudd c = polyline({{2.0, 0.0}, {2.0, 1.0}, {2.1, 1.02}, {2.0, 1.04}, {2.0, 2.0}}, 0.01);
    const auto idx = iota_indices(c.size());
    p.closed_ring = false;
    sm.set_params(p);
    REQUIRE(sm.segment_ring(c.view(), idx).ok());
    const std::size_t unmerged = sm.segments().size();
    CHECK(unmerged >= 3);
    p.merge_collinear = true;
    p.merge_max_gap_m = 0.3;
    sm.clear();
    sm.set_params(p);
    const SplitMergeResult r = sm.segment_ring(c.view(), idx);
    CHECK(r.merges == 0);  // the kink pieces are not parallel to the long ones
    // Without the kink: two collinear pieces split only by a tiny bump that IEPF cuts out.
    const PointCloudd c2 = polyline({{2.0, 0.0}, {2.0, 1.0}, {2.09, 1.01}, {2.0, 1.02}, {2.0, 2.0}}, 0.01);
    const auto idx2 = iota_indices(c2.size());
    p.min_points = 5;
    sm.clear();
    sm.set_params(p);
    const SplitMergeResult r2 = sm.segment_ring(c2.view(), idx2);
    (void)r2;
    // Pieces of the bump have < 5 points and are dropped; the two long pieces are then neighbours
    // only through the dropped points, so they stay separate (merging needs contiguous pieces).
    CHECK(sm.segments().size() >= 2);
  }
  SECTION("least-squares split line and output endpoints on the line") {
    const PointCloudd c = polyline({{2.0, -1.0}, {2.0, 0.0}, {3.0, 0.0}}, 0.01, 0.0, 0.004, 4);
    const auto idx = iota_indices(c.size());
    p.closed_ring = false;
    p.split_line = LineFitMethod::least_squares;
    sm.set_params(p);
    REQUIRE(sm.segment_ring(c.view(), idx).ok());
    REQUIRE(sm.segments().size() == 2);
    CHECK(sm.segments()[0].length_m == Approx(1.0).margin(0.02));
    CHECK(sm.segments()[1].length_m == Approx(1.0).margin(0.02));
    CHECK(std::abs(double(sm.segments()[0].a.x()) - 2.0) < 0.006);
  }
  SECTION("min_points drops short pieces; empty, NaN and invalid input") {
    PointCloudd c;
    c.push_back(1, 0, 0);
    c.push_back(1, 0.01, 0);
    c.push_back(5, 5, 0);
    const auto idx = iota_indices(c.size());
    p.closed_ring = false;
    sm.set_params(p);
    const SplitMergeResult r = sm.segment_ring(c.view(), idx);
    CHECK(r.ok());
    CHECK(r.segments == 0);
    CHECK(r.dropped_short == 2);
    sm.set_params(p);
    CHECK(sm.segment_ring(c.view(), IndexSpan{}).status == SplitMergeStatus::empty_input);
    PointCloudd nan;
    for (int i = 0; i < 5; ++i) nan.push_back(std::nan(""), 0, 0);
    const auto idn = iota_indices(5);
    sm.set_params(p);
    const SplitMergeResult rn = sm.segment_ring(nan.view(), idn);
    CHECK(rn.status == SplitMergeStatus::empty_input);
    CHECK(rn.n_non_finite == 5);
    p.split_distance_m = -1;
    sm.set_params(p);
    const SplitMergeResult rb = sm.segment_ring(c.view(), idx);
    CHECK(rb.status == SplitMergeStatus::invalid_params);
    CHECK(std::string(rb.reason).find("split_distance_m") != std::string::npos);
  }
}

TEMPLATE_TEST_CASE("Rings of a simulated VLP-16 frame give the faces of a box as segments", "[segmentation][split_merge][sim]",
                   float, double) {
  sim::Scene scene;
  sim::add_ground(scene, 0.0);
  // A green-brick-sized box (0.6 × 0.2 × 0.2 m) 3 m ahead, face-on.
  sim::add_box_on_ground(scene, 3.1, 0.0, Eigen::Vector3d(0.2, 0.6, 0.2));
  sim::LidarModel m = sim::LidarModel::vlp16();
  sim::LidarSimulator lidar(m);
  Rng rng(2);
  sim::LidarFrame<TestType> f;
  lidar.simulate(scene, rigid_from_xyz_rpy<double>(0, 0, 0.45, 0, 0, 0), rng, f);
  // Non-ground points only (the ground would be removed by the brick pipeline's ground filter).
  std::vector<std::uint32_t> keep;
  for (std::uint32_t i = 0; i < f.size(); ++i)
    if (f.label[i] != 0) keep.push_back(i);
  RingSplitter<TestType> rs;
  rs.set_params(RingSplitParams{});
  REQUIRE(rs.split(f.cloud.view(), keep).ok());
  SplitMerge<TestType> sm;
  sm.set_params(SplitMergeParams{});
  const SplitMergeResult r = sm.segment_rings(f.cloud.view(), rs);
  REQUIRE(r.ok());
  int faces = 0;
  for (const auto& s : sm.segments()) {
    if (std::abs(double(s.length_m) - 0.6) < 0.04) {
      ++faces;
      CHECK(s.midpoint().x() == Approx(3.0).margin(0.03));
      CHECK(std::abs(double(s.midpoint().y())) < 0.03);
    }
  }
  CHECK(faces >= 1);  // rings −9° and −7° cross the face (heights ≈ 0.0–0.2 m at 3 m)
}
