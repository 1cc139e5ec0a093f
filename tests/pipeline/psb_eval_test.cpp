// A small PSB evaluation (a few categories, one fold) with accuracy floors, and the evaluation's
// bookkeeping checked against its own per-cloud results. Skips, saying so, without the PSB copy.
#include "partgrasp/pipeline/eval/psb_eval.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace partgrasp {
namespace {

TEST(PsbEval, SmokeFoldMeetsAccuracyFloors) {
  PARTGRASP_REQUIRE_PSB(psb);
  PsbEvalOptions o;
  o.data = psb;
  o.params = bish_pa_params("P1");
  o.categories = {"Airplane", "Chair", "Cup", "Glasses", "Hand"};
  o.folds = {0};
  o.models_per_category = 12;  // 9 training and 3 test models per category
  const PsbEvalResult r = evaluate_psb(o);
  ASSERT_EQ(r.clouds.size(), 15u);

  // Recount from the per-cloud results (spec §10 definitions).
  int correct = 0;
  std::int64_t points = 0, correct_points = 0;
  for (const EvalCloudResult& c : r.clouds) {
    EXPECT_EQ(c.fold, 0);
    EXPECT_GT(c.points, 0);
    EXPECT_LE(c.correct_points, c.points);
    if (c.predicted == c.category) {
      ++correct;
      points += c.points;
      correct_points += c.correct_points;
    } else {
      EXPECT_EQ(c.correct_points, 0);
    }
  }
  EXPECT_DOUBLE_EQ(r.categorization_accuracy, 100.0 * correct / 15.0);
  if (points) {
    EXPECT_DOUBLE_EQ(r.segmentation_accuracy, 100.0 * double(correct_points) / double(points));
  }

  // Floors well below the full P1 result, so that a broken stage fails and noise does not.
  EXPECT_GE(r.categorization_accuracy, 60.0);
  EXPECT_GE(r.segmentation_accuracy, 75.0);

  const nlohmann::json j = nlohmann::json::parse(psb_eval_json(o, r));
  EXPECT_EQ(j.at("clouds").get<int>(), 15);
  EXPECT_TRUE(j.contains("per_category"));
  EXPECT_TRUE(j.at("time_per_cloud_s").contains("median"));
  EXPECT_TRUE(j.at("time_per_cloud_s").contains("p90"));
  EXPECT_EQ(j.at("results").size(), 15u);
}

}  // namespace
}  // namespace partgrasp
