#include "partgrasp/engine/file_bytes.hpp"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "io_test_helpers.hpp"
#include "partgrasp/engine/error.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

using test::re;
using test::TempDir;
using test::write_bytes;
using test::zlib_gzip;

// Bytes of every value, including NULs and the gzip magic in the middle.
std::string binary_sample(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::string s(n, '\0');
  for (char& c : s) c = static_cast<char>(rng() & 0xff);
  return s;
}

TEST(FileBytes, ReadsPlainFilesAsTheyAre) {
  TempDir dir;
  const std::string data = binary_sample(10000, 1) + "\x1f\x8b" + "tail";
  write_bytes(dir / "plain.bin", data);
  EXPECT_EQ(read_file_bytes(dir / "plain.bin"), data);
  write_bytes(dir / "empty.off", "");
  EXPECT_EQ(read_file_bytes(dir / "empty.off"), "");
}

TEST(FileBytes, InflatesGzipWhateverTheName) {
  TempDir dir;
  std::string text;
  for (int i = 0; i < 20000; ++i) text += std::to_string(i * 7) + " 0.5 -1.25\n";
  write_bytes(dir / "a.off.gz", zlib_gzip(text));
  write_bytes(dir / "a.off", zlib_gzip(text, 1));  // gzip content under a plain name
  EXPECT_EQ(read_file_bytes(dir / "a.off.gz"), text);
  EXPECT_EQ(read_file_bytes(dir / "a.off"), text);
  // Incompressible data too.
  const std::string noise = binary_sample(300000, 2);
  write_bytes(dir / "noise.gz", zlib_gzip(noise));
  EXPECT_EQ(read_file_bytes(dir / "noise.gz"), noise);
}

TEST(FileBytes, JoinsConcatenatedGzipMembers) {
  TempDir dir;
  write_bytes(dir / "two.gz", zlib_gzip("first part\n") + zlib_gzip("second part\n"));
  EXPECT_EQ(read_file_bytes(dir / "two.gz"), "first part\nsecond part\n");
}

TEST(FileBytes, GzipBytesRoundTripsThroughZlib) {
  const std::string data = binary_sample(200000, 3) + std::string(100000, 'a');
  const std::string gz = gzip_bytes(data);
  ASSERT_TRUE(is_gzip(gz));
  EXPECT_LT(gz.size(), data.size());
  EXPECT_EQ(gunzip_bytes(gz, "mem"), data);
  EXPECT_EQ(gunzip_bytes(gzip_bytes(""), "mem"), "");
}

TEST(FileBytes, MissingFileIsCannotOpen) {
  TempDir dir;
  const auto path = dir / "nope.off";
  EXPECT_ERROR(ParseError, read_file_bytes(path), re(path.string()) + ": cannot open");
  EXPECT_ERROR(ParseError, read_file_bytes(dir.path()), "cannot open");
}

TEST(FileBytes, TruncatedGzipNamesFileAndOffset) {
  TempDir dir;
  std::string text;
  for (int i = 0; i < 5000; ++i) text += "line " + std::to_string(i) + "\n";
  const std::string gz = zlib_gzip(text);
  const auto path = dir / "cut.seg.gz";
  write_bytes(path, gz.substr(0, gz.size() / 2));
  EXPECT_ERROR(ParseError, read_file_bytes(path),
               re(path.string()) + ": truncated gzip data at byte offset [0-9]+");
  // Cut inside the trailer only (the deflate data is whole).
  write_bytes(path, gz.substr(0, gz.size() - 3));
  EXPECT_ERROR(ParseError, read_file_bytes(path), "truncated gzip data at byte offset");
  // Only the magic.
  write_bytes(path, gz.substr(0, 2));
  EXPECT_ERROR(ParseError, read_file_bytes(path), "truncated gzip data at byte offset");
}

TEST(FileBytes, CorruptGzipNamesFileAndOffset) {
  TempDir dir;
  std::string text;
  for (int i = 0; i < 5000; ++i) text += "vertex " + std::to_string(i) + "\n";
  std::string gz = zlib_gzip(text);
  const auto path = dir / "bad.off.gz";
  // A bad block type in the first deflate header (byte 10 follows the 10-byte gzip header).
  std::string bad = gz;
  bad[10] = static_cast<char>(0x07);  // BFINAL=1, BTYPE=11 (reserved)
  write_bytes(path, bad);
  EXPECT_ERROR(ParseError, read_file_bytes(path),
               re(path.string()) + ": corrupt gzip data at byte offset [0-9]+: ");
  // A wrong CRC in the trailer.
  bad = gz;
  bad[bad.size() - 6] = static_cast<char>(bad[bad.size() - 6] ^ 0x55);
  write_bytes(path, bad);
  EXPECT_ERROR(ParseError, read_file_bytes(path), "corrupt gzip data at byte offset [0-9]+");
  // Garbage after a complete member.
  write_bytes(path, gz + "garbage");
  EXPECT_ERROR(ParseError, read_file_bytes(path),
               "corrupt gzip data at byte offset " + std::to_string(gz.size()) + ": trailing");
}

