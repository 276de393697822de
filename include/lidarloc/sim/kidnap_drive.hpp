#pragma once
/// @file
/// KidnapDriveScenario — a drive over an occupancy map with a kidnapping in the middle: the test
/// case of a tracker that must notice that the robot was carried away (reloc/tracker.hpp), its
/// tests, `bench_reloc` and `simulate_kidnap --mode drive`. One run:
///  - the robot starts at a random pose of the largest connected free region and drives at
///    `speed_mps` to random goals (each ≥ `min_goal_distance_m` away) along collision-free paths:
///    A* over the 8-connected free cells that keep `clearance_m` from every non-free cell (and the
///    map border), with a step cost that rises below `preferred_clearance_m` so that paths keep to
///    the middle of corridors; the path is followed by pure pursuit (lookahead `lookahead_m`, yaw
///    rate ≤ `max_yaw_rate_rad_s` at constant curvature, turning on the spot when the path points
///    behind the robot), integrated exactly on arcs in `substeps` steps per scan interval;
///  - a scan every 1/scan_rate_hz s, ray-cast by GridScanSimulator (range noise, dropouts, people
///    walking near the robot, replenished in the field of view so that about
///    `sensor.people_beam_fraction` of the beams hit people along the whole drive; a person closer
///    than `sensor.people_min_range_m` to the robot steps aside, walking away from it);
///  - wheel odometry from the true motion of each scan interval with the odometry motion model of
///    Thrun, Burgard & Fox (Probabilistic Robotics, §5.4: δrot1, δtrans, δrot2), each part with
///    zero-mean Gaussian noise whose σ grows with the motion — σ_rot = α1·|δrot| + α2·δtrans,
///    σ_trans = α3·δtrans + α4·(|δrot1| + |δrot2|) — plus a systematic error drawn once per run:
///    a distance scale 1 + N(0, scale_bias_sigma²) and a yaw drift of N(0, heading_bias²) rad per
///    metre driven (wheel diameter and wheel base errors). The odometry frame starts at the
///    identity: it knows nothing of the map;
///  - between scans `kidnap_scan − 1` and `kidnap_scan` the robot is carried to a random pose of
///    the same region at least `min_kidnap_distance_m` away (random yaw) while the odometry sees
///    nothing (its increment is exactly the identity); it then drives on from there.
///
/// Frames: truth T_map_base, odometry T_odom_base, the laser at T_base_laser on the robot.
/// Deterministic per (map, params, seed). Heap: the planner's per-cell arrays (at construction)
/// and the drive (per generate()). Thread safety: generate() mutates the scenario; one per thread.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <queue>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/grid2d/distance_transform.hpp"
#include "lidarloc/core/occupancy_grid.hpp"
#include "lidarloc/core/laser_scan.hpp"
#include "lidarloc/sim/grid_scan_simulator.hpp"

namespace lidarloc::sim {

/// Wheel-odometry error model (per scan interval; see the file comment).
struct OdometryNoiseParams {
  double rot_per_rot = 0.05;          ///< α1: yaw noise (1σ, rad) per rad turned
  double rot_per_trans = 0.02;        ///< α2: yaw noise (1σ, rad) per m driven (≈ 1.1°/m)
  double trans_per_trans = 0.05;      ///< α3: distance noise (1σ, m) per m driven
  double trans_per_rot = 0.01;        ///< α4: distance noise (1σ, m) per rad turned
  double scale_bias_sigma = 0.02;     ///< 1σ of the per-run distance scale error (2 %)
  double heading_bias_rad_per_m = 0.01;  ///< 1σ of the per-run yaw drift (rad per m driven, ≈ 0.6°/m)

