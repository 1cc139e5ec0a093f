#include "partgrasp/engine/labelled_folder.hpp"

#include <filesystem>

#include <gtest/gtest.h>

#include "io_test_helpers.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

namespace fs = std::filesystem;
using test::re;
using test::TempDir;
using test::write_bytes;
using test::write_text;
using test::zlib_gzip;

// DIR/<category>/<name>.pcd with decoys: hidden files and folders, other file types, a file at
// the top level. Files are created out of name order.
class LabelledFolder : public ::testing::Test {
 protected:
  void SetUp() override {
    mug_ = read_file_bytes(test::test_data_dir() / "io" / "mug_labelled.pcd");
    for (const char* c : {"mug", "bowl", ".git"}) fs::create_directories(dir_ / c);
    write_text(dir_ / "mug" / "zeta.pcd", mug_);
    write_bytes(dir_ / "mug" / "alpha.pcd.gz", zlib_gzip(mug_));
    write_text(dir_ / "mug" / "Beta.PCD", mug_);
    write_text(dir_ / "mug" / ".hidden.pcd", mug_);
    write_text(dir_ / "mug" / "notes.txt", "not a cloud");
    fs::create_directories(dir_ / "mug" / "sub.pcd");  // a folder named like a cloud
    write_text(dir_ / "bowl" / "b2.pcd", mug_);
    write_text(dir_ / "bowl" / "b10.pcd", mug_);
    write_text(dir_ / ".git" / "x.pcd", mug_);
    write_text(dir_ / "top.pcd", mug_);
  }
  std::string mug_;
  TempDir dir_;
};

TEST_F(LabelledFolder, ListsCloudsSortedByCategoryAndName) {
  const auto entries = list_labelled_folder(dir_.path());
  std::vector<std::string> got;
  for (const auto& e : entries) got.push_back(e.category + "/" + e.name);
  // Byte order (spec Q19): "B" < "a", "b10" < "b2".
  EXPECT_EQ(got,
            (std::vector<std::string>{"bowl/b10", "bowl/b2", "mug/Beta", "mug/alpha", "mug/zeta"}));
  EXPECT_EQ(entries[3].path, dir_ / "mug" / "alpha.pcd.gz");
}

TEST_F(LabelledFolder, LoadsAnEntryWithRgbLabels) {
  const auto entries = list_labelled_folder(dir_.path());
  for (const auto& e : entries) {
    SCOPED_TRACE(e.path.string());
    const CloudFile f = load_labelled_cloud(e);
    EXPECT_FALSE(f.had_normals);
    EXPECT_TRUE(f.had_labels);
    EXPECT_EQ(f.cloud.labels, (std::vector<std::int32_t>{0, 0, 1, 1, -1, 0}));
    EXPECT_EQ(f.cloud.label_set.size(), 2);
    EXPECT_EQ(f.cloud.radii[0], 0.005f);  // the reference's point_radius
  }
  // compat (Q6) changes nothing here: the only near-white colour is white itself.
  const CloudFile c =
      load_labelled_cloud(entries[0], labelled_cloud_options(LabelColorMode::compat));
  EXPECT_EQ(c.cloud.labels, (std::vector<std::int32_t>{0, 0, 1, 1, -1, 0}));
}

TEST_F(LabelledFolder, EmptyFolderListsNothing) {
  TempDir empty;
  EXPECT_TRUE(list_labelled_folder(empty.path()).empty());
}

TEST_F(LabelledFolder, MissingFolderAndAmbiguousNames) {
  EXPECT_ERROR(ParseError, list_labelled_folder(dir_ / "nope"),
               re((dir_ / "nope").string()) + ": cannot open the folder");
  EXPECT_ERROR(ParseError, list_labelled_folder(dir_ / "top.pcd"), "cannot open the folder");
  write_text(dir_ / "mug" / "alpha.pcd", mug_);
  EXPECT_ERROR(InvalidInput, list_labelled_folder(dir_.path()),
               "category mug holds both alpha\\.pcd and alpha\\.pcd\\.gz");
}

TEST_F(LabelledFolder, BadCloudNamesItsFile) {
  write_text(dir_ / "bowl" / "b2.pcd", mug_.substr(0, mug_.size() - 20));  // cut in the data
  const auto entries = list_labelled_folder(dir_.path());
  EXPECT_ERROR(ParseError, load_labelled_cloud(entries[1]),
               re((dir_ / "bowl" / "b2.pcd").string()) + " line [0-9]+: ");
}

}  // namespace
}  // namespace partgrasp
