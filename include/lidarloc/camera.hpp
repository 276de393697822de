#pragma once
/// @file Umbrella header of lidarloc/camera: pinhole + Brown–Conrady camera model, LiDAR → camera
/// extrinsics and projection with the image-bounds and depth-window filters, conics and the
/// ellipse fit, the monocular pose of a circle of known radius.
#include "lidarloc/camera/circle_pose.hpp"
#include "lidarloc/camera/conic.hpp"
#include "lidarloc/camera/distortion.hpp"
#include "lidarloc/camera/extrinsics.hpp"
#include "lidarloc/camera/pinhole_camera.hpp"
#include "lidarloc/camera/projection.hpp"
#include "lidarloc/core/image.hpp"
