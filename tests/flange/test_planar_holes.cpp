// Holes of a planar patch, LiDAR only (flange/planar_holes.hpp): simulated boards with known holes
// (free and known radius, one-ring holes, no holes, empty / NaN input, no allocation after
// warm-up), and the real 64-beam frames of pjlab-roundhole-board thinned to 16 lines: the two
// holes every subset resolves must agree across the two frames and the four ring subsets.
#define LIDARLOC_DEFINE_ALLOCATION_COUNTER
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include "flange/flange_test_support.hpp"
#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/filters/box_filter.hpp"
#include "lidarloc/flange/planar_holes.hpp"
#include "lidarloc/io/pcd.hpp"
#include "support/allocation_counter.hpp"
#include "support/test_data.hpp"

using namespace lidarloc;

namespace {

const double kHoleBoardX = 3.0;         // board plane, m in front of the sensor
const double kHoleRadius = 0.1;         // m
const double kHoleBoardOuter = 0.3;     // each simulated "board" is a disc with one hole
const Eigen::Vector3d kHoleA(kHoleBoardX, 0.6, 0.0), kHoleB(kHoleBoardX, -0.6, 0.0);

/// Two coplanar discs (outer 0.3 m, hole 0.1 m) 1.2 m apart facing the sensor, a wall behind.
void two_hole_board(const sim::LidarModel& model, Rng& rng, sim::LidarFrame<double>& frame,
                    const Eigen::Vector3d& a = kHoleA, const Eigen::Vector3d& b = kHoleB) {
  sim::Scene scene;
  sim::add_flange(scene, a, -Eigen::Vector3d::UnitX(), kHoleBoardOuter, kHoleRadius);
  sim::add_flange(scene, b, -Eigen::Vector3d::UnitX(), kHoleBoardOuter, kHoleRadius);
  scene.add(sim::Plane{Eigen::Vector3d::UnitX(), kHoleBoardX + 2.0}, sim::Surface{50.f});
  sim::LidarSimulator lidar(model);
  lidar.simulate(scene, Rigid3d::Identity(), rng, frame);
}

std::vector<std::uint32_t> holes_box(const PointView& v, double x0, double x1) {
  BoxFilterParams box;
  box.min_m = Eigen::Vector3d(x0, -1.0, -0.45);
  box.max_m = Eigen::Vector3d(x1, 1.0, 0.45);
  BoxFilter crop(box);
  crop.apply(v);
  return crop.indices();
}

const Eigen::Vector3d& nearest_truth(const Eigen::Vector3d& c) {
  return (c - kHoleA).norm() < (c - kHoleB).norm() ? kHoleA : kHoleB;
}

}  // namespace

TEMPLATE_TEST_CASE("planar holes: simulated board, free and known radius", "[flange][planar_holes]", float, double) {
  using Scalar = TestType;
  Rng rng(811);
  sim::LidarFrame<double> frame;
  two_hole_board(test::dense_model(0.005), rng, frame);
  const PointView view = frame.cloud.view();
  const auto roi = holes_box(view, 2.5, 3.5);  // the board; the wall behind (5 m) is left out
  PlanarHoleFinder<Scalar> finder;
  for (const double known : {0.0, kHoleRadius}) {
    PlanarHolesParams p;
    p.hole_radius_m = known;
    Rng r2(5);
    const PlanarHolesResult<Scalar>& res = finder.find(view, IndexSpan(roi.data(), roi.size()), p, r2);
    INFO("known radius " << known);
    REQUIRE(res.ok());
    CHECK(res.plane.normal.template cast<double>().dot(-Eigen::Vector3d::UnitX()) > 0.999);
    CHECK(std::abs(double(res.plane.offset) - kHoleBoardX) < 0.003);
    // s right (−y), t up (+z) as seen from the sensor.
    CHECK(res.frame.u.template cast<double>().dot(-Eigen::Vector3d::UnitY()) > 0.999);
    CHECK(res.frame.v.template cast<double>().dot(Eigen::Vector3d::UnitZ()) > 0.999);
    // The two holes, and the gap between the two discs (no face above or below it: open).
    REQUIRE(res.holes.size() == 3);
    CHECK(res.fitted() == 2);
    CHECK(res.holes[1].status == HoleStatus::open);
    CHECK(std::abs(res.holes[1].location.y()) < 0.05);
    // Sorted by s: the left hole (larger y) first.
    CHECK(res.holes[0].center.y() > res.holes[2].center.y());
    for (const PlanarHole<Scalar>& h : res.holes) {
      if (h.status == HoleStatus::open) continue;
      REQUIRE(h.ok());
      const Eigen::Vector3d c = h.center.template cast<double>();
      const Eigen::Vector3d& truth = nearest_truth(c);
      INFO("centre " << c.transpose() << " radius " << h.radius << " sigma " << h.sigma.transpose());
      CHECK(h.rings >= 6);
      // Rim points: uniform over a ~1 cm step (σ ≈ 3 mm each), ~16 of them: σ_centre ≈ 1 mm.
      CHECK((c - truth).norm() < 0.004);
      CHECK(std::abs(double(h.radius) - kHoleRadius) < (known > 0 ? 1e-6 : 0.004));
      CHECK(h.sigma.x() > 0);
      CHECK(h.sigma.x() < 0.003);
      CHECK(std::abs(double(h.rms)) < 0.01);
    }
  }
}

