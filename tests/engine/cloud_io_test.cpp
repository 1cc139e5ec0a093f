#include "partgrasp/engine/cloud_io.hpp"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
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

// A labelled, coloured cloud with some unlabelled points and a label name with a space.
SurfelCloud sample_cloud(int n = 400) {
  SurfelCloud c = test::random_cloud(n, 5, 0.001f, 0.02f, 4);
  c.label_set.entries[2].name = "handle part";
  std::mt19937 rng(3);
  c.colors.resize(3 * c.size());
  for (auto& v : c.colors) v = static_cast<std::uint8_t>(rng() & 0xff);
  for (std::size_t i = 0; i < c.size(); i += 7) c.labels[i] = -1;
  c.positions[0] = -0.f;  // the sign of zero survives
  c.positions[4] = 1e-30f;
  return c;
}

void expect_same_floats(const std::vector<float>& a, const std::vector<float>& b,
                        const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i)
    ASSERT_EQ(std::bit_cast<std::uint32_t>(a[i]), std::bit_cast<std::uint32_t>(b[i]))
        << what << "[" << i << "]: " << a[i] << " vs " << b[i];
}

void expect_same_cloud(const SurfelCloud& a, const SurfelCloud& b) {
  expect_same_floats(a.positions, b.positions, "positions");
  expect_same_floats(a.normals, b.normals, "normals");
  expect_same_floats(a.radii, b.radii, "radii");
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_EQ(a.colors, b.colors);
  ASSERT_EQ(a.label_set.size(), b.label_set.size());
  for (int i = 0; i < a.label_set.size(); ++i) {
    EXPECT_EQ(a.label_set.entries[i].name, b.label_set.entries[i].name);
    EXPECT_EQ(0, std::memcmp(a.label_set.entries[i].rgb, b.label_set.entries[i].rgb, 3));
  }
}

std::string file_bytes_raw(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(CloudIo, RoundTripEveryFormatAndEncoding) {
  TempDir dir;
  const SurfelCloud c = sample_cloud();
  struct Case {
    std::string file;
    CloudEncoding encoding;
    const char* marker;  // text the header must hold
  };
  const Case cases[] = {
      {"a.pcd", CloudEncoding::ascii, "DATA ascii"},
      {"b.pcd", CloudEncoding::binary, "DATA binary\n"},
      {"c.pcd", CloudEncoding::binary_compressed, "DATA binary_compressed"},
      {"c.pcd.gz", CloudEncoding::binary_compressed, "DATA binary_compressed"},
      {"a.pcd.gz", CloudEncoding::ascii, "DATA ascii"},
      {"a.ply", CloudEncoding::ascii, "format ascii"},
      {"b.ply", CloudEncoding::binary, "format binary_little_endian"},
      {"be.ply", CloudEncoding::binary_big_endian, "format binary_big_endian"},
      {"be.ply.gz", CloudEncoding::binary_big_endian, "format binary_big_endian"},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.file);
    const auto path = dir / k.file;
    CloudWriteOptions o;
    o.encoding = k.encoding;
    write_cloud(c, path, o);
    EXPECT_EQ(is_gzip(file_bytes_raw(path)), has_gzip_extension(path));
    EXPECT_NE(read_file_bytes(path).find(k.marker), std::string::npos);
    const CloudFile f = read_cloud_file(path);
    EXPECT_TRUE(f.had_normals && f.had_radius && f.had_labels && f.had_colors);
    EXPECT_EQ(f.width, c.size());
    EXPECT_EQ(f.height, 1u);
    expect_same_cloud(c, f.cloud);
  }
  // binary_compressed is smaller than binary for a cloud with repetitive fields.
  SurfelCloud flat = test::sphere_cloud(3000, 1.f, 0.01f);
  write_cloud(flat, dir / "flat_b.pcd", {CloudEncoding::binary});
  write_cloud(flat, dir / "flat_c.pcd", {CloudEncoding::binary_compressed});
  EXPECT_LT(std::filesystem::file_size(dir / "flat_c.pcd"),
            std::filesystem::file_size(dir / "flat_b.pcd"));
  expect_same_cloud(flat, read_cloud(dir / "flat_c.pcd"));
}

