#pragma once
/// @file
/// Umbrella header of the 2D grid matching blocks: the Euclidean distance transform, the
/// likelihood field (Thrun et al.'s sensor model), its max pyramid and the branch-and-bound
/// scan-to-grid matcher (Hess et al. 2016) — used by relocalization and scan matching.
#include "lidarloc/grid2d/branch_and_bound.hpp"
#include "lidarloc/grid2d/distance_transform.hpp"
#include "lidarloc/grid2d/likelihood_field.hpp"
#include "lidarloc/grid2d/likelihood_pyramid.hpp"
