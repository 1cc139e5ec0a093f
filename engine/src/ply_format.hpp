// PLY header, body and writer shared by the mesh and cloud readers (private to the engine).
//
// A PLY file is a text header ("ply", "format <encoding> 1.0", "element <name> <count>",
// "property <type> <name>", "property list <count type> <item type> <name>", "comment ...",
// "end_header") and a body of the elements' records in header order, as text (one record per
// line) or as packed little- or big-endian binary.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace partgrasp::detail::ply {

enum class Type : std::uint8_t { int8, uint8, int16, uint16, int32, uint32, float32, float64 };
enum class Encoding : std::uint8_t { ascii, binary_little_endian, binary_big_endian };

int type_size(Type t);
bool is_integral(Type t);
const char* type_name(Type t);
const char* encoding_name(Encoding e);

struct Property {
  std::string name;
  Type type = Type::float32;  // the value type; for a list the type of each item
  bool is_list = false;
  Type count_type = Type::uint8;  // lists only
};

struct Element {
  std::string name;
  std::int64_t count = 0;
  std::vector<Property> properties;
  // Index of the property called `name`, or -1.
  int find(std::string_view name) const;
};

struct Header {
  Encoding encoding = Encoding::ascii;
  std::vector<Element> elements;
  std::vector<std::string> comments;        // the text after "comment "
  std::vector<std::int64_t> comment_lines;  // the header line of each comment
  std::size_t body_offset = 0;              // first byte after "end_header\n"
  std::int64_t body_first_line = 0;         // the body's first line number (ascii)
  // Index of the element called `name`, or -1.
  int find(std::string_view name) const;
};

// Parses and checks the header. Throws ParseError naming the line.
Header parse_header(std::string_view bytes, const std::string& file);

// The requested properties of one element, read in full. Values are widened to double, which
// holds every PLY type exactly (float64 as is).
struct ElementData {
  std::string element;  // its name, for messages
  std::int64_t count = 0;
  std::vector<std::vector<double>> columns;  // one per requested scalar (empty if not present)
  std::vector<std::uint64_t> list_offsets;   // count + 1 when a list was requested
  std::vector<std::int64_t> list_values;     // all list items, integral lists only
  std::vector<std::int64_t> lines;           // ascii: the line of each record
  std::string file;
  // Throws ParseError locating record i: "line N: vertex 3: what" (ascii) or
  // "vertex 3: what" (binary).
  [[noreturn]] void fail(std::int64_t i, const std::string& what) const;
};

// Reads the body element by element, in header order.
class BodyReader {
 public:
  BodyReader(std::string_view bytes, const Header& header, std::string file);
  // Reads the element with index `element` (which must be the next one in the file).
  // `scalars` are property indices of scalar properties (-1: not present, column stays empty);
  // `list` is the index of an integral list property to keep, or -1.
  ElementData read(int element, std::span<const int> scalars, int list);
  // Skips the next element.
  void skip(int element);
  // Checks that nothing but blanks follows the last element.
  void finish();

 private:
  ElementData read_ascii(const Element& e, std::span<const int> scalars, int list);
  ElementData read_binary(const Element& e, std::span<const int> scalars, int list);

  std::string_view bytes_;
  const Header& header_;
  std::string file_;
  std::size_t pos_;    // binary: next byte
  std::int64_t line_;  // ascii: last line read
  int next_element_ = 0;
};

// Builds a PLY file in memory.
class Writer {
 public:
  explicit Writer(Encoding encoding) : encoding_(encoding) {}
  void header(std::span<const std::string> comments, std::span<const Element> elements);
  void value(Type t, double v);  // v must be representable in t
  void end_record();
  std::string& bytes() { return out_; }

 private:
  Encoding encoding_;
  std::string out_;
};

// Vertex colours from the three colour columns d.columns[first_column + k] (k = r, g, b; the
// properties `property_index[k]` of `element`): integral channels as 0..255, float channels
// as 0..1 scaled to 0..255. Writes 3 bytes per record into `rgb`; a channel out of range calls
// fail(record, what), which must throw.
void decode_colors(const ElementData& d, const Element& element, const int property_index[3],
                   int first_column,
                   const std::function<void(std::size_t, const std::string&)>& fail,
                   std::vector<std::uint8_t>& rgb);

}  // namespace partgrasp::detail::ply
