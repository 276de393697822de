#pragma once
/// @file
/// view_of_buffer — a PointView over a sensor_msgs/PointCloud2-style byte buffer, read in place.
///
/// The buffer holds height × width points of point_step bytes, rows row_step bytes apart; each
/// field is described by name, byte offset within a point, datatype (PointField codes 1–8) and
/// count. Recognised names: x, y, z; intensity (also "reflectivity", "i"); ring ("channel",
/// "laser_id", "line"); time ("t", "time_stamp", "timestamp", "time_offset"). Other fields are
/// ignored. Everything the view will read is bounds-checked once here, so reads are safe after.
/// Heap: only for an error message. Thread safety: pure functions; the view reads the caller's
/// buffer, which must outlive it.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/result.hpp"

namespace lidarloc {

struct PointFieldDesc {
  const char* name = "";
  std::uint32_t offset = 0;    ///< bytes from the start of a point
  std::uint8_t datatype = 0;   ///< sensor_msgs/PointField code: 1 int8 … 7 float32, 8 float64
  std::uint32_t count = 1;     ///< elements (only the first is read)
};

struct PointBufferLayout {
  std::uint32_t width = 0;
  std::uint32_t height = 1;
  std::uint32_t point_step = 0;  ///< bytes per point
  std::uint32_t row_step = 0;    ///< bytes per row; 0 means width * point_step
  const PointFieldDesc* fields = nullptr;
  std::size_t field_count = 0;
};

namespace detail {
inline bool name_is(const char* name, std::initializer_list<const char*> options) {
  for (const char* o : options)
    if (std::strcmp(name, o) == 0) return true;
  return false;
}
}  // namespace detail

/// Builds a view over `data` (`data_size` bytes) with the given layout, or says why it cannot.
inline Result<PointView> view_of_buffer(const void* data, std::size_t data_size,
                                        const PointBufferLayout& layout) {
  using detail::name_is;
  const std::uint64_t n = std::uint64_t(layout.width) * layout.height;
  const std::uint32_t row_step = layout.row_step ? layout.row_step : layout.width * layout.point_step;
  if (layout.point_step == 0 && n > 0)
    return Result<PointView>(ErrorCode::invalid_argument, "point buffer: point_step is 0");
  if (layout.height > 1 && std::uint64_t(row_step) != std::uint64_t(layout.width) * layout.point_step)
    return Result<PointView>(ErrorCode::unsupported,
                             "point buffer: padded rows (row_step != width * point_step) are not "
                             "supported; make one view per row");
  if (n * layout.point_step > data_size)
    return Result<PointView>(ErrorCode::out_of_range,
                             "point buffer: " + std::to_string(n) + " points of " +
                                 std::to_string(layout.point_step) + " bytes exceed the buffer's " +
                                 std::to_string(data_size) + " bytes");
  const auto* base = static_cast<const unsigned char*>(data);
  PointView v;
  v.count = static_cast<std::size_t>(n);
  for (std::size_t k = 0; k < layout.field_count; ++k) {
    const PointFieldDesc& f = layout.fields[k];
    if (f.name == nullptr) continue;
    const auto type = static_cast<DataType>(f.datatype);
    if (f.datatype < 1 || f.datatype > 8)
      return Result<PointView>(ErrorCode::parse_error, std::string("point buffer: field '") + f.name +
                                                           "' has unknown datatype " +
                                                           std::to_string(f.datatype));
    if (std::uint64_t(f.offset) + size_of(type) > layout.point_step)
      return Result<PointView>(ErrorCode::out_of_range, std::string("point buffer: field '") + f.name +
                                                            "' lies outside point_step");
    const FieldView fv{base ? base + f.offset : nullptr, layout.point_step, type};
    if (name_is(f.name, {"x"})) v.x = fv;
    else if (name_is(f.name, {"y"})) v.y = fv;
    else if (name_is(f.name, {"z"})) v.z = fv;
    else if (name_is(f.name, {"intensity", "reflectivity", "i"})) v.intensity = fv;
    else if (name_is(f.name, {"ring", "channel", "laser_id", "line"})) v.ring = fv;
    else if (name_is(f.name, {"time", "t", "time_stamp", "timestamp", "time_offset"})) v.time = fv;
  }
  if (n > 0 && (!v.x.present() || !v.y.present() || !v.z.present()))
    return Result<PointView>(ErrorCode::parse_error, "point buffer: fields x, y and z are required");
  if (n == 0) return PointView{};
  return v;
}

}  // namespace lidarloc
