// Never confidently wrong: ambiguous places give `ambiguous` with their candidates, a stale history
// in a look-alike place does not win, a short-range partial scan comes with its yaw, and the extra
// evidence of a request (earlier scans placed by odometry) is checked and used.
#include <cmath>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/reloc/relocalizer.hpp"
#include "lidarloc/sim/grid_scan_simulator.hpp"
#include "lidarloc/sim/grid_worlds.hpp"
#include "lidarloc/sim/kidnap_scenario.hpp"

using namespace lidarloc;

namespace {

/// A 7 m × 4 m room, symmetric under the half turn about its centre: two boxes and their twins.
const OccupancyGrid& symmetric_room() {
  static const OccupancyGrid g = [] {
    const double W = 8.0, H = 5.0;  // 0.5 m margin around the room
    OccupancyGrid m(int(W / 0.05), int(H / 0.05), 0.05, Pose2d(), CellState::unknown);
    sim::fill_rect(m, 0.5, 0.5, W - 0.5, H - 0.5, CellState::free);
    sim::wall(m, 0.5, 0.5, W - 0.5, 0.5);
    sim::wall(m, 0.5, H - 0.5, W - 0.5, H - 0.5);
    sim::wall(m, 0.5, 0.5, 0.5, H - 0.5);
    sim::wall(m, W - 0.5, 0.5, W - 0.5, H - 0.5);
    sim::fill_rect(m, 2.0, 1.0, 2.6, 1.4, CellState::occupied);
    sim::fill_rect(m, W - 2.6, H - 1.4, W - 2.0, H - 1.0, CellState::occupied);
    sim::fill_rect(m, 5.0, 3.2, 5.3, 4.5, CellState::occupied);
    sim::fill_rect(m, W - 5.3, H - 4.5, W - 5.0, H - 3.2, CellState::occupied);
    return m;
  }();
  return g;
}

const OccupancyGrid& corridor() {
  static const OccupancyGrid g = [] {
    sim::CorridorMapParams p;
    p.length_m = 40.0;
    return sim::make_corridor_map(p);
  }();
  return g;
}

Relocalizer<double>& reloc_for(const OccupancyGrid& g) {
  static Relocalizer<double> room, corr;
  Relocalizer<double>& r = &g == &symmetric_room() ? room : corr;
  if (!r.built()) REQUIRE(r.build(g, RelocalizerParams{}).ok());
  return r;
}

bool close_to(const Pose2d& a, const Pose2d& b, double m = 0.2, double deg = 3.0) {
  return (a.translation() - b.translation()).norm() <= m && std::abs(angle_diff(a.yaw, b.yaw)) <= deg_to_rad(deg);
}

template <typename Scalar>
bool has_candidate(const RelocalizationResult<Scalar>& r, const Pose2d& p) {
  for (std::size_t i = 0; i < r.candidate_count; ++i)
    if (close_to(r.candidates[i].T_map_base.template cast<double>(), p)) return true;
  return false;
}

/// Scans (the current one and three before it) of a stationary robot, with people walking.
struct Scans {
  LaserScan scan;
  std::vector<LaserScan> previous;
};
Scans simulate(const OccupancyGrid& g, const Pose2d& truth, std::uint64_t seed, sim::GridScanSimulatorParams sp = {}) {
  sim::GridScanSimulator sim(g, sp);
  Rng rng(seed);
  sim.randomize_scene(truth, rng);
  Scans s;
  s.previous.resize(3);
  for (LaserScan& p : s.previous) {
    sim.simulate(truth, rng, p);
    sim.step_people(0.2, rng);
  }
  sim.simulate(truth, rng, s.scan);
  return s;
}

RelocalizationRequest<double> request_of(const Scans& s) {
  RelocalizationRequest<double> req;
  req.scan = &s.scan;
  req.previous_scans = Span<const LaserScan>(s.previous.data(), s.previous.size());
  return req;
}

}  // namespace

TEST_CASE("A half-turn symmetric room: ambiguous, with the pose and its twin as candidates", "[reloc][ambiguity]") {
  Relocalizer<double>& rel = reloc_for(symmetric_room());
  const Pose2d truth(2.3, 2.9, 0.4), twin(8.0 - 2.3, 5.0 - 2.9, 0.4 + pi_v<double>);
  const Scans s = simulate(symmetric_room(), truth, 3);
  const RelocalizationResult<double> r = rel.relocalize(request_of(s));  // no history, no IMU
  INFO(to_string(r.status) << " " << r.reason << " candidates " << r.candidate_count);
  REQUIRE(r.status == RelocStatus::ambiguous);
  CHECK_FALSE(r.ok());
  CHECK(std::string(r.reason).find("ambiguity margin") != std::string::npos);
  REQUIRE(r.candidate_count >= 2);
  CHECK(has_candidate(r, truth));
  CHECK(has_candidate(r, twin));
  for (std::size_t i = 1; i < r.candidate_count; ++i) CHECK(r.candidates[i - 1].rank() >= r.candidates[i].rank());
  // The IMU yaw tells the twins apart (they face opposite ways): found, the truth.
  RelocalizationRequest<double> imu = request_of(s);
  imu.has_imu_yaw = true;
  imu.imu_yaw = truth.yaw + 0.05;
  const RelocalizationResult<double> ri = rel.relocalize(imu);
  REQUIRE(ri.ok());
  CHECK(close_to(ri.T_map_base, truth));
  CHECK(ri.candidates[0].T_map_base.x == ri.T_map_base.x);
}

