#include "partgrasp/engine/psb.hpp"

#include <algorithm>
#include <filesystem>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "io_test_helpers.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

namespace fs = std::filesystem;
using test::exactly;
using test::re;
using test::TempDir;
using test::write_bytes;
using test::write_text;
using test::zlib_gzip;

// A two-category PSB in miniature: Cup/1 compressed with a .vseg, Cup/2 plain without one.
class MiniPsb : public ::testing::Test {
 protected:
  void SetUp() override {
    write_text(dir_ / "categories.tsv",
               "category\tsemantic\tlabels\nCup\t1\tbody,handle\nBust\t0\thair,face,nose\n");
    write_text(dir_ / "folds.tsv", "model\tcategory\tfold\n1\tCup\t0\n2\tCup\t1\n7\tBust\t0\n");
    fs::create_directories(dir_ / "Cup");
    // A square of two triangles and a third triangle: 5 vertices, 3 faces.
    const std::string off =
        "OFF\n5 3 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 0 0\n3 0 1 2\n3 0 2 3\n3 1 4 2\n";
    write_bytes(dir_ / "Cup" / "1.off.gz", zlib_gzip(off));
    write_bytes(dir_ / "Cup" / "1.seg.gz", zlib_gzip("0\n0\n1\n"));
    write_bytes(dir_ / "Cup" / "1.vseg.gz", zlib_gzip("0\n0\n0\n0\n1\n"));
    write_text(dir_ / "Cup" / "2.off", off);
    write_text(dir_ / "Cup" / "2.seg", "1\n0\n1\n");
  }
  TempDir dir_;
};

TEST_F(MiniPsb, ReadsTheIndex) {
  const PsbIndex index = read_psb_index(dir_.path());
  ASSERT_EQ(index.categories.size(), 2u);
  EXPECT_EQ(index.categories[0].name, "Cup");
  EXPECT_TRUE(index.categories[0].semantic);
  EXPECT_EQ(index.categories[0].labels, (std::vector<std::string>{"body", "handle"}));
  EXPECT_FALSE(index.categories[1].semantic);
  EXPECT_EQ(index.categories[1].labels.size(), 3u);
  ASSERT_EQ(index.models.size(), 3u);
  EXPECT_EQ(index.models[2].id, 7);
  EXPECT_EQ(index.models[2].category, "Bust");
  EXPECT_EQ(index.model_ids("Cup"), (std::vector<int>{1, 2}));
  EXPECT_EQ(index.find_model(2)->fold, 1);
  EXPECT_EQ(index.find_category("Vase"), nullptr);
}

TEST_F(MiniPsb, LoadsModelsWithLabels) {
  const PsbIndex index = read_psb_index(dir_.path());
  const TriMesh a = load_psb_model(index, dir_.path(), "Cup", 1);
  EXPECT_EQ(a.num_vertices(), 5u);
  EXPECT_EQ(a.num_faces(), 3u);
  EXPECT_EQ(a.face_labels, (std::vector<std::int32_t>{0, 0, 1}));
  EXPECT_EQ(a.vertex_labels, (std::vector<std::int32_t>{0, 0, 0, 0, 1}));
  ASSERT_EQ(a.label_set.size(), 2);
  EXPECT_EQ(a.label_set.entries[1].name, "handle");
  std::uint8_t rgb[3];
  default_label_color(1, rgb);
  EXPECT_EQ(a.label_set.find_color(rgb[0], rgb[1], rgb[2]), 1);
  // No .vseg: vertex labels from the face labels by largest incident area (spec §1.2).
  const TriMesh b = load_psb_model(index, dir_.path(), "Cup", 2);
  EXPECT_EQ(b.face_labels, (std::vector<std::int32_t>{1, 0, 1}));
  EXPECT_EQ(b.vertex_labels, vertex_labels_from_faces(b));
  EXPECT_EQ(b.vertex_labels[4], 1);
  EXPECT_ERROR(InvalidInput, load_psb_model(index, dir_.path(), "Vase", 1),
               "PSB: unknown category 'Vase'");
  EXPECT_ERROR(InvalidInput, load_psb_model(index, dir_.path(), "Cup", 7),
               "model 7 is not listed for category Cup");
  EXPECT_ERROR(ParseError, load_psb_model(index, dir_.path(), "Bust", 7),
               re((dir_ / "Bust" / "7.off.gz").string()) + ": cannot open");
}