  Status validate() const {
    for (double v : {rot_per_rot, rot_per_trans, trans_per_trans, trans_per_rot, scale_bias_sigma,
                     heading_bias_rad_per_m})
      if (!(v >= 0) || !std::isfinite(v))
        return {ErrorCode::invalid_argument, "OdometryNoiseParams: every noise term must be finite and >= 0"};
    return {};
  }
};

struct KidnapDriveParams {
  /// Default: hokuyo_urg_params(), people on 12 % of the beams, kept ≥ 1 m from the robot, no glass.
  GridScanSimulatorParams sensor;
  Pose2d T_base_laser;                   ///< laser mount on the robot base
  std::size_t scan_count = 200;          ///< scans of the run
  double scan_rate_hz = 5.0;             ///< Hz
  double speed_mps = 0.5;                ///< m/s, cruise speed on straight stretches
  double max_yaw_rate_rad_s = 1.0;       ///< rad/s
  double clearance_m = 0.4;              ///< m, path cells and placed poses keep this from non-free cells
  double preferred_clearance_m = 1.0;    ///< m, the path cost rises below this clearance
  double lookahead_m = 0.4;              ///< m, pure-pursuit lookahead
  double min_goal_distance_m = 4.0;      ///< m, each goal at least this far (straight line)
  std::size_t kidnap_scan = 80;          ///< first scan after the carrying; >= scan_count: none
  double min_kidnap_distance_m = 5.0;    ///< m, the carrying moves the robot at least this far
  OdometryNoiseParams odometry;
  int substeps = 10;                     ///< integration steps per scan interval

  KidnapDriveParams() : sensor(hokuyo_urg_params()) {
    sensor.people_beam_fraction = 0.12;
    sensor.people_min_range_m = 1.0;  // people keep (step aside to) a metre from the robot
  }

  Status validate() const {
    if (Status s = sensor.validate(); !s.ok()) return s;
    if (Status s = odometry.validate(); !s.ok()) return s;
    if (!T_base_laser.is_finite()) return {ErrorCode::invalid_argument, "KidnapDriveParams.T_base_laser must be finite"};
    if (scan_count < 1 || scan_count > 1000000)
      return {ErrorCode::invalid_argument, "KidnapDriveParams.scan_count must be in [1, 1e6]"};
    if (!(scan_rate_hz > 0 && scan_rate_hz <= 1000))
      return {ErrorCode::invalid_argument, "KidnapDriveParams.scan_rate_hz must be in (0, 1000]"};
    if (!(speed_mps > 0 && speed_mps <= 10)) return {ErrorCode::invalid_argument, "KidnapDriveParams.speed_mps must be in (0, 10]"};
    if (!(max_yaw_rate_rad_s > 0 && max_yaw_rate_rad_s <= 20))
      return {ErrorCode::invalid_argument, "KidnapDriveParams.max_yaw_rate_rad_s must be in (0, 20]"};
    if (!(clearance_m >= 0 && clearance_m <= 10) || !(preferred_clearance_m > 0 && preferred_clearance_m <= 100))
      return {ErrorCode::invalid_argument, "KidnapDriveParams.clearance_m in [0, 10], preferred_clearance_m in (0, 100]"};
    if (!(lookahead_m > 0 && lookahead_m <= 10)) return {ErrorCode::invalid_argument, "KidnapDriveParams.lookahead_m must be in (0, 10]"};
    if (!(min_goal_distance_m >= 0 && min_goal_distance_m <= 1e4) || !(min_kidnap_distance_m >= 0 && min_kidnap_distance_m <= 1e4))
      return {ErrorCode::invalid_argument, "KidnapDriveParams.min_goal_distance_m / min_kidnap_distance_m must be in [0, 1e4]"};
    if (substeps < 1 || substeps > 1000) return {ErrorCode::invalid_argument, "KidnapDriveParams.substeps must be in [1, 1000]"};
    return {};
  }
};

/// One scan of a drive with its ground truth.
struct DriveScan {
  LaserScan scan;
  Pose2d truth;                 ///< T_map_base at the scan
  Pose2d odom;                  ///< T_odom_base: the wheel odometry at the scan
  bool after_kidnap = false;    ///< index >= kidnap_scan
  double people_fraction = 0.0; ///< fraction of the beams on people
};

struct KidnapDrive {
  std::vector<DriveScan> scans;
  Pose2d T_base_laser;
  std::size_t kidnap_scan = 0;    ///< index of the first scan after the carrying (scans.size(): none)
  Pose2d kidnap_from, kidnap_to;  ///< truth at the last scan before and the first scan after it
  double odom_scale = 1.0;        ///< this run's systematic distance scale of the odometry
  double odom_yaw_drift = 0.0;    ///< this run's systematic yaw drift, rad per m driven
  double distance_m = 0.0;        ///< driven (truth, carrying excluded)
};

class KidnapDriveScenario {
 public:
  /// Precomputes the clearance of every cell and the largest connected region the robot fits in.
  /// Borrows the grid: it must outlive the scenario.
  KidnapDriveScenario(const OccupancyGrid& grid, const KidnapDriveParams& params = {})
      : grid_(&grid), params_(params), sim_(grid, params.sensor) {
    const int w = grid.width(), h = grid.height();
    const std::size_t n = grid.cell_count();
    std::vector<std::uint8_t> sites(n);
    for (int iy = 0; iy < h; ++iy)
      for (int ix = 0; ix < w; ++ix) sites[grid.index(ix, iy)] = grid.is_free(ix, iy) ? 0 : 1;
    std::vector<float> d2;
    DistanceTransform().squared(sites.data(), w, h, d2);
    clearance_.resize(n);
    for (int iy = 0; iy < h; ++iy)
      for (int ix = 0; ix < w; ++ix) {
        const std::size_t i = grid.index(ix, iy);
        const double border = (std::min({ix, iy, w - 1 - ix, h - 1 - iy}) + 0.5) * grid.resolution();
        // Cell-centre distance to the nearest non-free cell centre, less half a cell: to its edge.
        const double edge = (std::sqrt(double(d2[i])) - 0.5) * grid.resolution();
        clearance_[i] = float(sites[i] ? 0.0 : std::min(border, edge));
      }
    label_regions();
  }

