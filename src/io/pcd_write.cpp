// PCD writer: x y z [intensity] [ring] [time] in ascii, binary or binary_compressed.
#include <charconv>
#include <cstring>

#include "file_io.hpp"
#include "lidarloc/io/detail/lzf.hpp"
#include "pcd_detail.hpp"

namespace lidarloc {

namespace {

// A field to write: its header entry and where its values come from.
struct OutField {
  const char* name;
  char type;
  std::uint32_t size;
  FieldView src;
};

// Writes point i's value of `f` to dst + i × stride, converted to the field's stored type.
void scatter(const OutField& f, std::size_t n, unsigned char* dst, std::size_t stride) {
  visit_field(f.src, [&](auto acc) {
    for (std::size_t i = 0; i < n; ++i) {
      if (f.type == 'U') {
        const std::uint16_t v = io_detail::convert_value<std::uint16_t>(acc[i]);
        std::memcpy(dst + i * stride, &v, sizeof v);
      } else if (f.size == 8) {
        const double v = static_cast<double>(acc[i]);
        std::memcpy(dst + i * stride, &v, sizeof v);
      } else {
        const float v = static_cast<float>(acc[i]);
        std::memcpy(dst + i * stride, &v, sizeof v);
      }
    }
  });
}

char* put_value(char* p, char* end, const OutField& f, std::size_t i) {
  if (f.type == 'U') return std::to_chars(p, end, io_detail::convert_value<std::uint16_t>(f.src.get<double>(i))).ptr;
  if (f.size == 8) return std::to_chars(p, end, f.src.get<double>(i)).ptr;
  return std::to_chars(p, end, f.src.get<float>(i)).ptr;  // shortest text that reads back exactly
}

void append_double(std::string& s, double v) {
  char buf[32];
  s.append(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
}

}  // namespace

Status write_pcd_to_memory(std::string& out, const PointView& points, PcdFormat format,
                           const PcdWriteParams& params) {
  out.clear();
  if (Status s = validate(params); !s) return s;
  const std::size_t n = points.size();
  if (n > 0 && (!points.x.present() || !points.y.present() || !points.z.present()))
    return {ErrorCode::invalid_argument, "write_pcd: the view has no x, y or z field"};
  std::uint64_t width = params.width, height = params.height;
  if (params.width == 0) {
    width = n;
    height = 1;
  } else if (width * height != n) {
    return {ErrorCode::invalid_argument,
            "write_pcd: PcdWriteParams.width × height = " + std::to_string(width) + " × " +
                std::to_string(height) + " differs from the view's " + std::to_string(n) + " points"};
  }
  if (width > UINT32_MAX) return {ErrorCode::unsupported, "write_pcd: more than 2^32 − 1 points per row"};

  const bool xyz_double = points.x.type == DataType::float64 || points.y.type == DataType::float64 ||
                          points.z.type == DataType::float64;
  const std::uint32_t xyz_size = xyz_double ? 8 : 4;
  OutField fields[6];
  std::size_t nf = 0;
  fields[nf++] = {"x", 'F', xyz_size, points.x};
  fields[nf++] = {"y", 'F', xyz_size, points.y};
  fields[nf++] = {"z", 'F', xyz_size, points.z};
  if (params.write_intensity && points.has_intensity()) fields[nf++] = {"intensity", 'F', 4, points.intensity};
  if (params.write_ring && points.has_ring()) fields[nf++] = {"ring", 'U', 2, points.ring};
  if (params.write_time && points.has_time()) fields[nf++] = {"time", 'F', 8, points.time};
  std::size_t point_size = 0;
  for (std::size_t f = 0; f < nf; ++f) point_size += fields[f].size;

  out += "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS";
  for (std::size_t f = 0; f < nf; ++f) (out += ' ') += fields[f].name;
  out += "\nSIZE";
  for (std::size_t f = 0; f < nf; ++f) (out += ' ') += std::to_string(fields[f].size);
  out += "\nTYPE";
  for (std::size_t f = 0; f < nf; ++f) (out += ' ') += fields[f].type;
  out += "\nCOUNT";
  for (std::size_t f = 0; f < nf; ++f) out += " 1";
  out += "\nWIDTH " + std::to_string(width) + "\nHEIGHT " + std::to_string(height) + "\nVIEWPOINT";
  const PcdViewpoint& vp = params.viewpoint;
  for (double v : {vp.tx, vp.ty, vp.tz, vp.qw, vp.qx, vp.qy, vp.qz}) {
    out += ' ';
    append_double(out, v);
  }
  out += "\nPOINTS " + std::to_string(n) + "\nDATA " + to_string(format) + "\n";
  const std::size_t header_size = out.size();

  if (format == PcdFormat::ascii) {
    // Each value takes at most 24 characters plus a separator.
    out.resize(header_size + n * nf * 25);
    char* p = &out[header_size];
    char* const end = &out[0] + out.size();
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t f = 0; f < nf; ++f) {
        p = put_value(p, end, fields[f], i);
        *p++ = f + 1 < nf ? ' ' : '\n';
      }
    }
    out.resize(static_cast<std::size_t>(p - out.data()));
  } else if (format == PcdFormat::binary) {
    out.resize(header_size + n * point_size);
    auto* base = reinterpret_cast<unsigned char*>(&out[0]) + header_size;
    std::size_t offset = 0;
    for (std::size_t f = 0; f < nf; ++f) {
      if (n) scatter(fields[f], n, base + offset, point_size);
      offset += fields[f].size;
    }
  } else {
    const std::uint64_t raw_size = std::uint64_t(n) * point_size;
    if (raw_size > UINT32_MAX)
      return {ErrorCode::unsupported, "write_pcd: binary_compressed data are limited to 4 GiB"};
    // Column-wise (all x, then all y, ...): neighbouring values of one field compress well.
    std::vector<unsigned char> columns(static_cast<std::size_t>(raw_size));
    std::size_t col = 0;
    for (std::size_t f = 0; f < nf; ++f) {
      if (n) scatter(fields[f], n, columns.data() + col, fields[f].size);
      col += n * fields[f].size;
    }
    std::vector<std::uint32_t> table;
    out.resize(header_size + 8 + detail::lzf_compress_bound(columns.size()));
    auto* base = reinterpret_cast<unsigned char*>(&out[0]) + header_size;
    const std::size_t packed = detail::lzf_compress(columns.data(), columns.size(), base + 8,
                                                    out.size() - header_size - 8, table);
    if (packed == 0 && !columns.empty())
      return {ErrorCode::io_error, "write_pcd: LZF compression failed"};  // unreachable with the bound
    const std::uint32_t sizes[2] = {static_cast<std::uint32_t>(packed), static_cast<std::uint32_t>(raw_size)};
    std::memcpy(base, sizes, 8);
    out.resize(header_size + 8 + packed);
  }
  return {};
}

Status write_pcd(const std::string& path, const PointView& points, PcdFormat format,
                 const PcdWriteParams& params) {
  std::string bytes;
  if (Status s = write_pcd_to_memory(bytes, points, format, params); !s)
    return {s.code(), path + ": " + s.message()};
  return io_detail::write_file(path, bytes.data(), bytes.size());
}

}  // namespace lidarloc
