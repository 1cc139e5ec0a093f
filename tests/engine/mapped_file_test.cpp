#include "partgrasp/engine/mapped_file.hpp"

#include <filesystem>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "io_test_helpers.hpp"
#include "partgrasp/engine/error.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

using test::TempDir;
using test::write_bytes;

TEST(MappedFile, ViewsTheFileBytes) {
  TempDir dir;
  std::mt19937 rng(3);
  std::string data(70000, '\0');  // more than a page, not a multiple of one
  for (char& c : data) c = char(rng() & 0xff);
  write_bytes(dir / "data.bin", data);
  const auto file = MappedFile::open(dir / "data.bin");
  EXPECT_EQ(file->bytes(), data);
  EXPECT_EQ(file->path(), (dir / "data.bin").string());
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(file->bytes().data()) % 4096, 0u);  // page aligned
}

TEST(MappedFile, OutlivesTheFileName) {
  // The mapping holds the pages, so removing (or atomically replacing) the file under a running
  // batch does not change what it reads.
  TempDir dir;
  write_bytes(dir / "data.bin", "first version");
  const auto file = MappedFile::open(dir / "data.bin");
  std::filesystem::remove(dir / "data.bin");
  write_bytes(dir / "data.bin", "second version, longer");
  EXPECT_EQ(file->bytes(), "first version");
}

TEST(MappedFile, EmptyFileIsAnEmptyView) {
  TempDir dir;
  write_bytes(dir / "empty.bin", "");
  EXPECT_TRUE(MappedFile::open(dir / "empty.bin")->bytes().empty());
}

TEST(MappedFile, MissingFileOrFolderIsAParseErrorNamingIt) {
  TempDir dir;
  for (const auto& p : {dir / "missing.bin", dir.path()}) {
    try {
      MappedFile::open(p);
      FAIL() << "no error for " << p;
    } catch (const ParseError& e) {
      EXPECT_EQ(e.file(), p.string());
      EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace partgrasp
