#include "partgrasp/engine/atomic_file.hpp"

#include <atomic>
#include <fstream>
#include <string>
#include <system_error>

#include <unistd.h>

#include "partgrasp/engine/error.hpp"

namespace partgrasp {
namespace fs = std::filesystem;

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
    write(out);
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
