#pragma once
/// @file
/// TfBuffer — the transform tree of a recording (tf2's buffer, without ROS): static transforms
/// (/tf_static, or edges whose value never changes, like a laser mount republished on /tf) and
/// time-stamped dynamic ones (odom → base_link), and `lookup(target, source, t)` = T_target_source
/// at time t.
///
/// Frames are named as in the messages with a leading '/' dropped (ROS 1 tf wrote "/odom"). Each
/// child frame has one parent (the latest one added). A dynamic edge is interpolated between the
/// two samples around t — translation linearly, rotation by slerp: with s = (t − t0)/(t1 − t0),
/// p = p0 + s·(p1 − p0), q = slerp(q0, q1, s). Outside its samples by more than
/// TfBufferParams::max_extrapolation_s the lookup says `extrapolation` instead of guessing.
///
/// Heap: adding grows the edge's sample vector (a whole-recording buffer, not a ring); lookups
/// allocate nothing. Thread safety: const member functions may run concurrently; add() may not.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lidarloc/core/enum.hpp"
#include "lidarloc/core/rigid3.hpp"
#include "lidarloc/io/bag/messages.hpp"

namespace lidarloc {

struct TfBufferParams {
  /// A lookup up to this far (s) before the first or after the last sample of a dynamic edge uses
  /// that sample; farther is `extrapolation`. Default 0: never extrapolate.
  double max_extrapolation_s = 0.0;

  /// Static text naming the bad field, or nullptr when valid.
  const char* invalid_reason() const {
    if (!(max_extrapolation_s >= 0.0) || !(max_extrapolation_s < 1e6))
      return "TfBufferParams::max_extrapolation_s must be finite and >= 0";
    return nullptr;
  }
};

#define LIDARLOC_TF_STATUS(X) \
  X(ok)             \
  X(invalid_params) /* TfBufferParams::invalid_reason() names the field */ \
  X(unknown_frame)  /* the target or source frame never appeared */ \
  X(not_connected)  /* both frames exist but in different trees */ \
  X(extrapolation)  /* t lies outside a dynamic edge's samples */
LIDARLOC_ENUM(TfStatus, std::uint8_t, LIDARLOC_TF_STATUS)

/// A lookup's answer: T_target_source when ok().
struct TfLookup {
  TfStatus status = TfStatus::unknown_frame;
  Rigid3d transform = Rigid3d::Identity();
  bool ok() const { return status == TfStatus::ok; }
  const char* reason() const { return to_string(status); }
};

class TfBuffer {
 public:
  struct Sample {
    std::int64_t stamp_ns = 0;
    Eigen::Vector3d translation = Eigen::Vector3d::Zero();
    Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();  ///< normalised
  };
  struct Edge {
    std::string parent, child;
    bool is_static = false;  ///< from a static topic
    bool constant = true;    ///< every sample equal: timeless like a static edge
    std::vector<Sample> samples;  ///< by time
  };

  explicit TfBuffer(const TfBufferParams& params = {}) : params_(params) {}

  void clear() { edges_.clear(); }
  /// Adds T_parent_child at stamp_ns (a static one replaces the edge's value).
  void add(std::string_view parent, std::string_view child, std::int64_t stamp_ns,
           const Eigen::Vector3d& translation, const Eigen::Quaterniond& rotation, bool is_static);
  void add(const TransformMsg& t, bool is_static) {
    add(t.header.frame_id, t.child_frame_id, t.header.stamp_ns, t.translation, t.rotation, is_static);
  }
  void add(const TfMsg& m, bool is_static) {
    for (std::size_t k = 0; k < m.count; ++k) add(m.transforms[k], is_static);
  }

  /// T_target_source at t (p_target = T · p_source).
  TfLookup lookup(std::string_view target, std::string_view source, std::int64_t stamp_ns) const;

  bool has_frame(std::string_view frame) const;
  /// The edge whose child is `child`, or nullptr.
  const Edge* edge(std::string_view child) const;
  const std::vector<Edge>& edges() const { return edges_; }
  /// The frame name as the buffer stores it (without a leading '/').
  static std::string_view normalise(std::string_view frame) {
    return !frame.empty() && frame.front() == '/' ? frame.substr(1) : frame;
  }

 private:
  /// The edge's value at t, or false (extrapolation).
  bool value_at(const Edge& e, std::int64_t t, Rigid3d& out) const;
  int index_of(std::string_view child) const;

  TfBufferParams params_;
  std::vector<Edge> edges_;
};

}  // namespace lidarloc
