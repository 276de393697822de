// EuclideanCluster against a brute-force oracle (union-find over all linked pairs), with every
// search backend, for float and double (fixed seeds).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/search.hpp"
#include "lidarloc/segmentation/euclidean_cluster.hpp"

using namespace lidarloc;

namespace {
struct Pi {
  float x, y, z, intensity;
};

/// Stripe-like patches (dense planar grids, similar intensity), blobs and isolated points, a
/// few NaN points.
std::vector<Pi> scene(std::uint64_t seed, std::size_t blobs, double spacing = 0.02) {
  Rng rng(seed);
  std::vector<Pi> pts;
  for (int s = 0; s < 3; ++s) {  // stripes 0.17 × 0.42 m
    const double cx = rng.uniform(-4, 4), cy = rng.uniform(-4, 4), base = rng.uniform(150, 230);
    for (double u = 0; u <= 0.17; u += spacing)
      for (double v = 0; v <= 0.42; v += spacing)
        pts.push_back({float(cx + u), float(cy + rng.normal(0, 0.003)), float(v), float(base + rng.normal(0, 6))});
  }
  for (std::size_t b = 0; b < blobs; ++b) {
    const double cx = rng.uniform(-5, 5), cy = rng.uniform(-5, 5), cz = rng.uniform(-1, 1), base = rng.uniform(100, 255);
    const std::size_t n = 1 + rng.uniform_index(15);
    for (std::size_t j = 0; j < n; ++j)
      pts.push_back({float(cx + rng.normal(0, 0.08)), float(cy + rng.normal(0, 0.08)), float(cz + rng.normal(0, 0.08)),
                     float(base + rng.normal(0, 25))});
  }
  // Shuffle (deterministically) so that input order is not spatial order.
  for (std::size_t i = pts.size(); i > 1; --i) std::swap(pts[i - 1], pts[rng.uniform_index(std::uint32_t(i))]);
  for (std::size_t i = 7; i < pts.size(); i += 101) pts[i].z = std::numeric_limits<float>::quiet_NaN();
  return pts;
}

struct Uf {
  std::vector<std::uint32_t> p;
  explicit Uf(std::size_t n) : p(n) { std::iota(p.begin(), p.end(), 0u); }
  std::uint32_t find(std::uint32_t a) {
    while (p[a] != a) a = p[a] = p[p[a]];
    return a;
  }
  void join(std::uint32_t a, std::uint32_t b) {
    a = find(a), b = find(b);
    if (a != b) p[std::max(a, b)] = std::min(a, b);
  }
};

struct OracleResult {
  std::vector<std::vector<std::uint32_t>> clusters;  // in order of first input position
  std::size_t small = 0, small_pts = 0, large = 0, large_pts = 0;
};

/// Connected components of "distance ≤ tol (in Scalar) and |ΔI| ≤ i_d and link(a, b)".
template <typename Scalar, typename Link>
OracleResult oracle(const std::vector<Pi>& pts, const std::vector<std::uint32_t>& order, const EuclideanClusterParams& p,
                    Link link) {
  const std::size_t n = order.size();
  std::vector<bool> ok(n);
  for (std::size_t k = 0; k < n; ++k) {
    const Pi& a = pts[order[k]];
    ok[k] = std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z);
  }
  const auto tol = Scalar(p.cluster_tolerance_m);
  Uf uf(n);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      if (!ok[i] || !ok[j]) continue;
      const Pi &a = pts[order[i]], &b = pts[order[j]];
      const Scalar dx = Scalar(a.x) - Scalar(b.x), dy = Scalar(a.y) - Scalar(b.y), dz = Scalar(a.z) - Scalar(b.z);
      if (!(dx * dx + dy * dy + dz * dz <= tol * tol)) continue;
      if (p.uses_intensity() && !(std::abs(a.intensity - b.intensity) <= p.max_intensity_diff)) continue;
      if (!link(order[i], order[j])) continue;
      uf.join(std::uint32_t(i), std::uint32_t(j));
    }
  std::vector<std::vector<std::uint32_t>> comps(n);
  for (std::size_t k = 0; k < n; ++k)
    if (ok[k]) comps[uf.find(std::uint32_t(k))].push_back(order[k]);  // root = smallest position
  OracleResult r;
  for (auto& c : comps) {
    if (c.empty()) continue;
    if (c.size() < p.min_cluster_size) ++r.small, r.small_pts += c.size();
    else if (c.size() > p.max_cluster_size) ++r.large, r.large_pts += c.size();
    else r.clusters.push_back(c);
  }
  return r;
}

std::vector<std::uint32_t> iota_order(std::size_t n) {
  std::vector<std::uint32_t> o(n);
  std::iota(o.begin(), o.end(), 0u);
  return o;
}

