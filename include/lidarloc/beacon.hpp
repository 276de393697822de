#pragma once
/// @file Umbrella header of lidarloc/beacon: the reflective two-stripe beacon — design equations,
/// the detector and its parameters, the pose from the identified stripes.
#include "lidarloc/beacon/design.hpp"
#include "lidarloc/beacon/detector.hpp"
#include "lidarloc/beacon/detector_params.hpp"
#include "lidarloc/beacon/pose.hpp"