TEST(FileBytes, RefusesOutputAboveTheLimit) {
  TempDir dir;
  const std::string zeros(1 << 20, '\0');  // 1 MiB inflating from about 1 KiB
  const auto path = dir / "bomb.gz";
  write_bytes(path, zlib_gzip(zeros));
  EXPECT_ERROR(ParseError, read_file_bytes(path, 1000),
               re(path.string()) + ": gzip data inflates to more than 1000 bytes");
  EXPECT_EQ(read_file_bytes(path, zeros.size()).size(), zeros.size());  // exactly at the limit
  EXPECT_ERROR(ParseError, read_file_bytes(path, zeros.size() - 1), "inflates to more than");
  EXPECT_EQ(kMaxInflatedBytes, std::uint64_t{4} << 30);
}

TEST(FileBytes, ExtensionsWithoutCompression) {
  EXPECT_EQ(strip_compression_extension("a/b/x.off.gz"), std::filesystem::path("a/b/x.off"));
  EXPECT_EQ(strip_compression_extension("x.off"), std::filesystem::path("x.off"));
  EXPECT_EQ(format_extension("X.OFF.GZ"), ".off");
  EXPECT_EQ(format_extension("cloud.pcd"), ".pcd");
  EXPECT_EQ(format_extension("noext"), "");
  EXPECT_EQ(format_extension("only.gz"), "");
  EXPECT_TRUE(has_gzip_extension("m.Ply.Gz"));
  EXPECT_FALSE(has_gzip_extension("m.ply"));
}

TEST(LineCursor, NumbersLinesAndHandlesLineEnds) {
  const std::string text = "first\r\n# comment only\n\n  value 3 # trailing\r\nlast";
  LineCursor cur(text, "t.txt");
  std::string_view line;
  ASSERT_TRUE(cur.next(line));
  EXPECT_EQ(line, "first");
  EXPECT_EQ(cur.line_number(), 1);
  ASSERT_TRUE(cur.next_content(line));
  EXPECT_EQ(line, "  value 3 ");
  EXPECT_EQ(cur.line_number(), 4);
  ASSERT_TRUE(cur.next_content(line));
  EXPECT_EQ(line, "last");
  EXPECT_EQ(cur.line_number(), 5);
  EXPECT_TRUE(cur.at_end());
  EXPECT_FALSE(cur.next(line));
  EXPECT_ERROR(ParseError, cur.fail("bad thing"), "^t\\.txt line 5: bad thing$");
  try {
    cur.fail("x");
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), "t.txt");
    EXPECT_EQ(e.line(), 5);
  }
  LineCursor offset(text, "t.txt", 10);
  ASSERT_TRUE(offset.next(line));
  EXPECT_EQ(offset.line_number(), 10);
}

TEST(Tokens, SplitsOnBlanks) {
  Tokens tok(" \t a  bb\tccc \r");
  std::string_view t;
  std::vector<std::string> got;
  while (tok.next(t)) got.emplace_back(t);
  EXPECT_EQ(got, (std::vector<std::string>{"a", "bb", "ccc"}));
  Tokens rest("x  rest of line ");
  ASSERT_TRUE(rest.next(t));
  EXPECT_EQ(rest.rest(), "rest of line ");
  EXPECT_TRUE(Tokens("  \t ").empty());
}

TEST(ParseNumber, WholeTokensOnly) {
  float f = 0;
  double d = 0;
  std::int64_t i = 0;
  std::int32_t i32 = 0;
  EXPECT_TRUE(parse_number("0.1", f));
  EXPECT_EQ(f, 0.1f);
  EXPECT_TRUE(parse_number("+2.5e-3", d));
  EXPECT_EQ(d, 2.5e-3);
  EXPECT_TRUE(parse_number("-17", i));
  EXPECT_EQ(i, -17);
  EXPECT_TRUE(parse_number("nan", f));
  EXPECT_TRUE(std::isnan(f));
  EXPECT_TRUE(parse_number("-inf", d));
  EXPECT_TRUE(std::isinf(d));
  EXPECT_FALSE(parse_number("1.5x", d));
  EXPECT_FALSE(parse_number("", d));
  EXPECT_FALSE(parse_number("+-1", d));
  EXPECT_FALSE(parse_number("1.0", i));
  EXPECT_FALSE(parse_number("3000000000", i32));
  EXPECT_TRUE(parse_number("3000000000", i));
  EXPECT_EQ(quote_token("ab\x01"), "'ab\\x01'");
}

}  // namespace
}  // namespace partgrasp
