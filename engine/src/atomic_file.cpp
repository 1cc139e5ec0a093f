#include "partgrasp/engine/atomic_file.hpp"

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <streambuf>
#include <string>
#include <system_error>

#include <unistd.h>

#include "partgrasp/engine/error.hpp"

namespace partgrasp {
namespace fs = std::filesystem;

namespace {

// The fault hook of the kill-mid-write test (docs/fuzzing.md): with
// PARTGRASP_TEST_ABORT_AFTER_BYTES=N in the environment, a write ends the process with
// std::abort(), as a kill would, once N bytes have reached the temporary file.
std::optional<std::uint64_t> abort_after_bytes() {
  const char* text = std::getenv("PARTGRASP_TEST_ABORT_AFTER_BYTES");
  if (text == nullptr) return std::nullopt;
  std::uint64_t n = 0;
  const char* end = text + std::strlen(text);
  if (std::from_chars(text, end, n).ptr != end) return std::nullopt;
  return n;
}

// Passes bytes on to `sink` until `left` runs out, then flushes and aborts.
class AbortingBuffer : public std::streambuf {
 public:
  AbortingBuffer(std::streambuf* sink, std::uint64_t left) : sink_(sink), left_(left) {}

 protected:
  int_type overflow(int_type c) override {
    if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
    if (left_ == 0) abort_now();
    --left_;
    return sink_->sputc(traits_type::to_char_type(c));
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    const std::streamsize now = std::streamsize(std::min<std::uint64_t>(std::uint64_t(n), left_));
    const std::streamsize put = sink_->sputn(s, now);
    left_ -= std::uint64_t(put);
    if (now < n) abort_now();
    return put;
  }
  int sync() override { return sink_->pubsync(); }

 private:
  [[noreturn]] void abort_now() {
    sink_->pubsync();
    std::abort();
  }
  std::streambuf* sink_;
  std::uint64_t left_;
};

}  // namespace

fs::path temporary_path_for(const fs::path& path) {
  static std::atomic<unsigned> counter{0};
  fs::path tmp = path;
  tmp += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  return tmp;
}

void commit_temporary(const fs::path& tmp, const fs::path& path) {
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw Error(path.string() + ": cannot replace the file: " + ec.message());
  }
}

void write_atomically(const fs::path& path, const std::function<void(std::ostream&)>& write) {
  if (path.has_parent_path() && !fs::exists(path.parent_path()))
    throw Error(path.string() + ": folder " + path.parent_path().string() + " does not exist");
  const fs::path tmp = temporary_path_for(path);
  try {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(path.string() + ": cannot open " + tmp.string() + " for writing");
    if (const auto limit = abort_after_bytes()) {
      AbortingBuffer buffer(out.rdbuf(), *limit);
      std::ostream limited(&buffer);
      write(limited);
      limited.flush();
    } else {
      write(out);
    }
    out.flush();
    if (!out) throw Error(path.string() + ": write failed (disk full?)");
    out.close();
    if (!out) throw Error(path.string() + ": write failed on close");
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  commit_temporary(tmp, path);
}

void write_file_atomically(const fs::path& path, std::span<const char> bytes) {
  write_atomically(path, [&](std::ostream& out) {
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  });
}

void make_output_folder(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error("cannot create the folder " + dir.string() + ": " + ec.message());
}

}  // namespace partgrasp
