#pragma once
/// @file
/// KidnapScenario — synthetic kidnapped-robot trials on an occupancy map for the relocalization
/// tests, the benchmark (benchmarks/bench_reloc.cpp) and the simulate_kidnap tool. A trial:
///  - a true robot pose at a random free position (clear of obstacles), random yaw;
///  - a pose history: the last `history_count` accepted poses of a straight drive that ends at
///    the true pose (mode `valid_prior`) or at another random pose at least
///    `min_kidnap_distance_m` away (mode `kidnapped`: the robot was carried off since), with
///    per-pose noise; or no history at all (mode `no_prior`);
///  - an IMU yaw: the true yaw plus Gaussian noise (the pre-integrated heading is good over the
///    short carrying time; imu_yaw_sigma_rad);
///  - `previous_scans` frames and then the current scan from the stationary robot, with people
///    walking between frames (GridScanSimulator: noise, ~15 % people, glass, dropouts);
///  - optionally `odometry_scans` earlier scans of a short drive that ended at the true pose — an
///    arc, the heading turning by a per-trial constant of up to ±odometry_turn_max_rad per step, so
///    that the earlier scans look elsewhere (one every odometry_step_m, nearest first, as far as the way back is clear of the map
///    and of people), each with its pose in the current base frame as wheel odometry reports it:
///    the true relative pose composed with per-step Gaussian noise (odometry_noise_fraction of the
///    step in x and y, odometry_yaw_noise_rad in yaw), accumulated from the current pose
///    backwards. They draw from a stream of their own: the trials (and the caller's Rng) are the
///    same with and without them.
/// Whether the true pose lies inside the history's 3σ region is reported (`prior_valid`).
///
/// Frames: T_map_base; the laser at T_base_laser on the robot. Deterministic per (params, seed).
/// Heap: the trial's scans and history.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/core/occupancy_grid.hpp"
#include "lidarloc/reloc/pose_history.hpp"
#include "lidarloc/core/laser_scan.hpp"
#include "lidarloc/sim/grid_scan_simulator.hpp"

namespace lidarloc::sim {

enum class HistoryMode : std::uint8_t { valid_prior = 0, kidnapped = 1, no_prior = 2 };

inline const char* to_string(HistoryMode m) {
  switch (m) {
    case HistoryMode::valid_prior: return "valid_prior";
    case HistoryMode::kidnapped: return "kidnapped";
    case HistoryMode::no_prior: return "no_prior";
  }
  return "unknown";
}

struct KidnapScenarioParams {
  GridScanSimulatorParams sensor;        ///< people_beam_fraction etc. (defaults below set 15 %)
  Pose2d T_base_laser = Pose2d(0.0, 0.0, 0.0);
  double clearance_m = 0.35;             ///< true poses keep this distance from obstacles
  HistoryMode mode = HistoryMode::valid_prior;
  std::size_t history_count = 10;
  double history_step_m = 0.08;          ///< spacing of the history poses along the drive
  double history_noise_m = 0.05;         ///< per-pose position noise (1σ)
  double history_noise_rad = 0.03;       ///< per-pose yaw noise (1σ)
  double min_kidnap_distance_m = 5.0;    ///< kidnapped: distance of the pre-kidnap pose
  bool with_imu = true;
  double imu_yaw_sigma_rad = 0.0175;     ///< 1σ of the IMU yaw (≈ 1°)
  std::size_t previous_scans = 3;        ///< frames before the current one (dynamic filter)
  double frame_interval_s = 0.2;
  std::size_t odometry_scans = 0;        ///< earlier scans along the drive to the pose (0 = none)
  double odometry_step_m = 0.3;          ///< m driven between two of them
  double odometry_turn_max_rad = 0.35;   ///< the drive turns by up to this per step (uniform, per trial)
  double odometry_noise_fraction = 0.02; ///< 1σ of each step's x and y error, as a fraction of the step
  double odometry_yaw_noise_rad = 0.005; ///< 1σ of each step's yaw error (≈ 0.3°)
  double odometry_clearance_m = 0.25;    ///< the drive keeps this clear of obstacles

  KidnapScenarioParams() {
    sensor.people_beam_fraction = 0.15;
    sensor.glass_panels = 1;
  }
};

/// An earlier scan with the robot pose then, in the current base frame.
struct OdometryScan {
  LaserScan scan;
  Pose2d T_now_then;       ///< as odometry reports it (noisy)
  Pose2d T_now_then_true;  ///< the truth
};

struct KidnapTrial {
  Pose2d truth;                       ///< T_map_base of the robot now
  Pose2d history_end;                 ///< where the history's drive ended (truth or pre-kidnap)
  std::vector<Pose2d> history;        ///< oldest first (empty for no_prior)
  bool prior_valid = false;           ///< truth inside the history's 3σ region (translation and yaw)
  bool has_imu_yaw = false;
  double imu_yaw = 0.0;
  Pose2d T_base_laser;
  std::vector<LaserScan> previous_scans;  ///< oldest first
  LaserScan scan;
  double people_fraction = 0.0;       ///< fraction of beams on people in the current scan
  std::vector<OdometryScan> odometry_scans;  ///< nearest first (empty unless requested)
};

class KidnapScenario {
 public:
  KidnapScenario(const OccupancyGrid& grid, const KidnapScenarioParams& params = {})
      : params_(params), sim_(grid, params.sensor) {}

