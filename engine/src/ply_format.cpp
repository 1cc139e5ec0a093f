#include "ply_format.hpp"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>

#include "binary_bytes.hpp"
#include "io_common.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"

namespace partgrasp::detail::ply {
namespace {

struct TypeInfo {
  Type type;
  const char* name;      // the PLY 1.0 name, written by us
  const char* alt_name;  // the sized alias also accepted
  int size;
};

constexpr TypeInfo kTypes[] = {
    {Type::int8, "char", "int8", 1},        {Type::uint8, "uchar", "uint8", 1},
    {Type::int16, "short", "int16", 2},     {Type::uint16, "ushort", "uint16", 2},
    {Type::int32, "int", "int32", 4},       {Type::uint32, "uint", "uint32", 4},
    {Type::float32, "float", "float32", 4}, {Type::float64, "double", "float64", 8},
};

bool parse_type(std::string_view s, Type& t) {
  for (const auto& info : kTypes)
    if (s == info.name || s == info.alt_name) {
      t = info.type;
      return true;
    }
  return false;
}

// The range of an integral type, for checking text values.
void integral_range(Type t, std::int64_t& lo, std::int64_t& hi) {
  switch (t) {
    case Type::int8:
      lo = -128, hi = 127;
      return;
    case Type::uint8:
      lo = 0, hi = 255;
      return;
    case Type::int16:
      lo = -32768, hi = 32767;
      return;
    case Type::uint16:
      lo = 0, hi = 65535;
      return;
    case Type::int32:
      lo = std::numeric_limits<std::int32_t>::min(), hi = std::numeric_limits<std::int32_t>::max();
      return;
    default:
      lo = 0, hi = std::numeric_limits<std::uint32_t>::max();
      return;
  }
}

// Parses one text value of type t; false if the token is not one.
bool parse_value(std::string_view token, Type t, double& v) {
  if (t == Type::float32) {
    float f;
    if (!parse_number(token, f)) return false;
    v = f;
    return true;
  }
  if (t == Type::float64) return parse_number(token, v);
  std::int64_t x;
  if (!parse_number(token, x)) return false;
  std::int64_t lo, hi;
  integral_range(t, lo, hi);
  if (x < lo || x > hi) return false;
  v = static_cast<double>(x);
  return true;
}

double load_value(const char* p, Type t, bool swap) {
  switch (t) {
    case Type::int8:
      return static_cast<std::int8_t>(*p);
    case Type::uint8:
      return static_cast<std::uint8_t>(*p);
    case Type::int16:
      return load<std::int16_t>(p, swap);
    case Type::uint16:
      return load<std::uint16_t>(p, swap);
    case Type::int32:
      return load<std::int32_t>(p, swap);
    case Type::uint32:
      return load<std::uint32_t>(p, swap);
    case Type::float32:
      return load<float>(p, swap);
    case Type::float64:
      return load<double>(p, swap);
  }
  return 0;
}

std::string property_label(const Property& p) {
  return "property '" + p.name + "' (" + type_name(p.type) + ")";
}

}  // namespace

int type_size(Type t) {
  for (const auto& info : kTypes)
    if (info.type == t) return info.size;
  return 0;
}

bool is_integral(Type t) {
  return t != Type::float32 && t != Type::float64;
}

const char* type_name(Type t) {
  for (const auto& info : kTypes)
    if (info.type == t) return info.name;
  return "?";
}

const char* encoding_name(Encoding e) {
  switch (e) {
    case Encoding::ascii:
      return "ascii";
    case Encoding::binary_little_endian:
      return "binary_little_endian";
    case Encoding::binary_big_endian:
      return "binary_big_endian";
  }
  return "?";
}

int Element::find(std::string_view n) const {
  for (std::size_t i = 0; i < properties.size(); ++i)
    if (properties[i].name == n) return static_cast<int>(i);
  return -1;
}

int Header::find(std::string_view n) const {
  for (std::size_t i = 0; i < elements.size(); ++i)
    if (elements[i].name == n) return static_cast<int>(i);
  return -1;
}

// ---- header ----------------------------------------------------------------------------------

Header parse_header(std::string_view bytes, const std::string& file) {
  Header h;
  LineCursor cur(bytes, file);
  std::string_view line;
  if (!cur.next(line) || line != "ply")
    throw ParseError(file, 1, "expected 'ply' as the first line (not a PLY file)");
  bool have_format = false, ended = false;
  while (!ended && cur.next(line)) {
    Tokens tok(line);
    std::string_view key;
    if (!tok.next(key)) continue;  // a blank line
    if (key == "comment") {
      std::string_view text = line.substr(line.find("comment") + 7);
      if (!text.empty() && (text[0] == ' ' || text[0] == '\t')) text.remove_prefix(1);
      h.comments.emplace_back(text);
      h.comment_lines.push_back(cur.line_number());
      continue;
    }
    if (key == "obj_info") continue;
    std::string_view a, b, c, d;
    if (key == "format") {
      double version = 0;
      if (!tok.next(a) || !tok.next(b) || !tok.empty() || !parse_number(b, version) ||
          version != 1.0)
        cur.fail("expected 'format <ascii|binary_little_endian|binary_big_endian> 1.0'");
      if (a == "ascii")
        h.encoding = Encoding::ascii;
      else if (a == "binary_little_endian")
        h.encoding = Encoding::binary_little_endian;
      else if (a == "binary_big_endian")
        h.encoding = Encoding::binary_big_endian;
      else
        cur.fail("unknown PLY format " + quote_token(a) +
                 ", expected ascii, binary_little_endian or binary_big_endian");
      have_format = true;
    } else if (key == "element") {
      std::int64_t count = 0;
      if (!tok.next(a) || !tok.next(b) || !tok.empty())
        cur.fail("expected 'element <name> <count>'");
      if (!parse_number(b, count))
        cur.fail("element " + std::string(a) + ": count " + quote_token(b) + " is not an integer");
      if (count < 0)
        cur.fail("element " + std::string(a) + ": negative count " + std::to_string(count));
      if (h.find(a) >= 0) cur.fail("element " + std::string(a) + " is declared twice");
      h.elements.push_back({std::string(a), count, {}});
    } else if (key == "property") {
      if (h.elements.empty()) cur.fail("property before any element");
      Element& e = h.elements.back();
      Property p;
      if (!tok.next(a)) cur.fail("expected 'property <type> <name>'");
      if (a == "list") {
        if (!tok.next(b) || !tok.next(c) || !tok.next(d) || !tok.empty())
          cur.fail("expected 'property list <count type> <item type> <name>'");
        if (!parse_type(b, p.count_type) || !is_integral(p.count_type))
          cur.fail("list count type " + quote_token(b) + " is not an integer type");
        if (!parse_type(c, p.type)) cur.fail("unknown property type " + quote_token(c));
        p.is_list = true;
        p.name = d;
      } else {
        if (!tok.next(b) || !tok.empty()) cur.fail("expected 'property <type> <name>'");
        if (!parse_type(a, p.type)) cur.fail("unknown property type " + quote_token(a));
        p.name = b;
      }
      if (e.find(p.name) >= 0)
        cur.fail("element " + e.name + ": property " + p.name + " is declared twice");
      e.properties.push_back(std::move(p));
    } else if (key == "end_header") {
      ended = true;
    } else {
      cur.fail("unknown header keyword " + quote_token(key));
    }
  }
  if (!ended) throw ParseError(file, cur.line_number(), "the header has no end_header line");
  if (!have_format) throw ParseError(file, cur.line_number(), "the header has no format line");
  h.body_offset = cur.offset();
  h.body_first_line = cur.line_number() + 1;
  return h;
}

// ---- body ------------------------------------------------------------------------------------

void ElementData::fail(std::int64_t i, const std::string& what) const {
  const std::string where = element + " " + std::to_string(i) + ": ";
  if (!lines.empty()) throw ParseError(file, lines[static_cast<std::size_t>(i)], where + what);
  throw ParseError(file, 0, where + what);
}

BodyReader::BodyReader(std::string_view bytes, const Header& header, std::string file)
    : bytes_(bytes),
      header_(header),
      file_(std::move(file)),
      pos_(header.body_offset),
      line_(header.body_first_line - 1) {}

ElementData BodyReader::read(int element, std::span<const int> scalars, int list) {
  if (element != next_element_) throw Error("ply: elements must be read in file order");
  const Element& e = header_.elements[static_cast<std::size_t>(element)];
  ++next_element_;
  if (list >= 0 && !is_integral(e.properties[static_cast<std::size_t>(list)].type))
    throw ParseError(file_, 0,
                     "element " + e.name + ": list " + e.properties[list].name + " holds " +
                         type_name(e.properties[list].type) + " values, expected an integer type");
  return header_.encoding == Encoding::ascii ? read_ascii(e, scalars, list)
                                             : read_binary(e, scalars, list);
}

void BodyReader::skip(int element) {
  read(element, {}, -1);
}

namespace {

// Sizes d's columns (and list offsets) for n records and returns, per property of e, the column
// it is read into (-1: skipped). Shared by the ascii and binary readers.
std::vector<int> prepare_columns(const Element& e, std::span<const int> scalars, int list,
                                 std::size_t n, ElementData& d) {
  std::vector<int> slot(e.properties.size(), -1);
  d.columns.resize(scalars.size());
  for (std::size_t k = 0; k < scalars.size(); ++k)
    if (scalars[k] >= 0) {
      slot[static_cast<std::size_t>(scalars[k])] = static_cast<int>(k);
      d.columns[k].resize(n);
    }
  if (list >= 0) {
    d.list_offsets.reserve(n + 1);
    d.list_offsets.push_back(0);
  }
  return slot;
}

}  // namespace

ElementData BodyReader::read_ascii(const Element& e, std::span<const int> scalars, int list) {
  ElementData d;
  d.element = e.name;
  d.count = e.count;
  d.file = file_;
  // Every value takes at least one character and a separator: a count beyond that is a lie,
  // refused before anything is allocated for it.
  const std::size_t remaining = bytes_.size() - pos_;
  const std::uint64_t min_bytes = 2 * std::max<std::size_t>(e.properties.size(), 1);
  if (static_cast<std::uint64_t>(e.count) > (remaining + 1) / min_bytes)
    throw ParseError(file_, line_ + 1,
                     "element " + e.name + " declares " + std::to_string(e.count) +
                         " records, more than the " + std::to_string(remaining) +
                         " bytes left can hold (truncated file or wrong count)");
  const std::size_t n = static_cast<std::size_t>(e.count);
  const std::vector<int> slot = prepare_columns(e, scalars, list, n, d);
  d.lines.resize(n);

  LineCursor cur(bytes_.substr(pos_), file_, line_ + 1);
  std::string_view line, token;
  for (std::size_t i = 0; i < n; ++i) {
    if (!cur.next_content(line, 0))
      throw ParseError(file_, cur.line_number(),
                       "the file ends after " + std::to_string(i) + " of " + std::to_string(n) +
                           " " + e.name + " records (truncated file?)");
    d.lines[i] = cur.line_number();
    Tokens tok(line);
    for (std::size_t p = 0; p < e.properties.size(); ++p) {
      const Property& prop = e.properties[p];
      if (!tok.next(token))
        d.fail(static_cast<std::int64_t>(i),
               "the line ends before " + property_label(prop) + " (too few values)");
      double v;
      if (!prop.is_list) {
        if (!parse_value(token, prop.type, v))
          d.fail(static_cast<std::int64_t>(i),
                 property_label(prop) + ": " + quote_token(token) + " is not a valid value");
        if (slot[p] >= 0) d.columns[static_cast<std::size_t>(slot[p])][i] = v;
        continue;
      }
      if (!parse_value(token, prop.count_type, v))
        d.fail(static_cast<std::int64_t>(i),
               "list '" + prop.name + "': count " + quote_token(token) + " is not a valid count");
      const auto items = static_cast<std::int64_t>(v);
      for (std::int64_t k = 0; k < items; ++k) {
        if (!tok.next(token))
          d.fail(static_cast<std::int64_t>(i),
                 "list '" + prop.name + "' declares " + std::to_string(items) +
                     " items but the line holds only " + std::to_string(k));
        if (!parse_value(token, prop.type, v))
          d.fail(static_cast<std::int64_t>(i), "list '" + prop.name + "' item " +
                                                   std::to_string(k) + ": " + quote_token(token) +
                                                   " is not a valid " + type_name(prop.type));
        if (static_cast<int>(p) == list) d.list_values.push_back(static_cast<std::int64_t>(v));
      }
      if (static_cast<int>(p) == list) d.list_offsets.push_back(d.list_values.size());
    }
    if (tok.next(token))
      d.fail(static_cast<std::int64_t>(i), "unexpected " + quote_token(token) +
                                               " after the record's " +
                                               std::to_string(e.properties.size()) + " properties");
  }
  pos_ += cur.offset();
  line_ = cur.line_number();
  return d;
}

ElementData BodyReader::read_binary(const Element& e, std::span<const int> scalars, int list) {
  ElementData d;
  d.element = e.name;
  d.count = e.count;
  d.file = file_;
  const bool swap = (header_.encoding == Encoding::binary_big_endian) !=
                    (std::endian::native == std::endian::big);
  bool has_lists = false;
  std::uint64_t min_bytes = 0;
  for (const Property& p : e.properties) {
    has_lists |= p.is_list;
    min_bytes += static_cast<std::uint64_t>(type_size(p.is_list ? p.count_type : p.type));
  }
  const std::size_t remaining = bytes_.size() - pos_;
  if (min_bytes > 0 && static_cast<std::uint64_t>(e.count) > remaining / min_bytes) {
    if (has_lists)
      throw ParseError(file_, 0,
                       "element " + e.name + " declares " + std::to_string(e.count) +
                           " records, more than the " + std::to_string(remaining) +
                           " bytes left can hold (truncated file or wrong count)");
    throw ParseError(file_, 0,
                     "the file ends in " + e.name + " " + std::to_string(remaining / min_bytes) +
                         " of " + std::to_string(e.count) + " (truncated file?)");
  }
  const std::size_t n = static_cast<std::size_t>(e.count);
  const std::vector<int> slot = prepare_columns(e, scalars, list, n, d);

  const char* const end = bytes_.data() + bytes_.size();
  const char* p = bytes_.data() + pos_;
  if (!has_lists) {
    // Fixed-size records: the bounds were checked above for the whole element.
    std::vector<std::size_t> offset(e.properties.size());
    std::size_t record = 0;
    for (std::size_t k = 0; k < e.properties.size(); ++k) {
      offset[k] = record;
      record += static_cast<std::size_t>(type_size(e.properties[k].type));
    }
    for (std::size_t k = 0; k < e.properties.size(); ++k) {
      if (slot[k] < 0) continue;
      double* column = d.columns[static_cast<std::size_t>(slot[k])].data();
      const Type t = e.properties[k].type;
      const char* q = p + offset[k];
      for (std::size_t i = 0; i < n; ++i, q += record) column[i] = load_value(q, t, swap);
    }
    pos_ += n * record;
    return d;
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = 0; k < e.properties.size(); ++k) {
      const Property& prop = e.properties[k];
      if (!prop.is_list) {
        const int size = type_size(prop.type);
        if (end - p < size)
          d.fail(static_cast<std::int64_t>(i), "the file ends inside the record (truncated)");
        if (slot[k] >= 0)
          d.columns[static_cast<std::size_t>(slot[k])][i] = load_value(p, prop.type, swap);
        p += size;
        continue;
      }
      const int count_size = type_size(prop.count_type);
      if (end - p < count_size)
        d.fail(static_cast<std::int64_t>(i), "the file ends inside the record (truncated)");
      const double items_v = load_value(p, prop.count_type, swap);
      p += count_size;
      if (items_v < 0)
        d.fail(static_cast<std::int64_t>(i),
               "list '" + prop.name + "' has negative count " +
                   std::to_string(static_cast<std::int64_t>(items_v)));
      const auto items = static_cast<std::uint64_t>(items_v);
      const int size = type_size(prop.type);
      if (items > static_cast<std::uint64_t>(end - p) / static_cast<std::uint64_t>(size))
        d.fail(static_cast<std::int64_t>(i),
               "list '" + prop.name + "' declares " + std::to_string(items) +
                   " items, more than the file holds (truncated file or bad count)");
      if (static_cast<int>(k) == list) {
        for (std::uint64_t m = 0; m < items; ++m)
          d.list_values.push_back(
              static_cast<std::int64_t>(load_value(p + m * size, prop.type, swap)));
        d.list_offsets.push_back(d.list_values.size());
      }
      p += items * static_cast<std::uint64_t>(size);
    }
  }
  pos_ = static_cast<std::size_t>(p - bytes_.data());
  return d;
}

