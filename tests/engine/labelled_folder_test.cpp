#include "partgrasp/engine/labelled_folder.hpp"

#include <filesystem>
#include <utility>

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

TEST(PartNames, AbsentFileGivesNoNames) {
  TempDir dir;
  EXPECT_TRUE(read_part_names(dir.path()).empty());
}

TEST(PartNames, WriteThenReadRoundTrips) {
  TempDir dir;
  LabelSet labels;
  labels.add("body");
  labels.add("handle", 10, 200, 30);
  write_part_names(dir.path(), labels);
  const LabelSet back = read_part_names(dir.path());
  ASSERT_EQ(back.size(), 2);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(back.entries[i].name, labels.entries[i].name);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(back.entries[i].rgb[k], labels.entries[i].rgb[k]);
  }
  EXPECT_EQ(back.find_color(10, 200, 30), 1);
}

TEST(PartNames, BadLinesNameTheFileAndLine) {
  const std::pair<const char*, const char*> cases[] = {
      {"# parts\nbody 1 2\n", "expected 'NAME R G B'"},
      {"body 1 2 3 4\n", "expected 'NAME R G B'"},
      {"body 1 2 x\n", "expected 'NAME R G B'"},
      {"body 1 2 256\n", "outside 0..255"},
      {"body 255 255 255\n", "white"},
      {"body 1 2 3\nbody 4 5 6\n", "named twice"},
      {"body 1 2 3\nhandle 1 2 3\n", "has the colour of part 'body'"},
  };
  for (const auto& [text, expected] : cases) {
    TempDir dir;
    write_text(dir / "parts.tsv", text);
    try {
      read_part_names(dir.path());
      ADD_FAILURE() << "accepted: " << text;
    } catch (const ParseError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find(expected), std::string::npos) << message;
      EXPECT_NE(message.find("parts.tsv"), std::string::npos) << message;
      EXPECT_GE(e.line(), 1) << message;
    }
  }
}

}  // namespace
}  // namespace partgrasp
