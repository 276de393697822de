#pragma once
/// @file
/// GridScanSimulator — LaserScans ray-cast on an occupancy grid, for relocalization tests, the
/// kidnapping benchmark and the simulate_kidnap tool: Gaussian range noise, random dropouts,
/// moving people (discs that stop beams; placed so that about `people_beam_fraction` of the beams
/// hit them, as in paper 001's experiments with ~15 % dynamic obstacles) and glass-like dropouts
/// (world-fixed angular sectors around the scene centre in which most beams return nothing).
/// For a moving sensor, replenish_people() forgets the people left behind and adds new ones in the
/// field of view, so the fraction of beams on people stays about the same along a drive.
///
/// Ray casting: exact grid traversal (Amanatides & Woo, "A Fast Voxel Traversal Algorithm",
/// Eurographics 1987) to the boundary of the first occupied cell; unknown cells are transparent,
/// leaving the grid is "no return". Beams report NaN for no return.
///
/// Frames: poses T_map_laser (REP-103). Borrows the grid: it must outlive the simulator.
/// Randomness only from the caller's Rng (same seed → same scans). Heap: the people vector and the
/// output scan (reused). Thread safety: const members are safe; people updates are not.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/grid_index.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/core/occupancy_grid.hpp"
#include "lidarloc/core/laser_scan.hpp"

namespace lidarloc::sim {

struct GridScanSimulatorParams {
  float angle_min = -pi_v<float>;        ///< rad
  float angle_increment = pi_v<float> / 360.f;  ///< rad (720 beams over 360°)
  int beams = 720;
  float range_min = 0.05f;               ///< m
  float range_max = 12.f;                ///< m
  double range_noise_sigma_m = 0.02;     ///< Gaussian range noise
  double dropout_probability = 0.01;     ///< per beam, random no return
  double people_beam_fraction = 0.0;     ///< target fraction of beams stopped by people (e.g. 0.15)
  double person_radius_m = 0.22;
  double people_min_range_m = 0.7;       ///< people are placed between these ranges from the sensor
  double people_max_range_m = 5.0;
  int max_people = 16;
  double person_speed_mps = 1.2;
  int glass_panels = 0;                  ///< world-fixed glass sectors
  double glass_sector_rad = 0.35;        ///< angular width of a glass sector seen from the scene centre
  double glass_dropout_probability = 0.8;

  Status validate() const {
    if (beams < 1 || !(angle_increment != 0.f) || !std::isfinite(angle_increment))
      return {ErrorCode::invalid_argument, "GridScanSimulatorParams: beams >= 1 and a finite non-zero angle_increment"};
    if (!(range_max > range_min) || !(range_min >= 0.f))
      return {ErrorCode::invalid_argument, "GridScanSimulatorParams: need 0 <= range_min < range_max"};
    if (!(range_noise_sigma_m >= 0) || !(dropout_probability >= 0 && dropout_probability <= 1) ||
        !(people_beam_fraction >= 0 && people_beam_fraction < 1) ||
        !(glass_dropout_probability >= 0 && glass_dropout_probability <= 1))
      return {ErrorCode::invalid_argument, "GridScanSimulatorParams: noise/probabilities out of range"};
    if (!(person_radius_m > 0) || !(people_max_range_m > people_min_range_m) || max_people < 0 || glass_panels < 0)
      return {ErrorCode::invalid_argument, "GridScanSimulatorParams: people/glass parameters out of range"};
    return {};
  }
};

/// A Hokuyo URG-like 2D scanner (the socspioneer lgfloor robot's): 512 beams over 180° (from
/// −π/2, 0.0061359233 rad apart), 0.02–5.6 m; the other fields keep their defaults.
inline GridScanSimulatorParams hokuyo_urg_params() {
  GridScanSimulatorParams p;
  p.angle_min = -1.5707963f;
  p.angle_increment = 0.0061359233f;
  p.beams = 512;
  p.range_min = 0.02f;
  p.range_max = 5.6f;
  return p;
}

/// What a simulated beam saw.
enum class BeamLabel : std::uint8_t { wall = 0, person = 1, dropout = 2, glass = 3, no_hit = 4 };

struct SimPerson {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  ///< m, map frame
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();  ///< m/s
  double radius = 0.22;
};

class GridScanSimulator {
 public:
  GridScanSimulator(const OccupancyGrid& grid, const GridScanSimulatorParams& params = {})
      : grid_(&grid), params_(params) {}

