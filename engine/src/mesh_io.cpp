#include "partgrasp/engine/mesh_io.hpp"

#include <array>
#include <cmath>
#include <limits>

#include "io_common.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"
#include "ply_format.hpp"

namespace partgrasp {
namespace {

using detail::append_number;
using detail::describe_float;
namespace ply = detail::ply;

constexpr const char* kAxis[3] = {"x", "y", "z"};
constexpr std::int64_t kMaxIndex = std::numeric_limits<std::int32_t>::max();

// Appends the fan (i0, ik, ik+1) of a convex polygon as triangles.
void add_fan(TriMesh& mesh, const std::vector<std::int32_t>& polygon, bool labelled,
             std::int32_t label) {
  for (std::size_t k = 1; k + 1 < polygon.size(); ++k) {
    mesh.faces.push_back({polygon[0], polygon[k], polygon[k + 1]});
    if (labelled) mesh.face_labels.push_back(label);
  }
}

// A colour channel as text: an integer 0..255, or a real 0..1 scaled to 0..255.
bool parse_channel(std::string_view token, std::uint8_t& c) {
  std::int64_t i;
  if (parse_number(token, i)) {
    if (i < 0 || i > 255) return false;
    c = static_cast<std::uint8_t>(i);
    return true;
  }
  float f;
  if (!parse_number(token, f) || !(f >= 0.f && f <= 1.f)) return false;
  c = static_cast<std::uint8_t>(std::lround(f * 255.f));
  return true;
}

// Reads a coordinate token; fails naming the vertex and the axis.
float read_coordinate(const LineCursor& cur, Tokens& tok, std::int64_t vertex, int axis) {
  std::string_view t;
  if (!tok.next(t))
    cur.fail("vertex " + std::to_string(vertex) + ": expected 3 coordinates, found " +
             std::to_string(axis));
  float v;
  if (!parse_number(t, v))
    cur.fail("vertex " + std::to_string(vertex) + ": " + kAxis[axis] + " is " + quote_token(t) +
             ", expected a number");
  if (!std::isfinite(v))
    cur.fail("vertex " + std::to_string(vertex) + ": " + kAxis[axis] + " is " + describe_float(v) +
             ", expected a finite number");
  return v;
}

// ---- OFF -------------------------------------------------------------------------------------

TriMesh parse_off(std::string_view bytes, const std::string& name) {
  TriMesh mesh;
  LineCursor cur(bytes, name);
  std::string_view line, t;
  if (!cur.next_content(line)) throw ParseError(name, 1, "empty file, expected an OFF header");
  Tokens header(line);
  header.next(t);
  bool has_normals = false, has_colors = false;
  if (t == "OFF") {
  } else if (t == "COFF") {
    has_colors = true;
  } else if (t == "NOFF") {
    has_normals = true;
  } else if (t == "CNOFF") {
    has_colors = has_normals = true;
  } else if (t.size() > 3 && t.substr(t.size() - 3) == "OFF") {
    cur.fail("unsupported OFF variant " + quote_token(t) +
             ", expected OFF, COFF, NOFF or CNOFF (no texture, 4-D or n-D vertices)");
  } else {
    cur.fail("expected the OFF header keyword, found " + quote_token(t));
  }

  // The counts "V F [E]" follow the keyword on its line or on the next content line.
  std::int64_t counts[3] = {0, 0, 0};
  int have = 0;
  auto take_counts = [&](Tokens& tok) {
    while (tok.next(t)) {
      if (have == 3) cur.fail("unexpected " + quote_token(t) + " after the counts 'V F E'");
      if (!parse_number(t, counts[have]))
        cur.fail("count " + quote_token(t) + " is not an integer, expected 'V F E'");
      ++have;
    }
  };
  take_counts(header);
  if (have == 0) {
    if (!cur.next_content(line)) cur.fail("the file ends before the counts line 'V F E'");
    Tokens tok(line);
    take_counts(tok);
  }
  if (have < 2) cur.fail("expected the counts 'V F [E]', found " + std::to_string(have) + " value");
  const std::int64_t V = counts[0], F = counts[1];
  if (V < 0 || F < 0)
    cur.fail("negative count (" + std::to_string(V) + " vertices, " + std::to_string(F) +
             " faces)");
  // The shortest vertex line is "0 0 0\n" and the shortest face line "3 0 0 0\n": counts beyond
  // what the rest of the file can hold are refused before anything is allocated.
  const std::uint64_t left = bytes.size() - cur.offset() + 1;
  if (V > kMaxIndex || static_cast<std::uint64_t>(V) > left / 6 ||
      static_cast<std::uint64_t>(F) > left / 8 || static_cast<std::uint64_t>(6 * V + 8 * F) > left)
    cur.fail("the counts (" + std::to_string(V) + " vertices, " + std::to_string(F) +
             " faces) are more than the " + std::to_string(left - 1) +
             " bytes left can hold (wrong counts or truncated file)");

  mesh.vertices.reserve(static_cast<std::size_t>(V));
  if (has_colors) mesh.vertex_colors.reserve(static_cast<std::size_t>(3 * V));
  for (std::int64_t i = 0; i < V; ++i) {
    if (!cur.next_content(line))
      cur.fail("the file ends after " + std::to_string(i) + " of " + std::to_string(V) +
               " vertices (truncated file?)");
    Tokens tok(line);
    Eigen::Vector3f p;
    for (int a = 0; a < 3; ++a) p[a] = read_coordinate(cur, tok, i, a);
    mesh.vertices.push_back(p);
    if (has_normals)
      for (int a = 0; a < 3; ++a) {
        float v;
        if (!tok.next(t) || !parse_number(t, v))
          cur.fail("vertex " + std::to_string(i) + ": expected 3 normal components (NOFF)");
      }
    if (has_colors) {
      int channels = 0;
      while (channels < 4 && tok.next(t)) {
        std::uint8_t c;
        if (!parse_channel(t, c))
          cur.fail("vertex " + std::to_string(i) + ": colour value " + quote_token(t) +
                   ", expected an integer 0..255 or a real 0..1");
        if (channels < 3) mesh.vertex_colors.push_back(c);
        ++channels;
      }
      if (channels < 3)
        cur.fail("vertex " + std::to_string(i) + ": expected a colour 'r g b [a]' (COFF)");
    }
    if (tok.next(t))
      cur.fail("vertex " + std::to_string(i) + ": unexpected " + quote_token(t) +
               " after the vertex values");
  }

  mesh.faces.reserve(static_cast<std::size_t>(F));
  std::vector<std::int32_t> polygon;
  for (std::int64_t f = 0; f < F; ++f) {
    if (!cur.next_content(line))
      cur.fail("the file ends after " + std::to_string(f) + " of " + std::to_string(F) +
               " faces (truncated file?)");
    Tokens tok(line);
    std::int64_t n = 0;
    tok.next(t);
    if (!parse_number(t, n))
      cur.fail("face " + std::to_string(f) + ": vertex count " + quote_token(t) +
               " is not an integer");
    if (n < 3)
      cur.fail("face " + std::to_string(f) + ": " + std::to_string(n) +
               " vertices, expected at least 3");
    polygon.clear();
    for (std::int64_t k = 0; k < n; ++k) {
      std::int64_t idx;
      if (!tok.next(t))
        cur.fail("face " + std::to_string(f) + ": expected " + std::to_string(n) +
                 " vertex indices, found " + std::to_string(k));
      if (!parse_number(t, idx))
        cur.fail("face " + std::to_string(f) + ": vertex index " + quote_token(t) +
                 " is not an integer");
      if (idx < 0 || idx >= V)
        cur.fail("face " + std::to_string(f) + ": vertex index " + std::to_string(idx) +
                 " out of range [0, " + std::to_string(V) + ")");
      polygon.push_back(static_cast<std::int32_t>(idx));
    }
    // OFF allows a face colour after the indices: an index into a colour map or r g b [a].
    int extra = 0;
    while (tok.next(t)) {
      double v;
      if (!parse_number(t, v) || ++extra > 4)
        cur.fail("face " + std::to_string(f) + ": unexpected " + quote_token(t) +
                 " after the vertex indices");
    }
    if (extra == 2)
      cur.fail("face " + std::to_string(f) + ": 2 values after the indices, expected a colour");
    add_fan(mesh, polygon, false, -1);
  }
  if (cur.next_content(line))
    cur.fail("unexpected content after the last face: " + quote_token(Tokens(line).rest()));
  return mesh;
}

// ---- OBJ -------------------------------------------------------------------------------------

// The vertex index of an OBJ face reference "i", "i/t", "i//n" or "i/t/n"; false on bad syntax.
bool parse_obj_reference(std::string_view ref, std::int64_t& index) {
  const std::size_t slash = ref.find('/');
  if (!parse_number(ref.substr(0, slash), index)) return false;
  if (slash == std::string_view::npos) return true;
  std::string_view rest = ref.substr(slash + 1);
  const std::size_t slash2 = rest.find('/');
  std::int64_t other;
  const std::string_view tex = rest.substr(0, slash2);
  if (!tex.empty() && !parse_number(tex, other)) return false;
  if (slash2 == std::string_view::npos) return !tex.empty();
  const std::string_view nrm = rest.substr(slash2 + 1);
  return !nrm.empty() && parse_number(nrm, other);
}

TriMesh parse_obj(std::string_view bytes, const std::string& name) {
  TriMesh mesh;
  LineCursor cur(bytes, name);
  std::string_view line, key, t;
  std::vector<std::int32_t> polygon;
  std::int64_t face_statements = 0;
  while (cur.next_content(line)) {
    Tokens tok(line);
    tok.next(key);
    if (key == "v") {
      const auto i = static_cast<std::int64_t>(mesh.vertices.size());
      if (i >= kMaxIndex) cur.fail("more vertices than 32-bit indices can address");
      Eigen::Vector3f p;
      for (int a = 0; a < 3; ++a) p[a] = read_coordinate(cur, tok, i, a);
      mesh.vertices.push_back(p);
      float extra[4];
      int n_extra = 0;
      while (tok.next(t)) {
        if (n_extra == 4 || !parse_number(t, extra[n_extra]))
          cur.fail("vertex " + std::to_string(i) + ": unexpected " + quote_token(t) +
                   ", expected 'v x y z [w]' or 'v x y z r g b'");
        ++n_extra;
      }
      if (n_extra == 2 || n_extra == 4)
        cur.fail("vertex " + std::to_string(i) + ": " + std::to_string(3 + n_extra) +
                 " values, expected 'v x y z [w]' or 'v x y z r g b'");
      const bool coloured = n_extra == 3;
      // Colours must be on every vertex or on none.
      const bool mixed = coloured ? mesh.vertex_colors.size() != 3 * static_cast<std::size_t>(i)
                                  : !mesh.vertex_colors.empty();
      if (mixed)
        cur.fail("vertex " + std::to_string(i) + (coloured ? " has" : " has no") +
                 " colour, unlike the vertices before it");
      if (coloured)
        for (int k = 0; k < 3; ++k) {
          if (!(extra[k] >= 0.f && extra[k] <= 1.f))
            cur.fail("vertex " + std::to_string(i) + ": colour " + describe_float(extra[k]) +
                     ", expected a value in [0, 1]");
          mesh.vertex_colors.push_back(static_cast<std::uint8_t>(std::lround(extra[k] * 255.f)));
        }
    } else if (key == "f") {
      const auto vcount = static_cast<std::int64_t>(mesh.vertices.size());
      polygon.clear();
      while (tok.next(t)) {
        std::int64_t idx;
        if (!parse_obj_reference(t, idx))
          cur.fail("face " + std::to_string(face_statements) + ": bad vertex reference " +
                   quote_token(t) + ", expected i, i/t, i//n or i/t/n");
        // 1-based, or negative counting back from the last vertex read so far.
        const std::int64_t zero_based = idx > 0 ? idx - 1 : vcount + idx;
        if (idx == 0 || zero_based < 0 || zero_based >= vcount)
          cur.fail("face " + std::to_string(face_statements) + ": vertex index " +
                   std::to_string(idx) + " out of range (" + std::to_string(vcount) +
                   " vertices so far; indices are 1-based or negative)");
        polygon.push_back(static_cast<std::int32_t>(zero_based));
      }
      if (polygon.size() < 3)
        cur.fail("face " + std::to_string(face_statements) + ": " + std::to_string(polygon.size()) +
                 " vertices, expected at least 3");
      add_fan(mesh, polygon, false, -1);
      ++face_statements;
    } else if (key == "vt" || key == "vn" || key == "vp" || key == "g" || key == "o" ||
               key == "s" || key == "usemtl" || key == "mtllib" || key == "l" || key == "p") {
      // Texture, normals, grouping, materials, lines and points: not part of a TriMesh.
    } else {
      cur.fail("unknown OBJ statement " + quote_token(key));
    }
  }
  return mesh;
}

// ---- PLY -------------------------------------------------------------------------------------

int find_scalar(const ply::Element& e, std::string_view prop, const std::string& name) {
  const int i = e.find(prop);
  if (i >= 0 && e.properties[static_cast<std::size_t>(i)].is_list)
    throw ParseError(
        name, 0,
        "element " + e.name + ": property " + std::string(prop) + " is a list, expected a scalar");
  return i;
}

TriMesh parse_ply_mesh(std::string_view bytes, const std::string& name) {
  TriMesh mesh;
  const ply::Header h = ply::parse_header(bytes, name);
  for (std::size_t i = 0; i < h.comments.size(); ++i)
    detail::parse_label_comment(h.comments[i], mesh.label_set, name, h.comment_lines[i]);
  const int vi = h.find("vertex");
  if (vi < 0) throw ParseError(name, 0, "the PLY header has no 'element vertex'");
  const int fi = h.find("face");
  const ply::Element& ve = h.elements[static_cast<std::size_t>(vi)];
  if (ve.count > kMaxIndex)
    throw ParseError(name, 0,
                     "element vertex: " + std::to_string(ve.count) +
                         " vertices, more than 32-bit indices can address");
  const int vprops[7] = {find_scalar(ve, "x", name),     find_scalar(ve, "y", name),
                         find_scalar(ve, "z", name),     find_scalar(ve, "red", name),
                         find_scalar(ve, "green", name), find_scalar(ve, "blue", name),
                         find_scalar(ve, "label", name)};
  for (int a = 0; a < 3; ++a)
    if (vprops[a] < 0)
      throw ParseError(name, 0, std::string("element vertex has no property ") + kAxis[a]);
  const int n_rgb = (vprops[3] >= 0) + (vprops[4] >= 0) + (vprops[5] >= 0);
  if (n_rgb != 0 && n_rgb != 3)
    throw ParseError(name, 0, "element vertex has only some of red, green, blue");

  int fprops[1] = {-1};
  int flist = -1;
  if (fi >= 0) {
    const ply::Element& fe = h.elements[static_cast<std::size_t>(fi)];
    flist = fe.find("vertex_indices");
    if (flist < 0) flist = fe.find("vertex_index");
    if (flist < 0 && fe.count > 0)
      throw ParseError(name, 0, "element face has no list vertex_indices (or vertex_index)");
    if (flist >= 0 && !fe.properties[static_cast<std::size_t>(flist)].is_list)
      throw ParseError(name, 0, "element face: vertex_indices is not a list");
    fprops[0] = find_scalar(fe, "label", name);
  }

  const std::int64_t V = ve.count;
  const int n_labels = mesh.label_set.size();
  auto read_label = [&](const ply::ElementData& d, double v, std::int64_t i) {
    if (v != std::floor(v) || v < -1 || v > kMaxIndex)
      d.fail(i, "label " + describe_float(v) + ", expected an integer >= -1");
    if (n_labels > 0 && v >= n_labels)
      d.fail(i, "label " + std::to_string(static_cast<std::int64_t>(v)) +
                    " out of range, the file names " + std::to_string(n_labels) + " labels");
    return static_cast<std::int32_t>(v);
  };

  ply::BodyReader body(bytes, h, name);
  for (int e = 0; e < static_cast<int>(h.elements.size()); ++e) {
    if (e == vi) {
      const ply::ElementData d = body.read(e, vprops, -1);
      const auto n = static_cast<std::size_t>(d.count);
      mesh.vertices.resize(n);
      for (std::size_t i = 0; i < n; ++i)
        for (int a = 0; a < 3; ++a) {
          const float v = detail::to_float(d.columns[a][i]);
          if (!std::isfinite(v))
            d.fail(static_cast<std::int64_t>(i), std::string(kAxis[a]) + " is " +
                                                     describe_float(d.columns[a][i]) +
                                                     ", expected a finite number");
          mesh.vertices[i][a] = v;
        }
      if (n_rgb == 3)
        ply::decode_colors(
            d, ve, &vprops[3], 3,
            [&](std::size_t i, const std::string& what) {
              d.fail(static_cast<std::int64_t>(i), what);
            },
            mesh.vertex_colors);
      if (vprops[6] >= 0) {
        mesh.vertex_labels.resize(n);
        for (std::size_t i = 0; i < n; ++i)
          mesh.vertex_labels[i] = read_label(d, d.columns[6][i], static_cast<std::int64_t>(i));
      }
    } else if (e == fi) {
      const ply::ElementData d = body.read(e, fprops, flist);
      const bool labelled = fprops[0] >= 0;
      mesh.faces.reserve(static_cast<std::size_t>(d.count));
      std::vector<std::int32_t> polygon;
      for (std::int64_t i = 0; i < d.count; ++i) {
        const std::uint64_t b = d.list_offsets[static_cast<std::size_t>(i)];
        const std::uint64_t end = d.list_offsets[static_cast<std::size_t>(i) + 1];
        if (end - b < 3)
          d.fail(i, std::to_string(end - b) + " vertex indices, expected at least 3");
        polygon.clear();
        for (std::uint64_t k = b; k < end; ++k) {
          const std::int64_t idx = d.list_values[k];
          if (idx < 0 || idx >= V)
            d.fail(i, "vertex index " + std::to_string(idx) + " out of range [0, " +
                          std::to_string(V) + ")");
          polygon.push_back(static_cast<std::int32_t>(idx));
        }
        add_fan(mesh, polygon, labelled,
                labelled ? read_label(d, d.columns[0][static_cast<std::size_t>(i)], i) : -1);
      }
    } else {
      body.skip(e);
    }
  }
  body.finish();
  return mesh;
}

// ---- writers ---------------------------------------------------------------------------------

std::string off_text(const TriMesh& mesh) {
  const bool colored = !mesh.vertex_colors.empty();
  std::string s = colored ? "COFF\n" : "OFF\n";
  s += std::to_string(mesh.num_vertices()) + " " + std::to_string(mesh.num_faces()) + " 0\n";
  for (std::size_t i = 0; i < mesh.num_vertices(); ++i) {
    for (int a = 0; a < 3; ++a) {
      if (a) s += ' ';
      append_number(s, mesh.vertices[i][a]);
    }
    if (colored) {
      for (int k = 0; k < 3; ++k) s += ' ' + std::to_string(int(mesh.vertex_colors[3 * i + k]));
      s += " 255";
    }
    s += '\n';
  }
  for (const auto& f : mesh.faces) {
    s += '3';
    for (int k = 0; k < 3; ++k) {
      s += ' ';
      append_number(s, std::int64_t{f[k]});
    }
    s += '\n';
  }
  return s;
}

std::string obj_text(const TriMesh& mesh) {
  const bool colored = !mesh.vertex_colors.empty();
  std::string s = "# written by partgrasp\n";
  for (std::size_t i = 0; i < mesh.num_vertices(); ++i) {
    s += 'v';
    for (int a = 0; a < 3; ++a) {
      s += ' ';
      append_number(s, mesh.vertices[i][a]);
    }
    if (colored)
      for (int k = 0; k < 3; ++k) {
        s += ' ';
        append_number(s, mesh.vertex_colors[3 * i + k] / 255.f);
      }
    s += '\n';
  }
  for (const auto& f : mesh.faces) {
    s += 'f';
    for (int k = 0; k < 3; ++k) {
      s += ' ';
      append_number(s, std::int64_t{f[k]} + 1);
    }
    s += '\n';
  }
  return s;
}

std::string ply_bytes(const TriMesh& mesh, PlyEncoding encoding) {
  const ply::Encoding enc = encoding == PlyEncoding::ascii ? ply::Encoding::ascii
                            : encoding == PlyEncoding::binary_big_endian
                                ? ply::Encoding::binary_big_endian
                                : ply::Encoding::binary_little_endian;
  std::vector<std::string> comments = {"written by partgrasp"};
  for (int i = 0; i < mesh.label_set.size(); ++i)
    comments.push_back(detail::label_comment(i, mesh.label_set.entries[i]));
  const bool colored = !mesh.vertex_colors.empty(), vlabels = !mesh.vertex_labels.empty(),
             flabels = !mesh.face_labels.empty();
  ply::Element ve{"vertex", static_cast<std::int64_t>(mesh.num_vertices()), {}};
  for (const char* a : kAxis) ve.properties.push_back({a, ply::Type::float32});
  if (colored)
    for (const char* c : {"red", "green", "blue"}) ve.properties.push_back({c, ply::Type::uint8});
  if (vlabels) ve.properties.push_back({"label", ply::Type::int32});
  ply::Element fe{"face", static_cast<std::int64_t>(mesh.num_faces()), {}};
  fe.properties.push_back({"vertex_indices", ply::Type::int32, true, ply::Type::uint8});
  if (flabels) fe.properties.push_back({"label", ply::Type::int32});
  const ply::Element elements[2] = {ve, fe};

  ply::Writer w(enc);
  w.header(comments, elements);
  w.bytes().reserve(w.bytes().size() + mesh.num_vertices() * 40 + mesh.num_faces() * 24);
  for (std::size_t i = 0; i < mesh.num_vertices(); ++i) {
    for (int a = 0; a < 3; ++a) w.value(ply::Type::float32, mesh.vertices[i][a]);
    if (colored)
      for (int k = 0; k < 3; ++k) w.value(ply::Type::uint8, mesh.vertex_colors[3 * i + k]);
    if (vlabels) w.value(ply::Type::int32, mesh.vertex_labels[i]);
    w.end_record();
  }
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    w.value(ply::Type::uint8, 3);
    for (int k = 0; k < 3; ++k) w.value(ply::Type::int32, mesh.faces[f][k]);
    if (flabels) w.value(ply::Type::int32, mesh.face_labels[f]);
    w.end_record();
  }
  return std::move(w.bytes());
}

}  // namespace