TEST(CloudIo, WriterRefusesWhatTheFormatLacks) {
  TempDir dir;
  const SurfelCloud c = sample_cloud(20);
  EXPECT_ERROR(InvalidInput, write_cloud(c, dir / "x.pcd", {CloudEncoding::binary_big_endian}),
               "PCD has no big-endian");
  EXPECT_ERROR(InvalidInput, write_cloud(c, dir / "x.ply", {CloudEncoding::binary_compressed}),
               "PLY has no binary_compressed");
  EXPECT_ERROR(InvalidInput, write_cloud(c, dir / "x.xyz"), "unknown cloud format '.xyz'");
  SurfelCloud bad = c;
  bad.radii[3] = -1.f;
  EXPECT_ERROR(InvalidInput, write_cloud(bad, dir / "x.pcd"), "surfel 3");
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(CloudIo, LabelsAsColoursRoundTrip) {
  TempDir dir;
  const SurfelCloud c = sample_cloud(300);
  CloudWriteOptions o;
  o.labels_as_colors = true;
  o.write_labels = false;
  write_cloud(c, dir / "rgb.pcd", o);
  // Read back with the cloud's own table: the very same labels.
  CloudReadOptions r;
  r.label_colors = LabelColorMode::clean;
  r.label_table = c.label_set;
  const SurfelCloud same = read_cloud(dir / "rgb.pcd", r);
  EXPECT_EQ(same.labels, c.labels);
  // Without a table: dense labels by first appearance, one-to-one with the originals.
  r.label_table = {};
  const SurfelCloud dense = read_cloud(dir / "rgb.pcd", r);
  std::map<int, int> forward, backward;
  int next = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const int l = c.labels[i];
    if (l < 0) {
      EXPECT_EQ(dense.labels[i], -1) << i;
      continue;
    }
    if (!forward.count(l)) forward[l] = next++;  // order of first appearance
    EXPECT_EQ(dense.labels[i], forward[l]) << i;
  }
  ASSERT_EQ(dense.label_set.size(), next);
  for (const auto& [orig, d] : forward) {
    EXPECT_EQ(dense.label_set.entries[d].name, "part" + std::to_string(d));
    EXPECT_EQ(0, std::memcmp(dense.label_set.entries[d].rgb, c.label_set.entries[orig].rgb, 3));
  }
}

TEST(CloudIo, RgbLabelsCleanAndCompat) {
  const auto mug = test::test_data_dir() / "io" / "mug_labelled.pcd";
  CloudReadOptions o;
  o.allow_missing_normals = true;
  o.label_colors = LabelColorMode::clean;
  const CloudFile f = read_cloud_file(mug, o);
  EXPECT_FALSE(f.had_normals);
  EXPECT_FALSE(f.had_radius);
  EXPECT_TRUE(f.had_labels);
  EXPECT_EQ(f.cloud.labels, (std::vector<std::int32_t>{0, 0, 1, 1, -1, 0}));
  ASSERT_EQ(f.cloud.label_set.size(), 2);
  EXPECT_EQ(f.cloud.label_set.entries[0].name, "part0");
  EXPECT_EQ(f.cloud.label_set.find_color(255, 0, 0), 0);
  EXPECT_EQ(f.cloud.label_set.find_color(0, 255, 0), 1);
  for (float r : f.cloud.radii) EXPECT_EQ(r, 0.005f);
  for (float n : f.cloud.normals) EXPECT_EQ(n, 0.f);
  EXPECT_FLOAT_EQ(f.cloud.positions[6], 0.05f);

  // A fixed table gives its own indices and names.
  o.label_table.add("handle", 0, 255, 0);
  o.label_table.add("body", 255, 0, 0);
  const SurfelCloud t = read_cloud(mug, o);
  EXPECT_EQ(t.labels, (std::vector<std::int32_t>{1, 1, 0, 0, -1, 1}));
  EXPECT_EQ(t.label_set.entries[0].name, "handle");

  // Near-white is a label when clean, background when compat (quirk Q6).
  TempDir dir;
  write_text(dir / "w.pcd",
             "VERSION .7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\n"
             "WIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n"
             "0 0 0 16514301\n1 0 0 255\n2 0 0 16777215\n");  // (251,252,253), blue, white
  o.label_table = {};
  EXPECT_EQ(read_cloud(dir / "w.pcd", o).labels, (std::vector<std::int32_t>{0, 1, -1}));
  o.label_colors = LabelColorMode::compat;
  EXPECT_EQ(read_cloud(dir / "w.pcd", o).labels, (std::vector<std::int32_t>{-1, 0, -1}));

  // A colour the table does not know.
  o.label_colors = LabelColorMode::clean;
  o.label_table.add("blue", 0, 0, 255);
  EXPECT_ERROR(ParseError, read_cloud(dir / "w.pcd", o),
               re((dir / "w.pcd").string()) +
                   " line 11: point 0: colour \\(251, 252, 253\\) is not in the label table");
  // No colours at all.
  write_text(dir / "plain.pcd",
             "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\n"
             "HEIGHT 1\nPOINTS 1\nDATA ascii\n0 0 0\n");
  EXPECT_ERROR(InvalidInput, read_cloud(dir / "plain.pcd", o),
               re((dir / "plain.pcd").string()) + ": has no colours");
}

