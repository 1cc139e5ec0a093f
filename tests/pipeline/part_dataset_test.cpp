// PartDataset: building from labelled clouds, the file round trip, and typed errors for bad files.
#include "partgrasp/pipeline/recognition/part_dataset.hpp"

#include <cmath>
#include <cstring>
#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <zlib.h>

#include "partgrasp/engine/cloud_io.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/pipeline/recognition/prototypes.hpp"
#include "partgrasp/pipeline/recognition/test_views.hpp"
#include "recognition_fixtures.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

BishPaParams small_params() {
  BishPaParams p = bish_pa_params("P1");
  p.image_size = 64;  // small images keep the test fast; the logic is size-independent
  return p;
}

const PartDataset& small_dataset() {
  static const PartDataset ds =
      build_part_dataset(test::builtin_training_set({"torus", "mug", "box"}, 3), small_params());
  return ds;
}

TEST(PartDataset, BuildsSortedCategoriesCloudsAndImages) {
  const PartDataset& ds = small_dataset();
  ASSERT_EQ(ds.categories.size(), 3u);
  EXPECT_EQ(ds.categories[0].name, "box");  // sorted by name (Q19)
  EXPECT_EQ(ds.categories[1].name, "mug");
  EXPECT_EQ(ds.categories[2].name, "torus");
  EXPECT_EQ(ds.categories[1].labels, (std::vector<std::string>{"body", "handle"}));
  EXPECT_EQ(ds.clouds.size(), 9u);
  EXPECT_EQ(ds.images.size(), 9u * 40u);
  for (std::size_t c = 0; c < ds.clouds.size(); ++c) {
    const DatasetCloud& cloud = ds.clouds[c];
    EXPECT_EQ(cloud.image_count, 40);
    for (int v = 0; v < cloud.image_count; ++v) {
      const DatasetImage& im = ds.images[cloud.first_image + v];
      EXPECT_EQ(im.cloud, int(c));
      EXPECT_EQ(im.view, v);
      EXPECT_LE(im.slabs.rows.count(), 5);
      EXPECT_GT(im.slabs.rows.count(), 0);
      EXPECT_EQ(im.labels.width, 64);
    }
  }
  for (const DatasetCategory& cat : ds.categories) EXPECT_EQ(cat.prototypes.size(), 2u);
}

TEST(PartDataset, LabelImagesMatchTheRenderedLabels) {
  // The stored label runs are the projector's label plane, run-length encoded.
  const PartDataset& ds = small_dataset();
  const auto clouds = test::builtin_training_set({"mug"}, 1);
  const TestViews views = make_test_views(clouds[0].cloud, ds.params, "cpu", true);
  const int mug0 = ds.categories[1].clouds[0];
  for (int v = 0; v < 40; ++v) {
    const DatasetImage& im = ds.images[ds.clouds[mug0].first_image + v];
    std::vector<std::int16_t> plane(64 * 64);
    expand_label_run_image(im.labels, plane);
    const auto rendered = views.images.label_view(v);
    ASSERT_TRUE(std::equal(plane.begin(), plane.end(), rendered.begin())) << "view " << v;
  }
}

std::string file_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

TEST(PartDataset, FileRoundTripIsExact) {
  const PartDataset& ds = small_dataset();
  test::TempDir dir;
  save_part_dataset(ds, dir / "ds.pgds");
  const std::string written = file_bytes(dir / "ds.pgds");
  const PartDataset back = load_part_dataset(dir / "ds.pgds");
  // The loaded arrays view the mapping, which outlives the file's name.
  std::filesystem::remove(dir / "ds.pgds");
  // Saving what was loaded (arrays in the mapping) gives the same bytes.
  save_part_dataset(back, dir / "again.pgds");
  EXPECT_TRUE(file_bytes(dir / "again.pgds") == written);
  EXPECT_EQ(back.params.image_size, ds.params.image_size);
  EXPECT_EQ(back.params.views, ds.params.views);
  ASSERT_EQ(back.categories.size(), ds.categories.size());
  for (std::size_t c = 0; c < ds.categories.size(); ++c) {
    EXPECT_EQ(back.categories[c].name, ds.categories[c].name);
    EXPECT_EQ(back.categories[c].labels, ds.categories[c].labels);
    EXPECT_EQ(back.categories[c].clouds, ds.categories[c].clouds);
    EXPECT_EQ(back.categories[c].prototypes, ds.categories[c].prototypes);
  }
  ASSERT_EQ(back.images.size(), ds.images.size());
  for (std::size_t i = 0; i < ds.images.size(); ++i) {
    const DatasetImage &a = ds.images[i], &b = back.images[i];
    ASSERT_EQ(a.labels.runs, b.labels.runs);
    ASSERT_EQ(a.labels.offsets, b.labels.offsets);
    for (auto [sa, sb] :
         {std::pair{&a.slabs.rows, &b.slabs.rows}, {&a.slabs.cols, &b.slabs.cols}}) {
      ASSERT_EQ(sa->runs, sb->runs);
      ASSERT_EQ(sa->slabs.size(), sb->slabs.size());
      for (std::size_t k = 0; k < sa->slabs.size(); ++k) {
        EXPECT_EQ(sa->slabs[k].start, sb->slabs[k].start);
        EXPECT_EQ(sa->slabs[k].end, sb->slabs[k].end);
        EXPECT_EQ(sa->slabs[k].rep, sb->slabs[k].rep);
        EXPECT_EQ(sa->slabs[k].pixels, sb->slabs[k].pixels);
      }
    }
  }
}