TriMesh parse_mesh(std::string_view bytes, std::string_view format, const std::string& name) {
  TriMesh mesh;
  if (format == ".off")
    mesh = parse_off(bytes, name);
  else if (format == ".obj")
    mesh = parse_obj(bytes, name);
  else if (format == ".ply")
    mesh = parse_ply_mesh(bytes, name);
  else
    throw InvalidInput(name + ": unknown mesh format " + quote_token(format) +
                       ", expected .off, .obj or .ply (optionally .gz)");
  validate(mesh, name);
  return mesh;
}

TriMesh read_mesh(const std::filesystem::path& path) {
  const std::string name = path.string();
  const std::string format = format_extension(path);
  if (format != ".off" && format != ".obj" && format != ".ply")
    throw InvalidInput(name + ": unknown mesh format " + quote_token(format) +
                       ", expected .off, .obj or .ply (optionally .gz)");
  return parse_mesh(read_file_bytes(path), format, name);
}

void write_mesh(const TriMesh& mesh, const std::filesystem::path& path,
                const MeshWriteOptions& options) {
  const std::string name = path.string();
  validate(mesh, name);
  const std::string format = format_extension(path);
  std::string bytes;
  if (format == ".off")
    bytes = off_text(mesh);
  else if (format == ".obj")
    bytes = obj_text(mesh);
  else if (format == ".ply")
    bytes = ply_bytes(mesh, options.ply_encoding);
  else
    throw InvalidInput(name + ": unknown mesh format " + quote_token(format) +
                       ", expected .off, .obj or .ply (optionally .gz)");
  detail::write_output(path, bytes, options.gzip_level);
}

}  // namespace partgrasp