TEST(CloudIo, PcdFieldsTypesAndInvalidPoints) {
  // Organised 2x2 ascii cloud: extra fields (a COUNT 3 field, curvature) skipped, rgba as
  // uint32, label as uint32 with 0xFFFFFFFF for "none", a float rgb given as float text, and
  // one invalid (NaN) point.
  TempDir dir;
  char rgb_text[32];
  const float packed = std::bit_cast<float>(0x00102030u);
  *std::to_chars(rgb_text, rgb_text + 31, packed).ptr = '\0';
  write_text(dir / "o.pcd",
             std::string("# .PCD v0.7\nVERSION 0.7\n"
                         "FIELDS x y z _ normal_x normal_y normal_z curvature rgba label\n"
                         "SIZE 4 4 4 4 4 4 4 4 4 4\nTYPE F F F F F F F F U U\n"
                         "COUNT 1 1 1 3 1 1 1 1 1 1\nWIDTH 2\nHEIGHT 2\n"
                         "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA ascii\n") +
                 "0 0 0 9 9 9 0 0 1 0.5 4278190335 1\n"
                 "nan nan nan 9 9 9 nan nan nan 0.5 0 0\n"
                 "1 2 3 9 9 9 0 2 0 0.5 16711680 4294967295\n"
                 "4 5 6 9 9 9 0 0 -1 0.5 65280 0\n");
  EXPECT_ERROR(ParseError, read_cloud(dir / "o.pcd"),
               re((dir / "o.pcd").string()) + " line 13: point 1: x is nan, expected a finite");
  CloudReadOptions o;
  o.skip_invalid_points = true;
  o.default_radius = 0.01f;
  const CloudFile f = read_cloud_file(dir / "o.pcd", o);
  EXPECT_EQ(f.skipped_points, 1u);
  EXPECT_EQ(f.width, 2u);
  EXPECT_EQ(f.height, 2u);
  ASSERT_EQ(f.cloud.size(), 3u);
  EXPECT_EQ(f.cloud.labels, (std::vector<std::int32_t>{1, -1, 0}));
  EXPECT_EQ(f.cloud.colors, (std::vector<std::uint8_t>{0, 0, 255, 255, 0, 0, 0, 255, 0}));
  EXPECT_EQ(f.cloud.normal(1), Eigen::Vector3f(0, 1, 0));  // (0, 2, 0) renormalised
  EXPECT_EQ(f.cloud.position(2), Eigen::Vector3f(4, 5, 6));
  EXPECT_EQ(f.cloud.radii[0], 0.01f);

  // Float rgb written as a float.
  write_text(dir / "f.pcd",
             std::string("VERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F F\n"
                         "COUNT 1 1 1 1\nWIDTH 1\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\n"
                         "DATA ascii\n0 0 0 ") +
                 rgb_text + "\n");
  o.allow_missing_normals = true;
  EXPECT_EQ(read_cloud(dir / "f.pcd", o).colors, (std::vector<std::uint8_t>{0x10, 0x20, 0x30}));
}

TEST(CloudIo, Pcd06HeaderAndDoubleBinary) {
  // VERSION .6 without VIEWPOINT and POINTS; x y z as doubles, an int16 label, binary data.
  std::string s =
      "VERSION .6\nFIELDS x y z normal_x normal_y normal_z radius label\n"
      "SIZE 8 8 8 4 4 4 4 2\nTYPE F F F F F F F I\nWIDTH 2\nHEIGHT 1\nDATA binary\n";
  auto put = [&](auto v) { s.append(reinterpret_cast<const char*>(&v), sizeof v); };
  put(0.125);
  put(-2.0);
  put(1e-3);
  put(0.f);
  put(0.f);
  put(1.f);
  put(0.25f);
  put(std::int16_t{-1});
  put(3.0);
  put(4.0);
  put(5.0);
  put(1.f);
  put(0.f);
  put(0.f);
  put(0.5f);
  put(std::int16_t{7});
  TempDir dir;
  write_bytes(dir / "d.pcd", s);
  const CloudFile f = read_cloud_file(dir / "d.pcd");
  ASSERT_EQ(f.cloud.size(), 2u);
  EXPECT_EQ(f.cloud.position(0), Eigen::Vector3f(0.125f, -2.f, 1e-3f));
  EXPECT_EQ(f.cloud.normal(1), Eigen::Vector3f(1, 0, 0));
  EXPECT_EQ(f.cloud.radii, (std::vector<float>{0.25f, 0.5f}));
  EXPECT_EQ(f.cloud.labels, (std::vector<std::int32_t>{-1, 7}));
  EXPECT_TRUE(f.cloud.label_set.empty());
  // Read through gzip too.
  write_bytes(dir / "d.pcd.gz", zlib_gzip(s));
  expect_same_cloud(f.cloud, read_cloud(dir / "d.pcd.gz"));
}

