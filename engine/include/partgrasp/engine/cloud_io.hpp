// Surfel cloud files: PCD and PLY, each optionally gzip-compressed.
//
// PCD (versions 0.7, and 0.6 headers without VIEWPOINT; DATA ascii, binary or
// binary_compressed): FIELDS with SIZE, TYPE (I, U, F) and COUNT. Fields used: x y z,
// normal_x normal_y normal_z, radius, rgb or rgba (packed 0x00RRGGBB / 0xAARRGGBB, stored as
// float or uint32), label (integer; uint32 0xFFFFFFFF reads as -1). Every other field is skipped
// by its size. POINTS must equal WIDTH x HEIGHT and the data must hold exactly that many points.
// PLY (ascii, binary little- or big-endian): element vertex with x y z, nx ny nz (or normal_x
// normal_y normal_z), optional radius, red green blue and label; other elements are skipped.
// Both formats store label names as comments "partgrasp label <index> <r> <g> <b> <name>"
// (written by write_cloud), which fill label_set.
//
// Reading checks every value and throws ParseError naming the file and the line (ascii) or the
// point index (binary): non-finite coordinates or normals, zero normals, radii <= 0, labels below
// -1 or beyond the named labels, counts that disagree, truncated data, trailing bytes, corrupt
// gzip or LZF. A file with no points (left) throws InvalidInput "... is empty".
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "partgrasp/engine/surfel_cloud.hpp"

namespace partgrasp {

// How colours are turned into part labels (spec §1.1).
enum class LabelColorMode {
  none,   // colours are only colours; labels come from a label field, if any
  clean,  // each distinct RGB colour is one label; white (255,255,255) is "no object" (-1)
  compat  // as clean, and any colour whose channels are all >= 250 is background (quirk Q6)
};

struct CloudReadOptions {
  // Radius of every surfel when the file has no radius field: the reference's point_radius
  // (spec §1.2), metres.
  float default_radius = 0.005f;
  // A file without normals is refused (InvalidInput "... has no normals; estimate them with
  // estimate_normals()") unless this is set; then the normals are (0, 0, 0), had_normals is
  // false, and the caller must estimate them before the cloud is used.
  bool allow_missing_normals = false;
  // Points with a non-finite coordinate or normal (the invalid points of organised PCD clouds)
  // are dropped and counted in CloudFile::skipped_points instead of being an error.
  bool skip_invalid_points = false;
  // Labels from colours. With clean or compat the label field, if any, is ignored; a file
  // without colours is refused (InvalidInput).
  LabelColorMode label_colors = LabelColorMode::none;
  // With label_colors: when not empty, the fixed colour-to-label table (its indices, names and
  // colours become the cloud's label_set, and a colour not in it is an error); when empty,
  // labels are dense indices in order of first appearance named "part<i>".
  LabelSet label_table;
};

// A cloud and what its file held.
struct CloudFile {
  SurfelCloud cloud;
  bool had_normals = false;  // false: normals are zero, see allow_missing_normals
  bool had_radius = false;   // false: every radius is default_radius
  bool had_labels = false;   // a label field, or labels decoded from colours
  bool had_colors = false;   // colours are in cloud.colors (also when they encode labels)
  std::uint32_t width = 0, height = 0;  // PCD organisation as stored; PLY: N x 1
  std::size_t skipped_points = 0;       // dropped by skip_invalid_points
};

// Reads `.pcd` or `.ply` (optionally `.gz`).
CloudFile read_cloud_file(const std::filesystem::path& path, const CloudReadOptions& options = {});
// The cloud alone; it has passed validate() unless normals were missing and allowed.
SurfelCloud read_cloud(const std::filesystem::path& path, const CloudReadOptions& options = {});
// Parses a cloud held in memory; `format` is ".pcd" or ".ply"; `name` names it in errors.
CloudFile parse_cloud(std::string_view bytes, std::string_view format, const std::string& name,
                      const CloudReadOptions& options = {});

enum class CloudEncoding {
  ascii,              // PCD DATA ascii, PLY ascii
  binary,             // PCD DATA binary, PLY binary_little_endian
  binary_big_endian,  // PLY only
  binary_compressed   // PCD only: DATA binary_compressed (LZF)
};

struct CloudWriteOptions {
  CloudEncoding encoding = CloudEncoding::binary;
  bool write_labels = true;       // a "label" field when the cloud has labels
  bool labels_as_colors = false;  // colours from label_set (label -1: white) instead of colors
  int gzip_level = 6;             // targets named "*.gz"
};

// Writes x y z, normals, radius, then rgb (colors, or label colours) and label when present,
// as the extension says (".pcd", ".ply", optionally ".gz"), atomically. Floats are written so
// that they read back identically. Throws InvalidInput for an invalid cloud (validate()), an
// unknown extension, an encoding the format lacks, or labels_as_colors without a label_set
// covering the labels; Error when the file cannot be written.
void write_cloud(const SurfelCloud& cloud, const std::filesystem::path& path,
                 const CloudWriteOptions& options = {});

// LZF as used by PCD binary_compressed (exposed for tests and tools). Decompression is fully
// bounds-checked: it throws ParseError(name, 0, "corrupt LZF data at byte offset N: ...") unless
// the data decodes to exactly `expected_size` bytes.
std::string lzf_decompress(std::string_view compressed, std::size_t expected_size,
                           const std::string& name);
std::string lzf_compress(std::string_view data);

}  // namespace partgrasp