void BodyReader::finish() {
  if (next_element_ != static_cast<int>(header_.elements.size()))
    throw Error("ply: finish() before every element was read");
  if (header_.encoding == Encoding::ascii) {
    LineCursor cur(bytes_.substr(pos_), file_, line_ + 1);
    std::string_view line;
    if (cur.next_content(line, 0))
      cur.fail("unexpected content after the last element: " + quote_token(Tokens(line).rest()));
    return;
  }
  if (pos_ != bytes_.size())
    throw ParseError(file_, 0,
                     std::to_string(bytes_.size() - pos_) +
                         " unexpected bytes after the last element at byte offset " +
                         std::to_string(pos_) + " (wrong counts or trailing garbage)");
}

// ---- writer ----------------------------------------------------------------------------------

void Writer::header(std::span<const std::string> comments, std::span<const Element> elements) {
  out_ += "ply\nformat ";
  out_ += encoding_name(encoding_);
  out_ += " 1.0\n";
  for (const std::string& c : comments) out_ += "comment " + c + "\n";
  for (const Element& e : elements) {
    out_ += "element " + e.name + " " + std::to_string(e.count) + "\n";
    for (const Property& p : e.properties) {
      out_ += "property ";
      if (p.is_list) {
        out_ += "list ";
        out_ += type_name(p.count_type);
        out_ += ' ';
      }
      out_ += type_name(p.type);
      out_ += ' ' + p.name + '\n';
    }
  }
  out_ += "end_header\n";
}