TEST(CloudIo, MissingNormalsNeedConsent) {
  const auto mug = test::test_data_dir() / "io" / "mug_labelled.pcd";
  EXPECT_ERROR(InvalidInput, read_cloud(mug),
               re(mug.string()) + ": has no normals.*; estimate them with estimate_normals\\(\\)");
  CloudReadOptions o;
  o.allow_missing_normals = true;
  const CloudFile f = read_cloud_file(mug, o);
  EXPECT_FALSE(f.had_normals);
  EXPECT_FALSE(f.had_labels);
  EXPECT_TRUE(f.had_colors);
  EXPECT_EQ(f.cloud.size(), 6u);
}

// ---- LZF -----------------------------------------------------------------------------------

TEST(Lzf, DecodesAHandMadeStream) {
  // "abc" as literals, then a back reference of length 6 at distance 3 (overlapping copy).
  const std::string stream(
      "\x02"
      "abc"
      "\x80\x02",
      6);
  EXPECT_EQ(lzf_decompress(stream, 9, "mem"), "abcabcabc");
  // A long reference: length 7 + 3 + 2 = 12 from distance 1.
  const std::string run(
      "\x00"
      "z"
      "\xe0\x03\x00",
      5);
  EXPECT_EQ(lzf_decompress(run, 13, "mem"), std::string(13, 'z'));
}

TEST(Lzf, RoundTripsAllKindsOfData) {
  std::mt19937 rng(9);
  std::vector<std::string> inputs = {"", "a", "ab", "abc", std::string(100000, '\0')};
  std::string noise(70000, '\0');
  for (char& ch : noise) ch = static_cast<char>(rng() & 0xff);
  inputs.push_back(noise);
  std::string text;
  for (int i = 0; i < 20000; ++i) text += "0.00" + std::to_string(i % 97) + " ";
  inputs.push_back(text);
  std::string far = noise.substr(0, 9000) + noise.substr(0, 9000);  // repeats beyond 8 KiB
  inputs.push_back(far);
  for (const std::string& in : inputs) {
    const std::string packed = lzf_compress(in);
    EXPECT_EQ(lzf_decompress(packed, in.size(), "mem"), in) << in.size();
  }
  EXPECT_LT(lzf_compress(text).size(), text.size() / 2);
}

TEST(Lzf, CorruptDataNamesTheOffset) {
  EXPECT_ERROR(ParseError,
               lzf_decompress(std::string("\x02"
                                          "ab",
                                          3),
                              3, "c.pcd"),
               "^c\\.pcd: corrupt LZF data at byte offset 0 .*past the end");
  EXPECT_ERROR(ParseError,
               lzf_decompress(std::string("\x00"
                                          "a"
                                          "\x20\x05",
                                          4),
                              4, "c.pcd"),
               "corrupt LZF data at byte offset 2 .*before the start");
  EXPECT_ERROR(ParseError,
               lzf_decompress(std::string("\x02"
                                          "abc",
                                          4),
                              2, "c.pcd"),
               "offset 0 .*exceed the declared 2 bytes");
  EXPECT_ERROR(ParseError,
               lzf_decompress(std::string("\x02"
                                          "abc",
                                          4),
                              5, "c.pcd"),
               "decodes to 3 bytes, expected 5");
  EXPECT_ERROR(ParseError,
               lzf_decompress(std::string("\x00"
                                          "a"
                                          "\xe0",
                                          3),
                              20, "c.pcd"),
               "offset 2 .*cut off");
}

// ---- bad input: each names the file and the line or point -----------------------------------

