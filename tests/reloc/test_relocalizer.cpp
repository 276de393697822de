#include <cmath>
#include <cstdlib>
#include <limits>

#include <catch2/catch.hpp>

#include "lidarloc/reloc/relocalizer.hpp"
#include "lidarloc/sim/grid_worlds.hpp"
#include "lidarloc/sim/kidnap_scenario.hpp"
#define LIDARLOC_DEFINE_ALLOCATION_COUNTER
#include "support/allocation_counter.hpp"


using namespace lidarloc;

namespace {
const OccupancyGrid& small_office() {
  static const OccupancyGrid g = [] {
    sim::OfficeMapParams p;
    p.width_m = p.height_m = 20.0;
    p.seed = 5;
    return sim::make_office_map(p);
  }();
  return g;
}

template <typename Scalar>
Relocalizer<Scalar>& reloc_for_office() {
  static Relocalizer<Scalar> r = [] {
    Relocalizer<Scalar> x;
    REQUIRE(x.build(small_office(), RelocalizerParams{}).ok());
    return x;
  }();
  return r;
}

template <typename Scalar>
RelocalizationRequest<Scalar> request_of(const sim::KidnapTrial& t, PoseHistory<Scalar>& h) {
  h.clear();
  for (const Pose2d& p : t.history) h.add(p.cast<Scalar>());
  RelocalizationRequest<Scalar> req;
  req.scan = &t.scan;
  req.T_base_laser = t.T_base_laser.cast<Scalar>();
  req.previous_scans = Span<const LaserScan>(t.previous_scans.data(), t.previous_scans.size());
  if (!t.history.empty()) req.history = &h;
  req.has_imu_yaw = t.has_imu_yaw;
  req.imu_yaw = Scalar(t.imu_yaw);
  return req;
}

/// One valid-prior kidnapping trial of the small office (seed 41).
sim::KidnapTrial office_trial() {
  sim::KidnapScenarioParams kp;
  sim::KidnapScenario sc(small_office(), kp);
  Rng rng(41);
  sim::KidnapTrial t;
  REQUIRE(sc.generate(rng, t));
  return t;
}

template <typename Scalar>
bool close(const RelocalizationResult<Scalar>& r, const Pose2d& truth, double m = 0.1, double deg = 2.0) {
  return r.ok() && (r.T_map_base.template cast<double>().translation() - truth.translation()).norm() <= m &&
         std::abs(angle_diff(double(r.T_map_base.yaw), truth.yaw)) <= deg_to_rad(deg);
}
}  // namespace

TEMPLATE_TEST_CASE("Relocalizer with a valid 3-sigma prior finds the pose in the prior stage", "[reloc][relocalizer]",
                   float, double) {
  Relocalizer<TestType>& rel = reloc_for_office<TestType>();
  sim::KidnapScenarioParams kp;
  kp.T_base_laser = Pose2d(0.2, 0.0, 0.0);
  sim::KidnapScenario sc(small_office(), kp);
  Rng rng(11);
  PoseHistory<TestType> h;
  int ok = 0;
  for (int i = 0; i < 8; ++i) {
    sim::KidnapTrial t;
    REQUIRE(sc.generate(rng, t));
    const auto r = rel.relocalize(request_of(t, h));
    INFO("trial " << i << " status " << to_string(r.status) << " stage " << to_string(r.stage));
    if (t.prior_valid) {
      CHECK(r.stage == RelocStage::prior);
      CHECK(r.used_dynamic_filter);
      CHECK(r.dynamic_removed > 0);
      CHECK(r.reduction_ratio > 0.3);
    }
    ok += close(r, t.truth) ? 1 : 0;
    if (r.ok()) {
      CHECK(r.score > 0.5);
      CHECK(r.covariance(0, 0) > 0);
      CHECK(rel.pose_valid(r.T_map_base));
    }
  }
  CHECK(ok >= 7);
}

