#pragma once
/// @file Umbrella header of lidarloc/io: point-cloud files (PCD, KITTI .bin).
#include "lidarloc/io/kitti.hpp"
#include "lidarloc/io/pcd.hpp"
#include "lidarloc/io/map.hpp"
#include "lidarloc/io/velodyne.hpp"  // VLP-16 packets (decoder, rotation assembler)
#include "lidarloc/io/vlp16_frame.hpp"  // VLP-16 frame layout (uint8 reflectivity)
#include "lidarloc/io/carmen.hpp"     // CARMEN logs (FLASER, ROBOTLASER1, ODOM)
#include "lidarloc/io/pnm.hpp"       // PGM / PPM images (P2, P3, P5, P6)
