#include "partgrasp/engine/cloud_io.hpp"

#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <unordered_map>

#include "binary_bytes.hpp"
#include "io_common.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"
#include "ply_format.hpp"

namespace partgrasp {
namespace {

using detail::append_number;
using detail::describe_float;
namespace ply = detail::ply;

constexpr const char* kPositionNames[3] = {"x", "y", "z"};
constexpr const char* kNormalNames[3] = {"normal_x", "normal_y", "normal_z"};
constexpr bool kSwapNative = std::endian::native == std::endian::big;  // PCD data is LE

// The per-point values a reader found, before checking and assembling them into a cloud.
struct RawPoints {
  std::string file;
  std::string element = "point";  // what errors call a point
  std::size_t n = 0;
  std::vector<double> xyz;          // 3n
  std::vector<double> normals;      // 3n or empty
  std::vector<double> radius;       // n or empty
  std::vector<std::uint8_t> rgb;    // 3n or empty
  std::vector<double> label;        // n or empty
  std::vector<std::int64_t> lines;  // ascii: the line of each point; empty for binary
  bool has_normals = false, has_radius = false, has_rgb = false, has_label = false;
  LabelSet named_labels;  // from "partgrasp label" comments
  std::uint32_t width = 0, height = 0;

  [[noreturn]] void fail(std::size_t i, const std::string& what) const {
    const std::string where = element + " " + std::to_string(i) + ": ";
    throw ParseError(file, lines.empty() ? 0 : lines[i], where + what);
  }
};

std::uint32_t pack_rgb(const std::uint8_t* c) {
  return std::uint32_t(c[0]) << 16 | std::uint32_t(c[1]) << 8 | std::uint32_t(c[2]);
}

// Checks the values, applies the options and builds the cloud.
CloudFile assemble(const RawPoints& raw, const CloudReadOptions& options) {
  const std::string& name = raw.file;
  CloudFile out;
  out.width = raw.width;
  out.height = raw.height;
  out.had_normals = raw.has_normals;
  out.had_radius = raw.has_radius;
  out.had_colors = raw.has_rgb;
  const bool from_colors = options.label_colors != LabelColorMode::none;
  out.had_labels = from_colors || raw.has_label;
  if (raw.n == 0) throw InvalidInput(name + ": the cloud is empty (the file holds 0 points)");

  if (!out.had_normals && !options.allow_missing_normals)
    throw InvalidInput(name +
                       ": has no normals (normal_x normal_y normal_z or nx ny nz); estimate them "
                       "with estimate_normals()");
  if (from_colors && !out.had_colors)
    throw InvalidInput(name + ": has no colours (rgb, rgba or red green blue) to read labels from");
  if (!out.had_radius && !(std::isfinite(options.default_radius) && options.default_radius > 0.f))
    throw InvalidInput(name + ": CloudReadOptions::default_radius is " +
                       describe_float(options.default_radius) + ", expected > 0");

  SurfelCloud& c = out.cloud;
  if (from_colors)
    c.label_set = options.label_table;
  else
    c.label_set = raw.named_labels;
  const bool fixed_table = from_colors && !options.label_table.empty();
  const int named = c.label_set.size();
  std::unordered_map<std::uint32_t, int> color_label;  // dense labels by first appearance
  if (from_colors && !fixed_table) color_label.reserve(16);

  c.positions.reserve(3 * raw.n);
  c.normals.reserve(3 * raw.n);
  c.radii.reserve(raw.n);
  if (out.had_labels) c.labels.reserve(raw.n);
  if (out.had_colors) c.colors.reserve(3 * raw.n);

  for (std::size_t i = 0; i < raw.n; ++i) {
    // Invalid points: any coordinate (or normal component) not finite.
    float p[3], nrm[3] = {0.f, 0.f, 0.f};
    bool valid = true;
    std::string why;
    for (int a = 0; a < 3 && valid; ++a) {
      p[a] = detail::to_float(raw.xyz[3 * i + a]);
      if (!std::isfinite(p[a])) {
        valid = false;
        why = std::string(kPositionNames[a]) + " is " + describe_float(raw.xyz[3 * i + a]) +
              ", expected a finite number";
      }
    }
    if (valid && out.had_normals)
      for (int a = 0; a < 3 && valid; ++a) {
        nrm[a] = detail::to_float(raw.normals[3 * i + a]);
        if (!std::isfinite(nrm[a])) {
          valid = false;
          why = std::string(kNormalNames[a]) + " is " + describe_float(raw.normals[3 * i + a]) +
                ", expected a finite number";
        }
      }
    if (!valid) {
      if (options.skip_invalid_points) {
        ++out.skipped_points;
        continue;
      }
      raw.fail(i, why + " (set skip_invalid_points to drop invalid points)");
    }
    if (out.had_normals) {
      const double len =
          std::sqrt(double(nrm[0]) * nrm[0] + double(nrm[1]) * nrm[1] + double(nrm[2]) * nrm[2]);
      if (!(len > 1e-12)) raw.fail(i, "the normal has zero length, expected a unit vector");
      // Files keep a few digits; renormalise only what is visibly off so that exact unit
      // normals read back bit for bit.
      if (std::fabs(len - 1.0) > 1e-5)
        for (float& v : nrm) v = static_cast<float>(v / len);
    }
    float r = options.default_radius;
    if (out.had_radius) {
      r = detail::to_float(raw.radius[i]);
      if (!(std::isfinite(r) && r > 0.f))
        raw.fail(i, "radius " + describe_float(raw.radius[i]) + ", expected a finite value > 0");
    }
    std::int32_t label = -1;
    if (from_colors) {
      const std::uint8_t* rgb = &raw.rgb[3 * i];
      const bool background = (rgb[0] == 255 && rgb[1] == 255 && rgb[2] == 255) ||
                              (options.label_colors == LabelColorMode::compat && rgb[0] >= 250 &&
                               rgb[1] >= 250 && rgb[2] >= 250);
      if (!background) {
        if (fixed_table) {
          label = c.label_set.find_color(rgb[0], rgb[1], rgb[2]);
          if (label < 0)
            raw.fail(i, "colour (" + std::to_string(rgb[0]) + ", " + std::to_string(rgb[1]) + ", " +
                            std::to_string(rgb[2]) + ") is not in the label table");
        } else {
          const auto [it, added] = color_label.try_emplace(pack_rgb(rgb), c.label_set.size());
          if (added) c.label_set.add("part" + std::to_string(it->second), rgb[0], rgb[1], rgb[2]);
          label = it->second;
        }
      }
    } else if (out.had_labels) {
      double v = raw.label[i];
      if (v == 4294967295.0) v = -1;  // uint32 fields store "none" as 0xFFFFFFFF
      if (!(v == std::floor(v) && v >= -1 && v <= std::numeric_limits<std::int32_t>::max()))
        raw.fail(i, "label " + describe_float(raw.label[i]) + ", expected an integer >= -1");
      if (named > 0 && v >= named)
        raw.fail(i, "label " + std::to_string(static_cast<std::int64_t>(v)) +
                        " out of range, the file names " + std::to_string(named) + " labels");
      label = static_cast<std::int32_t>(v);
    }

    c.positions.insert(c.positions.end(), p, p + 3);
    c.normals.insert(c.normals.end(), nrm, nrm + 3);
    c.radii.push_back(r);
    if (out.had_labels) c.labels.push_back(label);
    if (out.had_colors) c.colors.insert(c.colors.end(), &raw.rgb[3 * i], &raw.rgb[3 * i] + 3);
  }
  if (c.empty())
    throw InvalidInput(name + ": the cloud is empty (all " + std::to_string(raw.n) +
                       " points are invalid)");
  if (out.had_normals) validate(c, name);
  return out;
}

// ---- PCD -------------------------------------------------------------------------------------

enum class PcdData { ascii, binary, binary_compressed };

struct PcdField {
  std::string name;
  int size = 4;
  char type = 'F';
  int count = 1;
  std::size_t offset = 0;  // bytes into a point record
  std::size_t token = 0;   // first value index in an ascii line
};

struct PcdHeader {
  std::vector<PcdField> fields;
  std::uint64_t width = 0, height = 1, points = 0;
  PcdData data = PcdData::ascii;
  std::size_t point_size = 0;  // bytes of one record
  std::size_t values = 0;      // values per point (sum of counts)
  std::size_t body_offset = 0;
  std::int64_t body_first_line = 0;
  LabelSet named_labels;
  int find(std::string_view n) const {
    for (std::size_t i = 0; i < fields.size(); ++i)
      if (fields[i].name == n) return static_cast<int>(i);
    return -1;
  }
};

PcdHeader parse_pcd_header(std::string_view bytes, const std::string& name) {
  PcdHeader h;
  LineCursor cur(bytes, name);
  std::string_view line, key, t;
  bool have_fields = false, have_width = false, have_points = false, have_data = false;
  std::vector<int> sizes, counts;
  std::vector<char> types;
  std::int64_t sizes_line = 0, types_line = 0, counts_line = 0;
  while (!have_data && cur.next(line)) {
    Tokens tok(line);
    if (!tok.next(key)) continue;
    if (key[0] == '#') {
      std::string_view text = Tokens(line).rest().substr(1);
      detail::parse_label_comment(text, h.named_labels, name, cur.line_number());
      continue;
    }
    auto read_uint = [&](const char* what) {
      std::uint64_t v;
      if (!tok.next(t) || !parse_number(t, v) || !tok.empty())
        cur.fail(std::string(what) + ": expected one non-negative integer");
      return v;
    };
    if (key == "VERSION") {
      if (!tok.next(t) || !tok.empty()) cur.fail("VERSION: expected one version number");
      if (t != "0.7" && t != ".7" && t != "0.6" && t != ".6")
        cur.fail("unsupported PCD version " + quote_token(t) + ", expected 0.7 or 0.6");
    } else if (key == "FIELDS" || key == "COLUMNS") {
      while (tok.next(t)) {
        PcdField f;
        f.name = t;
        h.fields.push_back(std::move(f));
      }
      if (h.fields.empty()) cur.fail("FIELDS: no field names");
      have_fields = true;
    } else if (key == "SIZE") {
      sizes_line = cur.line_number();
      while (tok.next(t)) {
        int s;
        if (!parse_number(t, s) || (s != 1 && s != 2 && s != 4 && s != 8))
          cur.fail("SIZE: " + quote_token(t) + ", expected 1, 2, 4 or 8");
        sizes.push_back(s);
      }
    } else if (key == "TYPE") {
      types_line = cur.line_number();
      while (tok.next(t)) {
        if (t != "I" && t != "U" && t != "F")
          cur.fail("TYPE: " + quote_token(t) + ", expected I, U or F");
        types.push_back(t[0]);
      }
    } else if (key == "COUNT") {
      counts_line = cur.line_number();
      while (tok.next(t)) {
        int n;
        if (!parse_number(t, n) || n < 1)
          cur.fail("COUNT: " + quote_token(t) + ", expected a positive integer");
        counts.push_back(n);
      }
    } else if (key == "WIDTH") {
      h.width = read_uint("WIDTH");
      have_width = true;
    } else if (key == "HEIGHT") {
      h.height = read_uint("HEIGHT");  // 0.6 headers may leave it out: 1
    } else if (key == "VIEWPOINT") {
      int k = 0;
      double v;
      while (tok.next(t)) {
        if (!parse_number(t, v)) cur.fail("VIEWPOINT: " + quote_token(t) + " is not a number");
        ++k;
      }
      if (k != 7)
        cur.fail("VIEWPOINT: " + std::to_string(k) + " values, expected 7 (tx ty tz qw qx qy qz)");
    } else if (key == "POINTS") {
      h.points = read_uint("POINTS");
      have_points = true;
    } else if (key == "DATA") {
      if (!tok.next(t) || !tok.empty())
        cur.fail("DATA: expected ascii, binary or binary_compressed");
      if (t == "ascii")
        h.data = PcdData::ascii;
      else if (t == "binary")
        h.data = PcdData::binary;
      else if (t == "binary_compressed")
        h.data = PcdData::binary_compressed;
      else
        cur.fail("DATA " + quote_token(t) + ", expected ascii, binary or binary_compressed");
      have_data = true;
    } else {
      cur.fail("unknown PCD header keyword " + quote_token(key));
    }
  }
  if (!have_data) throw ParseError(name, cur.line_number(), "the PCD header has no DATA line");
  if (!have_fields) cur.fail("the PCD header has no FIELDS line");
  if (!have_width) cur.fail("the PCD header has no WIDTH line");
  const std::size_t nf = h.fields.size();
  // A missing SIZE or TYPE line is reported as missing, at the DATA line that ends the header.
  if (sizes_line == 0) cur.fail("the PCD header has no SIZE line (expected one size per field)");
  if (types_line == 0) cur.fail("the PCD header has no TYPE line (expected one type per field)");
  if (sizes.size() != nf)
    throw ParseError(name, sizes_line,
                     "SIZE has " + std::to_string(sizes.size()) + " values for " +
                         std::to_string(nf) + " fields");
  if (types.size() != nf)
    throw ParseError(name, types_line,
                     "TYPE has " + std::to_string(types.size()) + " values for " +
                         std::to_string(nf) + " fields");
  if (!counts.empty() && counts.size() != nf)
    throw ParseError(name, counts_line,
                     "COUNT has " + std::to_string(counts.size()) + " values for " +
                         std::to_string(nf) + " fields");
  for (std::size_t k = 0; k < nf; ++k) {
    PcdField& f = h.fields[k];
    f.size = sizes[k];
    f.type = types[k];
    f.count = counts.empty() ? 1 : counts[k];
    if (f.type == 'F' && f.size != 4 && f.size != 8)
      throw ParseError(
          name, types_line,
          "field " + f.name + ": TYPE F with SIZE " + std::to_string(f.size) + ", expected 4 or 8");
    f.offset = h.point_size;
    f.token = h.values;
    h.point_size += static_cast<std::size_t>(f.size) * static_cast<std::size_t>(f.count);
    h.values += static_cast<std::size_t>(f.count);
  }
  if (h.width > std::numeric_limits<std::uint32_t>::max() ||
      h.height > std::numeric_limits<std::uint32_t>::max())
    cur.fail("WIDTH x HEIGHT " + std::to_string(h.width) + " x " + std::to_string(h.height) +
             " is too large");
  const std::uint64_t wh = h.width * h.height;
  if (!have_points) h.points = wh;  // 0.6 headers may leave POINTS out
  if (h.points != wh)
    cur.fail("POINTS " + std::to_string(h.points) +
             " disagrees with WIDTH x HEIGHT = " + std::to_string(h.width) + " x " +
             std::to_string(h.height) + " = " + std::to_string(wh));
  h.body_offset = cur.offset();
  h.body_first_line = cur.line_number() + 1;
  return h;
}

double load_pcd_value(const char* p, char type, int size) {
  switch (type) {
    case 'F':
      return size == 4 ? double(detail::load<float>(p, kSwapNative))
                       : detail::load<double>(p, kSwapNative);
    case 'I':
      switch (size) {
        case 1:
          return static_cast<std::int8_t>(*p);
        case 2:
          return detail::load<std::int16_t>(p, kSwapNative);
        case 4:
          return detail::load<std::int32_t>(p, kSwapNative);
        default:
          return static_cast<double>(detail::load<std::int64_t>(p, kSwapNative));
      }
    default:
      switch (size) {
        case 1:
          return static_cast<std::uint8_t>(*p);
        case 2:
          return detail::load<std::uint16_t>(p, kSwapNative);
        case 4:
          return detail::load<std::uint32_t>(p, kSwapNative);
        default:
          return static_cast<double>(detail::load<std::uint64_t>(p, kSwapNative));
      }
  }
}

// Parses one ascii PCD value of the field's type.
bool parse_pcd_token(std::string_view t, char type, int size, double& v) {
  if (type == 'F') {
    if (size == 4) {
      float f;
      if (!parse_number(t, f)) return false;
      v = f;
      return true;
    }
    return parse_number(t, v);
  }
  std::int64_t i;
  if (!parse_number(t, i)) {
    std::uint64_t u;  // uint64 beyond int64
    if (type != 'U' || !parse_number(t, u)) return false;
    v = static_cast<double>(u);
    return true;
  }
  if (type == 'U' && i < 0) return false;
  v = static_cast<double>(i);
  return true;
}

// A packed colour as text: the uint32 bits (PCL writes float rgb so in ascii), or a float
// whose bits hold the colour.
bool parse_rgb_token(std::string_view t, std::uint32_t& bits) {
  if (parse_number(t, bits)) return true;
  float f;
  if (!parse_number(t, f)) return false;
  bits = std::bit_cast<std::uint32_t>(f);
  return true;
}

// The slots of the fields a cloud uses.
enum Slot { kX, kY, kZ, kNx, kNy, kNz, kRadius, kRgb, kLabel, kSlots };

CloudFile parse_pcd(std::string_view bytes, const std::string& name,
                    const CloudReadOptions& options) {
  const PcdHeader h = parse_pcd_header(bytes, name);
  int field_of[kSlots];
  const char* slot_names[kSlots] = {"x",        "y",      "z",   "normal_x", "normal_y",
                                    "normal_z", "radius", "rgb", "label"};
  for (int s = 0; s < kSlots; ++s) field_of[s] = h.find(slot_names[s]);
  if (field_of[kRgb] < 0) field_of[kRgb] = h.find("rgba");
  for (int s = 0; s < kSlots; ++s) {
    if (field_of[s] < 0) continue;
    const PcdField& f = h.fields[static_cast<std::size_t>(field_of[s])];
    if (f.count != 1)
      throw ParseError(
          name, 0, "field " + f.name + " has COUNT " + std::to_string(f.count) + ", expected 1");
    if (s == kRgb && f.size != 4)
      throw ParseError(name, 0,
                       "field " + f.name + " has SIZE " + std::to_string(f.size) +
                           ", expected 4 (packed 0xAARRGGBB)");
  }
  for (int a = 0; a < 3; ++a)
    if (field_of[kX + a] < 0)
      throw ParseError(name, 0, std::string("the PCD file has no field ") + kPositionNames[a]);
  const int n_normals = (field_of[kNx] >= 0) + (field_of[kNy] >= 0) + (field_of[kNz] >= 0);
  if (n_normals != 0 && n_normals != 3)
    throw ParseError(name, 0, "the PCD file has only some of normal_x normal_y normal_z");

  RawPoints raw;
  raw.file = name;
  raw.width = static_cast<std::uint32_t>(h.width);
  raw.height = static_cast<std::uint32_t>(h.height);
  raw.named_labels = h.named_labels;
  const std::size_t n = static_cast<std::size_t>(h.points);
  const std::size_t remaining = bytes.size() - h.body_offset;

  // Refuse counts the data cannot hold before allocating for them.
  const std::uint64_t min_point_bytes =
      h.data == PcdData::ascii ? 2 * std::max<std::size_t>(h.values, 1) : h.point_size;
  if (h.data != PcdData::binary_compressed && min_point_bytes > 0 &&
      h.points > (remaining + 1) / min_point_bytes) {
    if (h.data == PcdData::binary)
      throw ParseError(name, 0,
                       "the binary data holds " + std::to_string(remaining / h.point_size) +
                           " complete points (" + std::to_string(remaining) +
                           " bytes), expected POINTS " + std::to_string(h.points) +
                           " (truncated file or wrong count)");
    throw ParseError(name, h.body_first_line,
                     "POINTS " + std::to_string(h.points) + " is more than the " +
                         std::to_string(remaining) + " bytes of data can hold " +
                         "(truncated file or wrong count)");
  }

  // binary_compressed: the size words must agree with POINTS before anything is allocated.
  std::uint32_t compressed_size = 0;
  if (h.data == PcdData::binary_compressed) {
    if (remaining < 8)
      throw ParseError(name, 0, "binary_compressed data ends before its two size words");
    const char* words = bytes.data() + h.body_offset;
    const auto compressed = detail::load<std::uint32_t>(words, kSwapNative);
    const auto uncompressed = detail::load<std::uint32_t>(words + 4, kSwapNative);
    // (POINTS beyond 2^32 cannot match a 32-bit size; checked first so the product cannot wrap.)
    if (h.points > std::numeric_limits<std::uint32_t>::max() ||
        uncompressed != static_cast<std::uint64_t>(n) * h.point_size)
      throw ParseError(name, 0,
                       "binary_compressed: uncompressed size " + std::to_string(uncompressed) +
                           " bytes, expected POINTS x point size = " + std::to_string(n) + " x " +
                           std::to_string(h.point_size));
    if (compressed > remaining - 8)
      throw ParseError(name, 0,
                       "binary_compressed: " + std::to_string(compressed) +
                           " compressed bytes declared, " + std::to_string(remaining - 8) +
                           " present (truncated file)");
    if (compressed < remaining - 8)
      throw ParseError(name, 0,
                       std::to_string(remaining - 8 - compressed) +
                           " bytes after the compressed data (trailing garbage)");
    // LZF expands at most 88-fold (a 3-byte back reference gives 264 bytes).
    if (uncompressed > 88ull * compressed + 8)
      throw ParseError(name, 0,
                       "corrupt LZF data: " + std::to_string(compressed) +
                           " compressed bytes cannot decode to the declared " +
                           std::to_string(uncompressed));
    compressed_size = compressed;
  }

  const bool has_n = n_normals == 3, has_r = field_of[kRadius] >= 0, has_rgb = field_of[kRgb] >= 0,
             has_label = field_of[kLabel] >= 0;
  raw.n = n;
  raw.has_normals = has_n;
  raw.has_radius = has_r;
  raw.has_rgb = has_rgb;
  raw.has_label = has_label;
  raw.xyz.resize(3 * n);
  if (has_n) raw.normals.resize(3 * n);
  if (has_r) raw.radius.resize(n);
  if (has_rgb) raw.rgb.resize(3 * n);
  if (has_label) raw.label.resize(n);
  // Where slot s of point i goes.
  auto store = [&](int s, std::size_t i, double v) {
    switch (s) {
      case kX:
      case kY:
      case kZ:
        raw.xyz[3 * i + (s - kX)] = v;
        break;
      case kNx:
      case kNy:
      case kNz:
        raw.normals[3 * i + (s - kNx)] = v;
        break;
      case kRadius:
        raw.radius[i] = v;
        break;
      case kLabel:
        raw.label[i] = v;
        break;
      default:
        break;
    }
  };
  auto store_rgb = [&](std::size_t i, std::uint32_t bits) {
    raw.rgb[3 * i] = static_cast<std::uint8_t>(bits >> 16);
    raw.rgb[3 * i + 1] = static_cast<std::uint8_t>(bits >> 8);
    raw.rgb[3 * i + 2] = static_cast<std::uint8_t>(bits);
  };

  if (h.data == PcdData::ascii) {
    std::vector<int> slot_of_value(h.values, -1);
    for (int s = 0; s < kSlots; ++s)
      if (field_of[s] >= 0)
        slot_of_value[h.fields[static_cast<std::size_t>(field_of[s])].token] = s;
    std::vector<const PcdField*> field_of_value(h.values);
    for (const PcdField& f : h.fields)
      for (int k = 0; k < f.count; ++k) field_of_value[f.token + static_cast<std::size_t>(k)] = &f;
    raw.lines.resize(n);
    LineCursor cur(bytes.substr(h.body_offset), name, h.body_first_line);
    std::string_view line, t;
    for (std::size_t i = 0; i < n; ++i) {
      if (!cur.next_content(line, 0))
        throw ParseError(name, cur.line_number(),
                         "the data ends after " + std::to_string(i) + " points, expected POINTS " +
                             std::to_string(n) + " (truncated file or wrong count)");
      raw.lines[i] = cur.line_number();
      Tokens tok(line);
      for (std::size_t k = 0; k < h.values; ++k) {
        if (!tok.next(t))
          raw.fail(i, std::to_string(k) + " values, expected " + std::to_string(h.values) +
                          " (one per field and count)");
        const int s = slot_of_value[k];
        if (s < 0) continue;
        const PcdField& f = *field_of_value[k];
        if (s == kRgb) {
          std::uint32_t bits;
          if (!parse_rgb_token(t, bits))
            raw.fail(i, "field " + f.name + ": " + quote_token(t) + " is not a packed colour");
          store_rgb(i, bits);
          continue;
        }
        double v;
        if (!parse_pcd_token(t, f.type, f.size, v))
          raw.fail(i, "field " + f.name + ": " + quote_token(t) + " is not a valid " +
                          (f.type == 'F' ? "number" : "integer"));
        store(s, i, v);
      }
      if (tok.next(t))
        raw.fail(i, "unexpected " + quote_token(t) + " after the " + std::to_string(h.values) +
                        " values of the point");
    }
    if (cur.next_content(line, 0))
      cur.fail("more data than POINTS " + std::to_string(n) +
               " points: " + quote_token(Tokens(line).rest()));
    return assemble(raw, options);
  }

  // Binary: point-major records; binary_compressed: LZF of the field-major arrays.
  const char* data = bytes.data() + h.body_offset;
  std::string unpacked;
  std::size_t stride = h.point_size;  // bytes between a field's values of consecutive points
  auto field_base = [&](const PcdField& f) -> const char* { return data + f.offset; };
  std::vector<std::size_t> soa_offset(h.fields.size());
  if (h.data == PcdData::binary) {
    const std::uint64_t need = static_cast<std::uint64_t>(n) * h.point_size;
    if (remaining != need)
      throw ParseError(name, 0,
                       remaining < need
                           ? "the binary data holds " + std::to_string(remaining) +
                                 " bytes, expected POINTS x point size = " + std::to_string(n) +
                                 " x " + std::to_string(h.point_size) + " (truncated file)"
                           : std::to_string(remaining - need) + " bytes after the data of POINTS " +
                                 std::to_string(n) + " points (wrong count or trailing garbage)");
  } else {
    unpacked = lzf_decompress(std::string_view(data + 8, compressed_size),
                              static_cast<std::size_t>(n * h.point_size), name);
    data = unpacked.data();
    std::size_t off = 0;
    for (std::size_t k = 0; k < h.fields.size(); ++k) {
      soa_offset[k] = off;
      off += n * static_cast<std::size_t>(h.fields[k].size) *
             static_cast<std::size_t>(h.fields[k].count);
    }
  }
  for (int s = 0; s < kSlots; ++s) {
    if (field_of[s] < 0) continue;
    const std::size_t k = static_cast<std::size_t>(field_of[s]);
    const PcdField& f = h.fields[k];
    const char* p = field_base(f);
    if (h.data == PcdData::binary_compressed) {
      p = data + soa_offset[k];
      stride = static_cast<std::size_t>(f.size);
    }
    for (std::size_t i = 0; i < n; ++i, p += stride) {
      if (s == kRgb)
        store_rgb(i, detail::load<std::uint32_t>(p, kSwapNative));
      else
        store(s, i, load_pcd_value(p, f.type, f.size));
    }
  }
  return assemble(raw, options);
}

// ---- PLY -------------------------------------------------------------------------------------

CloudFile parse_ply_cloud(std::string_view bytes, const std::string& name,
                          const CloudReadOptions& options) {
  const ply::Header h = ply::parse_header(bytes, name);
  RawPoints raw;
  raw.file = name;
  raw.element = "vertex";
  for (std::size_t i = 0; i < h.comments.size(); ++i)
    detail::parse_label_comment(h.comments[i], raw.named_labels, name, h.comment_lines[i]);
  const int vi = h.find("vertex");
  if (vi < 0) throw ParseError(name, 0, "the PLY header has no 'element vertex'");
  const ply::Element& ve = h.elements[static_cast<std::size_t>(vi)];
  auto scalar = [&](std::string_view a, std::string_view b = {}) {
    int i = ve.find(a);
    if (i < 0 && !b.empty()) i = ve.find(b);
    if (i >= 0 && ve.properties[static_cast<std::size_t>(i)].is_list)
      throw ParseError(
          name, 0, "element vertex: property " + std::string(a) + " is a list, expected a scalar");
    return i;
  };
  const int props[10] = {scalar("x"),
                         scalar("y"),
                         scalar("z"),
                         scalar("nx", "normal_x"),
                         scalar("ny", "normal_y"),
                         scalar("nz", "normal_z"),
                         scalar("radius"),
                         scalar("red"),
                         scalar("green"),
                         scalar("blue")};
  const int label_prop[1] = {scalar("label")};
  for (int a = 0; a < 3; ++a)
    if (props[a] < 0)
      throw ParseError(name, 0, std::string("element vertex has no property ") + kPositionNames[a]);
  const int n_normals = (props[3] >= 0) + (props[4] >= 0) + (props[5] >= 0);
  const int n_rgb = (props[7] >= 0) + (props[8] >= 0) + (props[9] >= 0);
  if (n_normals != 0 && n_normals != 3)
    throw ParseError(name, 0, "element vertex has only some of nx ny nz");
  if (n_rgb != 0 && n_rgb != 3)
    throw ParseError(name, 0, "element vertex has only some of red green blue");
  std::vector<int> wanted(props, props + 10);
  wanted.push_back(label_prop[0]);

  ply::BodyReader body(bytes, h, name);
  for (int e = 0; e < static_cast<int>(h.elements.size()); ++e) {
    if (e != vi) {
      body.skip(e);
      continue;
    }
    ply::ElementData d = body.read(e, wanted, -1);
    const std::size_t n = static_cast<std::size_t>(d.count);
    raw.n = n;
    raw.width = static_cast<std::uint32_t>(std::min<std::size_t>(n, 0xffffffffu));
    raw.height = 1;
    raw.lines = std::move(d.lines);
    raw.xyz.resize(3 * n);
    for (std::size_t i = 0; i < n; ++i)
      for (int a = 0; a < 3; ++a) raw.xyz[3 * i + a] = d.columns[a][i];
    raw.has_normals = n_normals == 3;
    raw.has_radius = props[6] >= 0;
    raw.has_rgb = n_rgb == 3;
    raw.has_label = label_prop[0] >= 0;
    if (n_normals == 3) {
      raw.normals.resize(3 * n);
      for (std::size_t i = 0; i < n; ++i)
        for (int a = 0; a < 3; ++a) raw.normals[3 * i + a] = d.columns[3 + a][i];
    }
    if (props[6] >= 0) raw.radius = std::move(d.columns[6]);
    if (n_rgb == 3)
      ply::decode_colors(
          d, ve, &props[7], 7, [&](std::size_t i, const std::string& what) { raw.fail(i, what); },
          raw.rgb);
    if (label_prop[0] >= 0) raw.label = std::move(d.columns[10]);
  }
  body.finish();
  return assemble(raw, options);
}

// ---- writers ---------------------------------------------------------------------------------

// The colours to write, 3 per surfel, or empty.
std::vector<std::uint8_t> colors_to_write(const SurfelCloud& cloud, const CloudWriteOptions& o,
                                          const std::string& name) {
  if (!o.labels_as_colors) return cloud.colors;
  if (!cloud.has_labels())
    throw InvalidInput(name + ": labels_as_colors, but the cloud has no labels");
  std::vector<std::uint8_t> rgb(3 * cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const int l = cloud.labels[i];
    if (l < 0) {
      rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = 255;  // "no object" (spec §1.1)
      continue;
    }
    if (l >= cloud.label_set.size())
      throw InvalidInput(name + ": surfel " + std::to_string(i) + ": label " + std::to_string(l) +
                         " has no colour, label_set holds " +
                         std::to_string(cloud.label_set.size()) + " labels");
    std::memcpy(&rgb[3 * i], cloud.label_set.entries[static_cast<std::size_t>(l)].rgb, 3);
  }
  return rgb;
}

std::string pcd_bytes(const SurfelCloud& cloud, const CloudWriteOptions& o,
                      const std::string& name) {
  const std::vector<std::uint8_t> rgb = colors_to_write(cloud, o, name);
  const bool has_rgb = !rgb.empty(), has_label = o.write_labels && cloud.has_labels();
  const std::size_t n = cloud.size();
  std::string s = "# .PCD v0.7 - Point Cloud Data file format (written by partgrasp)\n";
  for (int i = 0; i < cloud.label_set.size(); ++i)
    s += "# " + detail::label_comment(i, cloud.label_set.entries[static_cast<std::size_t>(i)]) +
         "\n";
  const int nf = 7 + has_rgb + has_label;
  s += "VERSION 0.7\nFIELDS x y z normal_x normal_y normal_z radius";
  if (has_rgb) s += " rgb";
  if (has_label) s += " label";
  s += "\nSIZE";
  for (int k = 0; k < nf; ++k) s += " 4";
  s += "\nTYPE F F F F F F F";
  if (has_rgb) s += " U";  // packed 0x00RRGGBB, as PCL 1.13 writes rgb
  if (has_label) s += " U";
  s += "\nCOUNT";
  for (int k = 0; k < nf; ++k) s += " 1";
  s += "\nWIDTH " + std::to_string(n) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " +
       std::to_string(n) + "\nDATA ";

  // The 4-byte words of point i, field by field.
  auto words = [&](std::size_t i, std::uint32_t* w) {
    for (int a = 0; a < 3; ++a) w[a] = std::bit_cast<std::uint32_t>(cloud.positions[3 * i + a]);
    for (int a = 0; a < 3; ++a) w[3 + a] = std::bit_cast<std::uint32_t>(cloud.normals[3 * i + a]);
    w[6] = std::bit_cast<std::uint32_t>(cloud.radii[i]);
    int k = 7;
    if (has_rgb) w[k++] = pack_rgb(&rgb[3 * i]);
    if (has_label) w[k++] = static_cast<std::uint32_t>(cloud.labels[i]);
  };
  std::uint32_t w[9];
  switch (o.encoding) {
    case CloudEncoding::ascii:
      s += "ascii\n";
      s.reserve(s.size() + n * 90);
      for (std::size_t i = 0; i < n; ++i) {
        words(i, w);
        for (int k = 0; k < nf; ++k) {
          if (k) s += ' ';
          if (k < 7)
            append_number(s, std::bit_cast<float>(w[k]));
          else
            append_number(s, std::int64_t{w[k]});  // rgb bits and labels as uint32
        }
        s += '\n';
      }
      return s;
    case CloudEncoding::binary:
      s += "binary\n";
      s.reserve(s.size() + n * nf * 4);
      for (std::size_t i = 0; i < n; ++i) {
        words(i, w);
        for (int k = 0; k < nf; ++k) detail::store(s, w[k], kSwapNative);
      }
      return s;
    case CloudEncoding::binary_compressed: {
      s += "binary_compressed\n";
      std::string soa;
      soa.reserve(n * nf * 4);
      for (int k = 0; k < nf; ++k)
        for (std::size_t i = 0; i < n; ++i) {
          words(i, w);
          detail::store(soa, w[k], kSwapNative);
        }
      if (soa.size() > std::numeric_limits<std::uint32_t>::max())
        throw InvalidInput(name + ": too many points for PCD binary_compressed (4 GiB limit)");
      const std::string packed = lzf_compress(soa);
      detail::store(s, static_cast<std::uint32_t>(packed.size()), kSwapNative);
      detail::store(s, static_cast<std::uint32_t>(soa.size()), kSwapNative);
      s += packed;
      return s;
    }
    case CloudEncoding::binary_big_endian:
      break;
  }
  throw InvalidInput(name +
                     ": PCD has no big-endian encoding (use ascii, binary or "
                     "binary_compressed)");
}

std::string ply_cloud_bytes(const SurfelCloud& cloud, const CloudWriteOptions& o,
                            const std::string& name) {
  ply::Encoding enc;
  switch (o.encoding) {
    case CloudEncoding::ascii:
      enc = ply::Encoding::ascii;
      break;
    case CloudEncoding::binary:
      enc = ply::Encoding::binary_little_endian;
      break;
    case CloudEncoding::binary_big_endian:
      enc = ply::Encoding::binary_big_endian;
      break;
    default:
      throw InvalidInput(name +
                         ": PLY has no binary_compressed encoding (use ascii, binary or "
                         "binary_big_endian)");
  }
  const std::vector<std::uint8_t> rgb = colors_to_write(cloud, o, name);
  const bool has_rgb = !rgb.empty(), has_label = o.write_labels && cloud.has_labels();
  std::vector<std::string> comments = {"written by partgrasp"};
  for (int i = 0; i < cloud.label_set.size(); ++i)
    comments.push_back(
        detail::label_comment(i, cloud.label_set.entries[static_cast<std::size_t>(i)]));
  ply::Element ve{"vertex", static_cast<std::int64_t>(cloud.size()), {}};
  for (const char* p : {"x", "y", "z", "nx", "ny", "nz", "radius"})
    ve.properties.push_back({p, ply::Type::float32});
  if (has_rgb)
    for (const char* p : {"red", "green", "blue"}) ve.properties.push_back({p, ply::Type::uint8});
  if (has_label) ve.properties.push_back({"label", ply::Type::int32});
  ply::Writer w(enc);
  w.header(comments, std::span<const ply::Element>(&ve, 1));
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    for (int a = 0; a < 3; ++a) w.value(ply::Type::float32, cloud.positions[3 * i + a]);
    for (int a = 0; a < 3; ++a) w.value(ply::Type::float32, cloud.normals[3 * i + a]);
    w.value(ply::Type::float32, cloud.radii[i]);
    if (has_rgb)
      for (int k = 0; k < 3; ++k) w.value(ply::Type::uint8, rgb[3 * i + k]);
    if (has_label) w.value(ply::Type::int32, cloud.labels[i]);
    w.end_record();
  }
  return std::move(w.bytes());
}

}  // namespace

