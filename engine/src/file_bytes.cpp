#include "partgrasp/engine/file_bytes.hpp"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <fstream>
#include <limits>

#include <zlib.h>

#include "partgrasp/engine/error.hpp"

namespace partgrasp {
namespace fs = std::filesystem;

namespace {

// zlib counts bytes in uInt; feed and drain it in pieces well below that.
constexpr std::size_t kZlibChunk = std::size_t{1} << 30;

std::uint32_t read_le32(const unsigned char* p) {
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
         std::uint32_t(p[3]) << 24;
}

// Owns a z_stream set up for inflating gzip members.
struct Inflater {
  z_stream zs{};
  Inflater() {
    if (inflateInit2(&zs, 16 + MAX_WBITS) != Z_OK) throw Error("zlib: inflateInit2 failed");
  }
  ~Inflater() { inflateEnd(&zs); }
  Inflater(const Inflater&) = delete;
  Inflater& operator=(const Inflater&) = delete;
};

struct Deflater {
  z_stream zs{};
  explicit Deflater(int level) {
    if (deflateInit2(&zs, std::clamp(level, 0, 9), Z_DEFLATED, 16 + MAX_WBITS, 8,
                     Z_DEFAULT_STRATEGY) != Z_OK)
      throw Error("zlib: deflateInit2 failed");
  }
  ~Deflater() { deflateEnd(&zs); }
  Deflater(const Deflater&) = delete;
  Deflater& operator=(const Deflater&) = delete;
};

}  // namespace

bool is_gzip(std::string_view bytes) {
  return bytes.size() >= 2 && static_cast<unsigned char>(bytes[0]) == 0x1f &&
         static_cast<unsigned char>(bytes[1]) == 0x8b;
}

std::string gunzip_bytes(std::string_view gz, const std::string& name, std::uint64_t max_inflated) {
  const auto* base = reinterpret_cast<const unsigned char*>(gz.data());
  const std::size_t total = gz.size();
  std::string out;
  // The trailer's ISIZE (size mod 2^32 of the last member) is a good first guess for one member.
  if (total >= 18) {
    // The trailer can lie: deflate never expands beyond about 1032:1, so cap the guess there.
    const std::uint64_t hint = read_le32(base + total - 4);
    out.reserve(static_cast<std::size_t>(
        std::min<std::uint64_t>({hint, std::uint64_t{total} * 1032, max_inflated})));
  }

  Inflater inf;
  z_stream& zs = inf.zs;
  std::size_t in_pos = 0;       // bytes of `gz` handed to zlib so far
  bool member_started = false;  // inside a member that has not ended yet
  auto offset = [&] { return in_pos - zs.avail_in; };

  for (;;) {
    if (zs.avail_in == 0 && in_pos < total) {
      const std::size_t n = std::min(kZlibChunk, total - in_pos);
      zs.next_in = const_cast<unsigned char*>(base + in_pos);
      zs.avail_in = static_cast<uInt>(n);
      in_pos += n;
    }
    if (zs.avail_in == 0 && in_pos >= total) {
      if (member_started || total == 0)
        throw ParseError(name, 0,
                         "truncated gzip data at byte offset " + std::to_string(offset()) +
                             ": the stream ends before its end marker");
      return out;
    }
    if (!member_started) {
      // A new member must start with the magic; anything else after a member is garbage.
      const std::size_t at = offset();
      if (at + 2 > total || base[at] != 0x1f || base[at + 1] != 0x8b)
        throw ParseError(name, 0,
                         "corrupt gzip data at byte offset " + std::to_string(at) +
                             ": trailing bytes after the end of the gzip stream");
      member_started = true;
    }

    // Grow the output and let zlib write into its tail.
    // One byte beyond the limit is allowed into the buffer so that reaching it can be told.
    const std::size_t old_size = out.size();
    const std::size_t room = static_cast<std::size_t>(std::min<std::uint64_t>(
        {std::max<std::uint64_t>(old_size, 1 << 16), kZlibChunk, max_inflated + 1 - old_size}));
    out.resize(old_size + room);
    zs.next_out = reinterpret_cast<unsigned char*>(out.data() + old_size);
    zs.avail_out = static_cast<uInt>(room);
    const int rc = inflate(&zs, Z_NO_FLUSH);
    out.resize(old_size + (room - zs.avail_out));
    if (out.size() > max_inflated)
      throw ParseError(name, 0,
                       "gzip data inflates to more than " + std::to_string(max_inflated) +
                           " bytes, the limit (refusing a possible decompression bomb)");

    if (rc == Z_STREAM_END) {
      member_started = false;
      if (inflateReset(&zs) != Z_OK) throw Error("zlib: inflateReset failed");
      continue;
    }
    if (rc == Z_DATA_ERROR || rc == Z_NEED_DICT)
      throw ParseError(name, 0,
                       "corrupt gzip data at byte offset " + std::to_string(offset()) + ": " +
                           (zs.msg ? zs.msg : "invalid deflate data"));
    if (rc == Z_MEM_ERROR) throw Error(name + ": out of memory while inflating gzip data");
    if (rc == Z_BUF_ERROR && zs.avail_in == 0 && in_pos >= total)
      throw ParseError(name, 0,
                       "truncated gzip data at byte offset " + std::to_string(offset()) +
                           ": the stream ends before its end marker");
    if (rc != Z_OK && rc != Z_BUF_ERROR)
      throw ParseError(name, 0,
                       "corrupt gzip data at byte offset " + std::to_string(offset()) +
                           ": zlib error " + std::to_string(rc));
  }
}

std::string read_file_bytes(const fs::path& path, std::uint64_t max_inflated) {
  const std::string name = path.string();
  std::ifstream in(path, std::ios::binary);
  std::error_code ec;
  if (!in || fs::is_directory(path, ec))
    throw ParseError(name, 0, "cannot open the file for reading");
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  in.seekg(0, std::ios::beg);
  if (size < 0) throw ParseError(name, 0, "cannot open the file: its size is unknown");
  std::string bytes(static_cast<std::size_t>(size), '\0');
  if (size > 0 && !in.read(bytes.data(), size))
    throw ParseError(name, 0,
                     "cannot read the file (read " + std::to_string(in.gcount()) + " of " +
                         std::to_string(size) + " bytes)");
  if (is_gzip(bytes)) return gunzip_bytes(bytes, name, max_inflated);
  return bytes;
}

std::string gzip_bytes(std::string_view data, int level) {
  Deflater def(level);
  z_stream& zs = def.zs;
  std::string out;
  out.reserve(std::min<std::size_t>(data.size() / 2 + 64, kZlibChunk));
  std::size_t in_pos = 0;
  for (;;) {
    if (zs.avail_in == 0 && in_pos < data.size()) {
      const std::size_t n = std::min(kZlibChunk, data.size() - in_pos);
      zs.next_in = reinterpret_cast<unsigned char*>(const_cast<char*>(data.data() + in_pos));
      zs.avail_in = static_cast<uInt>(n);
      in_pos += n;
    }
    const bool last = in_pos >= data.size();
    const std::size_t old_size = out.size();
    const std::size_t room = std::max<std::size_t>(1 << 16, std::min(old_size, kZlibChunk));
    out.resize(old_size + room);
    zs.next_out = reinterpret_cast<unsigned char*>(out.data() + old_size);
    zs.avail_out = static_cast<uInt>(room);
    const int rc = deflate(&zs, last ? Z_FINISH : Z_NO_FLUSH);
    out.resize(old_size + (room - zs.avail_out));
    if (rc == Z_STREAM_END) return out;
    if (rc != Z_OK && rc != Z_BUF_ERROR) throw Error("zlib: deflate failed");
  }
}

bool has_gzip_extension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".gz";
}