  const KidnapScenarioParams& params() const { return params_; }

  /// Generates one trial; false if no free pose could be found (map too cluttered).
  bool generate(Rng& rng, KidnapTrial& t) {
    t = KidnapTrial{};
    t.T_base_laser = params_.T_base_laser;
    if (!sim_.random_free_pose(rng, params_.clearance_m, t.truth)) return false;
    t.history_end = t.truth;
    if (params_.mode == HistoryMode::kidnapped) {
      for (int k = 0; k < 1000; ++k) {
        Pose2d other;
        if (!sim_.random_free_pose(rng, params_.clearance_m, other)) return false;
        if ((other.translation() - t.truth.translation()).norm() >= params_.min_kidnap_distance_m) {
          t.history_end = other;
          break;
        }
      }
    }
    if (params_.mode != HistoryMode::no_prior) {
      // A straight drive ending at history_end (heading = its yaw), newest last.
      const Eigen::Vector2d dir(std::cos(t.history_end.yaw), std::sin(t.history_end.yaw));
      for (std::size_t i = 0; i < params_.history_count; ++i) {
        const double back = double(params_.history_count - 1 - i) * params_.history_step_m;
        const Eigen::Vector2d p = t.history_end.translation() - back * dir;
        // Named draws in a fixed order (argument order is unspecified; this is g++'s).
        const double nyaw = rng.normal(0, params_.history_noise_rad), ny = rng.normal(0, params_.history_noise_m),
                     nx = rng.normal(0, params_.history_noise_m);
        t.history.emplace_back(p.x() + nx, p.y() + ny, t.history_end.yaw + nyaw);
      }
      PoseHistory<double> h;
      for (const Pose2d& p : t.history) h.add(p);
      const SearchEllipse<double> e = h.search_region();
      t.prior_valid = e.contains(t.truth.translation()) && e.yaw_contains(t.truth.yaw);
    }
    if (params_.with_imu) {
      t.has_imu_yaw = true;
      t.imu_yaw = wrap_angle(t.truth.yaw + rng.normal(0, params_.imu_yaw_sigma_rad));
    }
    const Pose2d T_map_laser = t.truth * params_.T_base_laser;
    sim_.randomize_scene(T_map_laser, rng);
    t.previous_scans.resize(params_.previous_scans);
    for (std::size_t m = 0; m < params_.previous_scans; ++m) {
      sim_.simulate(T_map_laser, rng, t.previous_scans[m]);
      sim_.step_people(params_.frame_interval_s, rng);
    }
    sim_.simulate(T_map_laser, rng, t.scan);
    t.people_fraction = sim_.people_fraction(T_map_laser);
    add_odometry_scans(rng, t);
    return true;
  }

 private:
  /// The drive to the pose, backwards: a pose every odometry_step_m behind the robot while the way
  /// is clear (of the map and of people); each earlier scan is simulated at its true pose, with
  /// the people moving on.
  void add_odometry_scans(const Rng& main_rng, KidnapTrial& t) {
    if (params_.odometry_scans == 0) return;
    const double step = params_.odometry_step_m;
    const double sxy = params_.odometry_noise_fraction * step, syaw = params_.odometry_yaw_noise_rad;
    // Their own stream, seeded from a copy of the trial's (which is not advanced): the trials are
    // the same with and without them, so the two can be compared request by request.
    Rng peek = main_rng;
    Rng rng(std::uint64_t(peek.next_u32()) << 32 ^ peek.next_u32(), 0x6f646f6d65747279ULL);  // stream "odometry"
    const double turn = rng.uniform(-params_.odometry_turn_max_rad, params_.odometry_turn_max_rad);
    const Pose2d back(-step, 0.0, -turn);  // one step of the drive, undone
    Pose2d T_now_then, odom;  // the truth, and as odometry integrates it
    t.odometry_scans.reserve(params_.odometry_scans);
    for (std::size_t k = 1; k <= params_.odometry_scans; ++k) {
      T_now_then = T_now_then * back;
      const Pose2d then = t.truth * T_now_then;
      if (!sim_.is_clear(then.translation(), params_.odometry_clearance_m)) break;
      const double ex = rng.normal(0, sxy), ey = rng.normal(0, sxy), eyaw = rng.normal(0, syaw);
      odom = odom * Pose2d(back.x + ex, back.y + ey, back.yaw + eyaw);
      sim_.step_people(params_.frame_interval_s, rng);
      OdometryScan o;
      o.T_now_then = odom;
      o.T_now_then_true = T_now_then;
      sim_.simulate(then * params_.T_base_laser, rng, o.scan);
      // The map is clear there, so returns that close are a person where the robot would be: the
      // drive cannot have passed through them.
      std::size_t close = 0;
      for (float r : o.scan.ranges) close += o.scan.is_valid_range(r) && r < params_.odometry_clearance_m ? 1u : 0u;
      if (close >= 3) break;
      t.odometry_scans.push_back(std::move(o));
    }
  }

  KidnapScenarioParams params_;
  GridScanSimulator sim_;
};

}  // namespace lidarloc::sim