class CloudIoErrors : public ::testing::Test {
 protected:
  // An ascii PCD with normals and radius; `points` holds the data lines.
  std::string pcd(const std::string& file, const std::string& points, int n,
                  const std::string& extra_header = "", const std::string& dims = "") {
    const std::string wh = dims.empty() ? "WIDTH " + std::to_string(n) + "\nHEIGHT 1\n" : dims;
    write_text(dir_ / file,
               extra_header +
                   "VERSION 0.7\nFIELDS x y z normal_x normal_y normal_z radius label\n"
                   "SIZE 4 4 4 4 4 4 4 4\nTYPE F F F F F F F I\nCOUNT 1 1 1 1 1 1 1 1\n" +
                   wh + "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(n) + "\nDATA ascii\n" +
                   points);
    return (dir_ / file).string();
  }
  // The same cloud, written binary by the writer, then edited.
  std::string binary_pcd(const std::string& file, CloudEncoding encoding) {
    SurfelCloud c = test::random_cloud(5, 1, 0.01f, 0.02f);
    write_cloud(c, dir_ / file, {encoding});
    return (dir_ / file).string();
  }
  TempDir dir_;
};

TEST_F(CloudIoErrors, NanAndInfCoordinates) {
  auto p = pcd("nan.pcd", "0 0 0 0 0 1 0.01 0\n1 nan 0 0 0 1 0.01 0\n", 2);
  EXPECT_ERROR(ParseError, read_cloud(p),
               re(p) + " line 12: point 1: y is nan, expected a finite number");
  // Binary: the point index names the place (line 0).
  std::string bytes = read_file_bytes(binary_pcd("inf.pcd", CloudEncoding::binary));
  const std::size_t body = bytes.find("DATA binary\n") + 12;
  const float inf = std::numeric_limits<float>::infinity();
  std::memcpy(&bytes[body + 3 * 28 + 8], &inf, 4);  // point 3, z (7 fields of 4 bytes)
  write_bytes(dir_ / "inf.pcd", bytes);
  EXPECT_ERROR(ParseError, read_cloud(dir_ / "inf.pcd"),
               re((dir_ / "inf.pcd").string()) + ": point 3: z is inf, expected a finite number");
  // PLY binary: the vertex index.
  SurfelCloud c = test::random_cloud(4, 2, 0.01f, 0.02f);
  write_cloud(c, dir_ / "nan.ply", {CloudEncoding::binary_big_endian});
  bytes = read_file_bytes(dir_ / "nan.ply");
  const std::size_t vbody = bytes.find("end_header\n") + 11;
  std::memset(&bytes[vbody + 2 * 28], 0xff, 4);  // vertex 2, x: a NaN bit pattern
  write_bytes(dir_ / "nan.ply", bytes);
  EXPECT_ERROR(ParseError, read_cloud(dir_ / "nan.ply"),
               re((dir_ / "nan.ply").string()) + ": vertex 2: x is nan");
}

TEST_F(CloudIoErrors, NegativeAndZeroRadius) {
  auto p = pcd("neg.pcd", "0 0 0 0 0 1 0.01 0\n0 0 0 0 0 1 -0.01 0\n", 2);
  EXPECT_ERROR(ParseError, read_cloud(p),
               re(p) + " line 12: point 1: radius -0.01, expected a finite value > 0");
  p = pcd("zero.pcd", "0 0 0 0 0 1 0 0\n", 1);
  EXPECT_ERROR(ParseError, read_cloud(p), re(p) + " line 11: point 0: radius 0, expected");
  CloudReadOptions o;
  o.allow_missing_normals = true;
  o.default_radius = -1.f;
  const auto mug = test::test_data_dir() / "io" / "mug_labelled.pcd";
  EXPECT_ERROR(InvalidInput, read_cloud(mug, o),
               re(mug) + ": CloudReadOptions::default_radius is -1, expected > 0");
}

TEST_F(CloudIoErrors, ZeroNormal) {
  const auto p = pcd("zn.pcd", "0 0 0 0 0 0 0.01 0\n", 1);
  EXPECT_ERROR(ParseError, read_cloud(p), re(p) + " line 11: point 0: the normal has zero length");
}

TEST_F(CloudIoErrors, EmptyCloud) {
  auto p = pcd("empty.pcd", "", 0);
  EXPECT_ERROR(InvalidInput, read_cloud(p), re(p) + ": the cloud is empty");
  write_text(dir_ / "empty.ply",
             "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
             "property float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
             "end_header\n");
  EXPECT_ERROR(InvalidInput, read_cloud(dir_ / "empty.ply"), "empty\\.ply: the cloud is empty");
  p = pcd("allnan.pcd", "nan 0 0 0 0 1 0.01 0\n", 1);
  CloudReadOptions o;
  o.skip_invalid_points = true;
  EXPECT_ERROR(InvalidInput, read_cloud(p, o), "empty \\(all 1 points are invalid\\)");
}

