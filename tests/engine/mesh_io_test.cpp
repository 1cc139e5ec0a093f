#include "partgrasp/engine/mesh_io.hpp"

#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <typeinfo>

#include <gtest/gtest.h>

#include "io_test_helpers.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

using test::exactly;
using test::re;
using test::TempDir;
using test::write_bytes;
using test::write_text;
using test::zlib_gzip;

// A mesh whose coordinates span many magnitudes (short and long decimal forms), with labels,
// colours and label names (one with a space).
TriMesh sample_mesh() {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> unit(-1.f, 1.f);
  std::uniform_int_distribution<int> exponent(-30, 30);
  TriMesh m;
  const int V = 60;
  for (int i = 0; i < V; ++i) {
    Eigen::Vector3f p;
    for (int a = 0; a < 3; ++a) p[a] = unit(rng) * std::pow(10.f, float(exponent(rng)));
    m.vertices.push_back(p);
  }
  m.vertices[0] = {0.f, -0.f, 1.f};
  m.vertices[1] = {0.1f, 1e-38f, std::numeric_limits<float>::max()};
  std::uniform_int_distribution<int> vertex(0, V - 1);
  for (int f = 0; f < 90; ++f) {
    std::array<std::int32_t, 3> t;
    do {
      t = {vertex(rng), vertex(rng), vertex(rng)};
    } while (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]);
    m.faces.push_back(t);
    m.face_labels.push_back(f % 3);
  }
  for (int i = 0; i < V; ++i) {
    m.vertex_labels.push_back(i % 4 - 1);
    for (int k = 0; k < 3; ++k)
      m.vertex_colors.push_back(static_cast<std::uint8_t>((i * 37 + k * 91) % 256));
  }
  m.label_set.add("body");
  m.label_set.add("handle part", 10, 20, 30);
  m.label_set.add("lid");
  return m;
}

// Bitwise equality of the coordinates (so -0 and 0 differ, as they should after a round trip).
void expect_same_geometry(const TriMesh& a, const TriMesh& b) {
  ASSERT_EQ(a.num_vertices(), b.num_vertices());
  ASSERT_EQ(a.num_faces(), b.num_faces());
  for (std::size_t i = 0; i < a.num_vertices(); ++i)
    for (int k = 0; k < 3; ++k)
      ASSERT_EQ(std::bit_cast<std::uint32_t>(a.vertices[i][k]),
                std::bit_cast<std::uint32_t>(b.vertices[i][k]))
          << "vertex " << i << " axis " << k << ": " << a.vertices[i][k] << " vs "
          << b.vertices[i][k];
  EXPECT_EQ(a.faces, b.faces);
}

TEST(MeshIo, RoundTripEveryFormatAndEncoding) {
  TempDir dir;
  const TriMesh m = sample_mesh();
  struct Case {
    std::string file;
    PlyEncoding encoding;
  };
  const Case cases[] = {
      {"m.off", PlyEncoding::ascii},
      {"m.off.gz", PlyEncoding::ascii},
      {"m.obj", PlyEncoding::ascii},
      {"m.obj.gz", PlyEncoding::ascii},
      {"m.ply", PlyEncoding::ascii},
      {"m_le.ply", PlyEncoding::binary_little_endian},
      {"m_be.ply", PlyEncoding::binary_big_endian},
      {"m_be.ply.gz", PlyEncoding::binary_big_endian},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file);
    const auto path = dir / c.file;
    write_mesh(m, path, {c.encoding, 6});
    const std::string raw = [&] {
      std::ifstream in(path, std::ios::binary);
      return std::string(std::istreambuf_iterator<char>(in), {});
    }();
    EXPECT_EQ(is_gzip(raw), has_gzip_extension(path));
    const TriMesh r = read_mesh(path);
    expect_same_geometry(m, r);
    EXPECT_EQ(r.vertex_colors, m.vertex_colors);  // every format keeps colours
    if (format_extension(path) == ".ply") {
      EXPECT_EQ(r.face_labels, m.face_labels);
      EXPECT_EQ(r.vertex_labels, m.vertex_labels);
      ASSERT_EQ(r.label_set.size(), 3);
      for (int i = 0; i < 3; ++i) {
        EXPECT_EQ(r.label_set.entries[i].name, m.label_set.entries[i].name);
        EXPECT_EQ(0, std::memcmp(r.label_set.entries[i].rgb, m.label_set.entries[i].rgb, 3));
      }
    } else {
      EXPECT_TRUE(r.face_labels.empty());
      EXPECT_TRUE(r.vertex_labels.empty());
    }
  }
  // Binary PLY really is binary in the byte order asked for: 0.0f, -0.0f, 1.0f first.
  const std::string be = read_file_bytes(dir / "m_be.ply");
  const std::size_t body = be.find("end_header\n") + 11;
  EXPECT_EQ(be.substr(body, 12), std::string("\0\0\0\0\x80\0\0\0\x3f\x80\0\0", 12));
  const std::string le = read_file_bytes(dir / "m_le.ply");
  EXPECT_EQ(le.substr(le.find("end_header\n") + 11, 12),
            std::string("\0\0\0\0\0\0\0\x80\0\0\x80\x3f", 12));
}

