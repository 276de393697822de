#pragma once
/// @file Umbrella header of lidarloc/scan2d: LaserScan, cloud → scan, PLICP, scan odometry.
#include "lidarloc/core/laser_scan.hpp"
#include "lidarloc/scan2d/cloud_to_scan.hpp"
#include "lidarloc/scan2d/polar_scan.hpp"
#include "lidarloc/scan2d/plicp.hpp"
#include "lidarloc/scan2d/scan_odometry.hpp"
