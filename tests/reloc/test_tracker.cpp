// Tracker (reloc/tracker.hpp) against simulated ground truth: a kidnap while driving is noticed,
// answered without a pose and re-localized, never confidently wrong; the trigger (a jump of the
// match, a scan that does not fit) and one unfitting scan that is not a loss; two identical rooms
// kept as rival hypotheses until the robot drives out, the loser pruned; streams without
// odometry; bad input; no allocation per scan in steady state.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/reloc/tracker.hpp"
#include "lidarloc/sim/grid_scan_simulator.hpp"
#include "lidarloc/sim/grid_worlds.hpp"
#include "lidarloc/sim/kidnap_drive.hpp"
#include "reloc/reloc_test_maps.hpp"
#include "support/allocation_counter.hpp"

using namespace lidarloc;

namespace {


RelocalizerParams fine_params() {
  RelocalizerParams p;
  p.field.sigma_hit_m = 0.1;  // relocalize's default for a 5 cm map
  return p;
}

Relocalizer<double>& office_relocalizer() {
  static Relocalizer<double> r = [] {
    Relocalizer<double> x;
    REQUIRE(x.build(test::office20(), fine_params()).ok());
    return x;
  }();
  return r;
}

bool within(const Pose2d& a, const Pose2d& b) {
  return (a.translation() - b.translation()).norm() <= 0.2 && std::abs(angle_diff(a.yaw, b.yaw)) <= deg_to_rad(3.0);
}

/// One scan of a stream: the scan, its odometry and (first scan) the prior.
TrackerRequest<double> request(const LaserScan& scan, const Pose2d& T_base_laser, const Pose2d* odom,
                               const PoseHistory<double>* prior = nullptr) {
  TrackerRequest<double> q;
  q.scan = &scan;
  q.T_base_laser = T_base_laser;
  q.has_odom = odom != nullptr;
  if (odom) q.T_odom_base = *odom;
  q.history = prior;
  return q;
}

/// The drive's scans through a tracker, seeded with the true start; the answers.
std::vector<TrackerResult<double>> track_drive(Tracker<double>& tr, const sim::KidnapDrive& d) {
  PoseHistory<double> start;
  start.add(d.scans[0].truth);
  std::vector<TrackerResult<double>> out;
  for (std::size_t k = 0; k < d.scans.size(); ++k)
    out.push_back(tr.track(request(d.scans[k].scan, d.T_base_laser, &d.scans[k].odom, k == 0 ? &start : nullptr)));
  return out;
}

/// Fewer coarse optima per global search than the default (the test's time), where the test is
/// about something else than the global search's recall.
TrackerParams quick_params() {
  TrackerParams p;
  p.global_candidates = 8;
  return p;
}

/// A 360° scanner (12 m) on people's 12 % of the beams: the generated office re-localizes quickly.
sim::KidnapDriveParams office_drive() {
  sim::KidnapDriveParams p;
  const double people = p.sensor.people_beam_fraction, near = p.sensor.people_min_range_m;
  p.sensor = sim::GridScanSimulatorParams{};
  p.sensor.people_beam_fraction = people;
  p.sensor.people_min_range_m = near;
  p.scan_count = 50;
  p.kidnap_scan = 20;
  return p;
}

}  // namespace

