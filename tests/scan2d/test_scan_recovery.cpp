// The correlative search (CorrelativeScanMatcher, its branch-and-bound prior) and ScanOdometry's
// acceptance checks and retries: a step PLICP alone loses is recovered against simulated ground
// truth, and a scan nothing explains is flagged as predicted, never passed off as a match.
#include <cmath>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "lidarloc/core/rng.hpp"
#include "lidarloc/grid2d/branch_and_bound.hpp"
#include "lidarloc/grid2d/likelihood_pyramid.hpp"
#include "lidarloc/scan2d/correlative_scan_matcher.hpp"
#include "lidarloc/scan2d/scan_odometry.hpp"
#include "lidarloc/sim/scan_simulator_2d.hpp"

using namespace lidarloc;

namespace {

// An 10 m × 7 m room with furniture: asymmetric, so every pose is distinct.
Scene2D recovery_room() {
  Scene2D s;
  s.add_box(0, 0, 10, 7);
  s.add_box(4.0, 3.0, 5.5, 3.8);
  s.add_circle({1.2, 5.8}, 0.25);
  s.add_box(8.3, 0.4, 9.4, 1.1);
  s.add_segment({0, 2.5}, {1.5, 2.5});
  return s;
}

ScanSimulator2DParams recovery_lidar(double sigma = 0.005) {
  ScanSimulator2DParams p;
  p.beam_count = 181;
  p.range_noise_sigma_m = sigma;
  return p;
}

std::vector<Eigen::Vector2d> recovery_points(const LaserScan& s) {
  std::vector<Eigen::Vector2d> p;
  scan_to_points<double>(s, p);
  return p;
}

double recovery_dxy(const Pose2d& a, const Pose2d& b) { return std::hypot(a.x - b.x, a.y - b.y); }
double recovery_dyaw(const Pose2d& a, const Pose2d& b) { return std::abs(angle_diff(a.yaw, b.yaw)); }

}  // namespace

TEST_CASE("CorrelativeScanMatcher finds an offset beyond PLICP's window", "[scan2d][correlative]") {
  const Scene2D room = recovery_room();
  Rng rng(3);
  const Pose2d A(3.0, 2.0, 0.3), B(3.7, 2.45, 0.3 + deg_to_rad(40.0));
  const std::vector<Eigen::Vector2d> ref = recovery_points(simulate_scan(room, A, recovery_lidar(), &rng));
  const std::vector<Eigen::Vector2d> sens = recovery_points(simulate_scan(room, B, recovery_lidar(), &rng));
  const Pose2d truth = A.between(B);  // T_ref_sens

  CorrelativeScanMatcher m;
  REQUIRE(m.set_reference(ref.data(), ref.size()));
  CorrelativeScanMatchResult r;
  const CorrelativeSearchWindow wide{2.0, 90.0, 0.1, 0, 1024};
  REQUIRE(m.match(sens.data(), sens.size(), Pose2d(), wide, r));
  INFO("found " << r.T_ref_sens.x << " " << r.T_ref_sens.y << " " << rad_to_deg(r.T_ref_sens.yaw) << " score " << r.score);
  CHECK(recovery_dxy(r.T_ref_sens, truth) < 0.02);  // sub-cell refined (cells of 2.5 cm)
  CHECK(recovery_dyaw(r.T_ref_sens, truth) < deg_to_rad(0.5));
  CHECK(m.score(sens.data(), sens.size(), r.T_ref_sens) > m.score(sens.data(), sens.size(), Pose2d()) + 0.2);

  // PLICP from the same start (identity, 0.84 m / 40° away) does not get there within Table 4.1's window.
  PlicpMatcher<double> plicp;
  const auto direct = plicp.match(simulate_scan(room, A, recovery_lidar(0)), simulate_scan(room, B, recovery_lidar(0)), Pose2d());
  CHECK(!(direct.ok() && recovery_dxy(direct.T_ref_sens, truth) < 0.05));

  // A window that does not contain the answer: whatever it returns is not the truth; a
  // min_score no pose reaches: not found.
  const CorrelativeSearchWindow small{0.2, 10.0, 0.0, 3, 1024};
  if (m.match(sens.data(), sens.size(), Pose2d(), small, r)) CHECK(recovery_dxy(r.T_ref_sens, truth) > 0.3);
  CorrelativeScanMatcherParams strict;
  strict.min_score = 0.99;
  CorrelativeScanMatcher picky(strict);
  REQUIRE(picky.set_reference(ref.data(), ref.size()));
  CHECK_FALSE(picky.match(sens.data(), sens.size(), Pose2d(), wide, r));
  CHECK(std::string(r.reason).find("min_score") != std::string::npos);

  // Bad input: no reference, too few points, a bad window.
  CorrelativeScanMatcher empty;
  CHECK_FALSE(empty.match(sens.data(), sens.size(), Pose2d(), wide, r));
  CHECK_FALSE(empty.set_reference(ref.data(), 2));
  CHECK_FALSE(m.match(sens.data(), 2, Pose2d(), wide, r));
  CHECK_FALSE(m.match(sens.data(), sens.size(), Pose2d(std::nan(""), 0, 0), wide, r));
  CHECK_FALSE(m.match(sens.data(), sens.size(), Pose2d(), CorrelativeSearchWindow{0.0, 10.0, 0.0, 0, 1024}, r));
  CHECK(CorrelativeSearchWindow{1.0, 200.0, 0.0, 0, 1024}.validate().message().find("angular_deg") != std::string::npos);
  CorrelativeScanMatcherParams bad;
  bad.resolution_m = 0;
  CHECK(bad.validate().message().find("resolution_m") != std::string::npos);
}

