#pragma once
// Bounds-checked reading of ROS 1 serialized and CDR payloads (see io/bag/messages.hpp for the
// two wire formats). A failed read sets a sticky error with the byte offset and returns zeros, so
// a decoder reads its whole message and checks once at the end. Not installed.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "lidarloc/io/bag/messages.hpp"

namespace lidarloc::bag_detail {

class Wire {
 public:
  /// `type` names the message in errors (static text).
  Wire(Span<const std::uint8_t> payload, MessageEncoding encoding, const char* type)
      : p_(payload.data()), n_(payload.size()), type_(type) {
    if (encoding == MessageEncoding::ros1) return;
    if (encoding != MessageEncoding::cdr) {
      fail("the encoding is neither ros1 nor cdr");
      return;
    }
    cdr_ = true;
    if (n_ < 4 || p_[0] != 0) {
      fail("no CDR encapsulation header");
      return;
    }
    switch (p_[1]) {
      case 0x00: big_ = true; break;                       // CDR_BE
      case 0x01: break;                                    // CDR_LE
      case 0x06: big_ = true; max_align_ = 4; break;       // CDR2_BE (final types)
      case 0x07: max_align_ = 4; break;                    // CDR2_LE
      default: fail("unsupported CDR encapsulation (parameter lists or delimited XCDR2)"); return;
    }
    i_ = origin_ = 4;
  }

  bool ok() const { return error_ == nullptr; }
  bool cdr() const { return cdr_; }
  std::size_t offset() const { return i_; }
  std::size_t remaining() const { return n_ - i_; }

  Status status() const {
    if (ok()) return {};
    return {ErrorCode::parse_error, std::string(type_) + ": " + error_ + " at byte " + std::to_string(error_at_)};
  }
  void fail(const char* why) {
    if (error_ == nullptr) {
      error_ = why;
      error_at_ = i_;
    }
    i_ = n_;
  }

  void align(std::size_t a) {
    if (!cdr_ || !ok()) return;
    if (a > max_align_) a = max_align_;
    const std::size_t pad = (a - (i_ - origin_) % a) % a;
    if (pad > n_ - i_) fail("payload cut short");
    else i_ += pad;
  }

  template <typename T>
  T get() {
    align(sizeof(T));
    T v{};
    if (!ok() || n_ - i_ < sizeof(T)) {
      fail("payload cut short");
      return v;
    }
    unsigned char b[sizeof(T)];
    std::memcpy(b, p_ + i_, sizeof(T));
    if (big_)
      for (std::size_t k = 0; k < sizeof(T) / 2; ++k) std::swap(b[k], b[sizeof(T) - 1 - k]);
    std::memcpy(&v, b, sizeof(T));
    i_ += sizeof(T);
    return v;
  }
  std::uint8_t u8() { return get<std::uint8_t>(); }
  std::uint32_t u32() { return get<std::uint32_t>(); }
  float f32() { return get<float>(); }
  double f64() { return get<double>(); }

  /// A u32 element count, checked against the bytes left (each element ≥ min_bytes).
  std::uint32_t count(std::size_t min_bytes) {
    const std::uint32_t c = u32();
    if (ok() && min_bytes > 0 && std::uint64_t(c) * min_bytes > remaining()) {
      fail("an array count exceeds the payload");
      return 0;
    }
    return c;
  }

  const std::uint8_t* bytes(std::size_t k) {
    if (!ok() || k > n_ - i_) {
      fail("payload cut short");
      return nullptr;
    }
    const std::uint8_t* q = p_ + i_;
    i_ += k;
    return q;
  }

  void str(std::string& out) {
    std::uint32_t len = count(1);
    const std::uint8_t* q = bytes(len);
    if (q == nullptr) {
      out.clear();
      return;
    }
    if (cdr_ && len > 0 && q[len - 1] == 0) --len;  // CDR counts the NUL
    out.assign(reinterpret_cast<const char*>(q), len);
  }

  /// ROS 1 time (u32 s, u32 ns) or builtin_interfaces/Time (i32 s, u32 ns).
  std::int64_t time() {
    if (cdr_) {
      const auto s = get<std::int32_t>();
      return std::int64_t(s) * 1000000000 + get<std::uint32_t>();
    }
    const auto s = get<std::uint32_t>();
    return std::int64_t(s) * 1000000000 + get<std::uint32_t>();
  }

  void header(MessageHeader& h) {
    h.seq = cdr_ ? 0 : u32();
    h.stamp_ns = time();
    str(h.frame_id);
  }

  template <std::size_t N>
  void f64_array(std::array<double, N>& a) {
    for (double& v : a) v = f64();
  }
  void vector3(Eigen::Vector3d& v) {
    v.x() = f64();
    v.y() = f64();
    v.z() = f64();
  }
  void quaternion(Eigen::Quaterniond& q) {
    q.x() = f64();
    q.y() = f64();
    q.z() = f64();
    q.w() = f64();
  }

  /// A float32[] into `out` (resized; capacity reused).
  void f32_array(std::vector<float>& out) {
    const std::uint32_t c = count(4);
    align(4);
    const std::uint8_t* q = bytes(std::size_t(c) * 4);
    if (q == nullptr) {
      out.clear();
      return;
    }
    out.resize(c);
    if (c > 0) std::memcpy(out.data(), q, std::size_t(c) * 4);
    if (big_)
      for (float& f : out) {
        unsigned char b[4];
        std::memcpy(b, &f, 4);
        std::swap(b[0], b[3]);
        std::swap(b[1], b[2]);
        std::memcpy(&f, b, 4);
      }
  }

 private:
  const std::uint8_t* p_;
  std::size_t n_;
  std::size_t i_ = 0, origin_ = 0;
  std::size_t max_align_ = 8;
  bool cdr_ = false, big_ = false;
  const char* type_;
  const char* error_ = nullptr;
  std::size_t error_at_ = 0;
};

}  // namespace lidarloc::bag_detail