TEST_CASE("Tracker: a kidnap while driving is noticed, answered without a pose, re-localized, never wrong",
          "[reloc][tracker]") {
  sim::KidnapDriveScenario sc(test::office20(), office_drive());
  for (std::uint64_t seed : {3u, 4u}) {
    Rng rng(seed);
    sim::KidnapDrive d;
    REQUIRE(sc.generate(rng, d));
    Tracker<double> tr;
    REQUIRE(tr.init(office_relocalizer()).ok());  // the defaults
    const std::vector<TrackerResult<double>> r = track_drive(tr, d);
    int wrong = 0, streak = 0, relocalized_at = -1;
    for (std::size_t k = 0; k < r.size(); ++k) {
      const bool good = r[k].ok() && within(r[k].T_map_base, d.scans[k].truth);
      wrong += r[k].ok() && !good ? 1 : 0;
      if (k < d.kidnap_scan) {
        INFO("seed " << seed << " scan " << k << ": " << to_string(r[k].status) << " " << r[k].reason);
        CHECK(good);
      } else {
        streak = good ? streak + 1 : 0;
        if (streak == 10 && relocalized_at < 0) relocalized_at = int(k) - 9;
      }
    }
    INFO("seed " << seed << ": kidnap at " << d.kidnap_scan << ", re-localized at " << relocalized_at);
    CHECK(wrong == 0);
    // The first scan after the carrying already has no pose: it does not fit the tracked one.
    CHECK(r[d.kidnap_scan].status == TrackerStatus::suspect);
    CHECK(r[d.kidnap_scan].candidate_count == 1);
    // Lost after lost_after unfitting scans, then hypotheses until one wins clearly.
    const std::size_t lost = d.kidnap_scan + std::size_t(tr.params().lost_after) - 1;
    CHECK_FALSE(r[lost].ok());
    CHECK(r[lost].status != TrackerStatus::suspect);
    CHECK(r[lost].global_searches == 1);
    REQUIRE(relocalized_at >= 0);
    CHECK(relocalized_at - int(d.kidnap_scan) <= 20);
    // The commit comes after commit_scans scans of evidence, from the global search's hypotheses.
    CHECK(relocalized_at - int(d.kidnap_scan) >= tr.params().lost_after + tr.params().commit_scans - 2);
    CHECK(r[std::size_t(relocalized_at)].stage == RelocStage::global);
  }
}

TEST_CASE("Tracker: the trigger — a match that jumps, scans that do not fit; one bad scan is no loss",
          "[reloc][tracker]") {
  sim::KidnapDriveParams p = office_drive();
  p.kidnap_scan = 1000;
  p.scan_count = 24;
  sim::KidnapDriveScenario sc(test::office20(), p);
  Rng rng(3);
  sim::KidnapDrive d;
  REQUIRE(sc.generate(rng, d));
  PoseHistory<double> start;
  start.add(d.scans[0].truth);

  SECTION("one scan from elsewhere is suspect, the next fits again") {
    Tracker<double> tr;
    REQUIRE(tr.init(office_relocalizer()).ok());
    sim::GridScanSimulator other(test::office20(), p.sensor);
    LaserScan elsewhere;
    Pose2d far;
    REQUIRE(other.random_free_pose(rng, 0.4, far));
    while ((far.translation() - d.scans[12].truth.translation()).norm() < 5) REQUIRE(other.random_free_pose(rng, 0.4, far));
    other.simulate(far * d.T_base_laser, rng, elsewhere);
    for (std::size_t k = 0; k < d.scans.size(); ++k) {
      const LaserScan& s = k == 12 ? elsewhere : d.scans[k].scan;
      const TrackerResult<double> t = tr.track(request(s, d.T_base_laser, &d.scans[k].odom, k == 0 ? &start : nullptr));
      INFO("scan " << k << ": " << to_string(t.status) << " " << t.reason);
      if (k == 12) {
        CHECK(t.status == TrackerStatus::suspect);
        CHECK(t.unfit_scans == 1);
        CHECK(std::string(t.reason).find("does not fit") != std::string::npos);
      } else {
        CHECK(t.ok());
        CHECK(within(t.T_map_base, d.scans[k].truth));
        CHECK(t.unfit_scans == 0);
      }
    }
  }

  SECTION("an odometry jump the scans contradict fires the Mahalanobis trigger; lost, then found again") {
    Tracker<double> tr;
    REQUIRE(tr.init(office_relocalizer(), quick_params()).ok());
    const Pose2d glitch(0.0, 0.25, 0.0);  // the odometry claims a 25 cm sideways slip after scan 9
    int triggered = 0, wrong = 0, found_after = 0;
    bool lost = false;
    for (std::size_t k = 0; k < d.scans.size(); ++k) {
      const Pose2d odom = k >= 10 ? d.scans[k].odom * glitch : d.scans[k].odom;
      const TrackerResult<double> t = tr.track(request(d.scans[k].scan, d.T_base_laser, &odom, k == 0 ? &start : nullptr));
      INFO("scan " << k << ": " << to_string(t.status) << " d_M " << t.mahalanobis << " cand "
                    << (t.candidate_count ? t.candidates[0].T_map_base.x - d.scans[k].truth.x : 0.0) << ", "
                    << (t.candidate_count ? t.candidates[0].T_map_base.y - d.scans[k].truth.y : 0.0) << " score "
                    << (t.candidate_count ? t.candidates[0].score : 0.0));
      if (k < 10) CHECK(t.ok());
      if (k == 10) {
        CHECK_FALSE(t.ok());
        CHECK(t.triggered);
        CHECK(t.mahalanobis > tr.params().history.trigger_threshold);
        CHECK(t.status == TrackerStatus::suspect);
      }
      triggered += t.triggered ? 1 : 0;
      lost = lost || t.status == TrackerStatus::relocalizing || t.status == TrackerStatus::ambiguous;
      if (t.ok() && !within(t.T_map_base, d.scans[k].truth)) ++wrong;
      if (k > 10 && t.ok()) ++found_after;
    }
    CHECK(triggered >= 1);
    CHECK(lost);
    CHECK(wrong == 0);
    CHECK(found_after >= 5);
  }
}

