#include "partgrasp/engine/mapped_file.hpp"

#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "partgrasp/engine/error.hpp"

namespace partgrasp {

namespace {

// Closes the descriptor on every path out of open(); the mapping outlives it.
struct Descriptor {
  int fd = -1;
  ~Descriptor() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

std::shared_ptr<const MappedFile> MappedFile::open(const std::filesystem::path& path) {
  const std::string name = path.string();
  auto fail = [&](const std::string& why) -> std::shared_ptr<const MappedFile> {
    throw ParseError(name, 0, "cannot open: " + why);
  };
  Descriptor file{::open(name.c_str(), O_RDONLY | O_CLOEXEC)};
  if (file.fd < 0) return fail(std::strerror(errno));
  struct stat info {};
  if (::fstat(file.fd, &info) != 0) return fail(std::strerror(errno));
  if (!S_ISREG(info.st_mode)) return fail("not a regular file");
  const auto size = std::size_t(info.st_size);
  if (size == 0) return std::make_shared<const MappedFile>(Key{}, nullptr, 0, name);
  void* data = ::mmap(nullptr, size, PROT_READ, MAP_SHARED, file.fd, 0);
  if (data == MAP_FAILED) return fail(std::string("mmap: ") + std::strerror(errno));
  try {
    return std::make_shared<const MappedFile>(Key{}, data, size, name);  // ~MappedFile unmaps
  } catch (...) {
    ::munmap(data, size);
    throw;
  }
}

MappedFile::~MappedFile() {
  if (data_ != nullptr) ::munmap(const_cast<void*>(data_), size_);
}

}  // namespace partgrasp
