#pragma once
// RGB images for the tools' pictures (not part of the library): an occupancy grid drawn as a
// background, points and poses on top, written as binary PPM or as PNG (uncompressed DEFLATE
// "stored" blocks inside zlib framing — valid PNG, no zlib needed).
//
//   RgbImage img = draw_grid(grid);  img.dot(px, py, {255, 0, 0});  write_png(img, "out.png");

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "lidarloc/io/detail/gzip.hpp"
#include "lidarloc/core/occupancy_grid.hpp"

namespace lidarloc::cli {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
};

struct RgbImage {
  int width = 0, height = 0;
  std::vector<Rgb> pixels;  // row-major, row 0 at the top

  RgbImage() = default;
  RgbImage(int w, int h, Rgb fill = {255, 255, 255}) : width(w), height(h), pixels(std::size_t(w) * h, fill) {}
  void set(int x, int y, Rgb c) {
    if (x >= 0 && y >= 0 && x < width && y < height) pixels[std::size_t(y) * width + x] = c;
  }
  /// A filled square of side 2·radius + 1.
  void dot(int x, int y, Rgb c, int radius = 1) {
    for (int dy = -radius; dy <= radius; ++dy)
      for (int dx = -radius; dx <= radius; ++dx) set(x + dx, y + dy, c);
  }
  void line(int x0, int y0, int x1, int y1, Rgb c) {
    const int n = std::max(std::abs(x1 - x0), std::abs(y1 - y0));
    for (int i = 0; i <= n; ++i) {
      const double t = n ? double(i) / n : 0.0;
      set(int(std::lround(x0 + t * (x1 - x0))), int(std::lround(y0 + t * (y1 - y0))), c);
    }
  }
};

/// The grid as a picture, `scale` pixels per cell: occupied black, free white, unknown grey.
/// Map-frame points are drawn with `to_pixel`.
inline RgbImage draw_grid(const OccupancyGrid& g, int scale = 1) {
  RgbImage img(g.width() * scale, g.height() * scale);
  for (int iy = 0; iy < g.height(); ++iy)
    for (int ix = 0; ix < g.width(); ++ix) {
      const CellState s = g.state(ix, iy);
      const Rgb c = s == CellState::occupied ? Rgb{0, 0, 0} : s == CellState::free ? Rgb{255, 255, 255} : Rgb{190, 190, 190};
      for (int dy = 0; dy < scale; ++dy)
        for (int dx = 0; dx < scale; ++dx) img.set(ix * scale + dx, (g.height() - 1 - iy) * scale + dy, c);
    }
  return img;
}

/// Pixel of a map-frame point in an image from draw_grid(g, scale).
inline void to_pixel(const OccupancyGrid& g, int scale, const Eigen::Vector2d& p_map, int& px, int& py) {
  const Eigen::Vector2d q = g.map_to_grid(p_map) / g.resolution() * double(scale);
  px = int(std::floor(q.x()));
  py = g.height() * scale - 1 - int(std::floor(q.y()));
}

inline bool write_ppm(const RgbImage& img, const std::string& path) {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return false;
  std::fprintf(f, "P6\n%d %d\n255\n", img.width, img.height);
  const bool ok = std::fwrite(img.pixels.data(), 3, img.pixels.size(), f) == img.pixels.size();
  return std::fclose(f) == 0 && ok;
}

inline bool write_png(const RgbImage& img, const std::string& path) {
  auto be32 = [](std::string& s, std::uint32_t v) {
    for (int k = 3; k >= 0; --k) s.push_back(char((v >> (8 * k)) & 0xffu));
  };
  auto chunk = [&](std::string& out, const char* type, const std::string& data) {
    be32(out, std::uint32_t(data.size()));
    std::string td = std::string(type, 4) + data;
    out += td;
    be32(out, lidarloc::detail::crc32(reinterpret_cast<const std::uint8_t*>(td.data()), td.size()));
  };
  std::string raw;  // filter byte 0 + RGB per row
  raw.reserve(std::size_t(img.height) * (1 + 3 * std::size_t(img.width)));
  for (int y = 0; y < img.height; ++y) {
    raw.push_back('\0');
    for (int x = 0; x < img.width; ++x) {
      const Rgb& c = img.pixels[std::size_t(y) * img.width + x];
      raw.push_back(char(c.r));
      raw.push_back(char(c.g));
      raw.push_back(char(c.b));
    }
  }
  std::string z = "\x78\x01";  // zlib header: deflate, 32 KiB window, no dictionary
  for (std::size_t pos = 0; pos < raw.size() || pos == 0; pos += 65535) {
    const std::size_t n = std::min<std::size_t>(65535, raw.size() - pos);
    const bool last = pos + n >= raw.size();
    z.push_back(char(last ? 1 : 0));  // stored block
    z.push_back(char(n & 0xff));
    z.push_back(char(n >> 8));
    z.push_back(char(~n & 0xff));
    z.push_back(char((~n >> 8) & 0xff));
    z.append(raw, pos, n);
    if (last) break;
  }
  std::uint32_t a = 1, b = 0;  // Adler-32
  for (unsigned char c : raw) {
    a = (a + c) % 65521u;
    b = (b + a) % 65521u;
  }
  be32(z, (b << 16) | a);
  std::string out = "\x89PNG\r\n\x1a\n";
  std::string ihdr;
  be32(ihdr, std::uint32_t(img.width));
  be32(ihdr, std::uint32_t(img.height));
  ihdr += std::string("\x08\x02\x00\x00\x00", 5);  // 8-bit RGB, deflate, no filter, no interlace
  chunk(out, "IHDR", ihdr);
  chunk(out, "IDAT", z);
  chunk(out, "IEND", "");
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return false;
  const bool ok = std::fwrite(out.data(), 1, out.size(), f) == out.size();
  return std::fclose(f) == 0 && ok;
}

}  // namespace lidarloc::cli