namespace {
// Two identical rooms (desk, cabinet, pillar; door to the north) off one corridor, whose only
// features are a pillar near room A and a bench in the middle: from inside a room, facing away from
// the door, a 180° scan cannot tell A from B.
OccupancyGrid twin_rooms() {
  OccupancyGrid g(400, 240, 0.05, Pose2d(), CellState::unknown);
  sim::fill_rect(g, 1, 1, 19, 11, CellState::free);
  sim::wall(g, 1, 1, 19, 1);
  sim::wall(g, 1, 11, 19, 11);
  sim::wall(g, 1, 1, 1, 11);
  sim::wall(g, 19, 1, 19, 11);
  for (double x0 : {1.0, 12.0}) {
    sim::wall(g, x0 + 6, 1, x0 + 6, 7);
    sim::wall(g, x0, 7, x0 + 4.5, 7);
    sim::wall(g, x0 + 5.5, 7, x0 + 6, 7);
    sim::fill_rect(g, x0 + 1, 1.5, x0 + 2.5, 2.3, CellState::occupied);
    sim::fill_rect(g, x0 + 4.3, 1.0, x0 + 5.5, 1.6, CellState::occupied);
    sim::disc(g, x0 + 3.5, 4.5, 0.2);
  }
  sim::wall(g, 12, 1, 12, 7);
  sim::disc(g, 3.0, 9.5, 0.25);
  sim::fill_rect(g, 8.5, 10.4, 10.0, 10.95, CellState::occupied);
  return g;
}
}  // namespace

