#include "test_support.hpp"

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <random>

#include <unistd.h>

namespace partgrasp::test {
namespace fs = std::filesystem;

static fs::path shared_dir() {
  if (const char* env = std::getenv("PARTGRASP_SHARED_DIR"); env && *env) return env;
  return PARTGRASP_SHARED_DIR;
}

std::optional<fs::path> psb_dir() {
  const fs::path p = shared_dir() / "data" / "psb";
  if (fs::exists(p / "categories.tsv")) return p;
  return std::nullopt;
}

std::optional<fs::path> bish_vectors_dir() {
  const fs::path p = shared_dir() / "data" / "bish-vectors";
  if (fs::exists(p / "rows.tsv")) return p;
  return std::nullopt;
}

fs::path test_data_dir() { return PARTGRASP_TEST_DATA_DIR; }

TempDir::TempDir(const std::string& tag) {
  static std::atomic<int> counter{0};
  path_ = fs::temp_directory_path() /
          (tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  fs::remove_all(path_);
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

}  // namespace partgrasp::test
