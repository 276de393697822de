#pragma once
/// @file
/// PCD v0.7 files (the Point Cloud Library's format): reader and writer for `DATA ascii`,
/// `binary` and `binary_compressed` (PCL's LZF, column-wise layout).
///
/// Reading (`read_pcd`, `PcdReader`):
///  - fields in any order; unknown fields and the extra elements of COUNT > 1 fields are skipped;
///    every SIZE/TYPE pair F4 F8 U1 U2 U4 I1 I2 I4 (and U8 / I8, read through double);
///  - x, y, z are required; intensity is taken from "intensity" (else "reflectivity", else "i"),
///    any numeric type, as float; ring from "ring" (else "channel"), as uint16 (values clamped to
///    0…65535); time from "time" (else "t", "timestamp", "time_stamp") as double, copied as stored
///    (no unit conversion: nebula's `time_stamp` is in ns, PCL drivers' `time` in s);
///  - organised clouds (HEIGHT > 1) keep width × height and their NaN points in place; an
///    unorganised file (HEIGHT 1) gives `width = 0, height = 1` (PointCloud's convention), the
///    file's WIDTH stays in the PcdHeader.
/// Malformed input never crashes, hangs or allocates a declared size that the data cannot hold: it
/// returns an error naming the file and the cause, with the line (header, ascii data) or the byte
/// offset (binary data, LZF stream). Data are little-endian, as PCL writes them on every common
/// platform.
///
/// Writing (`write_pcd`): fields x y z [intensity] [ring] [time] as F4 F4 F4 [F4] [U2] [F8]
/// (x y z as F8 when the view stores doubles), the view's optional fields included when present.
///
/// Heap: a PcdReader keeps its file buffer, decompression buffer and header between reads, and
/// reading into the same PointCloud reuses its vectors: after the first frame, frames of the same
/// size and layout allocate nothing. Thread safety: one PcdReader per thread; the free functions
/// are reentrant.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "lidarloc/core/point_cloud.hpp"
#include "lidarloc/core/enum.hpp"
#include "lidarloc/core/point_view.hpp"
#include "lidarloc/core/result.hpp"

namespace lidarloc {

/// The DATA line's encoding; the enumerators are spelled as the DATA line spells them, so
/// to_string / from_string convert the line's word.
#define LIDARLOC_PCD_FORMAT(X)                                                                \
  X(ascii)             /* one text line per point */                                         \
  X(binary)            /* packed little-endian point records, in FIELDS order */              \
  X(binary_compressed) /* uint32 compressed size, uint32 uncompressed size, LZF columns */
LIDARLOC_ENUM(PcdFormat, std::uint8_t, LIDARLOC_PCD_FORMAT)

/// One entry of the FIELDS line with its SIZE, TYPE and COUNT.
struct PcdField {
  std::string name;
  char type = 'F';           ///< 'F' floating point, 'U' unsigned integer, 'I' signed integer
  std::uint32_t size = 4;    ///< bytes per element: 1, 2, 4 or 8
  std::uint32_t count = 1;   ///< elements per point (only the first is read)
  std::uint64_t offset = 0;  ///< bytes from the start of a point record (binary layout)

  std::uint64_t bytes() const { return std::uint64_t(size) * count; }
};

/// VIEWPOINT: the acquisition pose, translation (m) then orientation quaternion (w x y z).
struct PcdViewpoint {
  double tx = 0, ty = 0, tz = 0;
  double qw = 1, qx = 0, qy = 0, qz = 0;
};

/// Everything a PCD header declares, plus where the data start.
struct PcdHeader {
  std::string version;            ///< as written, e.g. "0.7" (empty without a VERSION line)
  std::vector<PcdField> fields;   ///< FIELDS order
  std::uint32_t width = 0;        ///< WIDTH (points per row; all points when height == 1)
  std::uint32_t height = 1;       ///< HEIGHT (rows; > 1 means organised)
  std::uint64_t points = 0;       ///< POINTS (always width × height in an accepted header)
  PcdViewpoint viewpoint;         ///< VIEWPOINT (identity when absent)
  PcdFormat format = PcdFormat::ascii;
  std::uint64_t point_size = 0;   ///< bytes of one point record: Σ size × count
  std::uint64_t data_offset = 0;  ///< byte offset of the first data byte (just after the DATA line)
  std::uint32_t data_line = 0;    ///< 1-based line number of the DATA line

