// --device cpu|cuda (issue 12): the names, the fallback that says why, the typed error of the GPU
// path where it cannot run, and — where a GPU is usable — categorisation and segmentation giving
// the CPU's exact results through it. On the CPU: the flat per-pair code the GPU runs equals
// bish() on PSB dataset images, the GPU check's bank file keeps them exactly, and the GPU label
// transfer's per-pixel code gives transfer_labels()'s labels on a PSB segmentation.
#include "partgrasp/pipeline/recognition/search_device.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "../gpu/flat_bank_file.hpp"
#include "../kernels/transfer_fixtures.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/kernels/bish.hpp"
#include "partgrasp/kernels/flat_bank.hpp"
#include "partgrasp/kernels/flat_label_bank.hpp"
#include "partgrasp/kernels/image_search.hpp"
#include "partgrasp/kernels/label_transfer.hpp"
#include "partgrasp/pipeline/recognition/categorizer.hpp"
#include "partgrasp/pipeline/recognition/segmenter.hpp"
#include "recognition_fixtures.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

const std::vector<std::string> kShapes = {"box", "mug", "torus"};

SurfelCloud unlabelled(const LabelledCloud& c) {
  SurfelCloud s = c.cloud;
  s.labels.clear();
  s.label_set = {};
  return s;
}

TEST(SearchDevice, NamesAndTheFallbackThatSaysWhy) {
  EXPECT_EQ(search_device_from_string("cpu"), SearchDevice::cpu);
  EXPECT_EQ(search_device_from_string("cuda"), SearchDevice::cuda);
  EXPECT_EQ(to_string(SearchDevice::cuda), "cuda");
  const std::string bad = test::error_of<InvalidInput>([] { search_device_from_string("gpu"); });
  EXPECT_NE(bad.find("'gpu' (expected cpu or cuda)"), std::string::npos) << bad;

  std::string note;
  EXPECT_EQ(usable_search_device(SearchDevice::cpu, &note), SearchDevice::cpu);
  EXPECT_TRUE(note.empty());
  const CudaDeviceInfo info = cuda_device_info();
  const SearchDevice used = usable_search_device(SearchDevice::cuda, &note);
  if (info.available) {
    EXPECT_EQ(used, SearchDevice::cuda);
    EXPECT_TRUE(note.empty()) << note;
  } else {
    EXPECT_EQ(used, SearchDevice::cpu);
    EXPECT_NE(note.find(info.reason), std::string::npos) << note;
    EXPECT_NE(note.find("running on the CPU"), std::string::npos) << note;
  }
}

TEST(SearchDevice, CudaWithoutAGpuIsUnavailableNamingTheReason) {
  const CudaDeviceInfo info = cuda_device_info();
  if (info.available) GTEST_SKIP() << "a GPU is usable here: " << info.name;
  const PartDataset ds = build_part_dataset(test::builtin_training_set({"mug", "box"}, 2), {});
  const SurfelCloud cloud = unlabelled(test::builtin_variant("mug", 0));
  const TestViews views = make_test_views(cloud, ds.params);
  CategorizeOptions co;
  co.device = SearchDevice::cuda;
  const std::string e1 = test::error_of<Unavailable>([&] { categorize(ds, views, co); });
  EXPECT_NE(e1.find(info.reason), std::string::npos) << e1;
  SegmentOptions so;
  so.device = SearchDevice::cuda;
  const std::string e2 = test::error_of<Unavailable>([&] { segment(ds, 0, cloud, views, so); });
  EXPECT_NE(e2.find(info.reason), std::string::npos) << e2;
}

TEST(SearchDevice, CudaGivesTheCpuResultsOnTheBuiltinShapes) {
  const CudaDeviceInfo info = cuda_device_info();
  if (!info.available) GTEST_SKIP() << "no GPU: " << info.reason;
  const PartDataset ds = build_part_dataset(test::builtin_training_set(kShapes, 4, 0), {});
  for (const std::string& shape : kShapes) {
    const SurfelCloud cloud = unlabelled(test::builtin_variant(shape, 0));
    const TestViews views = make_test_views(cloud, ds.params);
    for (const bool all_images : {false, true})
      for (const SetDistance d : {SetDistance::oneway, SetDistance::symmetric}) {
        CategorizeOptions co;
        co.distance = d;
        co.all_images = all_images;
        const Categorization cpu = categorize(ds, views, co);
        co.device = SearchDevice::cuda;
        const Categorization gpu = categorize(ds, views, co);
        EXPECT_EQ(gpu.scores, cpu.scores) << shape;
        EXPECT_EQ(gpu.category, cpu.category) << shape;
        EXPECT_EQ(gpu.pairs_considered, cpu.pairs_considered) << shape;
      }
    const int c = ds.find_category(shape);
    SegmentOptions so;
    const Segmentation cpu = segment(ds, c, cloud, views, so);
    so.device = SearchDevice::cuda;
    const Segmentation gpu = segment(ds, c, cloud, views, so);
    EXPECT_EQ(gpu.matched_images, cpu.matched_images) << shape;
    EXPECT_EQ(gpu.matched_values, cpu.matched_values) << shape;
    EXPECT_EQ(gpu.labels, cpu.labels) << shape;
  }
}

