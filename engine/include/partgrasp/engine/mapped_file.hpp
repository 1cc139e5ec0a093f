// A whole file mapped read-only into memory (POSIX mmap, MAP_SHARED).
//
// The part dataset is opened this way (part_dataset.hpp): its pages come from the page cache and
// are shared by every process that maps the same file, so eight batch workers on one machine
// hold one copy of the dataset, not eight. Nothing is read until a page is touched.
#pragma once

#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

namespace partgrasp {

class MappedFile {
 public:
  // Maps `path`. Throws ParseError(path, 0, "cannot open: REASON") when it cannot be opened or
  // mapped, or is not a regular file. An empty file maps to an empty view.
  static std::shared_ptr<const MappedFile> open(const std::filesystem::path& path);

  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  std::string_view bytes() const { return {static_cast<const char*>(data_), size_}; }
  const std::string& path() const { return path_; }

 private:
  // Only open() can make the key, so only open() constructs (through make_shared).
  class Key {
    friend class MappedFile;
    Key() = default;
  };

 public:
  MappedFile(Key, const void* data, std::size_t size, std::string path)
      : data_(data), size_(size), path_(std::move(path)) {}

 private:
  const void* data_ = nullptr;
  std::size_t size_ = 0;
  std::string path_;
};

}  // namespace partgrasp