TEST_F(MiniPsb, WrongColumnCountNamesTheLine) {
  write_text(dir_ / "categories.tsv", "category\tsemantic\tlabels\nCup\t1\tbody,handle\nBust\t0\n");
  EXPECT_ERROR(ParseError, read_psb_index(dir_.path()),
               re((dir_ / "categories.tsv").string()) + " line 3: 2 columns, expected 3");
  write_text(dir_ / "categories.tsv", "cat\tsemantic\tlabels\n");
  EXPECT_ERROR(ParseError, read_psb_index(dir_.path()), " line 1: expected the header");
  write_text(dir_ / "categories.tsv", "category\tsemantic\tlabels\nCup\tyes\tbody\n");
  EXPECT_ERROR(ParseError, read_psb_index(dir_.path()), " line 2: semantic 'yes', expected 0 or 1");
  write_text(dir_ / "categories.tsv", "category\tsemantic\tlabels\nCup\t1\tbody,,handle\n");
  EXPECT_ERROR(ParseError, read_psb_index(dir_.path()), " line 2: category Cup: bad label name");
}

TEST_F(MiniPsb, BadIntegersAndUnknownCategoriesInFolds) {
  const std::string folds = (dir_ / "folds.tsv").string();
  write_text(folds, "model\tcategory\tfold\n1\tCup\t0\n2x\tCup\t1\n");
  EXPECT_ERROR(ParseError, read_psb_index(dir_.path()),
               re(folds) + " line 3: model '2x', expected a non-negative integer");
  write_text(folds, "model\tcategory\tfold\n1\tCup\t-1\n");
  EXPECT_ERROR(ParseError, read_psb_index(dir_.path()), re(folds) + " line 2: fold '-1'");
  write_text(folds, "model\tcategory\tfold\n1\tCup\t0\n5\tMug\t0\n");
  EXPECT_ERROR(ParseError, read_psb_index(dir_.path()),
               re(folds) + " line 3: unknown category 'Mug' \\(not in categories\\.tsv\\)");
  write_text(folds, "model\tcategory\tfold\n1\tCup\t0\n1\tCup\t1\n");
  EXPECT_ERROR(ParseError, read_psb_index(dir_.path()),
               re(folds) + " line 3: model 1 is listed twice");
}

TEST_F(MiniPsb, LabelCountsMustMatch) {
  const PsbIndex index = read_psb_index(dir_.path());
  write_text(dir_ / "Cup" / "2.seg", "1\n0\n");
  EXPECT_ERROR(ParseError, load_psb_model(index, dir_.path(), "Cup", 2),
               re((dir_ / "Cup" / "2.seg").string()) +
                   ": 2 labels, expected 3 \\(one per face of .*2\\.off\\)");
  write_text(dir_ / "Cup" / "2.seg", "1\n0\n1\n1\n");
  EXPECT_ERROR(ParseError, load_psb_model(index, dir_.path(), "Cup", 2),
               " line 4: more labels than the 3 faces");
  write_bytes(dir_ / "Cup" / "1.vseg.gz", zlib_gzip("0\n0\n0\n"));
  EXPECT_ERROR(
      ParseError, load_psb_model(index, dir_.path(), "Cup", 1),
      re((dir_ / "Cup" / "1.vseg.gz").string()) + ": 3 labels, expected 5 \\(one per vertex");
}

TEST_F(MiniPsb, LabelOutOfRangeAndBadTokens) {
  const PsbIndex index = read_psb_index(dir_.path());
  write_text(dir_ / "Cup" / "2.seg", "1\n2\n1\n");
  EXPECT_ERROR(ParseError, load_psb_model(index, dir_.path(), "Cup", 2),
               re((dir_ / "Cup" / "2.seg").string()) +
                   " line 2: label 2 out of range \\[0, 2\\): category Cup has 2 labels");
  write_text(dir_ / "Cup" / "2.seg", "1\n-1\n1\n");  // faces must be labelled
  EXPECT_ERROR(ParseError, load_psb_model(index, dir_.path(), "Cup", 2),
               " line 2: label -1 out of");
  write_text(dir_ / "Cup" / "2.seg", "1\n0\nx\n");
  EXPECT_ERROR(ParseError, load_psb_model(index, dir_.path(), "Cup", 2),
               " line 3: 'x' is not an integer label");
}

