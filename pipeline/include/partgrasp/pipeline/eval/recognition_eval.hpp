// What the recognition evaluations share (spec §10): build a dataset from training clouds, run
// categorisation and segmentation on unlabelled test clouds, score them against their labels,
// and aggregate. eval/psb_eval (k-fold over the PSB) and eval/synth_eval (generated objects) are
// protocols on top of it, so both report the same numbers under the same JSON keys.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "partgrasp/pipeline/recognition/bish_pa_params.hpp"
#include "partgrasp/pipeline/recognition/categorizer.hpp"
#include "partgrasp/pipeline/recognition/part_dataset.hpp"
#include "partgrasp/pipeline/recognition/segmenter.hpp"

namespace partgrasp {

// How each test cloud is recognised.
struct RecognitionEvalOptions {
  BishPaParams params = bish_pa_params("P1");
  CategorizeOptions categorize;
  SegmentOptions segment;
  std::string backend = "cpu";
};

struct EvalCloudResult {
  std::string category, predicted, name;
  int fold = 0, repeat = 0;
  std::int64_t points = 0,
               correct_points = 0;  // correct_points counted only when categorised right
  double project_s = 0, categorize_s = 0, segment_s = 0, total_s = 0;
};

struct EvalCategoryResult {
  std::string category;
  int clouds = 0, correct = 0;
  std::int64_t points = 0, correct_points = 0;  // over correctly categorised clouds
  double categorization_accuracy = 0, segmentation_accuracy = 0;
};

struct RecognitionEvalResult {
  double categorization_accuracy = 0;  // percent of test clouds
  double segmentation_accuracy = 0;    // percent of points of correctly categorised clouds, pooled
  double segmentation_accuracy_mean = 0;     // the mean of per-cloud percentages (also reported)
  double time_median_s = 0, time_p90_s = 0;  // per cloud: project + categorise + segment
  double build_s = 0;                        // building the datasets, all together
  std::vector<EvalCategoryResult> per_category;
  std::vector<EvalCloudResult> clouds;
};

// Recognises `truth` without its labels against `dataset` and scores it (fold and repeat 0):
// categorise, then segment with the predicted category, as a user's run would; its points count
// as correct when the predicted part's name equals the true one. `labels`, when given, receives
// the predicted part per point (indices into the predicted category's dataset labels).
EvalCloudResult recognize_and_score(const PartDataset& dataset, const LabelledCloud& truth,
                                    const RecognitionEvalOptions& options,
                                    std::vector<int>* labels = nullptr);

// Builds a dataset from `train` (timed into result.build_s), then recognises each of `test`
// with recognize_and_score() and appends one EvalCloudResult per cloud, tagged with fold and
// repeat. `on_cloud` runs after each.
void evaluate_split(std::vector<LabelledCloud> train, const std::vector<const LabelledCloud*>& test,
                    const RecognitionEvalOptions& options, int fold, int repeat,
                    RecognitionEvalResult& result, const std::function<void()>& on_cloud = {});

// The nearest-rank q-quantile of v (q in [0, 1]; 0.5: the lower median), 0 for an empty v.
double percentile(std::vector<double> v, double q);

// Fills the accuracies, per-category results and time percentiles from result.clouds.
void aggregate(RecognitionEvalResult& result);

// The keys every evaluation's JSON shares: partgrasp_version, parameters (the BiSH-PA set and
// the recognition switches), categorization_accuracy, segmentation_accuracy,
// segmentation_accuracy_mean_per_cloud, time_per_cloud_s {median, p90}, build_s, clouds,
// per_category, results (one object per cloud, "model" its name). Returned as a JSON text.
std::string recognition_eval_json(const RecognitionEvalOptions& options,
                                  const RecognitionEvalResult& result);

// The per-category results as a Markdown table (category, clouds, Cat. %, Segm. %).
std::string recognition_eval_category_table(const RecognitionEvalResult& result);

}  // namespace partgrasp