TEST_CASE("The repetitive corridor: ambiguous with the truth among the candidates, never a confident wrong pose",
          "[reloc][ambiguity]") {
  Relocalizer<double>& rel = reloc_for(corridor());
  sim::KidnapScenarioParams kp;
  kp.mode = sim::HistoryMode::no_prior;
  sim::KidnapScenario sc(corridor(), kp);
  Rng rng(17);
  int ambiguous = 0, found = 0;
  for (int i = 0; i < 6; ++i) {
    sim::KidnapTrial t;
    REQUIRE(sc.generate(rng, t));
    RelocalizationRequest<double> req;
    req.scan = &t.scan;
    req.previous_scans = Span<const LaserScan>(t.previous_scans.data(), t.previous_scans.size());
    req.has_imu_yaw = t.has_imu_yaw;
    req.imu_yaw = t.imu_yaw;
    const RelocalizationResult<double> r = rel.relocalize(req);
    INFO("trial " << i << " " << to_string(r.status) << " candidates " << r.candidate_count);
    if (r.ok()) {
      ++found;
      CHECK(close_to(r.T_map_base, t.truth));  // found means right
    } else if (r.status == RelocStatus::ambiguous) {
      ++ambiguous;
      CHECK(r.candidate_count >= 2);
      CHECK(has_candidate(r, t.truth));
      // The tied places are the corridor's look-alikes, pitches apart.
      const Pose2d best = r.candidates[0].T_map_base, second = r.candidates[1].T_map_base;
      CHECK((best.translation() - second.translation()).norm() > 3.0);
    }
  }
  CHECK(ambiguous >= 3);
  CHECK(found + ambiguous >= 5);
}

TEST_CASE("A stale history at a look-alike place of the corridor does not win", "[reloc][ambiguity]") {
  Relocalizer<double>& rel = reloc_for(corridor());
  // The robot is carried 8 m down the corridor (two pitches: the same doors and pillar) and
  // turned; its history still describes the drive before.
  const Pose2d truth(21.3, 3.3, 0.3), before(truth.x - 8.0, truth.y, truth.yaw - 0.7);
  const Scans s = simulate(corridor(), truth, 5, sim::GridScanSimulatorParams{});
  PoseHistory<double> h;
  for (int i = 0; i < 10; ++i)
    h.add(Pose2d(before.x - 0.08 * (9 - i) * std::cos(before.yaw), before.y - 0.08 * (9 - i) * std::sin(before.yaw),
                 before.yaw));
  RelocalizationRequest<double> req = request_of(s);
  req.history = &h;
  req.has_imu_yaw = true;  // the gyro saw the turn
  req.imu_yaw = truth.yaw;
  const RelocalizationResult<double> r = rel.relocalize(req);
  INFO(to_string(r.status) << " stage " << to_string(r.stage) << " at " << r.T_map_base.x << ", " << r.T_map_base.y);
  CHECK(r.used_history);
  CHECK_FALSE(r.prior_trusted);  // the look-alike's yaw is the IMU's, not the history's
  CHECK_FALSE((r.ok() && !close_to(r.T_map_base, truth)));
  CHECK(r.status == RelocStatus::ambiguous);
  CHECK(has_candidate(r, truth));
  // The paper's rule (no cross-check) accepts the look-alike in the stale region.
  RelocalizerParams p;
  p.prior_global_check = false;
  Relocalizer<double> paper;
  REQUIRE(paper.build(corridor(), p).ok());
  const RelocalizationResult<double> rp = paper.relocalize(req);
  REQUIRE(rp.ok());
  CHECK(rp.stage == RelocStage::prior);
  CHECK((rp.T_map_base.translation() - truth.translation()).norm() > 5.0);
}