TEST_CASE("planar holes: one scanline through a hole is reported, never fitted", "[flange][planar_holes]") {
  // 8 beams 0.074 rad apart: at 3 m they are 22 cm apart, so at most one crosses each hole; the
  // board is placed so that the beam at +0.037 rad runs through the hole centres.
  sim::LidarModel m = sim::LidarModel::uniform(8, -0.26, 0.26, 1800);
  m.range_noise_sigma_m = 0.003;
  const double z = kHoleBoardX * std::tan(0.26 / 7.0);
  Rng rng(812);
  sim::LidarFrame<double> frame;
  two_hole_board(m, rng, frame, kHoleA + Eigen::Vector3d(0, 0, z), kHoleB + Eigen::Vector3d(0, 0, z));
  const PointView view = frame.cloud.view();
  const auto roi = holes_box(view, 2.5, 3.5);
  PlanarHoleFinder<double> finder;
  Rng r2(5);
  const auto& res = finder.find(view, IndexSpan(roi.data(), roi.size()), PlanarHolesParams{}, r2);
  REQUIRE(res.ok());
  // The two holes, and the open gaps between the discs (rings 22 cm apart: one per ring).
  int n_single = 0;
  for (const auto& h : res.holes) {
    if (h.status == HoleStatus::open) {
      CHECK(std::abs(h.location.y()) < 0.45);
      continue;
    }
    ++n_single;
    CHECK(h.status == HoleStatus::single_ring);
    CHECK(std::string(to_string(h.status)) == "single_ring");
    CHECK(h.rings == 1);
    CHECK(std::isnan(h.center.x()));
    CHECK(std::isnan(h.radius));
    CHECK(h.max_chord == Approx(2 * kHoleRadius).margin(0.015));  // the chord through the centre
    CHECK(std::abs(h.location.z() - z) < 0.005);
  }
  CHECK(n_single == 2);
  CHECK(res.fitted() == 0);
}

