#include "lidarloc/io/bag/cloud2_pcd.hpp"

#include <algorithm>
#include <cstring>

#include "../file_io.hpp"

namespace lidarloc {

Status cloud2_to_pcd(const PointCloud2Msg& c, std::string& out) {
  struct Col {
    const PointField* f;
    std::size_t bytes;  // one element
  };
  std::vector<Col> cols;
  for (const PointField& f : c.fields) {
    const std::size_t b = size_of(static_cast<DataType>(f.datatype));
    if (b == 0) return {ErrorCode::parse_error, "PointCloud2 field '" + f.name + "' has unknown datatype " + std::to_string(f.datatype)};
    if (f.count == 0) continue;
    if (std::uint64_t(f.offset) + std::uint64_t(b) * f.count > c.point_step)
      return {ErrorCode::out_of_range, "PointCloud2 field '" + f.name + "' lies outside point_step " + std::to_string(c.point_step)};
    if (f.name.empty() || f.name.find_first_of(" \t\r\n") != std::string::npos)
      return {ErrorCode::parse_error, "PointCloud2 field name '" + f.name + "' cannot be written to PCD"};
    cols.push_back({&f, b});
  }
  std::stable_sort(cols.begin(), cols.end(), [](const Col& a, const Col& b) { return a.f->offset < b.f->offset; });
  const std::uint64_t row_bytes = std::uint64_t(c.width) * c.point_step;
  const std::uint64_t row_step = c.height > 1 ? c.row_step : row_bytes;
  if (c.height > 0 && c.width > 0 &&
      (row_step < row_bytes || row_step * (c.height - 1) + row_bytes > c.data.size()))
    return {ErrorCode::out_of_range, "PointCloud2: " + std::to_string(c.height) + " × " + std::to_string(c.width) +
                                         " points exceed the " + std::to_string(c.data.size()) + " data bytes"};
  std::string fields, sizes, types, counts;
  std::size_t rec = 0;
  for (const Col& col : cols) {
    const auto t = static_cast<DataType>(col.f->datatype);
    const char type = t == DataType::float32 || t == DataType::float64 ? 'F'
                      : (t == DataType::int8 || t == DataType::int16 || t == DataType::int32) ? 'I' : 'U';
    fields += " " + col.f->name;
    sizes += " " + std::to_string(col.bytes);
    types += std::string(" ") + type;
    counts += " " + std::to_string(col.f->count);
    rec += col.bytes * col.f->count;
  }
  const std::uint64_t n = std::uint64_t(c.width) * c.height;
  out = "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS" + fields + "\nSIZE" + sizes + "\nTYPE" + types +
        "\nCOUNT" + counts + "\nWIDTH " + std::to_string(c.width) + "\nHEIGHT " + std::to_string(c.height) +
        "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(n) + "\nDATA binary\n";
  const std::size_t head = out.size();
  if (rec == 0 || n == 0) return {};  // no fields or no points: a header only
  out.resize(head + static_cast<std::size_t>(n * rec));
  char* w = &out[head];
  for (std::uint32_t r = 0; r < c.height; ++r)
    for (std::uint32_t i = 0; i < c.width; ++i) {
      const std::uint8_t* p = c.data.data() + r * row_step + std::uint64_t(i) * c.point_step;
      for (const Col& col : cols) {
        for (std::uint32_t e = 0; e < col.f->count; ++e) {
          std::memcpy(w, p + col.f->offset + e * col.bytes, col.bytes);
          if (c.is_bigendian) std::reverse(w, w + col.bytes);
          w += col.bytes;
        }
      }
    }
  return {};
}

Status write_cloud2_pcd(const std::string& path, const PointCloud2Msg& cloud, std::string& buffer) {
  Status s = cloud2_to_pcd(cloud, buffer);
  if (!s.ok()) return {s.code(), path + ": " + s.message()};
  return io_detail::write_file(path, buffer.data(), buffer.size());
}

}  // namespace lidarloc