// ---- LZF -------------------------------------------------------------------------------------
//
// The format (liblzf, as PCD uses it): a control byte c; c < 32 starts a run of c + 1 literal
// bytes; otherwise the top 3 bits give a length L (7: add the next byte), the low 5 bits and
// the next byte a distance D, and L + 2 bytes are copied from D + 1 bytes back in the output.

std::string lzf_decompress(std::string_view compressed, std::size_t expected_size,
                           const std::string& name) {
  std::string out(expected_size, '\0');
  const auto* in = reinterpret_cast<const unsigned char*>(compressed.data());
  const std::size_t in_len = compressed.size();
  std::size_t ip = 0, op = 0;
  auto corrupt = [&](std::size_t at, const std::string& why) {
    throw ParseError(name, 0,
                     "corrupt LZF data at byte offset " + std::to_string(at) +
                         " of the compressed block: " + why);
  };
  while (ip < in_len) {
    const std::size_t ctrl_at = ip;
    const unsigned ctrl = in[ip++];
    if (ctrl < 32) {
      const std::size_t len = ctrl + 1;
      if (len > in_len - ip) corrupt(ctrl_at, "a literal run goes past the end of the data");
      if (len > expected_size - op)
        corrupt(ctrl_at,
                "the output would exceed the declared " + std::to_string(expected_size) + " bytes");
      std::memcpy(out.data() + op, in + ip, len);
      ip += len;
      op += len;
      continue;
    }
    std::size_t len = ctrl >> 5;
    if (len == 7) {
      if (ip >= in_len) corrupt(ctrl_at, "a back reference is cut off");
      len += in[ip++];
    }
    if (ip >= in_len) corrupt(ctrl_at, "a back reference is cut off");
    const std::size_t distance = ((ctrl & 0x1fu) << 8) + in[ip++] + 1;
    len += 2;
    if (distance > op)
      corrupt(ctrl_at, "a back reference points " + std::to_string(distance) +
                           " bytes back, before the start of the output");
    if (len > expected_size - op)
      corrupt(ctrl_at,
              "the output would exceed the declared " + std::to_string(expected_size) + " bytes");
    // Byte by byte: the source may overlap the bytes being written (runs).
    char* dst = out.data() + op;
    const char* src = dst - distance;
    for (std::size_t k = 0; k < len; ++k) dst[k] = src[k];
    op += len;
  }
  if (op != expected_size)
    throw ParseError(name, 0,
                     "corrupt LZF data: it decodes to " + std::to_string(op) + " bytes, expected " +
                         std::to_string(expected_size));
  return out;
}

