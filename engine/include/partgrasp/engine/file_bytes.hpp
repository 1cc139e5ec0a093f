// Whole-file input for the readers: gzip inflated transparently, text walked line by line with
// 1-based line numbers, numbers parsed without allocating.
//
// Every reader of partgrasp starts from read_file_bytes(): a file that starts with the gzip magic
// (1f 8b) is inflated whatever its name says, so "cup.off.gz", "cup.off" holding gzip data and a
// plain "cup.off" all read the same. The format comes from the name with any compression
// extension stripped (format_extension("cup.off.gz") == ".off").
#pragma once

#include <charconv>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace partgrasp {

// The most bytes read_file_bytes() will inflate from one gzip file (4 GiB). A file that would
// inflate to more is refused with a ParseError: a decompression bomb, or data far beyond what any
// reader here can hold in memory.
inline constexpr std::uint64_t kMaxInflatedBytes = std::uint64_t{4} << 30;

// True when `bytes` starts with the gzip magic 1f 8b.
bool is_gzip(std::string_view bytes);

// Reads the whole file. When it starts with the gzip magic it is inflated (concatenated gzip
// members are joined, as gzip does). Throws ParseError:
//  - "cannot open" (line 0) when the file is missing or unreadable;
//  - "truncated gzip data at byte offset N" / "corrupt gzip data at byte offset N: <zlib's
//    reason>" (offsets into the compressed file) for a damaged stream or trailing garbage;
//  - "inflates to more than <max_inflated> bytes" for output above the limit.
std::string read_file_bytes(const std::filesystem::path& path,
                            std::uint64_t max_inflated = kMaxInflatedBytes);

// Inflates a gzip stream held in memory; `name` is the file named by errors. Same errors and
// limit as read_file_bytes().
std::string gunzip_bytes(std::string_view gz, const std::string& name,
                         std::uint64_t max_inflated = kMaxInflatedBytes);

// Compresses `data` into one gzip member (level 0..9; zlib's default is 6). Writers use it for
// targets named "*.gz".
std::string gzip_bytes(std::string_view data, int level = 6);

// True when the last extension is ".gz" (any case).
bool has_gzip_extension(const std::filesystem::path& path);
// The path without a trailing ".gz": "x.off.gz" -> "x.off"; "x.off" -> "x.off".
std::filesystem::path strip_compression_extension(const std::filesystem::path& path);
// The format extension in lower case, after stripping ".gz": "X.OFF.gz" -> ".off"; "" if none.
std::string format_extension(const std::filesystem::path& path);

// Walks text line by line. A line ends at "\n" (a "\r" before it is dropped, so CRLF files read
// the same); the last line needs no end. The cursor keeps the 1-based number of the line last
// returned so that errors can name it. `text` must outlive the cursor.
class LineCursor {
 public:
  LineCursor(std::string_view text, std::string file, std::int64_t first_line = 1);

  // The next line without its end; false at the end of the text.
  bool next(std::string_view& line);
  // The next line that holds something besides blanks and a comment starting with `comment`
  // (0: no comment character); the comment is cut off. False at the end of the text.
  bool next_content(std::string_view& line, char comment = '#');

  // The number of the line last returned (first_line - 1 before the first call).
  std::int64_t line_number() const { return line_; }
  // Byte offset of the first byte not yet returned.
  std::size_t offset() const { return pos_; }
  std::string_view remaining() const { return text_.substr(pos_); }
  bool at_end() const { return pos_ >= text_.size(); }
  const std::string& file() const { return file_; }

  // Throws ParseError(file, line_number(), what).
  [[noreturn]] void fail(const std::string& what) const;

 private:
  std::string_view text_;
  std::string file_;
  std::size_t pos_ = 0;
  std::int64_t line_;  // number of the line last returned
};

// Splits one line into tokens separated by blanks (space, tab, \r, \v, \f) without allocating.
class Tokens {
 public:
  explicit Tokens(std::string_view line) : rest_(line) {}
  // The next token; false when only blanks are left.
  bool next(std::string_view& token);
  // What is left after skipping leading blanks ("" when nothing).
  std::string_view rest();
  bool empty() { return rest().empty(); }

 private:
  std::string_view rest_;
};

// Number parsing over a whole token with std::from_chars: true only when the entire token is a
// number of the type (a leading '+' is accepted; integers out of range fail). Floating-point
// tokens may be "nan", "inf" or "infinity" (any case): callers check finiteness themselves so
// that they can say which value was not finite.
template <class T>
bool parse_number(std::string_view token, T& value) {
  if (token.size() > 1 && token[0] == '+' && token[1] != '-') token.remove_prefix(1);
  const char* first = token.data();
  const char* last = first + token.size();
  if (first == last) return false;
  const auto [end, ec] = std::from_chars(first, last, value);
  return ec == std::errc() && end == last;
}

// The shortest text that parse_number reads back to the same double (std::to_chars): what the
// text writers (pose files, trajectories, timestamps) write.
std::string shortest_text(double value);

// "a, b, c": names listed in messages ("unknown category 'x' (known: a, b, c)").
std::string join_names(const std::vector<std::string>& names);

// A short, quoted, printable rendering of a token for error messages ("'abc'", cut at 40 chars).
std::string quote_token(std::string_view token);

}  // namespace partgrasp