  bool organised() const { return height > 1; }
  /// The field named `name`, or nullptr.
  const PcdField* find(std::string_view name) const;
};

/// Parses the header of a PCD held in memory (`name` is used in error messages). Checks the
/// header's own consistency (counts of SIZE/TYPE/COUNT values, supported types, POINTS =
/// WIDTH × HEIGHT, no size overflow), not the data that follow.
Result<PcdHeader> parse_pcd_header(const void* data, std::size_t size,
                                   const std::string& name = "<memory>");

/// Reads only as much of the file as its header needs and parses it (see parse_pcd_header).
Result<PcdHeader> read_pcd_header(const std::string& path);

/// Reusable PCD reader: owns the file and decompression buffers so that reading a stream of
/// frames of the same size allocates nothing after the first one. `Scalar` (float or double) is
/// the cloud's coordinate type.
class PcdReader {
 public:
  /// Reads `path` into `out` (cleared first; its capacity is reused). On error, `out` is left
  /// empty and the Status says why.
  template <typename Scalar>
  Status read(const std::string& path, PointCloud<Scalar>& out);

  /// The same for a PCD held in memory; `name` is used in error messages. The data are not kept.
  template <typename Scalar>
  Status read_from_memory(const void* data, std::size_t size, const std::string& name,
                          PointCloud<Scalar>& out);

  /// Header of the last file read (valid after a successful read).
  const PcdHeader& header() const { return header_; }

 private:
  template <typename Scalar>
  Status decode(const unsigned char* data, std::size_t size, const std::string& name,
                PointCloud<Scalar>& out);

  PcdHeader header_;
  std::vector<unsigned char> file_;      ///< raw file bytes
  std::vector<unsigned char> unpacked_;  ///< decompressed columns (binary_compressed)
};

extern template Status PcdReader::read<float>(const std::string&, PointCloud<float>&);
extern template Status PcdReader::read<double>(const std::string&, PointCloud<double>&);
extern template Status PcdReader::read_from_memory<float>(const void*, std::size_t, const std::string&,
                                                          PointCloud<float>&);
extern template Status PcdReader::read_from_memory<double>(const void*, std::size_t, const std::string&,
                                                           PointCloud<double>&);

/// Reads a PCD file into a new cloud (one-off convenience over PcdReader).
Result<PointCloudf> read_pcd(const std::string& path);

/// Parses a PCD held in memory (`name` is used in error messages).
Result<PointCloudf> read_pcd_from_memory(const void* data, std::size_t size,
                                         const std::string& name = "<memory>");

/// How write_pcd lays out the file.
struct PcdWriteParams {
  /// Points per row for an organised cloud; 0 writes an unorganised cloud (WIDTH = number of
  /// points, HEIGHT 1). When non-zero, width × height must equal the number of points.
  std::uint32_t width = 0;
  std::uint32_t height = 1;  ///< rows (1 for unorganised clouds)
  PcdViewpoint viewpoint;    ///< written as VIEWPOINT
  bool write_intensity = true;  ///< write the view's intensity when it has one
  bool write_ring = true;       ///< write the view's ring when it has one
  bool write_time = true;       ///< write the view's time when it has one

  /// nullptr when valid, else static text naming the bad field: height must be ≥ 1, and 1 when
  /// width is 0.
  const char* invalid_reason() const {
    if (height == 0) return "PcdWriteParams.height must be at least 1";
    if (width == 0 && height != 1) return "PcdWriteParams.height must be 1 when width is 0 (an unorganised cloud)";
    return nullptr;
  }
};

/// Writes the view as a PCD file in the given encoding. Heap: a buffer of the file's size.
Status write_pcd(const std::string& path, const PointView& points,
                 PcdFormat format = PcdFormat::binary, const PcdWriteParams& params = {});

/// The same into a byte string (replaced, not appended to).
Status write_pcd_to_memory(std::string& out, const PointView& points,
                           PcdFormat format = PcdFormat::binary, const PcdWriteParams& params = {});

/// Writes an owning cloud, keeping its organisation (width × height) when it has one.
template <typename Scalar>
Status write_pcd(const std::string& path, const PointCloud<Scalar>& cloud,
                 PcdFormat format = PcdFormat::binary, PcdViewpoint viewpoint = {}) {
  PcdWriteParams params;
  if (cloud.width != 0 && std::uint64_t(cloud.width) * cloud.height == cloud.size()) {
    params.width = cloud.width;
    params.height = cloud.height;
  }
  params.viewpoint = viewpoint;
  return write_pcd(path, cloud.view(), format, params);
}

}  // namespace lidarloc
