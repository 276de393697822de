#pragma once
/// @file Umbrella header of lidarloc/bricks: brick classes and layouts, ground filter, segment
/// classification, symbolic map, RANSAC pattern fit, colour clustering (paper 002).
#include "lidarloc/bricks/brick_types.hpp"
#include "lidarloc/bricks/classify.hpp"
#include "lidarloc/bricks/colour_cluster.hpp"
#include "lidarloc/bricks/colour_segments.hpp"
#include "lidarloc/segmentation/ground_filter.hpp"
#include "lidarloc/bricks/pattern_ransac.hpp"
#include "lidarloc/bricks/symbolic_map.hpp"
#include "lidarloc/bricks/pipeline.hpp"
#include "lidarloc/bricks/exploration.hpp"