template <typename Clusterer>
void check_same(const Clusterer& ec, const EuclideanClusterResult& r, const OracleResult& o) {
  REQUIRE(r.ok());
  REQUIRE(ec.clusters().size() == o.clusters.size());
  std::size_t pts = 0;
  for (std::size_t k = 0; k < o.clusters.size(); ++k) {
    const IndexSpan c = ec.clusters()[k];
    REQUIRE(std::vector<std::uint32_t>(c.begin(), c.end()) == o.clusters[k]);
    pts += c.size();
  }
  CHECK(r.cluster_count == o.clusters.size());
  CHECK(r.clustered_point_count == pts);
  CHECK(r.rejected_small_count == o.small);
  CHECK(r.rejected_small_points == o.small_pts);
  CHECK(r.rejected_large_count == o.large);
  CHECK(r.rejected_large_points == o.large_pts);
}

template <typename Scalar>
using GridClusterer = EuclideanCluster<Scalar>;
template <typename Scalar>
using KdClusterer = EuclideanCluster<Scalar, KdTreeSearch<Scalar>>;
template <typename Scalar>
using BruteClusterer = EuclideanCluster<Scalar, BruteForceSearch<Scalar>>;
}  // namespace

TEMPLATE_TEST_CASE("euclidean clustering equals the connected components of the link relation", "[segmentation][cluster]",
                   GridClusterer<float>, GridClusterer<double>, KdClusterer<float>, KdClusterer<double>,
                   BruteClusterer<float>) {
  using Scalar = typename std::decay_t<decltype(std::declval<TestType&>().search())>::Scalar;
  const auto pts = scene(11, 60);
  const PointView v = make_point_view(pts);
  const auto all = iota_order(pts.size());
  const auto no_link = [](std::uint32_t, std::uint32_t) { return true; };

  SECTION("distance only, beacon tolerance") {
    EuclideanClusterParams p;
    p.cluster_tolerance_m = 0.42;
    TestType ec(p);
    check_same(ec, ec.extract(v), oracle<Scalar>(pts, all, p, no_link));
  }
  SECTION("with the intensity condition (i_d) and tight sizes: rejections counted") {
    EuclideanClusterParams p;
    p.cluster_tolerance_m = 0.15;
    p.max_intensity_diff = 20.f;
    p.min_cluster_size = 4;
    p.max_cluster_size = 60;
    TestType ec(p);
    const EuclideanClusterResult r = ec.extract(v);
    const OracleResult o = oracle<Scalar>(pts, all, p, no_link);
    check_same(ec, r, o);
    CHECK(o.small > 0);
    CHECK(o.large > 0);  // the stripes exceed 60 points
    CHECK(r.non_finite_count > 0);
  }
  SECTION("with a user link condition (same z half-space)") {
    EuclideanClusterParams p;
    p.cluster_tolerance_m = 0.3;
    p.min_cluster_size = 1;
    const auto link = [&](std::uint32_t a, std::uint32_t b) { return (pts[a].z > 0.2f) == (pts[b].z > 0.2f); };
    TestType ec(p);
    check_same(ec, ec.extract_if(v, link), oracle<Scalar>(pts, all, p, link));
  }
  SECTION("over a subset (descending order): clusters follow the subset order") {
    std::vector<std::uint32_t> subset;
    for (std::int64_t i = std::int64_t(pts.size()) - 1; i >= 0; i -= 2) subset.push_back(std::uint32_t(i));
    EuclideanClusterParams p;
    p.cluster_tolerance_m = 0.25;
    p.max_intensity_diff = 30.f;
    TestType ec(p);
    check_same(ec, ec.extract(v, subset), oracle<Scalar>(pts, subset, p, no_link));
  }
  SECTION("a large tolerance (several grid cells) and repeated frames") {
    EuclideanClusterParams p;
    p.cluster_tolerance_m = 1.5;
    p.max_cluster_size = 100000;
    TestType ec(p);
    const OracleResult o = oracle<Scalar>(pts, all, p, no_link);
    check_same(ec, ec.extract(v), o);
    const auto other = scene(12, 20);
    ec.extract(make_point_view(other));
    check_same(ec, ec.extract(v), o);  // same input → same output, no state leaks between frames
  }
}

TEST_CASE("all backends give the identical cluster list", "[segmentation][cluster]") {
  const auto pts = scene(5, 120, 0.017);
  EuclideanClusterParams p;
  p.max_intensity_diff = 40.f;
  GridClusterer<float> g(p);
  KdClusterer<float> k(p);
  BruteClusterer<float> b(p);
  const PointView v = make_point_view(pts);
  REQUIRE(g.extract(v).ok());
  REQUIRE(k.extract(v).ok());
  REQUIRE(b.extract(v).ok());
  CHECK(g.clusters().indices == k.clusters().indices);
  CHECK(g.clusters().offsets == k.clusters().offsets);
  CHECK(g.clusters().indices == b.clusters().indices);
  CHECK(g.clusters().size() >= 3);
  // Order: by first point in input order; within a cluster, input order.
  for (std::size_t c = 0; c < g.clusters().size(); ++c) {
    const IndexSpan s = g.clusters()[c];
    CHECK(std::is_sorted(s.begin(), s.end()));
    if (c > 0) CHECK(g.clusters()[c - 1][0] < s[0]);
  }
}

