// Categorisation and segmentation end to end on the built-in shapes (no PSB needed): a variant
// left out of the dataset is recognised and its parts recovered against its ground truth.
#include <gtest/gtest.h>

#include <fstream>
#include <limits>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/threads.hpp"
#include "partgrasp/pipeline/recognition/categorizer.hpp"
#include "partgrasp/pipeline/recognition/query_input.hpp"
#include "partgrasp/pipeline/recognition/segmenter.hpp"
#include "recognition_fixtures.hpp"
#include "test_support.hpp"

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
        if (shape == "mug") {
          EXPECT_GE(acc, 0.9) << "variant " << v << " refine " << int(r);
        }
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

TEST(Recognition, BareXyzCloudIsSegmentedLikeTheMesh) {
  // A PCD with only x y z (no normals, no radii), as a depth sensor gives: normals are estimated
  // and disc radii come from the point spacing (load_query), then recognition runs as usual.
  const PartDataset ds = build_part_dataset(test::builtin_training_set(kShapes, 4, 1), params());
  const LabelledCloud truth = test::builtin_variant("mug", 1);
  test::TempDir dir;
  {
    std::ofstream out(dir / "mug.pcd");
    out << "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH "
        << truth.cloud.size() << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS "
        << truth.cloud.size() << "\nDATA ascii\n";
    out.precision(9);
    for (std::size_t j = 0; j < truth.cloud.size(); ++j) {
      const Eigen::Vector3f p = truth.cloud.position(j);
      out << p.x() << " " << p.y() << " " << p.z() << "\n";
    }
  }
  const LoadedInput in = load_query((dir / "mug.pcd").string(), ds.params);
  EXPECT_EQ(in.kind, "cloud");
  EXPECT_TRUE(in.normals_estimated);
  EXPECT_FALSE(in.radii_from_file);
  ASSERT_EQ(in.cloud.size(), truth.cloud.size());
  const TestViews views = make_test_views(in.cloud, ds.params);
  const Categorization cat = categorize(ds, views);
  EXPECT_EQ(ds.categories[cat.category].name, "mug");
  const Segmentation seg = segment(ds, ds.find_category("mug"), in.cloud, views);
  EXPECT_GE(accuracy(seg.labels, truth, ds.categories[ds.find_category("mug")].labels), 0.85);
}

// The part prior (SegmentOptions::favoured_label): the favoured label's summed votes are
// scaled by the weight and nothing else changes; the provisional labels are the argmax of the
// scaled votes (ties to the lower label), so the favoured part can only grow.
TEST(Recognition, FavouredLabelScalesItsVotesOnly) {
  const PartDataset ds = build_part_dataset(test::builtin_training_set({"mug"}, 3, 0), params());
  const SurfelCloud cloud = unlabelled(test::builtin_variant("mug", 1));
  const TestViews views = make_test_views(cloud, ds.params);
  const int c = ds.find_category("mug");
  const int labels = int(ds.categories[c].labels.size());
  ASSERT_GE(labels, 2);
  SegmentOptions plain;
  plain.refine = Refinement::none;
  const Segmentation base = segment(ds, c, cloud, views, plain);
  for (int favoured = 0; favoured < labels; ++favoured) {
    SegmentOptions so = plain;
    so.favoured_label = favoured;
    so.favoured_weight = 4.0;  // a power of two: the scaled sums are exact
    const Segmentation seg = segment(ds, c, cloud, views, so);
    ASSERT_EQ(seg.votes.points, int(cloud.size()));
    ASSERT_EQ(seg.votes.labels, labels);
    std::int64_t grew = 0;
    for (int j = 0; j < seg.votes.points; ++j) {
      for (int l = 0; l < labels; ++l)
        ASSERT_EQ(seg.votes.at(j, l), base.votes.at(j, l) * (l == favoured ? 4.0 : 1.0))
            << "point " << j << " label " << l;
      if (!seg.votes.voted(j)) continue;
      int argmax = 0;  // the definition, ties to the lower index
      for (int l = 1; l < labels; ++l)
        if (seg.votes.at(j, l) > seg.votes.at(j, argmax)) argmax = l;
      ASSERT_EQ(seg.provisional[j], argmax) << "point " << j;
      if (base.provisional[j] == favoured) {
        ASSERT_EQ(seg.provisional[j], favoured) << "point " << j;
      }
      grew += seg.provisional[j] == favoured && base.provisional[j] != favoured;
    }
    // The weight matters here: some point with a minority of votes for the label changes.
    EXPECT_GT(grew, 0) << ds.categories[c].labels[favoured];
  }
  // Weight 1 is no prior at all, through the graph cut too.
  SegmentOptions one;
  one.favoured_label = 1;
  one.favoured_weight = 1.0;
  EXPECT_EQ(segment(ds, c, cloud, views, one).labels, segment(ds, c, cloud, views).labels);
  // Bad priors are typed errors.
  SegmentOptions bad;
  bad.favoured_label = labels;
  EXPECT_THROW(segment(ds, c, cloud, views, bad), InvalidInput);
  bad.favoured_label = -2;
  EXPECT_THROW(segment(ds, c, cloud, views, bad), InvalidInput);
  bad.favoured_label = 0;
  for (const double w : {0.0, -2.0, std::numeric_limits<double>::quiet_NaN()}) {
    bad.favoured_weight = w;
    EXPECT_THROW(segment(ds, c, cloud, views, bad), InvalidInput) << w;
  }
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
