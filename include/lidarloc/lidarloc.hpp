#pragma once
/// @file
/// The whole library: every system and its building blocks — but not the simulator, which is its
/// own opt-in umbrella (lidarloc/sim.hpp, CMake target lidarloc::sim) for tests, tools and demos.
/// Including it never pulls in optional dependencies (PCL, OpenCV); the nanoflann search backend
/// is included only when <nanoflann.hpp> is available and exceptions are enabled (Debian's
/// nanoflann 1.4.3 throws, so it cannot build with -fno-exceptions). The compile cost of a
/// translation unit that includes only this header is in docs/benchmarks.md.
#include "lidarloc/version.hpp"
#include "lidarloc/core.hpp"
#include "lidarloc/estimation.hpp"
#include "lidarloc/search.hpp"
#include "lidarloc/geometry.hpp"
#include "lidarloc/grid2d.hpp"
#include "lidarloc/filters.hpp"
#include "lidarloc/segmentation.hpp"
#include "lidarloc/io.hpp"
#include "lidarloc/sensor.hpp"
#include "lidarloc/camera.hpp"
#include "lidarloc/eval.hpp"
#include "lidarloc/beacon.hpp"
#include "lidarloc/scan2d.hpp"
#include "lidarloc/reloc.hpp"
#include "lidarloc/odometry.hpp"
#include "lidarloc/flange.hpp"
#include "lidarloc/bricks.hpp"
#include "lidarloc/diagnostics.hpp"