void expect_parse_error(const std::filesystem::path& p, const std::string& fragment) {
  try {
    load_part_dataset(p);
    FAIL() << "no error for " << p;
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), p.string());
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(PartDataset, BadFilesGiveTypedErrors) {
  const PartDataset& ds = small_dataset();
  test::TempDir dir;
  save_part_dataset(ds, dir / "ds.pgds");
  const std::string good = file_bytes(dir / "ds.pgds");

  test::write_text(dir / "magic.pgds", "NOTADATASET" + good.substr(11));
  expect_parse_error(dir / "magic.pgds", "magic");

  const auto rebuild = [&](const char* name) {
    return "rebuild it with `partgrasp dataset build --from SOURCE --out " + (dir / name).string();
  };
  std::string version = good;
  version[8] = 99;
  test::write_text(dir / "version.pgds", version);
  expect_parse_error(dir / "version.pgds", "format version 99, this build reads version " +
                                               std::to_string(PartDataset::kFormatVersion));
  expect_parse_error(dir / "version.pgds", rebuild("version.pgds"));

  for (std::size_t cut : {std::size_t(5), std::size_t(20), good.size() / 2, good.size() - 1}) {
    test::write_text(dir / "cut.pgds", good.substr(0, cut));
    expect_parse_error(dir / "cut.pgds", "truncated");
  }
  test::write_text(dir / "cut.pgds", good.substr(0, good.size() / 2));
  expect_parse_error(dir / "cut.pgds", "the file is truncated: " + std::to_string(good.size() / 2) +
                                           " of the " + std::to_string(good.size()) + " bytes");
  expect_parse_error(dir / "cut.pgds", rebuild("cut.pgds"));
  test::write_text(dir / "trailing.pgds", good + "x");
  expect_parse_error(dir / "trailing.pgds", "unexpected bytes");

  // One flipped bit anywhere after the header (here: in the JSON, in an image, in the trailer)
  // is caught by the checksum before anything is parsed.
  for (std::size_t at : {std::size_t(40), good.size() / 2, good.size() - 2}) {
    std::string flipped = good;
    flipped[at] = char(flipped[at] ^ 0x10);
    test::write_text(dir / "flipped.pgds", flipped);
    expect_parse_error(dir / "flipped.pgds", "checksum: the file is corrupted (CRC-32 stored");
    expect_parse_error(dir / "flipped.pgds", "partgrasp dataset build");
  }
}

