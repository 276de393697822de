#pragma once
// The simulated beam layouts the PLICP tests share: 1081 beams over 270° (a UTM-30LX-like
// scanner), any other count over 180°, optional Gaussian range noise; and their random poses.
// Test-only code.

#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/sim/scan_simulator_2d.hpp"

namespace lidarloc::test {

inline ScanSimulator2DParams plicp_test_beams(int n, double sigma_m = 0.0) {
  ScanSimulator2DParams p;
  p.beam_count = n;
  const double fov = n == 1081 ? deg_to_rad(270.0) : pi_v<double>;
  p.angle_min_rad = -fov / 2;
  p.angle_increment_rad = fov / (n - 1);
  p.range_noise_sigma_m = sigma_m;
  return p;
}

/// A pose with x in [x0, x1), y in [y0, y1), yaw in [yaw0, yaw1). Drawn yaw, y, x: the order g++
/// evaluated the former `Pose2d(rng.uniform(..), rng.uniform(..), rng.uniform(..))` in (a call's
/// argument order is unspecified), so every test keeps its data on every compiler.
inline Pose2d plicp_test_pose(Rng& rng, double x0, double x1, double y0, double y1, double yaw0, double yaw1) {
  const double yaw = rng.uniform(yaw0, yaw1), y = rng.uniform(y0, y1), x = rng.uniform(x0, x1);
  return Pose2d(x, y, yaw);
}

}  // namespace lidarloc::test
