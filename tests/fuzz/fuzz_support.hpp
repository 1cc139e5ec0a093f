// Shared by the libFuzzer harnesses (docs/fuzzing.md): run one reader on the input and accept
// exactly two outcomes, a result or one of partgrasp's typed errors. Anything else — another
// exception, a sanitizer report, a crash, a hang, an allocation over -malloc_limit_mb — is a
// finding.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "partgrasp/engine/cloud_io.hpp"
#include "partgrasp/engine/error.hpp"

namespace partgrasp::fuzz {

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// This process's scratch folder, for the readers that take a path: under /dev/shm (memory) when
// it exists, made once, removed at exit.
inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    std::string pattern = std::filesystem::exists("/dev/shm") ? "/dev/shm/partgrasp-fuzz-XXXXXX"
                                                              : "/tmp/partgrasp-fuzz-XXXXXX";
    if (mkdtemp(pattern.data()) == nullptr) std::abort();
    std::atexit([] { std::filesystem::remove_all(scratch_dir()); });
    return std::filesystem::path(pattern);
  }();
  return dir;
}

// Writes `bytes` to scratch_dir() / name and returns the path.
inline std::filesystem::path write_scratch(const std::string& name, std::string_view bytes) {
  const std::filesystem::path path = scratch_dir() / name;
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(bytes.data(), std::streamsize(bytes.size()));
  return path;
}

// Calls parse(); swallows partgrasp::Error (ParseError, InvalidInput, ...) and lets everything
// else escape, which libFuzzer reports as a crash ("deadly signal" after std::terminate).
template <class Parse>
void expect_result_or_typed_error(Parse&& parse) {
  try {
    parse();
  } catch (const Error&) {
  }
}

// The cloud readers' harnesses: parse_cloud() with the options that reach the most code, varied
// with the input's size (missing normals allowed, invalid points skipped).
inline void parse_cloud_varied(const std::uint8_t* data, std::size_t size, const char* extension,
                               const char* name) {
  CloudReadOptions options;
  options.allow_missing_normals = (size % 2) == 0;
  options.skip_invalid_points = (size % 3) == 0;
  expect_result_or_typed_error([&] { parse_cloud(as_text(data, size), extension, name, options); });
}

}  // namespace partgrasp::fuzz
