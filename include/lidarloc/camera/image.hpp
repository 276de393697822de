#pragma once
/// @file
/// Image lives in the data layer: lidarloc/core/image.hpp. This header includes it for the code
/// that still names the camera path.
#include "lidarloc/core/image.hpp"
