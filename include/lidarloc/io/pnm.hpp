#pragma once
/// @file
/// PGM / PPM images (Netpbm): P2 / P5 (grey) and P3 / P6 (RGB), ascii and binary, maxval
/// 1…65535 (binary samples of 2 bytes, big-endian, when maxval > 255), `#` comments in the
/// header, into core/image.hpp's `Image`.
///
/// Malformed input never crashes and never allocates more than the data can hold: every error
/// names the source, the byte offset and the cause — bad magic, missing or non-numeric header
/// fields, width / height 0 or > 65536, maxval 0 or > 65535, a declared size larger than the
/// bytes present (checked before the sample buffer is sized: binary needs size × bytes per sample,
/// ascii at least 2 bytes per sample but the last), samples above maxval, truncated data.
/// Extra bytes after the image (a second image of a multi-image file) are ignored.
///
/// Heap: the image's sample buffer (capacity reused when reading into an existing Image).
/// Thread safety: reentrant.

#include <string>

#include "lidarloc/core/image.hpp"
#include "lidarloc/core/result.hpp"

namespace lidarloc {

/// Parses a PGM/PPM held in memory into `out`; `source` names it in messages. On error `out`
/// is left empty (width = height = 0).
Status parse_pnm(const void* data, std::size_t size, const std::string& source, Image& out);

/// Reads a PGM/PPM file into `out` (see parse_pnm).
Status read_pnm(const std::string& path, Image& out);
Result<Image> read_pnm(const std::string& path);

enum class PnmEncoding { binary, ascii };

/// The image as PGM (1 channel) or PPM (3 channels) bytes: binary P5/P6 or ascii P2/P3.
Result<std::string> format_pnm(const Image& image, PnmEncoding encoding = PnmEncoding::binary);

/// Writes the image to `path` (see format_pnm).
Status write_pnm(const std::string& path, const Image& image, PnmEncoding encoding = PnmEncoding::binary);

}  // namespace lidarloc
