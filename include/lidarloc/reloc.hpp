#pragma once
/// @file Umbrella header of lidarloc/reloc: occupancy grids, likelihood field and pyramid,
/// branch-and-bound search, pose history, IMU pre-integration, dynamic filter, scan features, the
/// relocalizer (paper 001, docs/algorithms) and the tracker that relocalizes after a kidnap while driving.
#include "lidarloc/grid2d.hpp"
#include "lidarloc/reloc/dynamic_filter.hpp"
#include "lidarloc/reloc/field_refinement.hpp"
#include "lidarloc/reloc/imu_preintegration.hpp"
#include "lidarloc/reloc/pose_history.hpp"
#include "lidarloc/reloc/relocalizer.hpp"
#include "lidarloc/reloc/scan_features.hpp"
#include "lidarloc/reloc/tracker.hpp"