  const GridScanSimulatorParams& params() const { return params_; }
  std::vector<SimPerson>& people() { return people_; }
  const std::vector<SimPerson>& people() const { return people_; }

  /// Range (m) from a map-frame origin along a map-frame angle to the first occupied cell, or +∞
  /// within max_range_m / before leaving the grid.
  double cast(const Eigen::Vector2d& origin_map, double angle, double max_range_m) const {
    const OccupancyGrid& g = *grid_;
    const Eigen::Vector2d o = g.map_to_grid(origin_map) / g.resolution();  // cell units
    const double a = angle - g.T_map_grid().yaw;
    const double dx = std::cos(a), dy = std::sin(a);
    int ix = floor_index<int>(o.x()), iy = floor_index<int>(o.y());
    const int sx = dx > 0 ? 1 : -1, sy = dy > 0 ? 1 : -1;
    const double inf = std::numeric_limits<double>::infinity();
    const double tdx = dx != 0 ? std::abs(1.0 / dx) : inf, tdy = dy != 0 ? std::abs(1.0 / dy) : inf;
    double tx = dx != 0 ? ((dx > 0 ? (ix + 1 - o.x()) : (o.x() - ix)) * tdx) : inf;
    double ty = dy != 0 ? ((dy > 0 ? (iy + 1 - o.y()) : (o.y() - iy)) * tdy) : inf;
    const double tmax = max_range_m / g.resolution();
    double t = 0;
    if (g.is_occupied(ix, iy)) return 0.0;
    while (t <= tmax) {
      if (tx < ty) {
        t = tx;
        tx += tdx;
        ix += sx;
      } else {
        t = ty;
        ty += tdy;
        iy += sy;
      }
      if (!g.in_bounds(ix, iy)) return inf;
      if (g.state(ix, iy) == CellState::occupied) return t <= tmax ? t * g.resolution() : inf;
    }
    return inf;
  }

  /// Whether a disc of `clearance_m` around a map-frame point holds only free cells.
  bool is_clear(const Eigen::Vector2d& p_map, double clearance_m) const {
    const OccupancyGrid& g = *grid_;
    const Eigen::Vector2i c = g.cell_of(p_map);
    const int r = int(std::ceil(clearance_m / g.resolution()));
    for (int dy = -r; dy <= r; ++dy)
      for (int dx = -r; dx <= r; ++dx) {
        if (dx * dx + dy * dy > r * r) continue;
        if (!g.is_free(c.x() + dx, c.y() + dy)) return false;
      }
    return true;
  }

  /// A uniformly random pose whose position is clear of obstacles by `clearance_m` (free cells
  /// only), yaw uniform in (−π, π]. False after `max_tries` failures.
  bool random_free_pose(Rng& rng, double clearance_m, Pose2d& out, int max_tries = 100000) const {
    const OccupancyGrid& g = *grid_;
    for (int k = 0; k < max_tries; ++k) {
      const int ix = int(rng.uniform_index(std::uint32_t(g.width())));
      const int iy = int(rng.uniform_index(std::uint32_t(g.height())));
      if (!g.is_free(ix, iy)) continue;
      // Named draws in a fixed order: the order of a call's arguments is unspecified, so draws
      // inside one call would make the pose depend on the compiler (this is g++'s order).
      const double jy = rng.uniform(-0.5, 0.5), jx = rng.uniform(-0.5, 0.5);
      const Eigen::Vector2d p = g.cell_center(ix, iy) + g.T_map_grid().rotation() * Eigen::Vector2d(jx, jy) * g.resolution();
      if (!is_clear(p, clearance_m)) continue;
      out = Pose2d(p.x(), p.y(), rng.uniform(-pi_v<double>, pi_v<double>));
      return true;
    }
    return false;
  }

  /// Sets up the dynamic scene around a sensor pose: people added one by one at random clear
  /// positions in [people_min_range_m, people_max_range_m] until about people_beam_fraction of the
  /// beams hit them (or max_people), each walking in a random direction; glass sectors at random
  /// world angles around the pose.
  void randomize_scene(const Pose2d& T_map_laser, Rng& rng) {
    people_.clear();
    glass_.clear();
    center_ = T_map_laser.translation();
    for (int k = 0; k < params_.glass_panels; ++k) glass_.push_back(rng.uniform(-pi_v<double>, pi_v<double>));
    add_people(T_map_laser, -pi_v<double>, pi_v<double>, rng);
  }

