#pragma once
/// @file Umbrella header of lidarloc/sim: the synthetic LiDAR (models, scenes, ray caster, builders).
#include "lidarloc/sim/beacon_target.hpp"
#include "lidarloc/sim/lidar_model.hpp"
#include "lidarloc/sim/lidar_simulator.hpp"
#include "lidarloc/sim/primitives.hpp"
#include "lidarloc/sim/scene.hpp"
#include "lidarloc/sim/scene_builders.hpp"
#include "lidarloc/sim/scan_simulator_2d.hpp"  // planar ray caster over segments (PLICP tests)
#include "lidarloc/sim/grid_scan_simulator.hpp"  // occupancy-grid ray caster, people, glass (reloc)
#include "lidarloc/sim/grid_worlds.hpp"          // generated office / corridor maps (reloc)
#include "lidarloc/sim/kidnap_scenario.hpp"      // kidnapped-robot trials (reloc)
#include "lidarloc/sim/kidnap_drive.hpp"         // a drive with a kidnapping (reloc tracker)
#include "lidarloc/sim/arena.hpp"                // MBZIRC-like brick arena (bricks)
#include "lidarloc/sim/flange_scenes.hpp"        // two-flange LiDAR + camera rig (flange)
#include "lidarloc/sim/camera_renderer.hpp"  // RGB images by ray casting a Scene
#include "lidarloc/sim/arena_camera.hpp"     // the arena robot's camera and surface colours