std::string lzf_compress(std::string_view data) {
  constexpr std::size_t kHashBits = 14;
  constexpr std::size_t kMaxDistance = 1 << 13;   // 13 bits of distance
  constexpr std::size_t kMaxMatch = 7 + 255 + 2;  // longest back reference
  const auto* in = reinterpret_cast<const unsigned char*>(data.data());
  const std::size_t n = data.size();
  std::string out;
  out.reserve(n + n / 32 + 16);
  std::vector<std::uint32_t> last(std::size_t{1} << kHashBits, 0);  // position + 1, 0 = none
  auto hash = [&](std::size_t i) {
    const std::uint32_t v = std::uint32_t(in[i]) << 16 | std::uint32_t(in[i + 1]) << 8 | in[i + 2];
    return (v * 2654435761u) >> (32 - kHashBits);
  };
  auto flush_literals = [&](std::size_t from, std::size_t to) {
    while (from < to) {
      const std::size_t run = std::min<std::size_t>(32, to - from);
      out += static_cast<char>(run - 1);
      out.append(data.data() + from, run);
      from += run;
    }
  };
  std::size_t ip = 0, literal_start = 0;
  while (ip + 2 < n) {
    const std::uint32_t h = hash(ip);
    const std::size_t candidate = last[h];
    last[h] = static_cast<std::uint32_t>(ip + 1);
    if (candidate != 0) {
      const std::size_t ref = candidate - 1;
      const std::size_t distance = ip - ref;
      if (distance <= kMaxDistance && in[ref] == in[ip] && in[ref + 1] == in[ip + 1] &&
          in[ref + 2] == in[ip + 2]) {
        const std::size_t max_len = std::min(kMaxMatch, n - ip);
        std::size_t len = 3;
        while (len < max_len && in[ref + len] == in[ip + len]) ++len;
        flush_literals(literal_start, ip);
        const std::size_t l = len - 2, d = distance - 1;
        if (l < 7) {
          out += static_cast<char>((l << 5) | (d >> 8));
        } else {
          out += static_cast<char>((7 << 5) | (d >> 8));
          out += static_cast<char>(l - 7);
        }
        out += static_cast<char>(d & 0xff);
        for (std::size_t k = ip + 1; k < ip + len && k + 2 < n; ++k)
          last[hash(k)] = static_cast<std::uint32_t>(k + 1);
        ip += len;
        literal_start = ip;
        continue;
      }
    }
    ++ip;
  }
  flush_literals(literal_start, n);
  return out;
}