  /// For a moving sensor (a drive), keeps the fraction f of the beams at T_map_laser that hit
  /// people within [F / excess, F · excess] around F = people_beam_fraction: people farther than
  /// people_max_range_m + forget_margin_m from the sensor are forgotten; while f > F · excess a
  /// random one of the people in view leaves (into a door, a side corridor); when f < F / excess
  /// new ones are added, in the sensor's field of view only and none that would lift f above
  /// F · excess, until f ≥ F (or max_people). Glass is not touched.
  void replenish_people(const Pose2d& T_map_laser, Rng& rng, double forget_margin_m = 1.0, double excess = 1.5) {
    const Eigen::Vector2d o = T_map_laser.translation();
    const double keep = params_.people_max_range_m + forget_margin_m;
    people_.erase(std::remove_if(people_.begin(), people_.end(),
                                 [&](const SimPerson& p) { return (p.position - o).norm() > keep; }),
                  people_.end());
    while (!people_.empty() && people_fraction(T_map_laser) > excess * params_.people_beam_fraction) {
      in_view_.clear();
      for (int k = 0; k < params_.beams; ++k) {
        const double a = T_map_laser.yaw + double(params_.angle_min) + double(k) * double(params_.angle_increment);
        const std::size_t i = first_person(o, a);
        if (i < people_.size() && person_range(o, a) < cast(o, a, params_.range_max) &&
            std::find(in_view_.begin(), in_view_.end(), i) == in_view_.end())
          in_view_.push_back(i);
      }
      if (in_view_.empty()) break;
      people_.erase(people_.begin() + std::ptrdiff_t(in_view_[rng.uniform_index(std::uint32_t(in_view_.size()))]));
    }
    if (people_fraction(T_map_laser) >= params_.people_beam_fraction / excess) return;
    const double a0 = double(params_.angle_min);
    const double a1 = a0 + double(params_.beams - 1) * double(params_.angle_increment);
    add_people(T_map_laser, T_map_laser.yaw + std::min(a0, a1), T_map_laser.yaw + std::max(a0, a1), rng,
               excess * params_.people_beam_fraction);
  }

  /// Moves the people for dt seconds; one who would walk into an obstacle turns around.
  void step_people(double dt, Rng& rng) {
    for (SimPerson& p : people_) {
      const Eigen::Vector2d next = p.position + p.velocity * dt;
      if (is_clear(next, p.radius)) {
        p.position = next;
      } else {
        const double heading = rng.uniform(-pi_v<double>, pi_v<double>);
        p.velocity = p.velocity.norm() * Eigen::Vector2d(std::cos(heading), std::sin(heading));
      }
    }
  }

  /// Simulates a scan at T_map_laser. `labels` (optional) receives what each beam saw.
  void simulate(const Pose2d& T_map_laser, Rng& rng, LaserScan& out, std::vector<BeamLabel>* labels = nullptr) const {
    out.angle_min = params_.angle_min;
    out.angle_increment = params_.angle_increment;
    out.angle_max = params_.angle_min + float(params_.beams - 1) * params_.angle_increment;
    out.range_min = params_.range_min;
    out.range_max = params_.range_max;
    out.time_increment = 0.f;
    out.scan_time = 0.1f;
    out.intensities.clear();
    out.ranges.resize(std::size_t(params_.beams));
    if (labels) labels->assign(std::size_t(params_.beams), BeamLabel::no_hit);
    const Eigen::Vector2d o = T_map_laser.translation();
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (int k = 0; k < params_.beams; ++k) {
      const double a = T_map_laser.yaw + double(out.angle(std::size_t(k)));
      double r = cast(o, a, params_.range_max);
      BeamLabel label = std::isfinite(r) ? BeamLabel::wall : BeamLabel::no_hit;
      const double rp = person_range(o, a);
      if (rp < r) {
        r = rp;
        label = BeamLabel::person;
      }
      if (label == BeamLabel::wall && in_glass(o + r * Eigen::Vector2d(std::cos(a), std::sin(a))) &&
          rng.uniform01() < params_.glass_dropout_probability) {
        r = std::numeric_limits<double>::infinity();
        label = BeamLabel::glass;
      }
      if (std::isfinite(r) && rng.uniform01() < params_.dropout_probability) {
        r = std::numeric_limits<double>::infinity();
        label = BeamLabel::dropout;
      }
      if (std::isfinite(r)) r += rng.normal(0.0, params_.range_noise_sigma_m);
      const bool valid = std::isfinite(r) && r >= params_.range_min && r <= params_.range_max;
      out.ranges[std::size_t(k)] = valid ? float(r) : nan;
      if (labels) (*labels)[std::size_t(k)] = valid ? label : (label == BeamLabel::wall ? BeamLabel::no_hit : label);
    }
  }