  const KidnapDriveParams& params() const { return params_; }
  /// m from a cell to the nearest non-free cell (or the map border); 0 on non-free cells.
  double clearance(int ix, int iy) const { return grid_->in_bounds(ix, iy) ? double(clearance_[grid_->index(ix, iy)]) : 0.0; }
  /// Cells of the largest connected region that keeps clearance_m (where drives take place).
  std::size_t region_cells() const { return region_.size(); }

  /// Generates one drive; false when the map has no region to drive in or no reachable goal.
  bool generate(Rng& rng, KidnapDrive& out) {
    out = KidnapDrive{};
    out.T_base_laser = params_.T_base_laser;
    if (!params_.validate().ok() || region_.empty()) return false;
    const double dt = 1.0 / params_.scan_rate_hz;
    const OdometryNoiseParams& on = params_.odometry;
    // The run's systematic odometry errors (named draws in a fixed order).
    const double scale_noise = rng.normal(0.0, on.scale_bias_sigma);
    const double drift = rng.normal(0.0, on.heading_bias_rad_per_m);
    out.odom_scale = 1.0 + scale_noise;
    out.odom_yaw_drift = drift;
    Pose2d truth;
    if (!random_region_pose(rng, Eigen::Vector2d::Zero(), 0.0, truth)) return false;
    Pose2d odom;
    path_.clear();
    sim_.people().clear();
    out.kidnap_scan = params_.kidnap_scan < params_.scan_count ? params_.kidnap_scan : params_.scan_count;
    out.scans.resize(params_.scan_count);
    for (std::size_t k = 0; k < params_.scan_count; ++k) {
      if (k > 0) {
        const Pose2d before = truth;
        if (k == out.kidnap_scan) {
          out.kidnap_from = truth;
          if (!random_region_pose(rng, truth.translation(), params_.min_kidnap_distance_m, truth)) return false;
          out.kidnap_to = truth;
          path_.clear();  // plan anew from where it was put down; the odometry saw nothing
        } else {
          for (int s = 0; s < params_.substeps; ++s)
            if (!drive_step(rng, dt / params_.substeps, truth)) return false;
          out.distance_m += (truth.translation() - before.translation()).norm();
          odom = odom * noisy_increment(before.between(truth), out.odom_scale, drift, rng);
        }
        sim_.step_people(dt, rng);
        keep_people_away(truth.translation());
      }
      DriveScan& s = out.scans[k];
      const Pose2d T_map_laser = truth * params_.T_base_laser;
      sim_.replenish_people(T_map_laser, rng);
      sim_.simulate(T_map_laser, rng, s.scan);
      s.scan.stamp = double(k) * dt;
      s.truth = truth;
      s.odom = odom;
      s.after_kidnap = k >= out.kidnap_scan;
      s.people_fraction = sim_.people_fraction(T_map_laser);
    }
    return true;
  }

 private:
  bool traversable(int ix, int iy) const {
    return grid_->in_bounds(ix, iy) && double(clearance_[grid_->index(ix, iy)]) >= params_.clearance_m;
  }