TEST_CASE("Branch and bound with a prior: exact against brute force", "[scan2d][correlative][reloc]") {
  // A random byte grid and points; the penalised best lattice pose must equal brute force.
  Rng rng(11);
  const int W = 48, H = 40;
  std::vector<std::uint8_t> bytes(std::size_t(W * H));
  for (auto& b : bytes) b = rng.uniform(0, 1) < 0.3 ? std::uint8_t(rng.uniform(0, 255)) : 0;
  LikelihoodPyramid pyr;
  pyr.build_from_bytes(bytes, W, H, 4);
  std::vector<Eigen::Vector2d> pts;
  for (int k = 0; k < 25; ++k) pts.emplace_back(rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6));
  const double res = 0.05;
  BranchAndBoundParams bp;
  bp.min_score = 0.0;
  bp.angular_step_rad = deg_to_rad(5.0);
  bp.prior_translation_weight = 8.0;
  bp.prior_rotation_weight = 2.0;
  bp.prior_pose = Pose2d(1.2, 0.9, 0.1);
  SearchRegion region;
  region.window = {14, 10, 33, 27};
  BranchAndBoundMatcher bnb;
  BranchAndBoundResult r;
  REQUIRE(bnb.match(pyr, nullptr, res, Pose2d(), pts, {}, -0.4, 0.6, region, bp, r));
  // Brute force over the same lattice with the same integer arithmetic.
  double best = -1e300;
  Pose2d best_pose;
  const double units = 255.0 * double(pts.size());
  for (std::size_t k = 0; k < r.rotations; ++k) {
    const double yaw = -0.4 + double(k) * r.angular_step_rad;
    for (int y = region.window.y0; y <= region.window.y1; ++y)
      for (int x = region.window.x0; x <= region.window.x1; ++x) {
        const Pose2d T((x + 0.5) * res, (y + 0.5) * res, yaw);
        double sum = 0;
        for (const auto& p : pts) {
          const Eigen::Vector2d q = T * p;
          const int ix = int(std::floor(q.x() / res)), iy = int(std::floor(q.y() / res));
          if (ix >= 0 && iy >= 0 && ix < W && iy < H) sum += bytes[std::size_t(iy * W + ix)];
        }
        const double dx = T.x - bp.prior_pose.x, dy = T.y - bp.prior_pose.y, dr = angle_diff(yaw, bp.prior_pose.yaw);
        const double pen = std::floor(bp.prior_translation_weight * (dx * dx + dy * dy) * units + bp.prior_rotation_weight * dr * dr * units);
        const double s = std::max(0.0, sum - pen);
        if (s > best + 1e-9) best = s, best_pose = T;
      }
  }
  CHECK(r.score * units == Approx(best).margin(1e-6));
  // Without the prior the answer is the plain best, which the prior moved (it binds here).
  BranchAndBoundParams plain = bp;
  plain.prior_translation_weight = plain.prior_rotation_weight = 0;
  BranchAndBoundResult r0;
  REQUIRE(bnb.match(pyr, nullptr, res, Pose2d(), pts, {}, -0.4, 0.6, region, plain, r0));
  CHECK(r0.score >= r.score);
  BranchAndBoundParams badp = bp;
  badp.prior_rotation_weight = -1;
  CHECK(badp.validate().message().find("prior_") != std::string::npos);
}

