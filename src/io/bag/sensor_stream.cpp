#include "lidarloc/io/bag/sensor_stream.hpp"

#include <algorithm>

namespace lidarloc {

namespace {
bool ends_with(const std::string& s, const char* suffix) {
  const std::size_t n = std::char_traits<char>::length(suffix);
  return s.size() >= n && s.compare(s.size() - n, n, suffix) == 0;
}

std::string topic_list(const BagReader& r) {
  std::string s;
  for (const BagTopic& t : r.topics()) s += (s.empty() ? "" : ", ") + t.name + " (" + t.type + ")";
  return s.empty() ? "none" : s;
}

Status decode(MessageKind kind, const BagMessage& m, MessageEncoding enc, LaserScanMsg& scan, PointCloud2Msg& cloud,
              VelodyneScanMsg& vel) {
  switch (kind) {
    case MessageKind::laser_scan: return decode_laser_scan(m.data, enc, scan);
    case MessageKind::point_cloud2: return decode_point_cloud2(m.data, enc, cloud);
    case MessageKind::velodyne_scan: return decode_velodyne_scan(m.data, enc, vel);
    default: break;
  }
  return {ErrorCode::unsupported, std::string("not a sensor message kind: ") + to_string(kind)};
}
}  // namespace

const MessageHeader& BagSensorStream::header() const {
  switch (kind_) {
    case MessageKind::point_cloud2: return cloud_.header;
    case MessageKind::velodyne_scan: return velodyne_.header;
    default: return scan_.header;
  }
}

Status BagSensorStream::open(const std::string& path, const std::vector<MessageKind>& accepted,
                             const BagStreamOptions& options) {
  if (const char* why = options.invalid_reason()) return {ErrorCode::invalid_argument, why};
  auto r = BagReader::open(path, options.open);
  if (!r.ok()) return r.status();
  reader_ = std::move(r.value());
  tf_ = TfBuffer(options.tf);
  odom_ = TfBuffer(options.tf);
  started_ = false;
  index_ = 0;
  status_ = Status();
  const auto& topics = reader_.topics();
  const auto accepted_kind = [&](const BagTopic& t) {
    return std::find(accepted.begin(), accepted.end(), message_kind(t.type)) != accepted.end();
  };
  std::string wanted;
  for (MessageKind k : accepted) wanted += (wanted.empty() ? "" : " or ") + std::string(to_string(k));

  // The sensor topic.
  int chosen = -1;
  if (!options.topic.empty()) {
    chosen = reader_.find_topic(options.topic);
    if (chosen < 0) return {ErrorCode::invalid_argument, path + ": no topic " + options.topic + " (topics: " + topic_list(reader_) + ")"};
    if (!accepted_kind(topics[std::size_t(chosen)]))
      return {ErrorCode::invalid_argument, path + ": topic " + options.topic + " is " + topics[std::size_t(chosen)].type +
                                               ", not " + wanted};
  } else {
    for (std::size_t t = 0; t < topics.size(); ++t)
      if (accepted_kind(topics[t])) {
        if (chosen >= 0)
          return {ErrorCode::invalid_argument, path + ": several " + wanted + " topics (" + topics[std::size_t(chosen)].name +
                                                   ", " + topics[t].name + "): choose one with --topic"};
        chosen = int(t);
      }
    if (chosen < 0) return {ErrorCode::invalid_argument, path + ": no " + wanted + " topic (topics: " + topic_list(reader_) + ")"};
  }
  topic_ = std::uint32_t(chosen);
  kind_ = message_kind(topics[topic_].type);
  if (topics[topic_].encoding == MessageEncoding::unknown)
    return {ErrorCode::unsupported, path + ": topic " + topics[topic_].name + " is serialized as '" +
                                        topics[topic_].serialization + "', not ros1 or cdr"};

  // The odometry topic.
  int odom_topic = -1;
  if (options.odom_topic == "none") {
    odom_topic = -2;
  } else if (!options.odom_topic.empty()) {
    odom_topic = reader_.find_topic(options.odom_topic);
    if (odom_topic < 0 || message_kind(topics[std::size_t(odom_topic)].type) != MessageKind::odometry)
      return {ErrorCode::invalid_argument, path + ": no nav_msgs/Odometry topic " + options.odom_topic};
  }

  // Pass 1: transforms and odometry.
  std::vector<std::uint32_t> sel;
  int odometry_topics = 0;
  for (std::size_t t = 0; t < topics.size(); ++t) {
    const MessageKind k = message_kind(topics[t].type);
    if (k == MessageKind::tf && topics[t].encoding != MessageEncoding::unknown) sel.push_back(std::uint32_t(t));
    if (k == MessageKind::odometry && topics[t].encoding != MessageEncoding::unknown) {
      ++odometry_topics;
      if (odom_topic == -1 || odom_topic == int(t)) sel.push_back(std::uint32_t(t));
    }
  }
  if (!sel.empty()) {
    Status s = reader_.begin(sel);
    if (!s.ok()) return s;
    BagMessage m;
    TfMsg tfm;
    OdometryMsg od;
    while (reader_.next(m)) {
      const BagTopic& t = topics[m.topic];
      if (message_kind(t.type) == MessageKind::tf) {
        Status d = decode_tf(m.data, t.encoding, tfm);
        if (!d.ok()) return {d.code(), path + ": " + t.name + " at " + std::to_string(m.time_ns) + " ns: " + d.message()};
        tf_.add(tfm, ends_with(t.name, "tf_static"));
      } else {
        Status d = decode_odometry(m.data, t.encoding, od);
        if (!d.ok()) return {d.code(), path + ": " + t.name + " at " + std::to_string(m.time_ns) + " ns: " + d.message()};
        odom_.add(od.header.frame_id, od.child_frame_id, od.header.stamp_ns, od.position, od.orientation, false);
      }
    }
    if (!reader_.status().ok()) return reader_.status();
  }
  bool tf_moves = false;
  for (const TfBuffer::Edge& e : tf_.edges()) tf_moves = tf_moves || !(e.is_static || e.constant);
  odom_from_topic_ = odom_topic >= 0 || (odom_topic == -1 && !tf_moves && odometry_topics == 1);
  if (odom_topic == -1 && !odom_from_topic_) odom_.clear();

  // The first sensor message gives the sensor frame.
  Status s = reader_.begin({topic_});
  if (!s.ok()) return s;
  if (next()) {
    s = pick_frames(options);
    if (!s.ok()) return s;
  } else if (!status_.ok()) {
    return status_;
  }
  status_ = reader_.begin({topic_});
  started_ = false;
  index_ = 0;
  return status_;
}

Status BagSensorStream::pick_frames(const BagStreamOptions& options) {
  odom_frame_ = std::string(TfBuffer::normalise(options.odom_frame));
  base_frame_ = std::string(TfBuffer::normalise(options.base_frame));
  const TfBuffer& buf = odom_from_topic_ ? odom_ : tf_;
  if (odom_from_topic_) {
    if (!buf.edges().empty()) {
      const TfBuffer::Edge& e = buf.edges().front();
      if (odom_frame_.empty()) odom_frame_ = e.parent;
      if (base_frame_.empty()) base_frame_ = e.child;
    }
  } else if (odom_frame_.empty() || base_frame_.empty()) {
    // Up from the sensor frame to the first moving edge.
    std::string f(TfBuffer::normalise(frame_id()));
    for (int depth = 0; depth < 64; ++depth) {
      const TfBuffer::Edge* e = tf_.edge(f);
      if (e == nullptr) break;
      if (!(e->is_static || e->constant)) {
        if (base_frame_.empty()) base_frame_ = e->child;
        if (odom_frame_.empty()) odom_frame_ = e->parent;
        break;
      }
      f = e->parent;
    }
    // A sensor frame outside the tree (or none): the only moving edge, when there is one.
    const TfBuffer::Edge* moving = nullptr;
    int n_moving = 0;
    for (const TfBuffer::Edge& e : tf_.edges())
      if (!(e.is_static || e.constant)) {
        moving = &e;
        ++n_moving;
      }
    if (n_moving == 1 && (odom_frame_.empty() || base_frame_.empty()) && !tf_.has_frame(frame_id())) {
      if (base_frame_.empty()) base_frame_ = moving->child;
      if (odom_frame_.empty()) odom_frame_ = moving->parent;
    }
  }
  if (odom_frame_.empty() || base_frame_.empty()) {
    odom_frame_.clear();
    if (base_frame_.empty()) {
      // No odometry: the base is the root above the sensor (the mount is then T_root_sensor).
      std::string f(TfBuffer::normalise(frame_id()));
      for (int depth = 0; depth < 64; ++depth) {
        const TfBuffer::Edge* e = tf_.edge(f);
        if (e == nullptr) break;
        f = e->parent;
      }
      base_frame_ = f;
    }
  }
  return {};
}

bool BagSensorStream::next() {
  BagMessage m;
  if (!reader_.next(m)) {
    status_ = reader_.status();
    return false;
  }
  if (started_) ++index_;
  started_ = true;
  receive_ns_ = m.time_ns;
  const BagTopic& t = reader_.topics()[topic_];
  Status s = decode(kind_, m, t.encoding, scan_, cloud_, velodyne_);
  if (!s.ok()) {
    status_ = Status(s.code(), reader_.path() + ": " + t.name + " message " + std::to_string(index_) + ": " + s.message());
    return false;
  }
  return true;
}

TfLookup BagSensorStream::odom_pose(std::int64_t stamp_ns) const {
  if (!has_odometry()) return TfLookup{};
  return (odom_from_topic_ ? odom_ : tf_).lookup(odom_frame_, base_frame_, stamp_ns);
}

TfLookup BagSensorStream::sensor_mount() const {
  return tf_.lookup(base_frame_, frame_id(), stamp_ns());
}

}  // namespace lidarloc