  /// Labels the 8-connected traversable regions and keeps the cells of the largest.
  void label_regions() {
    const OccupancyGrid& g = *grid_;
    std::vector<std::int32_t> label(g.cell_count(), -1);
    std::vector<int> stack, cells;
    region_.clear();
    for (int iy = 0; iy < g.height(); ++iy)
      for (int ix = 0; ix < g.width(); ++ix) {
        const std::size_t i0 = g.index(ix, iy);
        if (label[i0] >= 0 || !traversable(ix, iy)) continue;
        cells.clear();
        stack.assign(1, int(i0));
        label[i0] = 1;
        while (!stack.empty()) {
          const int i = stack.back();
          stack.pop_back();
          cells.push_back(i);
          const int cx = i % g.width(), cy = i / g.width();
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              if (!traversable(cx + dx, cy + dy)) continue;
              const std::size_t j = g.index(cx + dx, cy + dy);
              if (label[j] >= 0) continue;
              label[j] = 1;
              stack.push_back(int(j));
            }
        }
        if (cells.size() > region_.size()) region_ = cells;
      }
    std::sort(region_.begin(), region_.end());
  }

  Eigen::Vector2d center_of(int i) const { return grid_->cell_center(i % grid_->width(), i / grid_->width()); }

  /// A random pose of the drive region (uniform cell, jittered inside it, uniform yaw) at least
  /// min_dist_m (straight line) from `away`.
  bool random_region_pose(Rng& rng, const Eigen::Vector2d& away, double min_dist_m, Pose2d& out) const {
    for (int k = 0; k < 10000; ++k) {
      const int i = region_[rng.uniform_index(std::uint32_t(region_.size()))];
      const Eigen::Vector2d c = center_of(i);
      if ((c - away).norm() < min_dist_m) continue;
      out = Pose2d(c.x(), c.y(), rng.uniform(-pi_v<double>, pi_v<double>));
      return true;
    }
    return false;
  }