// Per-vertex labels may be -1 (unlabelled) but no more than the category's labels; each message
// names the .vseg file as found (.gz or plain), the line and the range expected.
TEST_F(MiniPsb, VertexLabelOutOfRangeNamesTheFileAndLine) {
  const PsbIndex index = read_psb_index(dir_.path());
  const std::string gz = (dir_ / "Cup" / "1.vseg.gz").string();
  write_bytes(gz, zlib_gzip("0\n0\n0\n0\n2\n"));
  EXPECT_ERROR(ParseError, load_psb_model(index, dir_.path(), "Cup", 1),
               exactly(gz + " line 5: label 2 out of range [-1, 2): category Cup has 2 labels"));
  write_bytes(gz, zlib_gzip("0\n0\n0\n0\n-2\n"));
  EXPECT_ERROR(ParseError, load_psb_model(index, dir_.path(), "Cup", 1),
               exactly(gz + " line 5: label -2 out of range [-1, 2): category Cup has 2 labels"));
  write_bytes(gz, zlib_gzip("0\n0\n0\n0\nx\n"));
  EXPECT_ERROR(ParseError, load_psb_model(index, dir_.path(), "Cup", 1),
               exactly(gz + " line 5: 'x' is not an integer label"));
  // A plain .vseg is read before the .gz one: its name and line are the ones given (-1 on line 1
  // is accepted).
  const std::string plain = (dir_ / "Cup" / "1.vseg").string();
  write_text(plain, "-1\n0\n3\n0\n0\n");
  EXPECT_ERROR(ParseError, load_psb_model(index, dir_.path(), "Cup", 1),
               exactly(plain + " line 3: label 3 out of range [-1, 2): category Cup has 2 labels"));
}

// ---- the real benchmark (skipped when absent) ------------------------------------------------

// V and F from the OFF header, read independently of the mesh reader.
std::pair<std::size_t, std::size_t> off_counts(const fs::path& path) {
  const std::string text = read_file_bytes(path);
  std::istringstream in(text);
  std::string magic;
  std::size_t v = 0, f = 0;
  in >> magic >> v >> f;
  EXPECT_EQ(magic, "OFF");
  return {v, f};
}

std::size_t count_lines(const fs::path& path) {
  const std::string text = read_file_bytes(path);
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

TEST(Psb, IndexOfTheRealBenchmark) {
  PARTGRASP_REQUIRE_PSB(dir);
  const PsbIndex index = read_psb_index(dir);
  EXPECT_EQ(index.categories.size(), 19u);
  EXPECT_EQ(index.models.size(), 380u);
  int semantic = 0;
  for (const PsbCategory& c : index.categories) {
    semantic += c.semantic;
    EXPECT_EQ(index.model_ids(c.name).size(), 20u) << c.name;
  }
  EXPECT_EQ(semantic, 16);
  EXPECT_EQ(index.find_category("Cup")->labels, (std::vector<std::string>{"body", "handle"}));
}

TEST(Psb, LoadsCup21) {
  PARTGRASP_REQUIRE_PSB(dir);
  const PsbIndex index = read_psb_index(dir);
  const TriMesh m = load_psb_model(index, dir, "Cup", 21);
  const auto [v, f] = off_counts(dir / "Cup" / "21.off.gz");
  EXPECT_EQ(m.num_vertices(), v);
  EXPECT_EQ(m.num_faces(), f);
  EXPECT_EQ(m.face_labels.size(), count_lines(dir / "Cup" / "21.seg.gz"));
  EXPECT_EQ(m.vertex_labels.size(), count_lines(dir / "Cup" / "21.vseg.gz"));
  std::set<int> used;
  for (int l : m.face_labels) {
    EXPECT_GE(l, 0);
    EXPECT_LT(l, 2);
    used.insert(l);
  }
  EXPECT_EQ(used.size(), 2u);  // a cup has a body and a handle
  for (int l : m.vertex_labels) {
    EXPECT_GE(l, -1);
    EXPECT_LT(l, 2);
  }
  EXPECT_EQ(m.label_set.size(), 2);
}

TEST(Psb, LoadsEveryCupModel) {
  PARTGRASP_REQUIRE_PSB(dir);
  const PsbIndex index = read_psb_index(dir);
  for (int id : index.model_ids("Cup")) {
    const TriMesh m = load_psb_model(index, dir, "Cup", id);
    EXPECT_EQ(m.face_labels.size(), m.num_faces()) << id;
    EXPECT_EQ(m.vertex_labels.size(), m.num_vertices()) << id;
  }
}

}  // namespace
}  // namespace partgrasp
