#pragma once
/// @file Umbrella header of lidarloc/flange: flange localization by LiDAR–camera fusion (paper
/// 003): candidate circles → left/right centres, illumination assessment, rim points, the joint
/// plane + circle fit, the locator, the monocular baseline and the holes of a planar patch. The OpenCV image front end
/// (lidarloc/flange/opencv/) is not included: it needs OpenCV.
#include "lidarloc/flange/calibration.hpp"
#include "lidarloc/flange/candidates.hpp"
#include "lidarloc/flange/face_test.hpp"
#include "lidarloc/flange/flange_geometry.hpp"
#include "lidarloc/flange/illumination.hpp"
#include "lidarloc/flange/joint_fit.hpp"
#include "lidarloc/flange/locator.hpp"
#include "lidarloc/flange/monocular.hpp"
#include "lidarloc/flange/planar_holes.hpp"
#include "lidarloc/flange/rim.hpp"