  /// A* from the cell of `from` to cell `goal` over the traversable cells; the path (cell centres)
  /// in path_. The start cell itself may be non-traversable (a corner cut by the pursuit).
  bool plan(const Eigen::Vector2d& from, int goal) {
    const OccupancyGrid& g = *grid_;
    const Eigen::Vector2i s = g.cell_of(from);
    if (!g.in_bounds(s.x(), s.y())) return false;
    const int start = int(g.index(s.x(), s.y()));
    const std::size_t n = g.cell_count();
    cost_.assign(n, std::numeric_limits<float>::infinity());
    parent_.assign(n, -1);
    using Item = std::pair<float, int>;  // (f = g + h, cell)
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
    const int gx = goal % g.width(), gy = goal / g.width();
    const auto heuristic = [&](int cx, int cy) {  // octile distance, cells: admissible (cost ≥ length)
      const int ax = std::abs(cx - gx), ay = std::abs(cy - gy);
      return float(std::max(ax, ay) + (std::sqrt(2.0) - 1.0) * std::min(ax, ay));
    };
    cost_[std::size_t(start)] = 0.f;
    open.push({heuristic(s.x(), s.y()), start});
    const double pref = params_.preferred_clearance_m;
    while (!open.empty()) {
      const auto [f, i] = open.top();
      open.pop();
      if (i == goal) break;
      const int cx = i % g.width(), cy = i / g.width();
      if (f - heuristic(cx, cy) > cost_[std::size_t(i)] + 1e-3f) continue;  // stale entry
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          if ((dx == 0 && dy == 0) || !traversable(cx + dx, cy + dy)) continue;
          const std::size_t j = g.index(cx + dx, cy + dy);
          const double clr = double(clearance_[j]);
          const double step = (dx != 0 && dy != 0 ? std::sqrt(2.0) : 1.0) * (1.0 + 2.0 * std::max(0.0, (pref - clr) / pref));
          const float c = cost_[std::size_t(i)] + float(step);
          if (!(c < cost_[j])) continue;
          cost_[j] = c;
          parent_[j] = i;
          open.push({c + heuristic(cx + dx, cy + dy), int(j)});
        }
    }
    if (parent_[std::size_t(goal)] < 0 && goal != start) return false;
    path_.clear();
    for (int i = goal; i != start; i = parent_[std::size_t(i)]) path_.push_back(center_of(i));
    path_.push_back(from);
    std::reverse(path_.begin(), path_.end());
    target_ = 0;
    return true;
  }

  /// A new random goal of the region ≥ min_goal_distance_m away (closer ones if none), and its path.
  bool new_goal(Rng& rng, const Eigen::Vector2d& from) {
    for (int k = 0; k < 400; ++k) {
      const double need = k < 200 ? params_.min_goal_distance_m : 0.5 * params_.min_goal_distance_m;
      const int i = region_[rng.uniform_index(std::uint32_t(region_.size()))];
      if ((center_of(i) - from).norm() < need) continue;
      if (plan(from, i)) return true;
    }
    return false;
  }

  /// One integration step of the pure-pursuit drive (moves `truth` along an arc).
  bool drive_step(Rng& rng, double dt, Pose2d& truth) {
    const Eigen::Vector2d p = truth.translation();
    if (path_.empty() || (target_ + 1 >= path_.size() && (path_.back() - p).norm() < 0.25))
      if (!new_goal(rng, p)) return false;
    while (target_ + 1 < path_.size() && (path_[target_] - p).norm() < params_.lookahead_m) ++target_;
    const Eigen::Vector2d d = path_[target_] - p;
    const double alpha = angle_diff(std::atan2(d.y(), d.x()), truth.yaw);
    double v = 0.0, omega = 0.0;
    if (std::abs(alpha) > 0.5 * pi_v<double>) {
      omega = alpha > 0 ? params_.max_yaw_rate_rad_s : -params_.max_yaw_rate_rad_s;  // turn on the spot
    } else {
      const double L = std::max(d.norm(), 1e-3);
      const double curvature = 2.0 * std::sin(alpha) / L;  // the arc through the lookahead point
      v = params_.speed_mps;
      if (std::abs(v * curvature) > params_.max_yaw_rate_rad_s) v = params_.max_yaw_rate_rad_s / std::abs(curvature);
      v = std::min(v, d.norm() / dt);  // do not overshoot the last point
      omega = v * curvature;
    }
    // Exact unicycle arc.
    const double th = truth.yaw, dth = omega * dt;
    double dx, dy;
    if (std::abs(dth) < 1e-9) {
      dx = v * dt * std::cos(th);
      dy = v * dt * std::sin(th);
    } else {
      const double r = v / omega;
      dx = r * (std::sin(th + dth) - std::sin(th));
      dy = -r * (std::cos(th + dth) - std::cos(th));
    }
    truth = Pose2d(truth.x + dx, truth.y + dy, th + dth);
    return true;
  }

  /// People step aside: one closer to the robot than people_min_range_m walks straight away from it.
  void keep_people_away(const Eigen::Vector2d& robot) {
    const double near = params_.sensor.people_min_range_m;
    for (SimPerson& p : sim_.people()) {
      const Eigen::Vector2d d = p.position - robot;
      const double r = d.norm();
      if (r >= near || r < 1e-9) continue;
      p.velocity = p.velocity.norm() * d / r;
      const Eigen::Vector2d out = robot + near * d / r;
      if (sim_.is_clear(out, p.radius)) p.position = out;
    }
  }

  /// The odometry's reading of a true base-frame increment (the file comment's model).
  Pose2d noisy_increment(const Pose2d& u, double scale, double drift, Rng& rng) const {
    const OdometryNoiseParams& on = params_.odometry;
    const double trans = std::hypot(u.x, u.y);
    const double rot1 = trans > 1e-9 ? std::atan2(u.y, u.x) : 0.0;
    const double rot2 = angle_diff(u.yaw, rot1);
    const double s_rot1 = on.rot_per_rot * std::abs(rot1) + on.rot_per_trans * trans;
    const double s_trans = on.trans_per_trans * trans + on.trans_per_rot * (std::abs(rot1) + std::abs(rot2));
    const double s_rot2 = on.rot_per_rot * std::abs(rot2) + on.rot_per_trans * trans;
    const double n1 = rng.normal(0.0, s_rot1), nt = rng.normal(0.0, s_trans), n2 = rng.normal(0.0, s_rot2);
    const double r1 = rot1 + n1, t = trans * scale + nt, r2 = rot2 + n2 + drift * trans;
    return Pose2d(t * std::cos(r1), t * std::sin(r1), r1 + r2);
  }

  const OccupancyGrid* grid_;
  KidnapDriveParams params_;
  GridScanSimulator sim_;
  std::vector<float> clearance_;
  std::vector<int> region_;  // cell indices of the largest traversable region, ascending
  // Planner and pursuit state.
  std::vector<float> cost_;
  std::vector<std::int32_t> parent_;
  std::vector<Eigen::Vector2d> path_;
  std::size_t target_ = 0;
};

}  // namespace lidarloc::sim