TEST_CASE("LikelihoodPyramid::rebuild_from_bytes gives build_from_bytes's levels", "[scan2d][correlative][reloc]") {
  Rng rng(5);
  LikelihoodPyramid reused;
  for (int t = 0; t < 12; ++t) {
    const int w = 5 + int(rng.uniform(0, 40)), h = 5 + int(rng.uniform(0, 40)), levels = 1 + t % 6;
    std::vector<std::uint8_t> b(std::size_t(w * h));
    for (auto& v : b) v = rng.uniform(0, 1) < 0.4 ? std::uint8_t(rng.uniform(0, 255)) : 0;
    LikelihoodPyramid fresh;
    fresh.build_from_bytes(b, w, h, levels);
    reused.rebuild_from_bytes(b.data(), w, h, levels);
    REQUIRE(reused.levels() == levels);
    for (int l = 0; l < levels; ++l)
      for (int y = -40; y < h + 5; ++y)
        for (int x = -40; x < w + 5; ++x) REQUIRE(reused.level(l).value(x, y) == fresh.level(l).value(x, y));
  }
}

namespace {

// A drive through the room at 5 cm per scan that turns 50° within one scan at scan 40 (a fast
// turn, or scans dropped while turning): the constant-velocity prediction and Table 4.1's 45°
// window cannot follow it.
std::vector<Pose2d> drive_with_fast_turn() {
  std::vector<Pose2d> p;
  Pose2d x(2.0, 1.5, 0.2);
  for (int k = 0; k < 70; ++k) {
    p.push_back(x);
    x = x * Pose2d(0.05, 0.0, k == 39 ? deg_to_rad(50.0) : deg_to_rad(0.5));
  }
  return p;
}

struct RecoveryDrive {
  double turn_error_m = 0, turn_error_rad = 0;  // the step across the turn vs the truth
  double end_error_m = 0;
  std::vector<ScanOdometryResult> results;
  std::size_t predictions = 0, recoveries = 0;
};

RecoveryDrive recovery_drive(const ScanOdometryParams& p) {
  const Scene2D room = recovery_room();
  const std::vector<Pose2d> truth = drive_with_fast_turn();
  Rng rng(21);
  ScanOdometry odo(p);
  odo.reset(truth[0]);
  RecoveryDrive d;
  LaserScan scan;
  for (const Pose2d& t : truth) {
    simulate_scan(room, t, recovery_lidar(), scan, &rng);
    d.results.push_back(odo.update(scan, Pose2d()));
  }
  const Pose2d step = d.results[39].T_world_base.between(d.results[40].T_world_base), tstep = truth[39].between(truth[40]);
  d.turn_error_m = recovery_dxy(step, tstep);
  d.turn_error_rad = recovery_dyaw(step, tstep);
  d.end_error_m = recovery_dxy(d.results.back().T_world_base, truth.back());
  d.predictions = odo.predictions();
  d.recoveries = odo.recoveries();
  return d;
}

}  // namespace

