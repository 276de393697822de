#pragma once
/// @file Umbrella header of lidarloc/segmentation.
#include "lidarloc/segmentation/euclidean_cluster.hpp"
#include "lidarloc/segmentation/ground_filter.hpp"
#include "lidarloc/segmentation/rings.hpp"
#include "lidarloc/segmentation/split_merge.hpp"
