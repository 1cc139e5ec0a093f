#include "partgrasp/pipeline/eval/synth_eval.hpp"

#include <set>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/pipeline/eval/psb_eval.hpp"

namespace partgrasp {
namespace {

SynthEvalOptions small_options() {
  SynthEvalOptions o;
  o.categories = {"cup", "hammer", "fourleg"};
  o.train_per_category = 3;
  o.test_per_category = 2;
  o.seed = 40;
  return o;
}

TEST(SynthEval, CountsAddUpAndTheEasyFamiliesAreRecognised) {
  const SynthEvalOptions o = small_options();
  const RecognitionEvalResult r = evaluate_synth(o);
  ASSERT_EQ(r.clouds.size(), 6u);
  int correct = 0;
  std::int64_t points = 0, correct_points = 0;
  for (const EvalCloudResult& c : r.clouds) {
    // Test members follow the training ones: seeds 43 and 44.
    EXPECT_TRUE(c.name == c.category + "_43" || c.name == c.category + "_44") << c.name;
    EXPECT_LE(c.correct_points, c.points);
    if (c.predicted == c.category) {
      ++correct;
      points += c.points;
      correct_points += c.correct_points;
    } else {
      EXPECT_EQ(c.correct_points, 0);
    }
  }
  EXPECT_DOUBLE_EQ(r.categorization_accuracy, 100.0 * correct / 6.0);
  ASSERT_GT(points, 0);
  EXPECT_DOUBLE_EQ(r.segmentation_accuracy, 100.0 * double(correct_points) / double(points));
  ASSERT_EQ(r.per_category.size(), 3u);
  // Floors far below what the full evaluation reaches, so a broken stage fails and a hard
  // member does not.
  EXPECT_GE(r.categorization_accuracy, 66.0);
  EXPECT_GE(r.segmentation_accuracy, 70.0);
}

TEST(SynthEval, JsonHasTheKeysOfThePsbEvaluation) {
  SynthEvalOptions o = small_options();
  o.categories = {"cup", "pan"};
  o.train_per_category = 1;
  o.test_per_category = 1;
  const RecognitionEvalResult r = evaluate_synth(o);
  const nlohmann::json synth = nlohmann::json::parse(synth_eval_json(o, r));
  PsbEvalOptions psb_options;
  const nlohmann::json psb = nlohmann::json::parse(psb_eval_json(psb_options, PsbEvalResult{}));
  std::set<std::string> synth_keys, psb_keys;
  for (const auto& [k, v] : synth.items()) synth_keys.insert(k);
  for (const auto& [k, v] : psb.items())
    if (k != "fold_of_model") psb_keys.insert(k);
  EXPECT_EQ(synth_keys, psb_keys);
  EXPECT_EQ(synth["parameters"]["train_per_category"], 1);
  EXPECT_EQ(synth["results"].size(), 2u);
  EXPECT_EQ(synth["results"][0]["model"], "cup_41");  // seed 40 trains, 41 tests
}

TEST(SynthEval, RefusesEmptySplits) {
  SynthEvalOptions o = small_options();
  o.test_per_category = 0;
  EXPECT_THROW(evaluate_synth(o), InvalidInput);
  o = small_options();
  o.categories = {"teapot"};
  EXPECT_THROW(evaluate_synth(o), InvalidInput);
}

}  // namespace
}  // namespace partgrasp