TEST(MeshIo, WriterIsAtomicAndChecksItsInput) {
  TempDir dir;
  TriMesh m = sample_mesh();
  EXPECT_ERROR(Error, write_mesh(m, dir / "missing" / "m.off"), "does not exist");
  EXPECT_ERROR(InvalidInput, write_mesh(m, dir / "m.stl"), "unknown mesh format '.stl'");
  m.faces[3][1] = 999;
  EXPECT_ERROR(InvalidInput, write_mesh(m, dir / "m.off"), "face 3");
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));  // no temporaries left behind
}

TEST(MeshIo, OffPolygonsCommentsAndCounts) {
  // The hand-written cube: six quads, each fan-triangulated (i0, ik, ik+1).
  const TriMesh cube = read_mesh(test::test_data_dir() / "io" / "cube_quads.off");
  ASSERT_EQ(cube.num_vertices(), 8u);
  ASSERT_EQ(cube.num_faces(), 12u);
  EXPECT_EQ(cube.faces[0], (std::array<std::int32_t, 3>{0, 3, 2}));
  EXPECT_EQ(cube.faces[1], (std::array<std::int32_t, 3>{0, 2, 1}));
  EXPECT_EQ(cube.faces[11], (std::array<std::int32_t, 3>{3, 4, 7}));
  EXPECT_EQ(cube.vertices[6], Eigen::Vector3f(1, 1, 1));

  // Counts on the header line, CRLF ends, a pentagon, a face colour, COFF colours (int and real).
  TempDir dir;
  write_text(dir / "c.off",
             "COFF 5 1 0\r\n0 0 0 255 0 0 255\r\n1 0 0 0 255 0\r\n1 1 0 0 0 1.0\r\n"
             "0.5 1.5 0 0 0 0 1\r\n0 1 0 0.5 0.5 0.5\r\n5 0 1 2 3 4 0.1 0.2 0.3\r\n");
  const TriMesh c = read_mesh(dir / "c.off");
  ASSERT_EQ(c.num_faces(), 3u);
  EXPECT_EQ(c.faces[2], (std::array<std::int32_t, 3>{0, 3, 4}));
  EXPECT_EQ(c.vertex_colors,
            (std::vector<std::uint8_t>{255, 0, 0, 0, 255, 0, 0, 0, 255, 0, 0, 0, 128, 128, 128}));

  write_text(dir / "n.off", "NOFF\n3 1\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n");
  EXPECT_EQ(read_mesh(dir / "n.off").num_faces(), 1u);
  write_text(dir / "st.off", "STOFF\n3 1 0\n");
  EXPECT_ERROR(ParseError, read_mesh(dir / "st.off"),
               re((dir / "st.off").string()) + " line 1: unsupported OFF variant 'STOFF'");
}