// Rewrites the trailer of a (modified) dataset file so that its checksum matches again: the
// structure checks behind the checksum must hold on their own.
std::string with_checksum(std::string file) {
  file.resize(file.size() - 4);
  const auto crc = std::uint32_t(
      crc32(crc32(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(file.data()), uInt(file.size())));
  file.append(reinterpret_cast<const char*>(&crc), 4);
  return file;
}

TEST(PartDataset, CountsAreBoundedByTheBytesLeft) {
  // A well-formed, correctly checksummed file whose tables claim 2^40 images, or 2^31 slabs:
  // refused from the count alone, before anything of that size is allocated.
  const PartDataset& ds = small_dataset();
  test::TempDir dir;
  save_part_dataset(ds, dir / "ds.pgds");
  const std::string good = file_bytes(dir / "ds.pgds");
  std::uint32_t json_size;
  std::memcpy(&json_size, good.data() + 24, 4);
  const std::size_t image_count_at = (24 + 4 + json_size + 7) / 8 * 8;  // padded to 8
  std::uint64_t images;
  std::memcpy(&images, good.data() + image_count_at, 8);
  ASSERT_EQ(images, ds.images.size());  // the layout the test assumes

  std::string huge = good;
  const std::uint64_t claim = std::uint64_t{1} << 40;
  std::memcpy(huge.data() + image_count_at, &claim, 8);
  test::write_text(dir / "huge.pgds", with_checksum(huge));
  expect_parse_error(dir / "huge.pgds", "image table: 1099511627776 entries of at least");

  // The slab table's count follows the image records (108 bytes each), padded to 8.
  const std::size_t slab_count_at = (image_count_at + 8 + images * 108 + 7) / 8 * 8;
  std::string slabs = good;
  const std::uint64_t many = 0x7fffffff;
  std::memcpy(slabs.data() + slab_count_at, &many, 8);
  test::write_text(dir / "slabs.pgds", with_checksum(slabs));
  expect_parse_error(dir / "slabs.pgds", "slab table: 2147483647 entries of at least 28 bytes");

  // An image whose row slabs reach past the slab table: the slice is refused, not followed.
  const std::size_t first_slab_at = image_count_at + 8 + 4 + 4 + 12;  // image 0 rows.slab_first
  std::string beyond = good;
  const std::uint64_t far = std::uint64_t{1} << 33;
  std::memcpy(beyond.data() + first_slab_at, &far, 8);
  test::write_text(dir / "beyond.pgds", with_checksum(beyond));
  expect_parse_error(dir / "beyond.pgds", "image 0 rows slabs: entries 8589934592..");
}

// The byte offset of the first element of table `k` (0 slabs, 1 runs, 2 label runs, 3 label
// offsets) of a format-3 file, and its element count.
std::pair<std::size_t, std::uint64_t> table_of(const std::string& file, int k) {
  std::uint32_t json_size;
  std::memcpy(&json_size, file.data() + 24, 4);
  std::size_t at = (24 + 4 + json_size + 7) / 8 * 8;
  std::uint64_t count;
  std::memcpy(&count, file.data() + at, 8);
  at += 8 + count * 108;
  const std::size_t element_bytes[] = {28, 4, 6, 4};
  for (int t = 0;; ++t) {
    at = (at + 7) / 8 * 8;
    std::memcpy(&count, file.data() + at, 8);
    if (t == k) return {at + 8, count};
    at += 8 + count * element_bytes[t];
  }
}

TEST(PartDataset, TablesBehindAGoodChecksumAreStillChecked) {
  // Well-formed and correctly checksummed, but a label run says something the dataset cannot
  // mean: named by image and value.
  const PartDataset& ds = small_dataset();
  test::TempDir dir;
  save_part_dataset(ds, dir / "ds.pgds");
  const std::string good = file_bytes(dir / "ds.pgds");
  const auto [label_runs_at, label_runs] = table_of(good, 2);
  ASSERT_EQ(label_runs, [&] {
    std::uint64_t n = 0;
    for (const DatasetImage& im : ds.images) n += im.labels.runs.size();
    return n;
  }());
  // The first image with label runs owns the table's first run.
  int first_labelled = 0;
  while (ds.images[first_labelled].labels.runs.empty()) ++first_labelled;
  const std::string image = "image " + std::to_string(first_labelled);
  const int labels =
      int(ds.categories[ds.clouds[ds.images[first_labelled].cloud].category].labels.size());

  std::string bad_label = good;
  const std::int16_t label = 99;
  std::memcpy(bad_label.data() + label_runs_at + 4, &label, 2);
  test::write_text(dir / "label.pgds", with_checksum(bad_label));
  expect_parse_error(dir / "label.pgds",
                     image + ": label 99 but the category has " + std::to_string(labels));

  std::string bad_run = good;
  const std::int16_t first = 500;  // past the 64-pixel row, and after `last`
  std::memcpy(bad_run.data() + label_runs_at, &first, 2);
  test::write_text(dir / "run.pgds", with_checksum(bad_run));
  expect_parse_error(dir / "run.pgds", image + ": label run out of range");

  std::string bad_json = good;
  bad_json[24 + 4] = '[';  // the metadata JSON's opening brace
  test::write_text(dir / "json.pgds", with_checksum(bad_json));
  expect_parse_error(dir / "json.pgds", "metadata: bad JSON");
}

TEST(PartDataset, RejectsUnlabelledAndBadLabels) {
  auto clouds = test::builtin_training_set({"mug"}, 1);
  clouds[0].cloud.labels.clear();
  EXPECT_THROW(build_part_dataset(clouds, small_params()), InvalidInput);
  clouds = test::builtin_training_set({"mug"}, 1);
  clouds[0].cloud.labels[7] = 5;  // only 2 label names
  try {
    build_part_dataset(clouds, small_params());
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("surfel 7"), std::string::npos) << e.what();
  }
  EXPECT_THROW(build_part_dataset({}, small_params()), InvalidInput);
}

