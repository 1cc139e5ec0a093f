// Helpers for the reader and writer tests: checked exceptions and gzip made with zlib itself
// (independent of the engine's own gzip code).
#pragma once

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include <gtest/gtest.h>
#include <zlib.h>

#include "test_support.hpp"

namespace partgrasp::test {

// A damaged copy of `good`: one to four random edits (a byte flipped to anything, a byte set to
// a character that parses as part of a number, a cut, an inserted digit/sign/newline/space).
template <class Rng>
std::string damage(const std::string& good, Rng& rng) {
  std::string bad = good;
  const int edits = 1 + static_cast<int>(rng() % 4);
  for (int e = 0; e < edits; ++e) {
    const std::size_t at = rng() % bad.size();
    switch (rng() % 4) {
      case 0:
        bad[at] = static_cast<char>(rng() & 0xff);
        break;
      case 1:
        bad[at] = "0123456789 \n-.e#x"[rng() % 17];
        break;
      case 2:
        bad.resize(at + 1);
        break;
      default:
        bad.insert(at, 1, "9-\n "[rng() % 4]);
        break;
    }
  }
  return bad;
}

// Expects E whose message matches `pattern` (ECMAScript regex, searched).
#define EXPECT_ERROR(E, statement, pattern)                                      \
  do {                                                                           \
    const std::string msg_ = ::partgrasp::test::error_of<E>([&] { statement; }); \
    EXPECT_TRUE(std::regex_search(msg_, std::regex(pattern)))                    \
        << "message: " << msg_ << "\nexpected to match: " << (pattern);          \
  } while (0)

// One gzip member made with zlib's deflateInit2 (window bits 15 + 16 = gzip wrapper).
inline std::string zlib_gzip(const std::string& data, int level = 9) {
  z_stream zs{};
  if (deflateInit2(&zs, level, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK) return {};
  std::string out(deflateBound(&zs, static_cast<uLong>(data.size())) + 32, '\0');
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  zs.avail_in = static_cast<uInt>(data.size());
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = static_cast<uInt>(out.size());
  const int rc = deflate(&zs, Z_FINISH);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  EXPECT_EQ(rc, Z_STREAM_END);
  return out;
}

inline void write_bytes(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// Regex-escapes a path so it can be part of a pattern.
inline std::string re(const std::string& s) {
  static const std::regex special(R"([.^$|()\[\]{}*+?\\])");
  return std::regex_replace(s, special, R"(\$&)");
}

// A pattern that matches exactly `message`, the whole of it.
inline std::string exactly(const std::string& message) {
  std::string pattern = "^";  // built with += (GCC 12 warns on "^" + std::string&&)
  pattern += re(message);
  pattern += '$';
  return pattern;
}

}  // namespace partgrasp::test