TEST_CASE("ScanOdometry: a step PLICP loses is retried and recovered (ground truth)", "[scan2d][odometry][recovery]") {
  ScanOdometryParams plain;  // the former behaviour: PLICP from the prediction, else the prediction
  plain.recover = false;
  plain.correlative_without_odometry = false;
  const RecoveryDrive before = recovery_drive(plain);
  INFO("without retries: turn step error " << before.turn_error_m << " m, " << rad_to_deg(before.turn_error_rad) << " deg");
  CHECK(before.results[40].status == ScanOdometryStatus::predicted);  // the 50° turn: beyond the window
  CHECK(before.predictions >= 1);
  CHECK(before.turn_error_rad > deg_to_rad(20.0));

  ScanOdometryParams retry = plain;  // retries only (PLICP first, no tracking search)
  retry.recover = true;
  const RecoveryDrive after = recovery_drive(retry);
  INFO("with retries: turn step error " << after.turn_error_m << " m, " << rad_to_deg(after.turn_error_rad) << " deg, stage "
                                        << to_string(after.results[40].stage));
  CHECK(after.results[40].status == ScanOdometryStatus::matched);
  CHECK(after.results[40].recovered);
  CHECK(after.results[40].attempts >= 2);
  CHECK(after.results[40].stage != ScanMatchStage::plicp);
  CHECK(std::string(after.results[40].first_rejection).size() > 0);
  CHECK(after.turn_error_m < 0.02);
  CHECK(after.turn_error_rad < deg_to_rad(0.5));
  CHECK(after.predictions == 0);
  CHECK(after.recoveries >= 1);
  CHECK(after.end_error_m < 0.05);

  const RecoveryDrive tracked = recovery_drive(ScanOdometryParams{});  // the defaults: tracking search first, then retries
  CHECK(tracked.predictions == 0);
  CHECK(tracked.turn_error_rad < deg_to_rad(0.5));
  CHECK(tracked.end_error_m < 0.05);
  CHECK(tracked.results[10].stage == ScanMatchStage::tracking);
}

TEST_CASE("ScanOdometry: a scan nothing explains is flagged as predicted and counted", "[scan2d][odometry][recovery]") {
  const Scene2D room = recovery_room();
  Scene2D other;  // a different place: a long hall with pillars
  other.add_box(-20, -1.5, 20, 1.5);
  for (int k = -8; k <= 8; ++k) other.add_circle({2.3 * k, 0.0}, 0.1 + 0.02 * (k + 8));
  Rng rng(2);
  ScanOdometry odo;
  odo.reset(Pose2d(2, 1.5, 0));
  LaserScan scan;
  for (int k = 0; k < 10; ++k) {
    simulate_scan(room, Pose2d(2 + 0.04 * k, 1.5, 0), recovery_lidar(), scan, &rng);
    REQUIRE(odo.update(scan, Pose2d()).status != ScanOdometryStatus::predicted);
  }
  const Pose2d before = odo.pose();
  simulate_scan(other, Pose2d(0.3, 0.2, 1.0), recovery_lidar(), scan, &rng);
  const ScanOdometryResult r = odo.update(scan, Pose2d());
  INFO("status " << to_string(r.status) << " reason " << r.reason << " stage " << to_string(r.stage));
  CHECK(r.status == ScanOdometryStatus::predicted);
  CHECK(r.stage == ScanMatchStage::none);
  CHECK(r.attempts == 4);  // tracking, PLICP, wide window, correlative
  CHECK(std::string(r.reason).size() > 0);
  CHECK(odo.predictions() == 1);
  // The pose is the constant-velocity prediction (≈ 4 cm on), not a match.
  CHECK(recovery_dxy(r.T_world_base, before * Pose2d(0.04, 0, 0)) < 0.01);
  CHECK(r.new_keyframe);
  CHECK(std::string(to_string(ScanMatchStage::correlative)) == "correlative");
  ScanOdometryParams p;
  p.accept_residual_ratio = 2.0;  // below retry_residual_ratio
  CHECK(p.validate().message().find("accept_residual_ratio") != std::string::npos);
  p = ScanOdometryParams{};
  p.tracking_window.linear_m = -1;
  CHECK(p.validate().message().find("linear_m") != std::string::npos);
}
