#pragma once
/// @file Umbrella header of lidarloc/io: point-cloud files (PCD, KITTI .bin), VLP-16 packets,
/// CARMEN logs, occupancy-grid maps and PGM/PPM images.
#include "lidarloc/io/kitti.hpp"
#include "lidarloc/io/pcd.hpp"
#include "lidarloc/io/map.hpp"
#include "lidarloc/io/vlp16_packet.hpp"          // VLP-16 packet decoder
#include "lidarloc/io/vlp16_scan_assembler.hpp"  // VLP-16 packets into rotations
#include "lidarloc/io/vlp16_frame.hpp"  // VLP-16 frame layout (uint8 reflectivity)
#include "lidarloc/io/carmen.hpp"     // CARMEN logs (FLASER, ROBOTLASER1, ODOM)
#include "lidarloc/io/pnm.hpp"       // PGM / PPM images (P2, P3, P5, P6)
#include "lidarloc/io/bag/bag.hpp"            // ROS 1 bags, ROS 2 sqlite3 bags, MCAP: one reader
#include "lidarloc/io/bag/bag_reader.hpp"
#include "lidarloc/io/bag/cloud2_pcd.hpp"     // PointCloud2 messages → PCD
#include "lidarloc/io/bag/messages.hpp"       // message decoders (CDR, ROS 1)
#include "lidarloc/io/bag/sensor_stream.hpp"  // sensor messages of chosen topics in time order
#include "lidarloc/io/bag/tf_buffer.hpp"      // static and dynamic transforms at a time