  /// Fraction of the beams at T_map_laser that the current people stop first.
  double people_fraction(const Pose2d& T_map_laser) const {
    if (people_.empty()) return 0.0;
    const Eigen::Vector2d o = T_map_laser.translation();
    int hit = 0;
    for (int k = 0; k < params_.beams; ++k) {
      const double a = T_map_laser.yaw + double(params_.angle_min) + double(k) * double(params_.angle_increment);
      const double rp = person_range(o, a);
      if (std::isfinite(rp) && rp < cast(o, a, params_.range_max)) ++hit;
    }
    return double(hit) / double(params_.beams);
  }

 private:
  /// Adds people at random clear, visible positions in [people_min_range_m, people_max_range_m]
  /// from the sensor at map-frame bearings in [bearing_lo, bearing_hi), each walking in a random
  /// direction, until about people_beam_fraction of the beams hit people (or max_people); a
  /// person that would lift the fraction above max_fraction is not added.
  void add_people(const Pose2d& T_map_laser, double bearing_lo, double bearing_hi, Rng& rng,
                  double max_fraction = std::numeric_limits<double>::infinity()) {
    if (params_.people_beam_fraction <= 0) return;
    const Eigen::Vector2d o = T_map_laser.translation();
    for (int tries = 0; tries < 200 && int(people_.size()) < params_.max_people; ++tries) {
      if (people_fraction(T_map_laser) >= params_.people_beam_fraction) break;
      const double rr = rng.uniform(params_.people_min_range_m, params_.people_max_range_m);
      const double aa = rng.uniform(bearing_lo, bearing_hi);
      const Eigen::Vector2d p = o + rr * Eigen::Vector2d(std::cos(aa), std::sin(aa));
      if (!is_clear(p, params_.person_radius_m)) continue;
      // Visible from the sensor (not behind a wall).
      if (cast(o, aa, rr) < rr - params_.person_radius_m) continue;
      const double heading = rng.uniform(-pi_v<double>, pi_v<double>);
      people_.push_back({p, params_.person_speed_mps * Eigen::Vector2d(std::cos(heading), std::sin(heading)),
                         params_.person_radius_m});
      if (max_fraction < 1 && people_fraction(T_map_laser) > max_fraction) people_.pop_back();
    }
  }

  /// Nearest intersection of a ray with the people's discs (+∞ if none).
  double person_range(const Eigen::Vector2d& o, double a) const {
    double best = std::numeric_limits<double>::infinity();
    nearest_person(o, a, best);
    return best;
  }
  /// Index of the person a ray meets first (people_.size() if none).
  std::size_t first_person(const Eigen::Vector2d& o, double a) const {
    double range = std::numeric_limits<double>::infinity();
    return nearest_person(o, a, range);
  }
  std::size_t nearest_person(const Eigen::Vector2d& o, double a, double& best) const {
    const Eigen::Vector2d d(std::cos(a), std::sin(a));
    std::size_t who = people_.size();
    for (std::size_t i = 0; i < people_.size(); ++i) {
      const SimPerson& p = people_[i];
      const Eigen::Vector2d m = o - p.position;
      const double b = m.dot(d), c = m.squaredNorm() - p.radius * p.radius;
      const double disc = b * b - c;
      if (disc < 0) continue;
      const double t = -b - std::sqrt(disc);
      if (t > 0 && t < best) {
        best = t;
        who = i;
      }
    }
    return who;
  }

  bool in_glass(const Eigen::Vector2d& hit) const {
    if (glass_.empty()) return false;
    const Eigen::Vector2d v = hit - center_;
    const double a = std::atan2(v.y(), v.x());
    for (double g : glass_)
      if (std::abs(angle_diff(a, g)) <= 0.5 * params_.glass_sector_rad) return true;
    return false;
  }

  const OccupancyGrid* grid_;
  GridScanSimulatorParams params_;
  std::vector<SimPerson> people_;
  std::vector<double> glass_;  // world angles (rad) of the glass sectors, seen from center_
  std::vector<std::size_t> in_view_;  // replenish_people's workspace
  Eigen::Vector2d center_ = Eigen::Vector2d::Zero();
};

}  // namespace lidarloc::sim
