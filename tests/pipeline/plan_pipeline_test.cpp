// The whole pipeline on generated scenes: a simulated scan of a cup and a hammer, "grasp the cup
// by its handle", judged by the scene's ground truth.
#include "partgrasp/pipeline/plan/pipeline.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <vector>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/pipeline/motion/collision_world.hpp"
#include "partgrasp/pipeline/motion/kinematics.hpp"
#include "partgrasp/pipeline/recognition/bish_pa_params.hpp"
#include "partgrasp/pipeline/synth/scene_composer.hpp"
#include "partgrasp/pipeline/synth/synth_dataset.hpp"

namespace partgrasp {
namespace {

const PartDataset& dataset() {
  static const PartDataset ds =
      build_part_dataset(synth_clouds({"cup", "hammer", "jug", "pan"}, 0, 6, bish_pa_params("P1")),
                         bish_pa_params("P1"));
  return ds;
}

Scene two_objects(std::vector<std::string> categories, std::uint64_t seed) {
  ComposeOptions o;
  o.object_count = 2;
  o.categories = std::move(categories);
  o.seed = seed;
  return compose_scene(o);
}

int scene_index(const Scene& scene, const std::string& category) {
  for (std::size_t i = 0; i < scene.objects.size(); ++i)
    if (scene.objects[i].category == category) return int(i);
  return -1;
}

// The demo's scene (partgrasp demo): a cup and a hammer.
constexpr std::uint64_t kDemoSeed = 18292172199342682312ull;

TEST(Pipeline, GraspsTheCupByItsHandle) {
  const Scene scene = two_objects({"cup", "hammer"}, kDemoSeed);
  std::vector<PipelineStage> stages;
  PipelineOptions o;
  o.progress = [&](const PipelineProgress& p) {
    if (stages.empty() || stages.back() != p.stage) stages.push_back(p.stage);
  };
  const Pipeline pipeline(dataset(), o);
  const PipelineResult r = pipeline.run(scene, ".", {"cup", "handle"});
  ASSERT_TRUE(r.success()) << r.failure_cause << ": " << r.detail;
  ASSERT_GE(r.target, 0);
  const RecognizedCluster& target = r.clusters[r.target];
  EXPECT_EQ(target.category, "cup");
  EXPECT_EQ(target.truth_object, scene_index(scene, "cup"));
  EXPECT_GT(target.part_points, 0);
  ASSERT_TRUE(r.motion.found());
  ASSERT_TRUE(r.execution.has_value());
  EXPECT_TRUE(r.execution->success);
  EXPECT_EQ(r.execution->grasped_object, scene_index(scene, "cup"));
  EXPECT_GT(r.execution->part_points_touched, 0);
  // The chosen grasp is one of the ranked candidates and the tool ends on it.
  const GraspCandidate& g = r.grasps.at(r.motion.grasp);
  const Eigen::Isometry3d X_WT = tool_pose(r.robot, r.motion.waypoints.back(), r.X_WB);
  EXPECT_LT((X_WT.translation() - g.X_WG.translation()).norm(), 1e-5);
  EXPECT_EQ(r.motion.waypoints.front(), r.start);
  // The stages reported in order, and the time table is filled.
  const std::vector<PipelineStage> expected{PipelineStage::scan,     PipelineStage::fusion,
                                            PipelineStage::clusters, PipelineStage::categorize,
                                            PipelineStage::segment,  PipelineStage::categorize,
                                            PipelineStage::segment,  PipelineStage::grasps,
                                            PipelineStage::motion,   PipelineStage::execute};
  ASSERT_GE(stages.size(), 6u);
  EXPECT_EQ(stages.front(), PipelineStage::scan);
  EXPECT_EQ(stages.back(), PipelineStage::execute);
  for (std::size_t i = 1; i < stages.size(); ++i) {
    // stages never go back except categorize <-> segment between clusters
    const bool recognition =
        (stages[i] == PipelineStage::categorize || stages[i] == PipelineStage::segment) &&
        (stages[i - 1] == PipelineStage::categorize || stages[i - 1] == PipelineStage::segment);
    EXPECT_TRUE(recognition || int(stages[i]) > int(stages[i - 1])) << i;
  }
  EXPECT_GT(r.times.scan, 0);
  EXPECT_GT(r.times.fusion, 0);
  EXPECT_GT(r.times.categorize, 0);
  EXPECT_GT(r.times.grasps, 0);
  EXPECT_GT(r.times.motion, 0);
  EXPECT_NEAR(r.times.planning,
              r.times.viewpoint_filter + r.times.categorize + r.times.segment + r.times.grasps +
                  r.times.motion,
              1e-9);
  EXPECT_GE(r.times.total, r.times.planning + r.times.scan);
}

TEST(Pipeline, TheSameSeedGivesTheSamePlan) {
  const Scene scene = two_objects({"cup", "hammer"}, kDemoSeed);
  const Pipeline pipeline(dataset());
  const PipelineResult a = pipeline.run(scene, ".", {"cup", "handle"});
  const PipelineResult b = pipeline.run(scene, ".", {"cup", "handle"});
  ASSERT_EQ(a.grasps.size(), b.grasps.size());
  EXPECT_EQ(a.motion.grasp, b.motion.grasp);
  EXPECT_EQ(a.motion.waypoints, b.motion.waypoints);
  EXPECT_EQ(a.failure_cause, b.failure_cause);
}

TEST(Pipeline, BadTasksAreRefusedBeforeAnyStage) {
  const Scene scene = two_objects({"cup", "hammer"}, 3);
  int calls = 0;
  PipelineOptions o;
  o.progress = [&](const PipelineProgress&) { ++calls; };
  const Pipeline pipeline(dataset(), o);
  try {
    pipeline.run(scene, ".", {"teapot", "spout"});
    FAIL() << "expected InvalidInput";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("unknown category 'teapot' (the dataset has cup, hammer, "
                                         "jug, pan)"),
              std::string::npos)
        << e.what();
  }
  try {
    pipeline.run(scene, ".", {"cup", "spout"});
    FAIL() << "expected InvalidInput";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("has no part 'spout' (its parts: body, handle)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(calls, 0);
}

TEST(Pipeline, NoObjectOfTheCategoryIsAFailureNotACrash) {
  const Scene scene = two_objects({"hammer", "pan"}, 5);
  PipelineOptions o;
  const Pipeline pipeline(dataset(), o);
  const PipelineResult r = pipeline.run(scene, ".", {"jug", "handle"});
  EXPECT_FALSE(r.success());
  EXPECT_EQ(r.failure_cause, "no object of the category");
  EXPECT_NE(r.detail.find("is a 'jug'"), std::string::npos) << r.detail;
  EXPECT_EQ(r.target, -1);
  EXPECT_FALSE(r.execution.has_value());
}

// The category tolerance: a cluster is segmented as the task's category when it categorises as
// it, or when its score for it is within the tolerance of its best; 0 is the paper's rule.
TEST(Pipeline, CategoryToleranceAdmitsCloseRunnersUpOnly) {
  const Scene scene = two_objects({"hammer", "pan"}, 5);
  for (const double tolerance : {0.0, 0.05, 1.0}) {
    PipelineOptions o;
    o.category_tolerance = tolerance;
    const PipelineResult r = Pipeline(dataset(), o).run(scene, ".", {"jug", "handle"});
    ASSERT_FALSE(r.clusters.empty());
    int candidates = 0;
    for (const RecognizedCluster& c : r.clusters) {
      EXPECT_GE(c.task_score_ratio, 1.0);
      EXPECT_EQ(c.task_score_ratio == 1.0, c.category == "jug") << c.category;
      const bool candidate = c.category == "jug" || c.task_score_ratio <= 1 + tolerance;
      // A candidate is segmented unless no point got a vote; a non-candidate never is.
      if (!candidate) {
        EXPECT_FALSE(c.segmented) << "tolerance " << tolerance;
      }
      candidates += candidate;
    }
    if (candidates == 0) {
      EXPECT_EQ(r.failure_cause, "no object of the category");
    }
    // Neither a hammer nor a pan scores within 5 % of its best as a jug.
    if (tolerance <= 0.05) {
      EXPECT_EQ(candidates, 0) << "tolerance " << tolerance;
    }
    if (tolerance == 1.0) {
      // The pan scores 1.46 times its best as a jug, the hammer 2.03 times: the pan is segmented
      // as a jug.
      EXPECT_GE(candidates, 1);
      for (const RecognizedCluster& c : r.clusters) {
        if (c.task_score_ratio <= 2.0) {
          EXPECT_TRUE(c.segmented) << c.category;
        }
      }
    }
  }
  PipelineOptions bad;
  bad.category_tolerance = -0.1;
  EXPECT_THROW(Pipeline(dataset(), bad), InvalidInput);
}

// Precision and recall of a cluster's l* points against the scene's ground truth: the truth
// (object, part) that the fused map keeps per surfel (SurfelMap::object, part), as eval scans
// scores it, over the cluster's points of its own object.
struct PartRecovery {
  int labelled = 0, truth = 0, correct = 0;
  double precision() const { return labelled > 0 ? double(correct) / labelled : 0.0; }
  double recall() const { return truth > 0 ? double(correct) / truth : 0.0; }
};

PartRecovery part_recovery(const PipelineResult& r, const RecognizedCluster& cluster,
                           const Scene& scene, int part) {
  PartRecovery out;
  const SurfelMap& map = r.perception.map;
  const std::vector<std::int32_t>& indices = r.perception.objects.at(cluster.cluster).indices;
  const int o = cluster.truth_object;
  const std::string& part_name = cluster.cloud.label_set.entries.at(part).name;
  for (std::size_t j = 0; j < indices.size(); ++j) {
    const std::int32_t i = indices[j];
    if (map.object[i] != o || map.part[i] < 0) continue;
    const bool is_part = scene.objects[o].parts[map.part[i]] == part_name;
    const bool said_part = cluster.cloud.labels[j] == part;
    out.truth += is_part;
    out.labelled += said_part;
    out.correct += is_part && said_part;
  }
  return out;
}

// The part prior (PipelineOptions::part_vote_weight) on cups whose handles the silhouettes hide
// in many views: weighing the handle's votes 2x (the default) finds more of the true handle, and
// what it adds is mostly handle. 1 is the paper's rule.
TEST(Pipeline, PartWeightRecoversTheHandleTheSilhouettesHide) {
  for (const std::uint64_t seed : {1037248706610227058ull, 10818823766056842806ull}) {
    const Scene scene = two_objects({"cup", seed == 1037248706610227058ull ? "pan" : "jug"}, seed);
    PartRecovery with[2];
    for (int w = 0; w < 2; ++w) {
      PipelineOptions o;
      o.part_vote_weight = w == 0 ? 1.0 : PipelineOptions().part_vote_weight;
      const PipelineResult r = Pipeline(dataset(), o).run(scene, ".", {"cup", "handle"});
      for (const RecognizedCluster& c : r.clusters)
        if (c.segmented && c.truth_object == scene_index(scene, "cup"))
          with[w] = part_recovery(r, c, scene, 1);
    }
    // Measured: recall 0.48 -> 0.91 at precision 1.00 (seed ...058), 0.59 -> 0.79 at 0.99.
    ASSERT_GT(with[0].truth, 0);
    EXPECT_GE(with[1].recall(), with[0].recall() + 0.15) << "seed " << seed;
    EXPECT_GE(with[1].precision(), 0.9) << "seed " << seed;
  }
  PipelineOptions bad;
  for (const double w : {0.0, -1.0, std::numeric_limits<double>::infinity()}) {
    bad.part_vote_weight = w;
    EXPECT_THROW(Pipeline(dataset(), bad), InvalidInput) << w;
  }
}

// Entering later: a known category skips categorisation; own grasps replace generation. Grasps
// far out of the arm's reach give "no motion plan", with every attempt recorded.
TEST(Pipeline, KnownCategoryAndOwnGrasps) {
  const Scene scene = two_objects({"cup", "hammer"}, 3);
  PipelineOptions o;
  o.known_category = true;
  int source_calls = 0;
  o.grasp_source = [&](const SurfelCloud& target, int part, const SurfelCloud&) {
    ++source_calls;
    EXPECT_FALSE(target.labels.empty());
    EXPECT_EQ(part, 1);  // cup: body, handle
    GraspCandidate far;
    far.X_WG.translation() = Eigen::Vector3d(3, 0, 1);
    return std::vector<GraspCandidate>{far};
  };
  const Pipeline pipeline(dataset(), o);
  const PipelineResult r = pipeline.run(scene, ".", {"cup", "handle"});
  for (const RecognizedCluster& c : r.clusters) EXPECT_EQ(c.category, "cup");
  EXPECT_GE(source_calls, 1);
  EXPECT_EQ(r.failure_cause, "no motion plan");
  ASSERT_FALSE(r.motion.attempts.empty());
  EXPECT_EQ(r.motion.attempts[0].outcome, "no IK for the grasp");
}

}  // namespace
}  // namespace partgrasp