TEST_F(CloudIoErrors, PointCountsDisagree) {
  auto p = pcd("wh.pcd", "0 0 0 0 0 1 0.01 0\n", 1, "", "WIDTH 2\nHEIGHT 2\n");
  EXPECT_ERROR(ParseError, read_cloud(p),
               re(p) + " line 10: POINTS 1 disagrees with WIDTH x HEIGHT = 2 x 2 = 4");
  p = pcd("few.pcd",
          "0.0000 0.0000 0.0000 0.0000 0.0000 1.0000 0.0100 0\n"
          "0.0000 0.0000 0.0000 0.0000 0.0000 1.0000 0.0100 0\n",
          3);
  EXPECT_ERROR(ParseError, read_cloud(p),
               re(p) + " line 12: the data ends after 2 points, expected POINTS 3");
  p = pcd("many.pcd", "0 0 0 0 0 1 0.01 0\n0 0 0 0 0 1 0.01 0\n", 1);
  EXPECT_ERROR(ParseError, read_cloud(p), re(p) + " line 12: more data than POINTS 1");
  p = pcd("short.pcd", "0 0 0 0 0 1 0.01\n", 1);
  EXPECT_ERROR(ParseError, read_cloud(p), re(p) + " line 11: point 0: 7 values, expected 8");
  // Binary: too few and too many bytes for POINTS.
  std::string bytes = read_file_bytes(binary_pcd("b.pcd", CloudEncoding::binary));
  write_bytes(dir_ / "b.pcd", bytes.substr(0, bytes.size() - 10));
  EXPECT_ERROR(ParseError, read_cloud(dir_ / "b.pcd"),
               re((dir_ / "b.pcd").string()) + ": the binary data holds .* expected POINTS");
  write_bytes(dir_ / "b.pcd", bytes + "xx");
  EXPECT_ERROR(ParseError, read_cloud(dir_ / "b.pcd"), "2 bytes after the data of POINTS 5");
  // Absurd counts are refused before allocating.
  p = pcd("huge.pcd", "0 0 0 0 0 1 0.01 0\n", 1, "", "WIDTH 4000000000\nHEIGHT 1\n");
  write_text(
      p, read_file_bytes(p).replace(read_file_bytes(p).find("POINTS 1"), 8, "POINTS 4000000000"));
  EXPECT_ERROR(ParseError, read_cloud(p), re(p) + " line 11: POINTS 4000000000 is more than");
}

TEST_F(CloudIoErrors, BadTokens) {
  auto p = pcd("tok.pcd", "0 0 0 0 0 1 0.01 0\n0 0 abc 0 0 1 0.01 0\n", 2);
  EXPECT_ERROR(ParseError, read_cloud(p),
               re(p) + " line 12: point 1: field z: 'abc' is not a valid number");
  p = pcd("lab.pcd", "0 0 0 0 0 1 0.01 1.5\n", 1);
  EXPECT_ERROR(ParseError, read_cloud(p), re(p) + " line 11: point 0: field label: '1.5'");
  write_text(dir_ / "kw.pcd", "VERSION 0.7\nFIELDZ x y z\n");
  EXPECT_ERROR(ParseError, read_cloud(dir_ / "kw.pcd"),
               "kw\\.pcd line 2: unknown PCD header keyword 'FIELDZ'");
}

// A malformed label comment in a PLY cloud's header is named by its header line.
TEST_F(CloudIoErrors, PlyLabelCommentNamesItsLine) {
  write_text(dir_ / "c.ply",
             "ply\nformat ascii 1.0\ncomment written by hand\n"
             "comment partgrasp label 0 255 0 body\nelement vertex 1\nproperty float x\n"
             "property float y\nproperty float z\nend_header\n0 0 0\n");
  CloudReadOptions o;
  o.allow_missing_normals = true;
  EXPECT_ERROR(ParseError, read_cloud(dir_ / "c.ply", o),
               "c\\.ply line 4: malformed label comment 'partgrasp label 0 255 0 body'");
}

TEST_F(CloudIoErrors, LabelOutOfRange) {
  const auto p = pcd("lab.pcd", "0 0 0 0 0 1 0.01 0\n0 0 0 0 0 1 0.01 2\n", 2,
                     "# partgrasp label 0 255 0 0 body\n# partgrasp label 1 0 255 0 handle\n");
  EXPECT_ERROR(ParseError, read_cloud(p),
               re(p) + " line 14: point 1: label 2 out of range, the file names 2 labels");
  const auto q = pcd("lab2.pcd", "0 0 0 0 0 1 0.01 -2\n", 1);
  EXPECT_ERROR(ParseError, read_cloud(q), re(q) + " line 11: point 0: label -2, expected");
}