TEST(MeshIo, ObjReferenceFormsAndNegativeIndices) {
  TempDir dir;
  write_text(dir / "q.obj",
             "# comment\nmtllib q.mtl\no thing\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0 1.0\n"
             "vt 0 0\nvn 0 0 1\ng side\nusemtl red\ns off\n"
             "f 1/1/1 2/1/1 3//1\nf -4 -2 -1\nf 1/1 3/1 4/1 2\n");
  const TriMesh q = read_mesh(dir / "q.obj");
  ASSERT_EQ(q.num_vertices(), 4u);
  ASSERT_EQ(q.num_faces(), 4u);
  EXPECT_EQ(q.faces[0], (std::array<std::int32_t, 3>{0, 1, 2}));
  EXPECT_EQ(q.faces[1], (std::array<std::int32_t, 3>{0, 2, 3}));
  EXPECT_EQ(q.faces[2], (std::array<std::int32_t, 3>{0, 2, 3}));
  EXPECT_EQ(q.faces[3], (std::array<std::int32_t, 3>{0, 3, 1}));
}

// Big-endian byte images of values, built independently of the writer.
template <class T>
void put_be(std::string& s, T v) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if constexpr (std::endian::native == std::endian::little)
    for (std::size_t i = sizeof(T); i-- > 0;) s += static_cast<char>(b[i]);
  else
    s.append(reinterpret_cast<const char*>(b), sizeof(T));
}

TEST(MeshIo, PlyBigEndianWithSkippedProperties) {
  std::string s =
      "ply\nformat binary_big_endian 1.0\ncomment made by hand\n"
      "element vertex 3\nproperty double x\nproperty uchar flag\nproperty double y\n"
      "property double z\nproperty float confidence\nproperty list uchar int junk\n"
      "element face 1\nproperty list int uint vertex_indices\nproperty int label\n"
      "element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n";
  const double xyz[3][3] = {{0.25, -1.5, 3.0}, {1e-3, 2.0, -0.0}, {7.0, 8.0, 9.5}};
  for (int i = 0; i < 3; ++i) {
    put_be(s, xyz[i][0]);
    s += '\x07';
    put_be(s, xyz[i][1]);
    put_be(s, xyz[i][2]);
    put_be(s, 0.5f);
    s += static_cast<char>(i);  // junk list of i ints
    for (int k = 0; k < i; ++k) put_be(s, std::int32_t{-k});
  }
  put_be(s, std::int32_t{3});
  for (std::uint32_t k : {2u, 0u, 1u}) put_be(s, k);
  put_be(s, std::int32_t{5});
  put_be(s, std::int32_t{0});
  put_be(s, std::int32_t{1});
  TempDir dir;
  write_bytes(dir / "be.ply", s);
  const TriMesh m = read_mesh(dir / "be.ply");
  ASSERT_EQ(m.num_vertices(), 3u);
  for (int i = 0; i < 3; ++i)
    for (int a = 0; a < 3; ++a) EXPECT_EQ(m.vertices[i][a], float(xyz[i][a]));
  ASSERT_EQ(m.num_faces(), 1u);
  EXPECT_EQ(m.faces[0], (std::array<std::int32_t, 3>{2, 0, 1}));
  EXPECT_EQ(m.face_labels, std::vector<std::int32_t>{5});
}

TEST(MeshIo, PlyAsciiWithVertexIndexAndColours) {
  TempDir dir;
  write_text(dir / "a.ply",
             "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
             "property float z\nproperty float red\nproperty float green\nproperty float blue\n"
             "property int label\nelement face 1\nproperty list uchar int vertex_index\n"
             "end_header\n0 0 0 1 0 0 0\n1 0 0 0 1 0 1\n\n1 1 0 0 0 1 -1\n0 1 0 0.5 0.5 0.5 1\n"
             "4 0 1 2 3\n");
  const TriMesh m = read_mesh(dir / "a.ply");
  EXPECT_EQ(m.num_faces(), 2u);
  EXPECT_EQ(m.vertex_labels, (std::vector<std::int32_t>{0, 1, -1, 1}));
  EXPECT_EQ(m.vertex_colors[0], 255);
  EXPECT_EQ(m.vertex_colors[9], 128);
}

