#pragma once
/// @file Umbrella header of lidarloc/core.
#include "lidarloc/core/angles.hpp"
#include "lidarloc/core/assert.hpp"
#include "lidarloc/core/grid_index.hpp"
#include "lidarloc/core/point_buffer.hpp"
#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/core/rigid3.hpp"
#include "lidarloc/core/rng.hpp"
#include "lidarloc/core/span.hpp"