TEST(PartDataset, ReadsTheReferenceFolderLayout) {
  // DIR/<category>/<name>.pcd with one RGB colour per part (spec §1.1), as the reference stores
  // its training clouds: colours become labels shared across the category's clouds.
  test::TempDir dir;
  for (const std::string shape : {"mug", "torus"})
    for (int v = 0; v < 2; ++v) {
      LabelledCloud c = test::builtin_variant(shape, v);
      c.cloud.label_set = {};
      for (const std::string& name : c.label_names) c.cloud.label_set.add(name);
      std::filesystem::create_directories(dir.path() / shape);
      CloudWriteOptions wo;
      wo.write_labels = false;
      wo.labels_as_colors = true;
      write_cloud(c.cloud, dir.path() / shape / (c.name + ".pcd"), wo);
    }
  const std::vector<LabelledCloud> clouds = load_labelled_folder_clouds(dir.path(), {});
  ASSERT_EQ(clouds.size(), 4u);
  EXPECT_EQ(clouds[0].category, "mug");
  EXPECT_EQ(clouds[0].name, "mug_0");
  EXPECT_EQ(clouds[0].label_names, clouds[1].label_names);  // the same colours, the same labels
  ASSERT_EQ(clouds[0].label_names.size(), 2u);
  EXPECT_EQ(clouds[0].label_names[0][0], '#');
  // Labels survive the colour round trip point by point.
  const LabelledCloud truth = test::builtin_variant("mug", 0);
  for (std::size_t j = 0; j < truth.cloud.size(); ++j)
    ASSERT_EQ(clouds[0].cloud.labels[j], truth.cloud.labels[j]) << "point " << j;
  const PartDataset ds = build_part_dataset(clouds, small_params());
  EXPECT_EQ(ds.categories.size(), 2u);
  EXPECT_EQ(ds.categories[0].labels.size(), 2u);
  EXPECT_EQ(load_labelled_folder_clouds(dir.path(), {"torus"}).size(), 2u);
  EXPECT_THROW(load_labelled_folder_clouds(dir.path() / "none", {}), ParseError);
}

TEST(Prototypes, KMedoidsFindsOneMedoidPerClearCluster) {
  // Two well separated groups {0,1,2} and {3,4,5} on a line.
  const std::vector<double> x = {0, 1, 2, 100, 101, 103};
  const int n = 6;
  std::vector<std::int64_t> d(n * n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) d[i * n + j] = std::int64_t(std::abs(x[i] - x[j]));
  EXPECT_EQ(k_medoids(d, n, 2, false, 1), (std::vector<int>{1, 4}));
  for (std::uint64_t seed = 1; seed < 20; ++seed) {
    const auto m = k_medoids(d, n, 2, true, seed);
    ASSERT_EQ(m.size(), 2u);
    EXPECT_LT(m[0], 3);
    EXPECT_GE(m[1], 3);
    EXPECT_EQ(m, k_medoids(d, n, 2, true, seed));  // seeded: deterministic
  }
  EXPECT_EQ(k_medoids(d, n, 8, false, 1).size(), 6u);  // fewer rows than k: all
}

TEST(Prototypes, PamIsOptimalOnSmallRandomMatrices) {
  // PAM (BUILD + SWAP) is a local search; on small matrices compare its total cost with the
  // brute-force optimum over all 2-subsets: within 20 % always, exact on 90 %.
  std::mt19937_64 rng(7);
  int exact = 0, cases = 200;
  for (int t = 0; t < cases; ++t) {
    const int n = 4 + int(rng() % 6);
    std::vector<double> px(n), py(n);
    for (int i = 0; i < n; ++i) px[i] = double(rng() % 1000), py[i] = double(rng() % 1000);
    std::vector<std::int64_t> d(n * n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        d[i * n + j] = std::int64_t(std::hypot(px[i] - px[j], py[i] - py[j]));
    auto cost = [&](const std::vector<int>& m) {
      std::int64_t s = 0;
      for (int i = 0; i < n; ++i) {
        std::int64_t best = INT64_MAX;
        for (int j : m) best = std::min(best, d[i * n + j]);
        s += best;
      }
      return s;
    };
    std::int64_t optimum = INT64_MAX;
    for (int a = 0; a < n; ++a)
      for (int b = a + 1; b < n; ++b) optimum = std::min(optimum, cost({a, b}));
    const std::int64_t got = cost(k_medoids(d, n, 2, false, 1));
    EXPECT_LE(double(got), 1.2 * double(optimum));
    exact += got == optimum;
  }
  EXPECT_GE(exact, cases * 9 / 10) << exact << " of " << cases << " exact";
}

}  // namespace
}  // namespace partgrasp