TEST_CASE("planar holes: bad input gives a reason", "[flange][planar_holes]") {
  PlanarHoleFinder<double> finder;
  PointCloud<double> empty;
  Rng rng(1);
  CHECK(finder.find(empty.view(), {}, PlanarHolesParams{}, rng).status == PlanarHolesStatus::too_few_points);

  // All NaN.
  PointCloud<double> nan_cloud;
  for (int i = 0; i < 100; ++i) {
    const double q = std::numeric_limits<double>::quiet_NaN();
    nan_cloud.push_back(q, q, q);
  }
  std::vector<std::uint32_t> all(100);
  for (std::uint32_t i = 0; i < 100; ++i) all[i] = i;
  const auto& r1 = finder.find(nan_cloud.view(), IndexSpan(all.data(), all.size()), PlanarHolesParams{}, rng);
  CHECK(r1.status == PlanarHolesStatus::too_few_points);
  CHECK(r1.holes.empty());

  // Invalid parameters name the field.
  PlanarHolesParams bad;
  bad.max_chord_m = 0.01;
  CHECK(std::string(validate(bad).message()).find("max_chord_m") != std::string::npos);
  const auto& r2 = finder.find(nan_cloud.view(), {}, bad, rng);
  CHECK(r2.status == PlanarHolesStatus::invalid_params);
  CHECK(std::string(to_string(r2.status)) == "invalid_params");

  // A wall with no hole: a plane, no gaps.
  sim::Scene scene;
  scene.add(sim::Plane{Eigen::Vector3d::UnitX(), 3.0}, sim::Surface{50.f});
  sim::LidarSimulator lidar(test::dense_model(0.005));
  sim::LidarFrame<double> frame;
  Rng r3(813);
  lidar.simulate(scene, Rigid3d::Identity(), r3, frame);
  BoxFilterParams edge;  // z limits the rings dip in and out of along the wall
  edge.min_m = Eigen::Vector3d(2.5, -1.0, -0.5);
  edge.max_m = Eigen::Vector3d(3.5, 1.0, 0.5);
  BoxFilter crop(edge);
  crop.apply(frame.cloud.view());
  const std::vector<std::uint32_t> roi = crop.indices();
  const auto& r4 = finder.find(frame.cloud.view(), IndexSpan(roi.data(), roi.size()), PlanarHolesParams{}, r3);
  // Rings that dip in and out of the box's z limits leave gaps at the border: open, not holes.
  CHECK(r4.fitted() == 0);
  for (const auto& h : r4.holes) CHECK(h.status == HoleStatus::open);
  // With the box clear of the ring elevations: no gap at all.
  BoxFilterParams inner;
  inner.min_m = Eigen::Vector3d(2.5, -0.3, -0.45);
  inner.max_m = Eigen::Vector3d(3.5, 0.3, 0.45);
  crop.set_params(inner);
  crop.apply(frame.cloud.view());
  const std::vector<std::uint32_t> roi2 = crop.indices();
  const auto& r5 = finder.find(frame.cloud.view(), IndexSpan(roi2.data(), roi2.size()), PlanarHolesParams{}, r3);
  CHECK(r5.status == PlanarHolesStatus::no_holes);
  CHECK(std::string(to_string(r5.status)) == "no_holes");
  CHECK(r4.plane_inliers > 100);

  // Ring selection needs a ring field.
  std::vector<std::uint32_t> sel;
  CHECK_FALSE(select_rings(nan_cloud.view(), {}, 4, 0, sel));
  CHECK(sel.empty());
  CHECK(select_rings(frame.cloud.view(), {}, 4, 1, sel));
  for (const std::uint32_t i : sel) CHECK(frame.cloud.view().ring_at(i) % 4 == 1);
}

TEST_CASE("planar holes: a repeated frame allocates nothing", "[flange][planar_holes]") {
  Rng rng(814);
  sim::LidarFrame<double> frame;
  two_hole_board(test::dense_model(0.005), rng, frame);
  const PointView view = frame.cloud.view();
  const auto roi = holes_box(view, 2.5, 3.5);
  PlanarHoleFinder<float> finder;
  Rng r1(5);
  REQUIRE(finder.find(view, IndexSpan(roi.data(), roi.size()), PlanarHolesParams{}, r1).fitted() == 2);
  std::size_t fitted = 0;
  const std::size_t n = test::count_allocations([&] {
    Rng r2(5);
    fitted = finder.find(view, IndexSpan(roi.data(), roi.size()), PlanarHolesParams{}, r2).fitted();
  });
  CHECK(fitted == 2);
  CHECK(n == 0);
}

