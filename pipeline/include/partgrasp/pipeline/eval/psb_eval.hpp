// The PSB evaluation of BiSH-PA (spec §10, paper.md §IV-A, Table II): k-fold cross-validation
// over the labelled Princeton Segmentation Benchmark, categorisation and segmentation accuracy,
// and time per cloud.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "partgrasp/pipeline/recognition/bish_pa_params.hpp"
#include "partgrasp/pipeline/recognition/categorizer.hpp"
#include "partgrasp/pipeline/recognition/segmenter.hpp"

namespace partgrasp {

struct PsbEvalOptions {
  std::filesystem::path data;  // the PSB folder (categories.tsv, folds.tsv, ...)
  BishPaParams params = bish_pa_params("P1");
  std::vector<std::string> categories;  // empty: the 16 semantic ones
  bool all_categories = false;          // all 19 (categorisation only makes sense for all)
  std::vector<int> folds;               // test folds to run; empty: all
  int repeats = 1;  // repeat 0 uses folds.tsv; repeat r > 0 re-draws stratified folds, seed r
  int models_per_category = 0;  // > 0: only the first models of each category (smoke)
  CategorizeOptions categorize;
  SegmentOptions segment;
  std::string backend = "cpu";
  // Called after each test cloud with (clouds done, clouds in all).
  std::function<void(int, int)> progress;
};

struct PsbCloudResult {
  std::string category, predicted;
  int model = 0, fold = 0, repeat = 0;
  std::int64_t points = 0,
               correct_points = 0;  // correct_points counted only when categorised right
  double project_s = 0, categorize_s = 0, segment_s = 0, total_s = 0;
};

struct PsbCategoryResult {
  std::string category;
  int clouds = 0, correct = 0;
  std::int64_t points = 0, correct_points = 0;  // over correctly categorised clouds
  double categorization_accuracy = 0, segmentation_accuracy = 0;
};

struct PsbEvalResult {
  double categorization_accuracy = 0;  // percent of test clouds
  double segmentation_accuracy = 0;    // percent of points of correctly categorised clouds, pooled
  double segmentation_accuracy_mean = 0;     // the mean of per-cloud percentages (also reported)
  double time_median_s = 0, time_p90_s = 0;  // per cloud: project + categorise + segment
  double build_s = 0;                        // building the fold datasets, all together
  std::vector<PsbCategoryResult> per_category;
  std::vector<PsbCloudResult> clouds;
  std::vector<std::vector<int>>
      fold_models;  // per repeat: model id -> fold, as (id, fold) pairs flattened
};

// Runs the evaluation. Throws ParseError / InvalidInput for a bad PSB folder or options.
PsbEvalResult evaluate_psb(const PsbEvalOptions& options);

// The result as JSON (with partgrasp_version and the parameters) and as a Markdown table next to
// the paper's Table II row.
std::string psb_eval_json(const PsbEvalOptions& options, const PsbEvalResult& result);
std::string psb_eval_markdown(const PsbEvalOptions& options, const PsbEvalResult& result);

}  // namespace partgrasp
