// Categorisation and segmentation end to end on the built-in shapes (no PSB needed): a variant
// left out of the dataset is recognised and its parts recovered against its ground truth.
#include <gtest/gtest.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/threads.hpp"
#include "partgrasp/pipeline/recognition/categorizer.hpp"
#include "partgrasp/pipeline/recognition/segmenter.hpp"
#include "recognition_fixtures.hpp"

namespace partgrasp {
namespace {

// The sphere is left out: its silhouette is a disc from every side, so it cannot be told from
// the others' end-on views, and its hemispheres not from each other.
const std::vector<std::string> kShapes = {"box", "mug", "torus"};

BishPaParams params() {
  BishPaParams p = bish_pa_params("P1");
  p.image_size = 256;
  return p;
}

double accuracy(const std::vector<int>& labels, const LabelledCloud& truth,
                const std::vector<std::string>& names) {
  std::int64_t ok = 0;
  for (std::size_t j = 0; j < labels.size(); ++j)
    ok += names[labels[j]] == truth.label_names[truth.cloud.labels[j]];
  return double(ok) / double(labels.size());
}

SurfelCloud unlabelled(const LabelledCloud& c) {
  SurfelCloud s = c.cloud;
  s.labels.clear();
  s.label_set = {};
  return s;
}

TEST(Recognition, LeftOutVariantsAreCategorisedAndSegmented) {
  for (int v = 0; v < 3; ++v) {
    const PartDataset ds = build_part_dataset(test::builtin_training_set(kShapes, 4, v), params());
    for (const std::string& shape : kShapes) {
      const LabelledCloud truth = test::builtin_variant(shape, v);
      const SurfelCloud cloud = unlabelled(truth);
      const TestViews views = make_test_views(cloud, ds.params);
      for (SetDistance d : {SetDistance::oneway, SetDistance::symmetric}) {
        CategorizeOptions co;
        co.distance = d;
        const Categorization cat = categorize(ds, views, co);
        EXPECT_EQ(ds.categories[cat.category].name, shape) << "variant " << v;
        // Pruning never changes the scores.
        co.prune = false;
        EXPECT_EQ(categorize(ds, views, co).scores, cat.scores);
      }
      const int c = ds.find_category(shape);
      for (Refinement r : {Refinement::none, Refinement::icm, Refinement::graphcut}) {
        SegmentOptions so;
        so.refine = r;
        const Segmentation seg = segment(ds, c, cloud, views, so);
        ASSERT_EQ(seg.labels.size(), cloud.size());
        const double acc = accuracy(seg.labels, truth, ds.categories[c].labels);
        // Only the mug's parts show in its silhouettes; the box's sides and the torus' halves are
        // symmetric, so only the mug has an accuracy floor.
        if (shape == "mug") EXPECT_GE(acc, 0.9) << "variant " << v << " refine " << int(r);
        for (int l : seg.labels) ASSERT_TRUE(l >= 0 && l < int(ds.categories[c].labels.size()));
      }
    }
  }
}

TEST(Recognition, SameResultOnAnyThreadCount) {
  const PartDataset ds = build_part_dataset(test::builtin_training_set(kShapes, 3, 0), params());
  const SurfelCloud cloud = unlabelled(test::builtin_variant("mug", 0));
  std::vector<int> first;
  std::vector<std::int64_t> first_scores;
  for (int threads : {1, 2, 3}) {
    set_thread_count(threads);
    const TestViews views = make_test_views(cloud, ds.params);
    const Categorization cat = categorize(ds, views);
    const Segmentation seg = segment(ds, cat.category, cloud, views);
    if (first.empty()) {
      first = seg.labels;
      first_scores = cat.scores;
    }
    EXPECT_EQ(seg.labels, first) << threads << " threads";
    EXPECT_EQ(cat.scores, first_scores) << threads << " threads";
  }
  set_thread_count(0);
}

TEST(Recognition, BadRequestsAreTypedErrors) {
  const PartDataset ds = build_part_dataset(test::builtin_training_set({"mug"}, 2), params());
  const SurfelCloud cloud = unlabelled(test::builtin_variant("mug", 0));
  const TestViews views = make_test_views(cloud, ds.params);
  EXPECT_THROW(segment(ds, 5, cloud, views), InvalidInput);
  EXPECT_THROW(segment(ds, -1, cloud, views), InvalidInput);
}

}  // namespace
}  // namespace partgrasp