// ---- bad input: each names the file and the line or element -----------------------------------

class MeshIoErrors : public ::testing::Test {
 protected:
  std::string write(const std::string& file, const std::string& text) {
    write_text(dir_ / file, text);
    return (dir_ / file).string();
  }
  TempDir dir_;
};

TEST_F(MeshIoErrors, TruncatedOff) {
  const auto p = write("t.off",
                       "OFF\n3 2 0\n0.000000 0.000000 0.000000\n1.000000 0.000000 0.000000\n"
                       "0.000000 1.000000 0.000000\n3 0 1 2\n");
  EXPECT_ERROR(ParseError, read_mesh(p), re(p) + " line 6: the file ends after 1 of 2 faces");
}

TEST_F(MeshIoErrors, WrongCountsOff) {
  auto p = write("few.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 2 1\n");
  EXPECT_ERROR(ParseError, read_mesh(p), re(p) + " line 7: unexpected content after the last face");
  p = write("neg.off", "OFF\n-3 1 0\n");
  EXPECT_ERROR(ParseError, read_mesh(p), re(p) + " line 2: negative count");
  // Far more than the file could hold: refused before allocating.
  p = write("huge.off", "OFF\n2000000000 2000000000 0\n0 0 0\n");
  EXPECT_ERROR(ParseError, read_mesh(p), re(p) + " line 2: the counts .* more than the .* bytes");
  p = write("nocount.off", "OFF\n");
  EXPECT_ERROR(ParseError, read_mesh(p), re(p) + " line 1: the file ends before the counts");
}

TEST_F(MeshIoErrors, NonFiniteCoordinates) {
  auto p = write("nan.off", "OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n");
  EXPECT_ERROR(ParseError, read_mesh(p),
               re(p) + " line 4: vertex 1: y is nan, expected a finite number");
  p = write("inf.obj", "v 0 0 0\nv 1 0 -inf\nv 0 1 0\nf 1 2 3\n");
  EXPECT_ERROR(ParseError, read_mesh(p), re(p) + " line 2: vertex 1: z is -inf");
  // Binary PLY: the element index names the place.
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n";
  const float v[6] = {0, 0, 0, 1, std::numeric_limits<float>::infinity(), 0};
  s.append(reinterpret_cast<const char*>(v), sizeof v);
  write_bytes(dir_ / "inf.ply", s);
  EXPECT_ERROR(ParseError, read_mesh(dir_ / "inf.ply"),
               re((dir_ / "inf.ply").string()) + ": vertex 1: y is inf, expected a finite number");
}

TEST_F(MeshIoErrors, FaceVertexOutOfRange) {
  auto p = write("oor.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n");
  EXPECT_ERROR(ParseError, read_mesh(p),
               re(p) + " line 6: face 0: vertex index 3 out of range \\[0, 3\\)");
  p = write("oor.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n");
  EXPECT_ERROR(ParseError, read_mesh(p), re(p) + " line 4: face 0: vertex index 4 out of range");
  p = write("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n");
  EXPECT_ERROR(ParseError, read_mesh(p), re(p) + " line 4: face 0: vertex index 0 out of range");
  p = write("oor.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
            "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
            "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n");
  EXPECT_ERROR(ParseError, read_mesh(p),
               re(p) + " line 13: face 0: vertex index -1 out of range \\[0, 3\\)");
}

