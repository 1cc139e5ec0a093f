// Pictures of projections, contact sheets, PNG files, and atomic outputs.
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <gtest/gtest.h>

#include "io_test_helpers.hpp"
#include "partgrasp/engine/atomic_file.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/image_io.hpp"
#include "partgrasp/engine/threads.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

namespace fs = std::filesystem;

ImageBatch two_pixel_batch() {
  ImageBatch b(2, 3, 2, /*with_labels=*/true);
  // View 0: pixel (0, 1) shows surfel 5 with label 1 at depth 2; pixel (1, 2) surfel 7, no label.
  b.mask[1] = 1, b.index[1] = 5, b.label[1] = 1, b.depth[1] = 2.f;
  b.mask[5] = 1, b.index[5] = 7, b.label[5] = -1, b.depth[5] = 4.f;
  return b;
}

TEST(ImageIo, ColorViewPaintsMaskLabelsAndDepth) {
  const ImageBatch b = two_pixel_batch();
  LabelSet labels;
  labels.add("body");
  labels.add("handle", 10, 20, 30);
  const RgbImage mask = color_view(b, 0, ViewColoring::mask);
  EXPECT_EQ(mask.at(0, 1)[0], 0);    // object black
  EXPECT_EQ(mask.at(0, 0)[0], 255);  // background white
  const RgbImage lab = color_view(b, 0, ViewColoring::label, labels);
  EXPECT_EQ(lab.at(0, 1)[0], 10);
  EXPECT_EQ(lab.at(0, 1)[2], 30);
  EXPECT_EQ(lab.at(1, 2)[0], 128);  // unlabelled: grey
  const RgbImage depth = color_view(b, 0, ViewColoring::depth);
  EXPECT_GT(depth.at(0, 1)[0], depth.at(1, 2)[0]);  // nearer is brighter
  EXPECT_THROW(color_view(b, 2, ViewColoring::mask), InvalidInput);
}

TEST(ImageIo, ContactSheetTilesImagesInOrder) {
  std::vector<RgbImage> images;
  for (int k = 0; k < 5; ++k) images.emplace_back(4, 3, std::uint8_t(10 * k));
  const RgbImage sheet = contact_sheet(images, 3);
  EXPECT_EQ(sheet.width, 3 * 4 + 4 * 2);
  EXPECT_EQ(sheet.height, 2 * 3 + 3 * 2);
  EXPECT_EQ(sheet.at(2, 2)[0], 0);                   // image 0 top-left
  EXPECT_EQ(sheet.at(2, 2 + 2 * (4 + 2))[0], 20);    // image 2, first row
  EXPECT_EQ(sheet.at(2 + 3 + 2, 2 + 4 + 2)[0], 40);  // image 4, second row
  images.emplace_back(5, 3);
  EXPECT_THROW(contact_sheet(images, 3), InvalidInput);
}

TEST(ImageIo, PngRoundTripIsExact) {
  test::TempDir dir;
  RgbImage img(7, 5);
  for (std::size_t i = 0; i < img.rgb.size(); ++i) img.rgb[i] = std::uint8_t(i * 37);
  write_png(dir / "a.png", img);
  const RgbImage back = read_png(dir / "a.png");
  EXPECT_EQ(back.width, 7);
  EXPECT_EQ(back.height, 5);
  EXPECT_EQ(back.rgb, img.rgb);
  EXPECT_THROW(read_png(dir / "missing.png"), ParseError);
  test::write_text(dir / "junk.png", "not a png");
  EXPECT_THROW(read_png(dir / "junk.png"), ParseError);
}

// A file that is not an image, or no file at all: the message names the file and says it could
// not be read as an image.
TEST(ImageIo, ReadPngOfANonImageNamesTheFile) {
  test::TempDir dir;
  const std::string junk = (dir / "junk.png").string();
  test::write_text(junk, "not a png");
  EXPECT_ERROR(ParseError, read_png(junk),
               test::re(junk + ": cannot read as an image, expected a PNG"));
  const std::string missing = (dir / "missing.png").string();
  EXPECT_ERROR(ParseError, read_png(missing),
               test::re(missing + ": cannot open: no such file, or not readable"));
}

TEST(AtomicFile, OutputFolderIsMadeWithItsParentsOrRefusedByName) {
  test::TempDir dir;
  make_output_folder(dir / "a/b/c");
  EXPECT_TRUE(std::filesystem::is_directory(dir / "a/b/c"));
  make_output_folder(dir / "a/b/c");  // already there: nothing to do
  test::write_text(dir / "file", "x");
  try {
    make_output_folder(dir / "file/sub");
    ADD_FAILURE() << "made a folder under a file";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot create the folder"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("file/sub"), std::string::npos) << e.what();
  }
}

TEST(AtomicFile, FailedWriteLeavesTheOldFileAndNoTemporary) {
  test::TempDir dir;
  const fs::path target = dir / "out.txt";
  write_atomically(target, [](std::ostream& o) { o << "old"; });
  EXPECT_THROW(write_atomically(target,
                                [](std::ostream& o) {
                                  o << "half";
                                  throw std::runtime_error("disk on fire");
                                }),
               std::runtime_error);
  std::ifstream in(target);
  std::string text;
  in >> text;
  EXPECT_EQ(text, "old");
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) files += e.is_regular_file();
  EXPECT_EQ(files, 1);  // the temporary was removed
  EXPECT_THROW(write_atomically(dir / "no" / "such" / "dir.txt", [](std::ostream&) {}), Error);
}

TEST(Threads, CountIsSetAndRejectsNegative) {
  set_thread_count(1);
  EXPECT_EQ(thread_count(), 1);
  set_thread_count(0);
  EXPECT_GE(thread_count(), 1);
  EXPECT_THROW(set_thread_count(-2), InvalidInput);
}

}  // namespace
}  // namespace partgrasp
