#include "io_common.hpp"

#include <cmath>
#include <sstream>

#include "partgrasp/engine/atomic_file.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"

namespace partgrasp::detail {

namespace {
constexpr std::string_view kLabelKey = "partgrasp label";
}  // namespace

std::string label_comment(int index, const LabelSet::Entry& entry) {
  std::string s(kLabelKey);
  s += ' ' + std::to_string(index);
  for (int k = 0; k < 3; ++k) s += ' ' + std::to_string(int(entry.rgb[k]));
  // A name cannot hold a line end inside a one-line comment.
  std::string name = entry.name;
  for (char& c : name)
    if (c == '\n' || c == '\r') c = ' ';
  return s + ' ' + name;
}

bool parse_label_comment(std::string_view text, LabelSet& labels, const std::string& file,
                         std::int64_t line) {
  Tokens tok(text);
  std::string_view a, b;
  if (!tok.next(a) || a != "partgrasp" || !tok.next(b) || b != "label") return false;
  std::string_view t[4];
  int values[4];
  for (int k = 0; k < 4; ++k)
    if (!tok.next(t[k]) || !parse_number(t[k], values[k]) || values[k] < 0 ||
        (k > 0 && values[k] > 255))
      throw ParseError(file, line,
                       "malformed label comment " + quote_token(text) +
                           ", expected 'partgrasp label <index> <r> <g> <b> <name>'");
  if (values[0] != labels.size())
    throw ParseError(file, line,
                     "label comment for index " + std::to_string(values[0]) + ", expected index " +
                         std::to_string(labels.size()) + " (labels must be listed in order)");
  labels.add(std::string(tok.rest()), static_cast<std::uint8_t>(values[1]),
             static_cast<std::uint8_t>(values[2]), static_cast<std::uint8_t>(values[3]));
  return true;
}

void write_output(const std::filesystem::path& path, const std::string& bytes, int gzip_level) {
  if (has_gzip_extension(path)) {
    const std::string gz = gzip_bytes(bytes, gzip_level);
    write_file_atomically(path, gz);
  } else {
    write_file_atomically(path, bytes);
  }
}

std::string describe_float(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace partgrasp::detail