// Real data: a 64-beam LiDAR (non-uniform rings, 0.17° apart in the middle, 0.2° azimuth step)
// 3.3 m in front of a board with four holes in a 2×2 pattern. Every 4th ring is kept (offsets
// 0–3) to emulate a 16-line sensor: the upper two holes are crossed by 5–6 rings per subset and
// fitted; the lower two by one ring (the beams there are 1° apart) and reported as single_ring.
// No ground truth: the proof is consistency. Measured (docs/benchmarks.md "## flange"): same
// subset across the two frames ≤ 1.6 mm (centre) and ≤ 1.0 mm (radius); across the four subsets
// ≤ 5.7 mm per axis and ≤ 5.2 mm in radius (each subset's plane sits on its own lasers, whose range
// offsets differ by ±2 cm); the predicted σ per fit is 1–2 mm. Tolerances: 3 mm / 2 mm across
// frames, 8 mm per axis / 7 mm radius across subsets, 3 mm for the hole-to-hole distance.
TEST_CASE("planar holes: pjlab round-hole board, 16 of 64 rings, two frames", "[flange][planar_holes][data]") {
  LIDARLOC_REQUIRE_DATA(f0, "pjlab-roundhole-board/2022-01-18-15-25-03-449.pcd");
  LIDARLOC_REQUIRE_DATA(f1, "pjlab-roundhole-board/2022-01-18-15-25-04-349.pcd");
  BoxFilterParams box;  // round the board (docs/algorithms/flange.md)
  box.min_m = Eigen::Vector3d(2.8, -0.3, -1.0);
  box.max_m = Eigen::Vector3d(4.0, 1.6, 0.5);
  PlanarHoleFinder<double> finder;
  struct Fit {
    Eigen::Vector3d c[2];
    double r[2];
  };
  std::vector<Fit> fits[2];  // [frame][offset]
  std::vector<std::uint32_t> roi, subset;
  int frame_no = 0;
  for (const std::string& path : {f0, f1}) {
    Result<PointCloudf> cloud = read_pcd(path);
    REQUIRE(cloud.ok());
    const PointView view = cloud.value().view();
    REQUIRE(view.has_ring());
    BoxFilter crop(box);
    REQUIRE(crop.apply(view).ok());
    roi = crop.indices();
    for (std::uint32_t k = 0; k < 4; ++k) {
      REQUIRE(select_rings(view, IndexSpan(roi.data(), roi.size()), 4, k, subset));
      Rng rng(1);
      const PlanarHolesResult<double>& res = finder.find(view, IndexSpan(subset.data(), subset.size()), PlanarHolesParams{}, rng);
      INFO(path << " offset " << k);
      REQUIRE(res.ok());
      CHECK(res.plane_rms < 0.015);
      CHECK(res.holes.size() == 4);
      Fit fit;
      int n_ok = 0, n_unresolved = 0;
      for (const PlanarHole<double>& h : res.holes) {
        // The lower holes: one ring of the subset crosses each (single_ring), or the ring below
        // them in the subset misses the board (open).
        if (h.status == HoleStatus::single_ring || h.status == HoleStatus::open) ++n_unresolved;
        if (!h.ok()) continue;
        REQUIRE(n_ok < 2);
        fit.c[n_ok] = h.center;
        fit.r[n_ok] = h.radius;
        ++n_ok;
        CHECK(h.rings >= 5);
        CHECK(h.rms < 0.01);
      }
      REQUIRE(n_ok == 2);
      CHECK(n_unresolved == 2);
      CHECK(fit.c[0].y() > fit.c[1].y());  // sorted left to right seen from the sensor
      fits[frame_no].push_back(fit);
    }
    ++frame_no;
  }
  // Across the two frames, per subset.
  for (std::size_t k = 0; k < 4; ++k)
    for (int h = 0; h < 2; ++h) {
      INFO("offset " << k << " hole " << h);
      CHECK((fits[0][k].c[h] - fits[1][k].c[h]).norm() < 0.003);
      CHECK(std::abs(fits[0][k].r[h] - fits[1][k].r[h]) < 0.002);
    }
  // Across all eight fits.
  for (int h = 0; h < 2; ++h) {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
    double rlo = 1e9, rhi = -1e9;
    for (const auto& per_frame : fits)
      for (const Fit& f : per_frame) {
        lo = lo.cwiseMin(f.c[h]);
        hi = hi.cwiseMax(f.c[h]);
        rlo = std::min(rlo, f.r[h]);
        rhi = std::max(rhi, f.r[h]);
      }
    INFO("hole " << h << " spread " << (hi - lo).transpose() << " radius " << rlo << ".." << rhi);
    CHECK((hi - lo).maxCoeff() < 0.008);
    CHECK(rhi - rlo < 0.007);
    CHECK(rlo > 0.09);  // the holes are ~0.21 m across
    CHECK(rhi < 0.12);
  }
  double dlo = 1e9, dhi = -1e9;
  for (const auto& per_frame : fits)
    for (const Fit& f : per_frame) {
      const double d = (f.c[0] - f.c[1]).norm();
      dlo = std::min(dlo, d);
      dhi = std::max(dhi, d);
    }
  INFO("hole-to-hole distance " << dlo << ".." << dhi);
  CHECK(dhi - dlo < 0.003);
}
