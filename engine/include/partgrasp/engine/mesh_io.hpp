// Triangle mesh files: OFF, OBJ and PLY, each optionally gzip-compressed.
//
// Reading (the format comes from the extension with ".gz" stripped; gzip content is detected
// by its magic whatever the name):
//  - OFF: header "OFF", "COFF" (vertex colours r g b [a], 0..255 integers or 0..1 reals),
//    "NOFF" (vertex normals, ignored) or "CNOFF"; other variants (ST, 4, n) are refused.
//    The counts "V F [E]" may follow the keyword on its line; '#' starts a comment.
//    A face "n i_0 ... i_{n-1} [colour]" with n > 3 is fan-triangulated (i_0, i_k, i_{k+1}).
//  - OBJ: "v x y z [w]" or "v x y z r g b" (colours 0..1), "f" with "i", "i/t", "i//n",
//    "i/t/n" references to vertices defined above (1-based, or negative counting back from the
//    last one); "vt", "vn", "vp", "g", "o", "s", "usemtl", "mtllib", "l", "p" are ignored;
//    anything else is refused.
//  - PLY (ascii, binary_little_endian, binary_big_endian): element vertex with x y z of any
//    numeric type, optional red green blue (integers 0..255 or reals 0..1) and integer label;
//    element face with list vertex_indices (or vertex_index) and optional integer label.
//    Other properties and elements are skipped by their size. Comments
//    "partgrasp label <index> <r> <g> <b> <name>" (written by write_mesh) fill label_set.
// Polygon faces keep their label on every triangle of the fan.
//
// Errors: ParseError naming the file and the line (text) or the element index (binary) with what
// was expected: bad tokens, counts that are negative, wrong or larger than the file could hold
// (refused before allocating), truncated files, trailing content, non-finite coordinates, face
// indices out of range. The result is then checked with validate(mesh, file).
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "partgrasp/engine/tri_mesh.hpp"

namespace partgrasp {

enum class PlyEncoding { ascii, binary_little_endian, binary_big_endian };

struct MeshWriteOptions {
  PlyEncoding ply_encoding = PlyEncoding::ascii;  // PLY only
  int gzip_level = 6;                             // targets named "*.gz"
};

TriMesh read_mesh(const std::filesystem::path& path);

// Parses a mesh held in memory; `format` is ".off", ".obj" or ".ply"; `name` names it in errors.
TriMesh parse_mesh(std::string_view bytes, std::string_view format, const std::string& name);

// Writes the mesh as the extension says (".off", ".obj", ".ply", each optionally ".gz", then
// gzip-compressed), atomically (write_atomically). Coordinates are written in the shortest form
// that reads back to the same float, so write then read gives identical data.
// What each format keeps: OFF vertices, faces and vertex colours (as COFF); OBJ vertices, faces
// and vertex colours; PLY everything (vertex and face labels, colours, label_set as comments).
// Throws InvalidInput for an unknown extension or a mesh that fails validate(), Error when the
// file cannot be written.
void write_mesh(const TriMesh& mesh, const std::filesystem::path& path,
                const MeshWriteOptions& options = {});

}  // namespace partgrasp