TEST_CASE("A valid history: trusted without the global check; checked, it breaks the corridor's tie",
          "[reloc][ambiguity]") {
  Relocalizer<double>& rel = reloc_for(corridor());
  const Pose2d truth(21.3, 3.3, 0.3);
  const Scans s = simulate(corridor(), truth, 7);
  PoseHistory<double> h;
  for (int i = 0; i < 10; ++i)
    h.add(Pose2d(truth.x - 0.08 * (9 - i) * std::cos(truth.yaw), truth.y - 0.08 * (9 - i) * std::sin(truth.yaw),
                 truth.yaw + 0.01 * (i % 3 - 1)));
  RelocalizationRequest<double> req = request_of(s);
  req.history = &h;
  req.has_imu_yaw = true;
  req.imu_yaw = truth.yaw;
  // Trusted (found in the history's region with its heading, scoring well): no global search.
  const RelocalizationResult<double> r = rel.relocalize(req);
  INFO(to_string(r.status) << " " << r.reason);
  REQUIRE(r.ok());
  CHECK(r.prior_trusted);
  CHECK(r.stage == RelocStage::prior);
  CHECK(close_to(r.T_map_base, truth));
  CHECK(r.best_global_score == 0.0);
  // Without the history the same scan is ambiguous.
  RelocalizationRequest<double> none = req;
  none.history = nullptr;
  CHECK(rel.relocalize(none).status == RelocStatus::ambiguous);
  // Checked anyway, the look-alikes 8 m away tie with it and the history breaks the tie; the
  // check, bounded by the answer's rank, scores fewer nodes than one that searches as without it.
  RelocalizerParams p;
  p.check_trusted_prior = true;
  Relocalizer<double> checked;
  REQUIRE(checked.build(corridor(), p).ok());
  const RelocalizationResult<double> rc = checked.relocalize(req);
  REQUIRE(rc.ok());
  CHECK(rc.stage == RelocStage::prior);
  CHECK(close_to(rc.T_map_base, truth));
  REQUIRE(rc.candidate_count >= 2);
  CHECK(rc.runner_up_score > rc.candidates[0].rank() - 0.05);
  CHECK(std::abs(rc.candidates[1].T_map_base.x - truth.x) > 7.0);
  p.cross_check_allowance = 1.0;
  Relocalizer<double> full;
  REQUIRE(full.build(corridor(), p).ok());
  const RelocalizationResult<double> rf = full.relocalize(req);
  REQUIRE(rf.ok());
  CHECK(close_to(rf.T_map_base, rc.T_map_base, 0.01, 0.1));
  CHECK(rc.nodes_scored < rf.nodes_scored);
  CHECK(r.nodes_scored < rc.nodes_scored);
}

TEST_CASE("Yaw of a short-range partial scan: the distance polish", "[reloc][ambiguity][refinement]") {
  // A 180° 5.6 m scanner in the 20 m office, started 2.5° and 4 cm off: the polish on the distance
  // field returns within 1° of the true yaw on every trial.
  sim::OfficeMapParams op;
  op.width_m = op.height_m = 20.0;
  op.seed = 5;
  const OccupancyGrid g = sim::make_office_map(op);
  LikelihoodFieldParams fp;
  LikelihoodField field;
  REQUIRE(field.build(g, fp).ok());
  sim::GridScanSimulatorParams sp;
  sp.angle_min = -1.5707963f;
  sp.angle_increment = 0.0061359233f;
  sp.beams = 512;
  sp.range_max = 5.6f;
  sp.range_noise_sigma_m = 0.02;
  sp.people_beam_fraction = 0.15;
  sim::GridScanSimulator sim(g, sp);
  Rng rng(23);
  double worst = 0, worst_field = 0, sum = 0, sum_field = 0;
  for (int i = 0; i < 20; ++i) {
    Pose2d truth;
    REQUIRE(sim.random_free_pose(rng, 0.4, truth));
    LaserScan scan;
    sim.randomize_scene(truth, rng);
    sim.simulate(truth, rng, scan);
    std::vector<Eigen::Vector2d> pts;
    scan_to_points(scan, pts);
    if (pts.size() < 30) continue;
    const Pose2d start(truth.x + 0.04, truth.y - 0.02, truth.yaw + deg_to_rad(2.5));
    const FieldRefinementResult<double> r = refine_on_field(field, pts, {}, start);
    const FieldRefinementResult<double> p = polish_on_distance(field, pts, r.T_map_base);
    const double ef = std::abs(angle_diff(r.T_map_base.yaw, truth.yaw)), ep = std::abs(angle_diff(p.T_map_base.yaw, truth.yaw));
    worst_field = std::max(worst_field, ef);
    worst = std::max(worst, ep);
    sum_field += ef;
    sum += ep;
    INFO("trial " << i << " field " << (r.T_map_base.translation() - truth.translation()).norm() << " m "
                  << rad_to_deg(angle_diff(r.T_map_base.yaw, truth.yaw)) << " deg, polished "
                  << (p.T_map_base.translation() - truth.translation()).norm() << " m "
                  << rad_to_deg(angle_diff(p.T_map_base.yaw, truth.yaw)) << " deg, " << pts.size() << " points");
    CHECK((p.T_map_base.translation() - truth.translation()).norm() < 0.3);  // (along a corridor: loose)
    CHECK(p.covariance(2, 2) > 0);
  }
  INFO("yaw error worst / sum: field " << rad_to_deg(worst_field) << " / " << rad_to_deg(sum_field) << " deg, polished "
                                      << rad_to_deg(worst) << " / " << rad_to_deg(sum) << " deg");
  CHECK(rad_to_deg(worst) < 1.0);
  CHECK(sum < sum_field);
  // Degenerate polish input: no points, no iterations, too few inliers — the pose is kept.
  const Pose2d p0(5, 5, 0.1);
  CHECK(polish_on_distance(field, std::vector<Eigen::Vector2d>{}, p0).T_map_base.x == p0.x);
  DistancePolishParams none;
  none.max_iterations = 0;
  CHECK(polish_on_distance(field, std::vector<Eigen::Vector2d>{{1, 0}}, p0, none).iterations == 0);
  CHECK(polish_on_distance(field, std::vector<Eigen::Vector2d>{{1, 0}, {0, 1}}, p0).T_map_base.yaw == p0.yaw);
  DistancePolishParams bad;
  bad.truncation_m = 0;
  CHECK(bad.validate().message().find("truncation_m") != std::string::npos);
}

