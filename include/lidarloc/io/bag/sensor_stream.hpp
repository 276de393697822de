#pragma once
/// @file
/// BagSensorStream — what a tool needs to run on a bag: the messages of one sensor topic, decoded,
/// in time order, together with the odometry pose and the sensor mount at each message's time.
///
///   BagSensorStream s;
///   BagStreamOptions o;  o.topic = args.get_string("--topic");   // "" = the only scan topic
///   if (Status st = s.open(path, {MessageKind::laser_scan}, o); !st.ok()) fail(st.message());
///   while (s.next()) {
///     const LaserScan& scan = s.laser_scan().scan;
///     TfLookup odom = s.odom_pose();      // T_odom_base at the scan's stamp
///     TfLookup mount = s.sensor_mount();  // T_base_sensor
///   }
///   if (!s.status().ok()) fail(s.status().message());
///
/// Opening reads every transform topic (tf2_msgs/TFMessage, tf/tfMessage; a topic whose name ends
/// in "tf_static" is static) and the odometry topic into TfBuffers first, so that a lookup at a
/// message's time interpolates between the samples around it even when they come later in the
/// bag. Frames: the sensor frame is the message's header.frame_id; unless named, the base frame is
/// the first frame above the sensor whose edge to its parent moves (the mount edges never change),
/// and the odometry frame is that parent — `laser → base_link` (fixed) and `base_link → odom`
/// (moving) give base_link and odom. With an Odometry topic (named, or the only one when /tf has
/// no moving edge) the odometry is its pose: frame_id → child_frame_id.
///
/// Heap: the transform buffers hold the whole recording's transforms (small next to sensor data);
/// next() reuses the message objects. Thread safety: one stream per thread.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "lidarloc/core/pose2.hpp"
#include "lidarloc/core/result.hpp"
#include "lidarloc/io/bag/bag_reader.hpp"
#include "lidarloc/io/bag/messages.hpp"
#include "lidarloc/io/bag/tf_buffer.hpp"

namespace lidarloc {

struct BagStreamOptions {
  std::string topic;       ///< sensor topic; "" = the only topic of an accepted kind
  std::string odom_topic;  ///< nav_msgs/Odometry topic; "" = auto (see the file comment), "none" = none
  std::string odom_frame;  ///< "" = auto
  std::string base_frame;  ///< "" = auto
  TfBufferParams tf;       ///< for both the transform and the odometry buffers
  BagOpenOptions open;

  /// Static text naming the bad field, or nullptr when valid.
  const char* invalid_reason() const {
    if (const char* w = tf.invalid_reason()) return w;
    return open.invalid_reason();
  }
};

class BagSensorStream {
 public:
  /// Opens the bag, picks the sensor topic among those of the `accepted` kinds, loads the
  /// transforms and odometry. Errors name the bag and say which topics were there.
  Status open(const std::string& path, const std::vector<MessageKind>& accepted, const BagStreamOptions& options = {});

  /// Decodes the next sensor message; false at the end or on an error (see status()).
  bool next();
  const Status& status() const { return status_; }

  const BagReader& reader() const { return reader_; }
  const BagTopic& topic() const { return reader_.topics()[topic_]; }
  MessageKind kind() const { return kind_; }
  std::size_t index() const { return index_; }  ///< of the current message, from 0

  /// The current message's header stamp (ns) and frame.
  std::int64_t stamp_ns() const { return header().stamp_ns; }
  double stamp() const { return header().stamp(); }
  const std::string& frame_id() const { return header().frame_id; }
  const MessageHeader& header() const;
  std::int64_t receive_time_ns() const { return receive_ns_; }  ///< the bag's time of the message

  const LaserScanMsg& laser_scan() const { return scan_; }
  const PointCloud2Msg& point_cloud() const { return cloud_; }
  const VelodyneScanMsg& velodyne_scan() const { return velodyne_; }
  /// The current point cloud as a PointView (a copy only for big-endian or padded clouds).
  Result<PointView> cloud_view() { return cloud_.view(scratch_); }

  /// The odometry frames in use ("" when there is no odometry).
  const std::string& odom_frame() const { return odom_frame_; }
  const std::string& base_frame() const { return base_frame_; }
  bool has_odometry() const { return !odom_frame_.empty(); }
  /// T_odom_base at t (default: the current message's stamp).
  TfLookup odom_pose(std::int64_t stamp_ns) const;
  TfLookup odom_pose() const { return odom_pose(stamp_ns()); }
  /// T_base_sensor (the mount) at the current message's stamp.
  TfLookup sensor_mount() const;
  const TfBuffer& tf() const { return tf_; }

 private:
  Status pick_frames(const BagStreamOptions& options);

  BagReader reader_;
  std::uint32_t topic_ = 0;
  MessageKind kind_ = MessageKind::unknown;
  TfBuffer tf_, odom_;
  bool odom_from_topic_ = false;
  std::string odom_frame_, base_frame_;
  LaserScanMsg scan_;
  PointCloud2Msg cloud_;
  VelodyneScanMsg velodyne_;
  std::vector<std::uint8_t> scratch_;
  std::size_t index_ = 0;
  std::int64_t receive_ns_ = 0;
  bool started_ = false;
  Status status_;
};

}  // namespace lidarloc