// The device code's arithmetic on real dataset images, checked here on the CPU, and the round
// trip of the bank file the GPU check reads.
TEST(SearchDevice, FlatCodeEqualsBishOnPsbImages) {
  PARTGRASP_REQUIRE_PSB(psb);
  const BishPaParams params = bish_pa_params("P1");
  const PartDataset ds =
      build_part_dataset(load_psb_clouds(psb, {"Cup"}, {21, 22, 23, 24}, params), params);
  const std::vector<const SlabImage*> images = ds.bank();
  ASSERT_GE(images.size(), 100u);
  const FlatSlabBank flat = make_flat_bank(images);
  int pairs = 0;
  for (std::size_t t = 0; t < images.size(); t += 2)
    for (std::size_t d = 0; d < images.size(); ++d)
      for (const bool compat : {true, false}) {
        const BishOptions o{compat, true};
        ASSERT_EQ(flat_bish(flat, int(t), flat, int(d), o), bish(*images[t], *images[d], o));
        ASSERT_EQ(flat_bish_lower_bound(flat, int(t), flat, int(d), o),
                  bish_lower_bound(*images[t], *images[d], o));
        pairs += compat;
      }
  EXPECT_GE(pairs, 10000);

  const test::TempDir dir("flat-bank");
  const std::filesystem::path file = dir / "cup.bank";
  test::save_flat_bank(flat, file);
  const std::vector<SlabImage> back = test::slab_images_of(test::load_flat_bank(file));
  ASSERT_EQ(back.size(), images.size());
  for (std::size_t t = 0; t < images.size(); t += 7)
    for (std::size_t d = 0; d < images.size(); d += 5)
      ASSERT_EQ(bish(back[t], back[d], {false, true}), bish(*images[t], *images[d], {false, true}));
}

// The GPU label transfer's per-pixel code, run on the host (flat_transfer_labels), on a real
// segmentation: the views of PSB Cup/21 matched to their nearest images of a dataset of Cups
// 22-24, as segment() matches them, labels equal to transfer_labels() in both fill modes.
TEST(SearchDevice, FlatTransferEqualsTheCpuOnPsbViews) {
  PARTGRASP_REQUIRE_PSB(psb);
  const BishPaParams params = bish_pa_params("P1");
  const PartDataset ds =
      build_part_dataset(load_psb_clouds(psb, {"Cup"}, {22, 23, 24}, params), params);
  const std::vector<LabelledCloud> test_cloud = load_psb_clouds(psb, {"Cup"}, {21}, params);
  ASSERT_EQ(test_cloud.size(), 1u);
  const TestViews views = make_test_views(unlabelled(test_cloud[0]), params);
  const std::vector<const SlabImage*> bank = ds.bank();
  SearchOptions search;
  search.bish = params.bish_options();
  const int n = int(views.slabs.size());
  std::vector<BishMatch> matches(n);
  std::vector<LabelTransferJob> jobs(n);
  for (int k = 0; k < n; ++k) {
    const int d = nearest_image(views.slabs[k], bank, search).index;
    matches[k] = bish_match(views.slabs[k], ds.images[d].slabs, search.bish);
    jobs[k] = {views.images.mask_view(k), &views.slabs[k], &ds.images[d].slabs, &matches[k], d};
  }
  const FlatLabelBank flat = make_flat_label_bank(ds.label_bank());
  const int W = views.images.width, H = views.images.height;
  const std::size_t pixels = std::size_t(W) * H;
  for (const bool compat : {true, false}) {
    const std::vector<std::int16_t> cpu =
        test::transfer_each(jobs, ds.label_bank(), TransferOptions{compat});
    std::vector<std::int16_t> host(n * pixels, 55);
    flat_transfer_labels(flat, jobs, TransferOptions{compat}, host);
    EXPECT_EQ(host, cpu) << "compat " << compat;
    EXPECT_GT(std::count_if(cpu.begin(), cpu.end(), [](std::int16_t l) { return l >= 0; }), 100000);
  }
}

}  // namespace
}  // namespace partgrasp