TEST_CASE("Relocalizer: spiral expansion from a nearby wrong prior, global without a prior", "[reloc][relocalizer]") {
  Relocalizer<double>& rel = reloc_for_office<double>();
  sim::KidnapScenarioParams kp;
  sim::KidnapScenario sc(small_office(), kp);
  Rng rng(29);
  PoseHistory<double> h;
  int spiral = 0, spiral_ok = 0;
  for (int i = 0; i < 6; ++i) {
    sim::KidnapTrial t;
    REQUIRE(sc.generate(rng, t));
    // Shift the whole history by 2.5 m: outside its 3σ ellipse, within the first spiral rings.
    const Eigen::Vector2d shift(2.5 * std::cos(1.0 + i), 2.5 * std::sin(1.0 + i));
    for (Pose2d& p : t.history) p = Pose2d(p.x + shift.x(), p.y + shift.y(), p.yaw);
    const auto r = rel.relocalize(request_of(t, h));
    if (r.stage == RelocStage::spiral) {
      ++spiral;
      spiral_ok += close(r, t.truth) ? 1 : 0;
      CHECK(r.spiral_rings >= 1);
    }
    // (A look-alike place inside the shifted 3σ region can still be accepted in the prior stage —
    // the benchmark measures how often; here only the spiral mechanics are checked.)
  }
  CHECK(spiral >= 4);
  CHECK(spiral_ok >= spiral - 1);

  kp.mode = sim::HistoryMode::no_prior;
  sim::KidnapScenario none(small_office(), kp);
  int global_ok = 0;
  for (int i = 0; i < 4; ++i) {
    sim::KidnapTrial t;
    REQUIRE(none.generate(rng, t));
    auto req = request_of(t, h);
    if (i % 2) req.has_imu_yaw = false;  // full 360° search
    const auto r = rel.relocalize(req);
    CHECK(r.stage == RelocStage::global);
    CHECK_FALSE(r.used_history);
    CHECK(r.used_imu == bool(i % 2 == 0));
    global_ok += close(r, t.truth) ? 1 : 0;
  }
  CHECK(global_ok >= 3);
}

TEST_CASE("Relocalizer degenerate input: not built, no scan, all-NaN, bad metadata, bad params",
          "[reloc][relocalizer]") {
  Relocalizer<double> unbuilt;
  LaserScan scan;
  scan.angle_min = -1.f;
  scan.angle_increment = 0.01f;
  scan.range_max = 10.f;
  scan.ranges.assign(200, std::numeric_limits<float>::quiet_NaN());
  RelocalizationRequest<double> req;
  req.scan = &scan;
  CHECK(unbuilt.relocalize(req).status == RelocStatus::not_built);
  Relocalizer<double>& rel = reloc_for_office<double>();
  RelocalizationRequest<double> none;
  CHECK(rel.relocalize(none).status == RelocStatus::invalid_request);
  const auto nan = rel.relocalize(req);
  CHECK(nan.status == RelocStatus::too_few_points);
  CHECK(nan.valid_points == 0);
  LaserScan bad = scan;
  bad.angle_increment = 0.f;
  req.scan = &bad;
  CHECK(rel.relocalize(req).status == RelocStatus::invalid_request);
  req.scan = &scan;
  req.has_imu_yaw = true;
  req.imu_yaw = std::numeric_limits<double>::quiet_NaN();
  CHECK(rel.relocalize(req).status == RelocStatus::invalid_request);
  RelocalizerParams p;
  p.accept_score = 2.0;
  Relocalizer<double> r2;
  const Status s = r2.build(small_office(), p);
  CHECK_FALSE(s.ok());
  CHECK(s.message().find("scores") != std::string::npos);
  CHECK(r2.build(OccupancyGrid(), RelocalizerParams{}).code() == ErrorCode::empty_input);
  // A map without any obstacle: nothing can match.
  Relocalizer<double> blank;
  REQUIRE(blank.build(OccupancyGrid(100, 100, 0.05, Pose2d(), CellState::free), RelocalizerParams{}).ok());
  LaserScan s3 = scan;
  s3.ranges.assign(200, 3.f);
  req.scan = &s3;
  req.has_imu_yaw = false;
  CHECK(blank.relocalize(req).status == RelocStatus::not_found);
}