void Writer::value(Type t, double v) {
  if (encoding_ == Encoding::ascii) {
    char buf[32];
    std::to_chars_result r;
    if (t == Type::float32)
      r = std::to_chars(buf, buf + sizeof buf, static_cast<float>(v));
    else if (t == Type::float64)
      r = std::to_chars(buf, buf + sizeof buf, v);
    else
      r = std::to_chars(buf, buf + sizeof buf, static_cast<std::int64_t>(v));
    out_.append(buf, r.ptr);
    out_ += ' ';
    return;
  }
  const bool swap =
      (encoding_ == Encoding::binary_big_endian) != (std::endian::native == std::endian::big);
  switch (t) {
    case Type::int8:
      out_ += static_cast<char>(static_cast<std::int8_t>(v));
      return;
    case Type::uint8:
      out_ += static_cast<char>(static_cast<std::uint8_t>(v));
      return;
    case Type::int16:
      store(out_, static_cast<std::int16_t>(v), swap);
      return;
    case Type::uint16:
      store(out_, static_cast<std::uint16_t>(v), swap);
      return;
    case Type::int32:
      store(out_, static_cast<std::int32_t>(v), swap);
      return;
    case Type::uint32:
      store(out_, static_cast<std::uint32_t>(v), swap);
      return;
    case Type::float32:
      store(out_, static_cast<float>(v), swap);
      return;
    case Type::float64:
      store(out_, v, swap);
      return;
  }
}

void Writer::end_record() {
  if (encoding_ != Encoding::ascii) return;
  if (!out_.empty() && out_.back() == ' ')
    out_.back() = '\n';
  else
    out_ += '\n';
}

void decode_colors(const ElementData& d, const Element& element, const int property_index[3],
                   int first_column,
                   const std::function<void(std::size_t, const std::string&)>& fail,
                   std::vector<std::uint8_t>& rgb) {
  const auto n = static_cast<std::size_t>(d.count);
  rgb.resize(3 * n);
  for (int k = 0; k < 3; ++k) {
    const bool integral =
        is_integral(element.properties[static_cast<std::size_t>(property_index[k])].type);
    const std::vector<double>& column = d.columns[static_cast<std::size_t>(first_column + k)];
    for (std::size_t i = 0; i < n; ++i) {
      double c = column[i];
      if (!integral) c = std::round(c * 255.0);
      if (!(c >= 0 && c <= 255))
        fail(i, "colour channel " + describe_float(column[i]) +
                    (integral ? ", expected 0..255" : ", expected 0..1"));
      rgb[3 * i + k] = static_cast<std::uint8_t>(c);
    }
  }
}

}  // namespace partgrasp::detail::ply