TEST_CASE("Tracker: twin rooms stay ambiguous until the robot drives out; the twin is pruned", "[reloc][tracker]") {
  const OccupancyGrid g = twin_rooms();
  Relocalizer<double> rel;
  REQUIRE(rel.build(g, fine_params()).ok());
  // Tracked in room B facing the door, carried to room A facing away from it, turning to the door
  // and driving out into the corridor. Exact odometry (the carrying unseen).
  std::vector<Pose2d> truth;
  for (int k = 0; k < 5; ++k) truth.emplace_back(15.5, 3.0 + 0.1 * k, pi_v<double> / 2);
  const std::size_t kidnap = truth.size();
  for (int k = 0; k < 4; ++k) truth.emplace_back(4.0, 3.2, -pi_v<double> / 2);
  for (int k = 1; k <= 8; ++k) truth.emplace_back(4.0, 3.2, -pi_v<double> / 2 + 0.1 + 0.375 * k);
  while ((truth.back().translation() - Eigen::Vector2d(6.0, 9.0)).norm() > 0.1) {
    const Pose2d& p = truth.back();
    const Eigen::Vector2d d = Eigen::Vector2d(6.0, 9.0) - p.translation();
    const double step = std::min(0.25, d.norm()), yaw = std::atan2(d.y(), d.x());
    truth.emplace_back(p.x + step * std::cos(yaw), p.y + step * std::sin(yaw), yaw);
  }
  sim::GridScanSimulator scanner(g, sim::hokuyo_urg_params());
  Rng rng(3);
  Tracker<double> tr;
  TrackerParams tp = quick_params();
  tp.global_every = 2;  // half the global searches
  REQUIRE(tr.init(rel, tp).ok());
  PoseHistory<double> start;
  start.add(truth[0]);
  Pose2d odom;
  bool twins_seen = false, pruned = false;
  int committed_at = -1, wrong = 0;
  std::size_t previous_count = 0;
  for (std::size_t k = 0; k < truth.size(); ++k) {
    if (k > 0 && k != kidnap) odom = odom * truth[k - 1].between(truth[k]);
    LaserScan s;
    scanner.simulate(truth[k], rng, s);
    const TrackerResult<double> t = tr.track(request(s, Pose2d(), &odom, k == 0 ? &start : nullptr));
    INFO("scan " << k << ": " << to_string(t.status) << ", " << t.candidate_count << " candidates");
    if (k < kidnap) CHECK(t.ok());
    if (t.ok() && !within(t.T_map_base, truth[k])) ++wrong;
    if (t.ok() && k > kidnap && committed_at < 0) committed_at = int(k);
    if (t.status == TrackerStatus::ambiguous) {
      // Both rooms among the candidates: the truth in A and its twin 11 m east in B.
      const Pose2d twin(truth[k].x + 11.0, truth[k].y, truth[k].yaw);
      bool a = false, b = false;
      for (std::size_t i = 0; i < t.candidate_count; ++i) {
        a = a || within(t.candidates[i].T_map_base, truth[k]);
        b = b || within(t.candidates[i].T_map_base, twin);
      }
      twins_seen = twins_seen || (a && b);
    }
    // The global search's look-alikes are dropped again at the next scan.
    if (!t.ok() && previous_count >= 5 && t.candidate_count <= 3) pruned = true;
    previous_count = t.ok() ? 0 : t.candidate_count;
  }
  CHECK(twins_seen);
  CHECK(pruned);
  CHECK(wrong == 0);
  REQUIRE(committed_at > 0);
  // Not before the robot is through the door (y > 6.5 m: the corridor comes into view).
  CHECK(truth[std::size_t(committed_at)].y > 6.5);
}

TEST_CASE("Tracker: without odometry the paper's loop answers (relocalize() with the accepted poses)",
          "[reloc][tracker]") {
  sim::KidnapDriveParams p = office_drive();
  p.kidnap_scan = 1000;
  p.scan_count = 6;
  sim::KidnapDriveScenario sc(test::office20(), p);
  Rng rng(5);
  sim::KidnapDrive d;
  REQUIRE(sc.generate(rng, d));
  Tracker<double> tr;
  REQUIRE(tr.init(office_relocalizer()).ok());
  int good = 0;
  for (std::size_t k = 0; k < d.scans.size(); ++k) {
    const TrackerResult<double> t = tr.track(request(d.scans[k].scan, d.T_base_laser, nullptr));
    if (k == 0) CHECK(t.stage == RelocStage::global);  // no prior, no odometry: the global search
    if (t.ok()) {
      CHECK(within(t.T_map_base, d.scans[k].truth));
      good += 1;
    }
  }
  CHECK(good >= 5);
  CHECK(tr.has_pose());
}