TEST_CASE("Relocalizer: extra points with origins, bad extra input, bad decision parameters", "[reloc][ambiguity]") {
  Relocalizer<double>& rel = reloc_for(symmetric_room());
  const Pose2d truth(2.3, 2.9, 0.4);
  const Scans s = simulate(symmetric_room(), truth, 3);
  // An earlier scan 0.6 m back, placed by odometry: its end points and origin in the current frame.
  const Pose2d T_now_then(-0.6, 0.1, -0.2);
  const Scans e = simulate(symmetric_room(), truth * T_now_then, 4);
  std::vector<Eigen::Vector2d> extra, origins;
  scan_to_points(e.scan, T_now_then, extra);
  origins.assign(extra.size(), T_now_then.translation());
  RelocalizationRequest<double> req = request_of(s);
  req.extra_points_base = Span<const Eigen::Vector2d>(extra.data(), extra.size());
  req.extra_origins_base = Span<const Eigen::Vector2d>(origins.data(), origins.size());
  const RelocalizationResult<double> r = rel.relocalize(req);
  CHECK(r.extra_points == extra.size());
  CHECK(r.status == RelocStatus::ambiguous);  // the twin room is a twin for the wider view too
  CHECK(has_candidate(r, truth));
  // Origins not parallel to the points: a clear error.
  RelocalizationRequest<double> bad = req;
  bad.extra_origins_base = Span<const Eigen::Vector2d>(origins.data(), origins.size() - 1);
  const RelocalizationResult<double> rb = rel.relocalize(bad);
  CHECK(rb.status == RelocStatus::invalid_request);
  CHECK(std::string(rb.reason).find("extra_origins_base") != std::string::npos);
  // Non-finite extra points are skipped.
  std::vector<Eigen::Vector2d> nan_pts = extra;
  nan_pts[0].x() = std::numeric_limits<double>::quiet_NaN();
  nan_pts[1].y() = std::numeric_limits<double>::infinity();
  RelocalizationRequest<double> nan_req = req;
  nan_req.extra_points_base = Span<const Eigen::Vector2d>(nan_pts.data(), nan_pts.size());
  CHECK(rel.relocalize(nan_req).extra_points == extra.size() - 2);
  CHECK(std::string(to_string(RelocStatus::ambiguous)) == "ambiguous");
  // Decision parameters outside their range name themselves.
  RelocalizerParams p;
  p.ambiguity_margin = -0.1;
  CHECK(p.validate().message().find("ambiguity_margin") != std::string::npos);
  p = RelocalizerParams{};
  p.cross_check_allowance = 2;
  CHECK(p.validate().message().find("cross_check_allowance") != std::string::npos);
  p = RelocalizerParams{};
  p.candidate_separation_m = 0;
  CHECK(p.validate().message().find("candidate_separation") != std::string::npos);
  p = RelocalizerParams{};
  p.local_probe_radius_m = std::numeric_limits<double>::quiet_NaN();
  CHECK_FALSE(p.validate().ok());
  p = RelocalizerParams{};
  p.polish.truncation_m = -1;
  CHECK(p.validate().message().find("truncation_m") != std::string::npos);
}
