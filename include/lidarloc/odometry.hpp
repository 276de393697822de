#pragma once
/// @file Umbrella header of lidarloc/odometry: differential-drive wheel odometry, calibration, gyro fusion.
#include "lidarloc/odometry/calibration.hpp"
#include "lidarloc/odometry/diff_drive.hpp"
#include "lidarloc/odometry/encoder.hpp"
#include "lidarloc/odometry/gyro_odometry.hpp"
#include "lidarloc/odometry/synchronised_run.hpp"
#include "lidarloc/odometry/tick_log.hpp"
#include "lidarloc/odometry/trajectory_calibration.hpp"