// SIZE, TYPE and COUNT need one value per field; the position fields need COUNT 1; the header
// must end in DATA. Each message names the file, the header line (or the field) and the rule.
TEST_F(CloudIoErrors, PcdHeaderCountsMustMatchTheFields) {
  const auto write = [&](const std::string& file, const std::string& size, const std::string& type,
                         const std::string& count,
                         const std::string& data = "DATA ascii\n0 0 0\n") {
    write_text(dir_ / file, "VERSION 0.7\nFIELDS x y z\n" + size + "\n" + type + "\n" + count +
                                "\nWIDTH 1\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\n" + data);
    return (dir_ / file).string();
  };
  CloudReadOptions o;
  o.allow_missing_normals = true;
  EXPECT_EQ(read_cloud(write("good.pcd", "SIZE 4 4 4", "TYPE F F F", "COUNT 1 1 1"), o).size(), 1u);
  auto p = write("size.pcd", "SIZE 4 4", "TYPE F F F", "COUNT 1 1 1");
  EXPECT_ERROR(ParseError, read_cloud(p, o),
               exactly(p + " line 3: SIZE has 2 values for 3 fields"));
  p = write("type.pcd", "SIZE 4 4 4", "TYPE F F F F", "COUNT 1 1 1");
  EXPECT_ERROR(ParseError, read_cloud(p, o),
               exactly(p + " line 4: TYPE has 4 values for 3 fields"));
  p = write("count.pcd", "SIZE 4 4 4", "TYPE F F F", "COUNT 1 1");
  EXPECT_ERROR(ParseError, read_cloud(p, o),
               exactly(p + " line 5: COUNT has 2 values for 3 fields"));
  p = write("xcount.pcd", "SIZE 4 4 4", "TYPE F F F", "COUNT 3 1 1", "DATA ascii\n0 0 0 0 0\n");
  EXPECT_ERROR(ParseError, read_cloud(p, o), exactly(p + ": field x has COUNT 3, expected 1"));
  p = write("nosize.pcd", "", "TYPE F F F", "COUNT 1 1 1");
  EXPECT_ERROR(ParseError, read_cloud(p, o),
               exactly(p + " line 10: the PCD header has no SIZE line (expected one size per "
                           "field)"));
  p = write("notype.pcd", "SIZE 4 4 4", "", "COUNT 1 1 1");
  EXPECT_ERROR(ParseError, read_cloud(p, o),
               exactly(p + " line 10: the PCD header has no TYPE line (expected one type per "
                           "field)"));
  p = write("nodata.pcd", "SIZE 4 4 4", "TYPE F F F", "COUNT 1 1 1", "");
  EXPECT_ERROR(ParseError, read_cloud(p, o),
               exactly(p + " line 9: the PCD header has no DATA line"));
}

// "partgrasp label" comments in a PCD header: malformed, or not numbered 0, 1, 2, ...
TEST_F(CloudIoErrors, PcdLabelCommentsMustBeWellFormedAndInOrder) {
  const std::string point = "0 0 0 0 0 1 0.01 0\n";
  auto p = pcd("first.pcd", point, 1, "# partgrasp label 1 255 0 0 body\n");
  EXPECT_ERROR(ParseError, read_cloud(p),
               exactly(p + " line 1: label comment for index 1, expected index 0 (labels must be "
                           "listed in order)"));
  p = pcd("second.pcd", point, 1,
          "# partgrasp label 0 255 0 0 body\n# partgrasp label 2 0 255 0 handle\n");
  EXPECT_ERROR(ParseError, read_cloud(p),
               exactly(p + " line 2: label comment for index 2, expected index 1 (labels must be "
                           "listed in order)"));
  p = pcd("colour.pcd", point, 1, "VERSION 0.7\n# partgrasp label 0 300 0 0 body\n");
  EXPECT_ERROR(ParseError, read_cloud(p),
               exactly(p + " line 2: malformed label comment ' partgrasp label 0 300 0 0 body', "
                           "expected 'partgrasp label <index> <r> <g> <b> <name>'"));
}

