#pragma once
/// @file Umbrella header of lidarloc/reloc: occupancy grids, likelihood field and pyramid,
/// branch-and-bound search, pose history, IMU pre-integration, dynamic filter, scan features, the
/// relocalizer (paper 001, DESIGN.md §3) and the tracker that relocalizes after a kidnap while driving.
#include "lidarloc/reloc/branch_and_bound.hpp"
#include "lidarloc/reloc/distance_transform.hpp"
#include "lidarloc/reloc/dynamic_filter.hpp"
#include "lidarloc/reloc/field_refinement.hpp"
#include "lidarloc/reloc/imu_preintegration.hpp"
#include "lidarloc/reloc/likelihood_field.hpp"
#include "lidarloc/reloc/likelihood_pyramid.hpp"
#include "lidarloc/reloc/occupancy_grid.hpp"
#include "lidarloc/reloc/pose_history.hpp"
#include "lidarloc/reloc/relocalizer.hpp"
#include "lidarloc/reloc/scan_features.hpp"
#include "lidarloc/reloc/tracker.hpp"