TEST_F(MeshIoErrors, BadTokensAndTrailingGarbage) {
  auto p = write("tok.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 x0\n3 0 1 2\n");
  EXPECT_ERROR(ParseError, read_mesh(p), re(p) + " line 5: vertex 2: z is 'x0', expected a number");
  p = write("stmt.obj", "v 0 0 0\nbogus 1 2\n");
  EXPECT_ERROR(ParseError, read_mesh(p), re(p) + " line 2: unknown OBJ statement 'bogus'");
  p = write("tok.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
            "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
            "end_header\n0 0 0\n1 0 0 7\n0 1 0\n3 0 1 2\n");
  EXPECT_ERROR(ParseError, read_mesh(p), re(p) + " line 11: vertex 1: unexpected '7'");
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n";
  s += std::string(12, '\0') + "junk";
  write_bytes(dir_ / "tail.ply", s);
  EXPECT_ERROR(ParseError, read_mesh(dir_ / "tail.ply"),
               re((dir_ / "tail.ply").string()) + ": 4 unexpected bytes after the last element");
}

TEST_F(MeshIoErrors, TruncatedAndAbsurdPly) {
  std::string s =
      "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n";
  const std::string head = s;
  s += std::string(12 * 2 + 5, '\0');  // 2 vertices and a bit
  write_bytes(dir_ / "cut.ply", s);
  EXPECT_ERROR(ParseError, read_mesh(dir_ / "cut.ply"),
               re((dir_ / "cut.ply").string()) + ": the file ends in vertex 2 of 3");
  std::string lists =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n" +
      std::string(36, '\0') + "\x03" + std::string(6, '\0');
  write_bytes(dir_ / "cutface.ply", lists);
  EXPECT_ERROR(ParseError, read_mesh(dir_ / "cutface.ply"),
               ": face 0: list 'vertex_indices' declares 3 items, more than the file holds");
  const auto p = write("absurd.ply",
                       "ply\nformat ascii 1.0\nelement vertex 2000000000\nproperty float x\n"
                       "property float y\nproperty float z\nend_header\n0 0 0\n");
  EXPECT_ERROR(ParseError, read_mesh(p),
               re(p) + " line 8: element vertex declares 2000000000 records, more than");
}

TEST_F(MeshIoErrors, LabelOutOfRange) {
  const auto p = write("lab.ply",
                       "ply\nformat ascii 1.0\ncomment partgrasp label 0 255 0 0 body\n"
                       "comment partgrasp label 1 0 255 0 handle\nelement vertex 3\n"
                       "property float x\nproperty float y\nproperty float z\nelement face 1\n"
                       "property list uchar int vertex_indices\nproperty int label\nend_header\n"
                       "0 0 0\n1 0 0\n0 1 0\n3 0 1 2 2\n");
  EXPECT_ERROR(ParseError, read_mesh(p),
               re(p) + " line 16: face 0: label 2 out of range, the file names 2 labels");
}

// PLY header errors, read from memory: each names the file as given, the header line and what
// was expected there.
TEST_F(MeshIoErrors, PlyHeaderErrorsNameTheLine) {
  struct Case {
    const char* text;
    const char* message;  // after "in/h.ply"
  };
  const Case cases[] = {
      {"plx\nformat ascii 1.0\nelement vertex 0\nend_header\n",
       " line 1: expected 'ply' as the first line (not a PLY file)"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n0\n",
       " line 4: unknown property type 'quad'"},
      {"ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nelement face 0\n"
       "property list uchar quad vertex_indices\nend_header\n",
       " line 6: unknown property type 'quad'"},
      {"ply\nformat ascii 2.0\nelement vertex 0\nend_header\n",
       " line 2: expected 'format <ascii|binary_little_endian|binary_big_endian> 1.0'"},
      {"ply\ncomment made by hand\nformat text 1.0\nelement vertex 0\nend_header\n",
       " line 3: unknown PLY format 'text', expected ascii, binary_little_endian or "
       "binary_big_endian"},
      {"ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\n",
       " line 4: the header has no end_header line"},
      {"ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nelement face 0\n"
       "element vertex 0\nend_header\n",
       " line 6: element vertex is declared twice"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.text);
    EXPECT_ERROR(ParseError, parse_mesh(c.text, ".ply", "in/h.ply"),
                 exactly(std::string("in/h.ply") + c.message));
  }
}