// PLY header errors through the cloud reader, from memory: the file as given and the line.
TEST_F(CloudIoErrors, PlyHeaderErrorsNameTheLine) {
  EXPECT_ERROR(ParseError, parse_cloud("plx\nformat ascii 1.0\nend_header\n", ".ply", "in/c.ply"),
               exactly("in/c.ply line 1: expected 'ply' as the first line (not a PLY file)"));
  EXPECT_ERROR(ParseError,
               parse_cloud("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                           "property quad y\nend_header\n",
                           ".ply", "in/c.ply"),
               exactly("in/c.ply line 5: unknown property type 'quad'"));
  EXPECT_ERROR(ParseError,
               parse_cloud("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", ".ply",
                           "in/c.ply"),
               exactly("in/c.ply line 4: the header has no end_header line"));
}

TEST_F(CloudIoErrors, CorruptLzfAndGzip) {
  std::string bytes = read_file_bytes(binary_pcd("c.pcd", CloudEncoding::binary_compressed));
  const std::size_t body = bytes.find("DATA binary_compressed\n") + 23;
  bytes[body + 8] = static_cast<char>(0x3f);  // first control byte: a reference before the start
  write_bytes(dir_ / "c.pcd", bytes);
  EXPECT_ERROR(ParseError, read_cloud(dir_ / "c.pcd"),
               re((dir_ / "c.pcd").string()) + ": corrupt LZF data at byte offset 0");
  const std::string gz = zlib_gzip(read_file_bytes(binary_pcd("g.pcd", CloudEncoding::binary)));
  write_bytes(dir_ / "g.pcd.gz", gz.substr(0, gz.size() - 20));
  EXPECT_ERROR(ParseError, read_cloud(dir_ / "g.pcd.gz"),
               re((dir_ / "g.pcd.gz").string()) + ": truncated gzip data at byte offset");
  // Declared compressed size larger than the file.
  bytes = read_file_bytes(binary_pcd("d.pcd", CloudEncoding::binary_compressed));
  write_bytes(dir_ / "d.pcd", bytes.substr(0, bytes.size() - 1));
  EXPECT_ERROR(ParseError, read_cloud(dir_ / "d.pcd"), "compressed bytes declared, .* present");
  // Sizes that LZF cannot produce (more than 88-fold) are refused before allocating.
  std::string bomb =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 100000\n"
      "HEIGHT 10\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1000000\nDATA binary_compressed\n";
  const std::uint32_t sizes[2] = {4, 12000000};
  bomb.append(reinterpret_cast<const char*>(sizes), 8);
  bomb += std::string("\x00\x00\xe0\xff", 4);
  write_bytes(dir_ / "bomb.pcd", bomb);
  EXPECT_ERROR(ParseError, read_cloud(dir_ / "bomb.pcd"),
               re((dir_ / "bomb.pcd").string()) +
                   ": corrupt LZF data: 4 compressed bytes cannot decode to the declared 12000000");
}

}  // namespace
}  // namespace partgrasp

namespace partgrasp {
namespace {

// Damaged files (flipped bytes, cuts) must end in a partgrasp::Error or a valid cloud, nothing
// else: no crash, no std:: exception, no huge allocation.
TEST(CloudIo, DamagedFilesThrowOnlyPartgraspErrors) {
  TempDir dir;
  const SurfelCloud c = sample_cloud(12);
  std::mt19937 rng(4321);
  const std::pair<const char*, CloudEncoding> files[] = {
      {"a.pcd", CloudEncoding::ascii},
      {"b.pcd", CloudEncoding::binary},
      {"c.pcd", CloudEncoding::binary_compressed},
      {"a.ply", CloudEncoding::ascii},
      {"b.ply", CloudEncoding::binary_big_endian}};
  for (const auto& [file, encoding] : files) {
    write_cloud(c, dir / file, {encoding});
    const std::string good = read_file_bytes(dir / file);
    const std::string format = format_extension(file);
    int errors = 0;
    for (int trial = 0; trial < 400; ++trial) {
      const std::string bad = test::damage(good, rng);
      try {
        CloudReadOptions o;
        o.allow_missing_normals = trial % 2 == 0;
        o.skip_invalid_points = trial % 3 == 0;
        o.label_colors = trial % 5 == 0 ? LabelColorMode::clean : LabelColorMode::none;
        parse_cloud(bad, format, file, o);
      } catch (const Error&) {
        ++errors;
      } catch (const std::exception& e) {
        ADD_FAILURE() << file << " trial " << trial << ": " << typeid(e).name() << ": " << e.what();
      }
    }
    EXPECT_GT(errors, 100) << file;
  }
}

}  // namespace
}  // namespace partgrasp