TEST_CASE("Tracker: bad input gets a reason, not a crash; parameters are checked", "[reloc][tracker]") {
  Tracker<double> unbound;
  LaserScan scan;
  scan.angle_min = -1.f;
  scan.angle_increment = 0.01f;
  scan.range_min = 0.1f;
  scan.range_max = 10.f;
  scan.ranges.assign(200, std::nanf(""));
  CHECK(unbound.track(request(scan, Pose2d(), nullptr)).status == TrackerStatus::not_built);
  Relocalizer<double> unbuilt;
  CHECK_FALSE(unbound.init(unbuilt).ok());
  Tracker<double> tr;
  REQUIRE(tr.init(office_relocalizer()).ok());
  TrackerRequest<double> q;
  CHECK(tr.track(q).status == TrackerStatus::invalid_request);
  const Pose2d nan_odom(std::nan(""), 0, 0);
  CHECK(tr.track(request(scan, Pose2d(), &nan_odom)).status == TrackerStatus::invalid_request);
  CHECK(tr.track(request(scan, Pose2d(0, std::nan(""), 0), nullptr)).status == TrackerStatus::invalid_request);
  const TrackerResult<double> empty = tr.track(request(scan, Pose2d(), nullptr));
  CHECK(empty.status == TrackerStatus::too_few_points);
  CHECK_FALSE(empty.ok());
  LaserScan broken = scan;
  broken.angle_increment = 0.f;
  CHECK(tr.track(request(broken, Pose2d(), nullptr)).status == TrackerStatus::invalid_request);

  TrackerParams bad;
  bad.commit_scans = 0;
  CHECK(std::string(bad.validate().message()).find("commit_scans") != std::string::npos);
  bad = TrackerParams{};
  bad.track_window_m = -0.3;
  CHECK(std::string(bad.validate().message()).find("track_window_m") != std::string::npos);
  bad = TrackerParams{};
  bad.commit_margin = std::nan("");
  CHECK_FALSE(bad.validate().ok());
  CHECK_FALSE(tr.init(office_relocalizer(), bad).ok());
  CHECK(tr.track(request(scan, Pose2d(), nullptr)).status == TrackerStatus::not_built);  // unbound again
}

TEST_CASE("Tracker: no heap allocation per scan in steady state (tracking and relocalizing)", "[reloc][tracker]") {
  sim::KidnapDriveParams p = office_drive();
  p.scan_count = 22;
  p.kidnap_scan = 10;
  sim::KidnapDriveScenario sc(test::office20(), p);
  Rng rng(1);
  sim::KidnapDrive d;
  REQUIRE(sc.generate(rng, d));
  Tracker<double> tr;
  REQUIRE(tr.init(office_relocalizer(), quick_params()).ok());
  PoseHistory<double> start;
  start.add(d.scans[0].truth);
  // Warm-up over the whole drive (every path, the relocalizer's buffers at their sizes), then the
  // same drive again from the start: every scan of the second pass is measured.
  for (std::size_t k = 0; k < d.scans.size(); ++k)
    tr.track(request(d.scans[k].scan, d.T_base_laser, &d.scans[k].odom, k == 0 ? &start : nullptr));
  std::vector<std::size_t> allocations(d.scans.size());
  std::vector<TrackerStatus> status(d.scans.size());
  tr.reset();
  for (std::size_t k = 0; k < d.scans.size(); ++k) {
    const TrackerRequest<double> q = request(d.scans[k].scan, d.T_base_laser, &d.scans[k].odom, k == 0 ? &start : nullptr);
    TrackerResult<double> t;
    allocations[k] = lidarloc::test::count_allocations([&] { t = tr.track(q); });
    status[k] = t.status;
  }
  bool relocalizing = false;
  for (std::size_t k = 1; k < d.scans.size(); ++k) {
    INFO("scan " << k << ": " << to_string(status[k]));
    CHECK(allocations[k] == 0);
    relocalizing = relocalizing || status[k] == TrackerStatus::relocalizing || status[k] == TrackerStatus::ambiguous;
  }
  CHECK(relocalizing);  // the relocalizing path was measured too
}