fs::path strip_compression_extension(const fs::path& path) {
  if (!has_gzip_extension(path)) return path;
  fs::path stripped = path;
  stripped.replace_extension();
  return stripped;
}

std::string format_extension(const fs::path& path) {
  std::string ext = strip_compression_extension(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

// ---- LineCursor ------------------------------------------------------------------------------

LineCursor::LineCursor(std::string_view text, std::string file, std::int64_t first_line)
    : text_(text), file_(std::move(file)), line_(first_line - 1) {}

bool LineCursor::next(std::string_view& line) {
  if (pos_ >= text_.size()) return false;
  const char* begin = text_.data() + pos_;
  const std::size_t left = text_.size() - pos_;
  const void* nl = std::memchr(begin, '\n', left);
  std::size_t len = nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - begin) : left;
  pos_ += nl ? len + 1 : len;
  if (len > 0 && begin[len - 1] == '\r') --len;
  line = std::string_view(begin, len);
  ++line_;
  return true;
}

bool LineCursor::next_content(std::string_view& line, char comment) {
  while (next(line)) {
    if (comment != 0) {
      const std::size_t c = line.find(comment);
      if (c != std::string_view::npos) line = line.substr(0, c);
    }
    if (!Tokens(line).empty()) return true;
  }
  return false;
}

void LineCursor::fail(const std::string& what) const {
  throw ParseError(file_, line_, what);
}

// ---- Tokens ----------------------------------------------------------------------------------

namespace {
inline bool is_blank(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}
}  // namespace

bool Tokens::next(std::string_view& token) {
  std::size_t i = 0;
  const std::size_t n = rest_.size();
  while (i < n && is_blank(rest_[i])) ++i;
  if (i == n) {
    rest_ = {};
    return false;
  }
  std::size_t j = i;
  while (j < n && !is_blank(rest_[j])) ++j;
  token = rest_.substr(i, j - i);
  rest_.remove_prefix(j);
  return true;
}

std::string_view Tokens::rest() {
  std::size_t i = 0;
  while (i < rest_.size() && is_blank(rest_[i])) ++i;
  rest_.remove_prefix(i);
  return rest_;
}

std::string join_names(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

std::string shortest_text(double value) {
  char buf[32];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, value).ptr);
}

std::string quote_token(std::string_view token) {
  constexpr std::size_t kMax = 40;
  std::string s = "'";
  for (std::size_t i = 0; i < token.size() && i < kMax; ++i) {
    const unsigned char c = static_cast<unsigned char>(token[i]);
    if (std::isprint(c)) {
      s += static_cast<char>(c);
    } else {
      static constexpr char kHex[] = "0123456789abcdef";
      s += "\\x";
      s += kHex[c >> 4];
      s += kHex[c & 15];
    }
  }
  if (token.size() > kMax) s += "...";
  return s + "'";
}

}  // namespace partgrasp