// ---- entry points ----------------------------------------------------------------------------

CloudFile parse_cloud(std::string_view bytes, std::string_view format, const std::string& name,
                      const CloudReadOptions& options) {
  if (format == ".pcd") return parse_pcd(bytes, name, options);
  if (format == ".ply") return parse_ply_cloud(bytes, name, options);
  throw InvalidInput(name + ": unknown cloud format " + quote_token(format) +
                     ", expected .pcd or .ply (optionally .gz)");
}

CloudFile read_cloud_file(const std::filesystem::path& path, const CloudReadOptions& options) {
  const std::string name = path.string();
  const std::string format = format_extension(path);
  if (format != ".pcd" && format != ".ply")
    throw InvalidInput(name + ": unknown cloud format " + quote_token(format) +
                       ", expected .pcd or .ply (optionally .gz)");
  return parse_cloud(read_file_bytes(path), format, name, options);
}

SurfelCloud read_cloud(const std::filesystem::path& path, const CloudReadOptions& options) {
  return std::move(read_cloud_file(path, options).cloud);
}

void write_cloud(const SurfelCloud& cloud, const std::filesystem::path& path,
                 const CloudWriteOptions& options) {
  const std::string name = path.string();
  validate(cloud, name);
  const std::string format = format_extension(path);
  std::string bytes;
  if (format == ".pcd")
    bytes = pcd_bytes(cloud, options, name);
  else if (format == ".ply")
    bytes = ply_cloud_bytes(cloud, options, name);
  else
    throw InvalidInput(name + ": unknown cloud format " + quote_token(format) +
                       ", expected .pcd or .ply (optionally .gz)");
  detail::write_output(path, bytes, options.gzip_level);
}

}  // namespace partgrasp
