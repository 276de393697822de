#pragma once
/// @file
/// A sensor_msgs/PointCloud2 message as a binary PCD v0.7 file with every field kept (name, size,
/// type and count as the PointFields declare them), little-endian, width × height as in the
/// message (organised clouds keep their NaN points). Padding between fields and rows is dropped;
/// big-endian clouds are byte-swapped. What `bag_export` writes; `read_pcd` reads it back.
///
/// Heap: the output buffer (`buffer`, reused between calls). Thread safety: reentrant.

#include <cstdint>
#include <string>
#include <vector>

#include "lidarloc/core/result.hpp"
#include "lidarloc/io/bag/messages.hpp"

namespace lidarloc {

/// The PCD bytes of `cloud` into `out` (replaced). Errors name the field that does not fit.
Status cloud2_to_pcd(const PointCloud2Msg& cloud, std::string& out);
/// Writes cloud2_to_pcd's bytes to `path`; `buffer` is reused.
Status write_cloud2_pcd(const std::string& path, const PointCloud2Msg& cloud, std::string& buffer);

}  // namespace lidarloc