TEST_CASE("euclidean clustering: empty, NaN-only, degenerate and invalid input", "[segmentation][cluster]") {
  EuclideanCluster<float> ec;
  EuclideanClusterResult r = ec.extract(PointView{});
  CHECK(r.ok());
  CHECK(ec.clusters().empty());

  std::vector<Pi> nan(40, Pi{std::nanf(""), 0, 0, 200});
  r = ec.extract(make_point_view(nan));
  CHECK(r.ok());
  CHECK(r.non_finite_count == 40);
  CHECK(ec.clusters().empty());

  // 2000 identical points: one cluster, above max → rejected and counted, not lost.
  std::vector<Pi> same(2000, Pi{1, 1, 1, 180});
  r = ec.extract(make_point_view(same));
  CHECK(r.ok());
  CHECK(ec.clusters().empty());
  CHECK(r.rejected_large_count == 1);
  CHECK(r.rejected_large_points == 2000);

  EuclideanClusterParams p;
  p.max_intensity_diff = 10.f;
  EuclideanCluster<float> needs_i(p);
  std::vector<float> xs = {0, 1}, ys = {0, 0}, zs = {0, 0};
  r = needs_i.extract(view_of_arrays(2, xs.data(), ys.data(), zs.data()));
  CHECK(r.status == ClusterStatus::missing_field);
  CHECK(std::string(r.reason).find("intensity") != std::string::npos);

  std::vector<std::uint32_t> bad = {0, 40};
  r = ec.extract(make_point_view(nan), bad);
  CHECK(r.status == ClusterStatus::index_out_of_range);

  for (auto mutate : {+[](EuclideanClusterParams& q) { q.cluster_tolerance_m = 0; },
                      +[](EuclideanClusterParams& q) { q.cluster_tolerance_m = std::nan(""); },
                      +[](EuclideanClusterParams& q) { q.min_cluster_size = 0; },
                      +[](EuclideanClusterParams& q) { q.max_cluster_size = 2; },
                      +[](EuclideanClusterParams& q) { q.max_intensity_diff = -1.f; }}) {
    EuclideanClusterParams q;
    mutate(q);
    CHECK_FALSE(validate(q).ok());
    EuclideanCluster<float> e(q);
    CHECK(e.extract(make_point_view(same)).status == ClusterStatus::invalid_params);
    CHECK(std::string(to_string(ClusterStatus::invalid_params)) == "invalid_params");
  }

  // A NaN intensity links to nothing.
  std::vector<Pi> two = {{0, 0, 0, std::nanf("")}, {0.01f, 0, 0, 100}, {0.02f, 0, 0, 101}};
  p = {};
  p.max_intensity_diff = 5.f;
  p.min_cluster_size = 1;
  EuclideanCluster<float> ni(p);
  REQUIRE(ni.extract(make_point_view(two)).ok());
  REQUIRE(ni.clusters().size() == 2);
  CHECK(ni.clusters().cluster_size(0) == 1);
  CHECK(ni.clusters().cluster_size(1) == 2);
}

TEST_CASE("beacon-like stripes: two clusters at l = max(h, w), gap s = 1.5 l", "[segmentation][cluster]") {
  // The design equations' 6 m VLP-16 beacon: w = 0.168, h = 0.419, s = 0.629, leaf 0.017.
  const double w = 0.168, h = 0.419, s = 0.629, leaf = 0.017;
  PointCloudf c;
  c.has_intensity = true;
  for (double yaw : {0.0, 0.7854, 2.0}) {  // the gap must separate the stripes at any heading
    c.clear();
    c.has_intensity = true;
    for (int side = -1; side <= 1; side += 2)
      for (double u = s / 2; u <= s / 2 + w + 1e-9; u += leaf)
        for (double v = -h / 2; v <= h / 2 + 1e-9; v += leaf) {
          const double along = side * u;
          c.push_back(float(3 + along * -std::sin(yaw)), float(along * std::cos(yaw)), float(v), 200.f);
        }
    EuclideanClusterParams p;
    p.cluster_tolerance_m = std::max(h, w);
    p.max_intensity_diff = 50.f;
    EuclideanCluster<float> ec(p);
    REQUIRE(ec.extract(c.view()).ok());
    REQUIRE(ec.clusters().size() == 2);
    CHECK(ec.clusters().cluster_size(0) == c.size() / 2);
  }
}
