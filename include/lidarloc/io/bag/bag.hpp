#pragma once
/// @file
/// Umbrella of the bag reader: containers, message decoders, transform buffer, sensor stream.
#include "lidarloc/io/bag/bag_reader.hpp"
#include "lidarloc/io/bag/cloud2_pcd.hpp"
#include "lidarloc/io/bag/messages.hpp"
#include "lidarloc/io/bag/sensor_stream.hpp"
#include "lidarloc/io/bag/tf_buffer.hpp"
