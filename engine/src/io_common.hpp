// Small pieces shared by the file readers and writers (private to the engine).
#pragma once

#include <charconv>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <string_view>

#include "partgrasp/engine/surfel_cloud.hpp"

namespace partgrasp::detail {

// The comment that stores one label_set entry in PLY and PCD headers:
// "partgrasp label <index> <r> <g> <b> <name>" (the name is the rest of the line).
std::string label_comment(int index, const LabelSet::Entry& entry);

// When `text` (a comment without its marker) is a label comment, appends its entry to `labels`
// and returns true. Throws ParseError(file, line) when it is malformed or its index is not the
// next one. Other comments return false.
bool parse_label_comment(std::string_view text, LabelSet& labels, const std::string& file,
                         std::int64_t line);

// Writes `bytes` to `path` atomically, gzip-compressed first when the name ends in ".gz".
void write_output(const std::filesystem::path& path, const std::string& bytes, int gzip_level);

// Appends the shortest text that reads back to the same value.
inline void append_number(std::string& out, float v) {
  char buf[32];
  out.append(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
}
inline void append_number(std::string& out, std::int64_t v) {
  char buf[24];
  out.append(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
}

// A double as float, with values beyond the float range (where the conversion is undefined)
// turned into infinities of their sign so that finiteness checks catch them.
inline float to_float(double v) {
  constexpr double kMax = 3.4028234663852886e38;  // FLT_MAX
  if (v > kMax) return std::numeric_limits<float>::infinity();
  if (v < -kMax) return -std::numeric_limits<float>::infinity();
  return static_cast<float>(v);  // NaN stays NaN
}

// "nan", "inf", "-inf" for messages naming a non-finite value.
std::string describe_float(double v);

}  // namespace partgrasp::detail
