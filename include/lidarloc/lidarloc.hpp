#pragma once
/// @file
/// The whole library. Including it never pulls in optional dependencies (PCL, OpenCV); the
/// nanoflann search backend is included only when <nanoflann.hpp> is available and exceptions are
/// enabled (Debian's nanoflann 1.4.3 throws, so it cannot build with -fno-exceptions).
#include "lidarloc/version.hpp"
#include "lidarloc/core.hpp"
#include "lidarloc/scan2d.hpp"
#include "lidarloc/odometry.hpp"
#include "lidarloc/geometry.hpp"
#include "lidarloc/estimation.hpp"
#include "lidarloc/io.hpp"
#include "lidarloc/grid2d.hpp"
#include "lidarloc/reloc.hpp"
#include "lidarloc/diagnostics.hpp"
#include "lidarloc/sim.hpp"
#include "lidarloc/eval.hpp"
#include "lidarloc/filters.hpp"
#include "lidarloc/search.hpp"
#include "lidarloc/segmentation.hpp"
#include "lidarloc/camera.hpp"
#include "lidarloc/flange.hpp"
#include "lidarloc/bricks.hpp"
