#pragma once
/// @file
/// Occupancy maps from files:
///  - ROS map_server maps: a flat YAML file (image, resolution, origin [x, y, yaw], negate,
///    occupied_thresh, free_thresh, mode) next to a PGM image (P2 ASCII or P5 binary, 8 or 16 bit);
///  - BeeSoft / CARMEN-era `global_map[0]` text maps, as the CMU Wean Hall map (plain or gzip).
/// Both give an OccupancyGrid (core/occupancy_grid.hpp). Errors name the file, the line or byte,
/// and the cause; malformed input never crashes or hangs. Compiled in src/io/map.cpp (no
/// dependency: the gzip reader is lidarloc's own, src/io/gzip.cpp).
///
/// map_server semantics: the first image row is the top of the map (largest y); a pixel value v of
/// maxval M gives p = (M − v)/M (negate: 0) or v/M (negate: 1); p > occupied_thresh → occupied,
/// p < free_thresh → free, otherwise unknown. mode `trinary` (default) and `scale` agree on those
/// classes (the grid is three-valued, so `scale`'s intermediate values are unknown); mode `raw`
/// takes v as the occupancy percentage itself (0 free … 100 occupied, > 100 unknown) thresholded
/// the same way.

#include <cstdint>
#include <string>
#include <vector>

#include "lidarloc/core/result.hpp"
#include "lidarloc/core/occupancy_grid.hpp"

namespace lidarloc {

/// The keys of a map_server YAML file.
struct MapYaml {
  std::string image;               ///< path as written in the file
  std::string image_path;          ///< resolved against the YAML file's folder
  double resolution = 0.0;         ///< m per cell
  double origin[3] = {0, 0, 0};    ///< pose of the lower-left pixel: x (m), y (m), yaw (rad)
  int negate = 0;
  double occupied_thresh = 0.65;
  double free_thresh = 0.196;
  std::string mode = "trinary";    ///< trinary | scale | raw
};

/// A grey image as read from a PGM file; row 0 is the top row of the file.
struct GrayImage {
  int width = 0;
  int height = 0;
  int maxval = 255;
  std::vector<std::uint16_t> pixels;  ///< row-major, width × height
};

/// Parses the text of a map_server YAML file (flat `key: value` lines, `#` comments, origin as a
/// `[x, y, yaw]` list). `source` names the file in messages; `folder` resolves a relative image.
Result<MapYaml> parse_map_yaml(const std::string& text, const std::string& source = "<yaml>",
                               const std::string& folder = "");

/// Parses a PGM image (P2 or P5, maxval 1…65535; 16-bit P5 is big-endian).
Result<GrayImage> parse_pgm(const std::string& bytes, const std::string& source = "<pgm>");

/// Classifies the pixels of a map_server image into an occupancy grid.
Result<OccupancyGrid> occupancy_from_image(const GrayImage& image, const MapYaml& meta);

/// Loads a map_server map: the YAML file and the image it names.
Result<OccupancyGrid> load_map_yaml(const std::string& yaml_path);

/// Writes `grid` as a map_server map: `yaml_path` and a P5 PGM (`image_file`, relative to the
/// YAML's folder; default: the YAML's name with .pgm) with map_saver's values (occupied 0,
/// free 254, unknown 205; thresholds 0.65 / 0.196, so loading it gives the same grid back).
Status save_map_yaml(const OccupancyGrid& grid, const std::string& yaml_path, const std::string& image_file = "");

/// How to read a BeeSoft `global_map[0]` map.
struct BeesoftMapOptions {
  /// Values near 1 are free (the Wean Hall data's actual polarity, contrary to its instruct.txt;
  /// see ../shared/data/cmu-wean/SOURCE.md): occupancy p = 1 − v. false: p = v.
  bool value_is_free_probability = true;
  /// The file lists, for each x (column of the map), the values along y (bee-map.c's order).
  /// false: each line of values is a row of constant y.
  bool outer_index_is_x = true;
  double occupied_thresh = 0.65;  ///< p above → occupied
  double free_thresh = 0.196;     ///< p below → free; −1 (or anything between) → unknown
};

/// Loads a BeeSoft map (text, or gzip-compressed text detected by its magic bytes). The header's
/// `robot_specifications->resolution` is in cm; the map frame's origin is the corner of cell (0, 0).
Result<OccupancyGrid> load_beesoft_map(const std::string& path, const BeesoftMapOptions& options = {});
/// The same from the (decompressed) text.
Result<OccupancyGrid> parse_beesoft_map(const std::string& text, const std::string& source = "<map>",
                                        const BeesoftMapOptions& options = {});

/// A map by file type: `.yaml`/`.yml` → load_map_yaml, anything else → load_beesoft_map.
Result<OccupancyGrid> load_map(const std::string& path);

}  // namespace lidarloc