// A malformed or out-of-order "partgrasp label" comment in a PLY header: named by its header
// line and its text or index.
TEST_F(MeshIoErrors, PlyLabelCommentsMustBeWellFormedAndInOrder) {
  const std::string tail =
      "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  const std::string head = "ply\nformat ascii 1.0\ncomment partgrasp label 0 255 0 0 body\n";
  ASSERT_EQ(parse_mesh(head + tail, ".ply", "in/l.ply").label_set.size(), 1);
  EXPECT_ERROR(
      ParseError,
      parse_mesh(head + "comment partgrasp label 2 0 255 0 handle\n" + tail, ".ply", "in/l.ply"),
      re("in/l.ply") + " line 4: " +
          re("label comment for index 2, expected index 1 (labels must be listed in order)") + "$");
  EXPECT_ERROR(ParseError,
               parse_mesh("ply\nformat ascii 1.0\ncomment partgrasp label 0 300 0 0 body\n" + tail,
                          ".ply", "in/l.ply"),
               re("in/l.ply") + " line 3: " +
                   re("malformed label comment 'partgrasp label 0 300 0 0 body', expected "
                      "'partgrasp label <index> <r> <g> <b> <name>'") +
                   "$");
}

TEST_F(MeshIoErrors, MissingCorruptAndUnknown) {
  EXPECT_ERROR(ParseError, read_mesh(dir_ / "none.off"), "none\\.off: cannot open");
  std::string gz = zlib_gzip("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  gz[gz.size() - 8] = static_cast<char>(gz[gz.size() - 8] ^ 1);  // CRC
  write_bytes(dir_ / "bad.off.gz", gz);
  EXPECT_ERROR(ParseError, read_mesh(dir_ / "bad.off.gz"),
               re((dir_ / "bad.off.gz").string()) + ": corrupt gzip data at byte offset");
  EXPECT_ERROR(InvalidInput, read_mesh(dir_ / "x.stl"), "unknown mesh format");
}

}  // namespace
}  // namespace partgrasp

namespace partgrasp {
namespace {

// Damaged files (flipped bytes, cuts) must end in a partgrasp::Error or a valid mesh, nothing
// else: no crash, no std:: exception, no huge allocation.
TEST(MeshIo, DamagedFilesThrowOnlyPartgraspErrors) {
  TempDir dir;
  TriMesh m = sample_mesh();
  m.vertices.resize(12);
  m.vertex_labels.resize(12);
  m.vertex_colors.resize(36);
  m.faces.resize(10);
  m.face_labels.resize(10);
  for (auto& f : m.faces)
    for (auto& v : f) v %= 12;
  std::mt19937 rng(1234);
  const std::pair<const char*, PlyEncoding> files[] = {{"d.off", PlyEncoding::ascii},
                                                       {"d.obj", PlyEncoding::ascii},
                                                       {"d.ply", PlyEncoding::ascii},
                                                       {"l.ply", PlyEncoding::binary_little_endian},
                                                       {"b.ply", PlyEncoding::binary_big_endian}};
  for (const auto& [file, encoding] : files) {
    write_mesh(m, dir / file, {encoding, 6});
    const std::string good = read_file_bytes(dir / file);
    const std::string format = format_extension(file);
    int errors = 0;
    for (int trial = 0; trial < 400; ++trial) {
      const std::string bad = test::damage(good, rng);
      try {
        const TriMesh r = parse_mesh(bad, format, file);
        validate(r, file);
      } catch (const Error&) {
        ++errors;
      } catch (const std::exception& e) {
        ADD_FAILURE() << file << " trial " << trial << ": " << typeid(e).name() << ": " << e.what();
      }
    }
    EXPECT_GT(errors, 100) << file;  // most damage is detected
  }
}

}  // namespace
}  // namespace partgrasp