TEST_CASE("Relocalizer is deterministic and allocates nothing after warm-up", "[reloc][relocalizer]") {
  Relocalizer<double>& rel = reloc_for_office<double>();
  const sim::KidnapTrial t = office_trial();
  PoseHistory<double> h;
  const auto req = request_of(t, h);
  const auto a = rel.relocalize(req);  // warm-up
  RelocalizationResult<double> b;
  CHECK(lidarloc::test::count_allocations([&] { b = rel.relocalize(req); }) == 0);
  REQUIRE(a.ok());
  CHECK(a.T_map_base.x == b.T_map_base.x);
  CHECK(a.T_map_base.yaw == b.T_map_base.yaw);
  CHECK(a.nodes_scored == b.nodes_scored);
  // The global stage too.
  RelocalizationRequest<double> g = req;
  g.history = nullptr;
  rel.relocalize(g);
  RelocalizationResult<double> c;
  CHECK(lidarloc::test::count_allocations([&] { c = rel.relocalize(g); }) == 0);
  CHECK(c.stage == RelocStage::global);
  // With extra points and their origins (earlier scans placed by odometry): the candidates, the
  // ranking over the previous scans and the free-space check of the extra beams reuse buffers.
  std::vector<Eigen::Vector2d> extra, origins;
  scan_to_points(t.previous_scans[0], Pose2d(-0.3, 0.0, 0.1) * t.T_base_laser, extra);
  origins.assign(extra.size(), (Pose2d(-0.3, 0.0, 0.1) * t.T_base_laser).translation());
  RelocalizationRequest<double> x = g;
  x.extra_points_base = Span<const Eigen::Vector2d>(extra.data(), extra.size());
  x.extra_origins_base = Span<const Eigen::Vector2d>(origins.data(), origins.size());
  rel.relocalize(x);
  RelocalizationResult<double> d;
  CHECK(lidarloc::test::count_allocations([&] { d = rel.relocalize(x); }) == 0);
  CHECK(d.extra_points == extra.size());
  CHECK(d.candidate_count >= 1);
}

TEST_CASE("Relocalizer: absurd but finite input (history 1e20 m away, ranges of 1e29 m) gives an answer or a reason",
          "[reloc][relocalizer]") {
  // Before the grid indices were saturated (core/grid_index.hpp), these requests converted
  // doubles beyond int's range to cell indices: undefined behaviour, which CI's sanitizer stage
  // aborts on. Now the far history is a prior outside the map (the global search answers) and
  // the far end points are misses.
  Relocalizer<double>& rel = reloc_for_office<double>();
  sim::KidnapTrial t = office_trial();
  for (Pose2d& p : t.history) p = Pose2d(p.x + 1e20, p.y - 1e20, p.yaw);
  PoseHistory<double> h;
  const auto far = rel.relocalize(request_of(t, h));
  INFO("far history: " << to_string(far.status) << " stage " << to_string(far.stage));
  CHECK(far.stage == RelocStage::global);
  CHECK(close(far, t.truth));

  LaserScan huge = t.scan;
  huge.range_max = 1e30f;
  for (std::size_t k = 0; k < huge.ranges.size(); k += 4) huge.ranges[k] = 1e29f;
  auto req = request_of(t, h);
  req.history = nullptr;
  req.scan = &huge;
  req.previous_scans = {};
  const auto r = rel.relocalize(req);
  INFO("far end points: " << to_string(r.status) << " reason " << r.reason);
  CHECK((r.status == RelocStatus::ok || r.status == RelocStatus::not_found));
  if (r.ok()) CHECK(close(r, t.truth));
}
