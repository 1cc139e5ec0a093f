// The PSB evaluation of BiSH-PA (spec §10, paper.md §IV-A, Table II): k-fold cross-validation
// over the labelled Princeton Segmentation Benchmark, categorisation and segmentation accuracy,
// and time per cloud.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "partgrasp/pipeline/eval/recognition_eval.hpp"

namespace partgrasp {

struct PsbEvalOptions : RecognitionEvalOptions {
  std::filesystem::path data;           // the PSB folder (categories.tsv, folds.tsv, ...)
  std::vector<std::string> categories;  // empty: the 16 semantic ones
  bool all_categories = false;          // all 19 (categorisation only makes sense for all)
  std::vector<int> folds;               // test folds to run; empty: all
  int repeats = 1;  // repeat 0 uses folds.tsv; repeat r > 0 re-draws stratified folds, seed r
  int models_per_category = 0;  // > 0: only the first models of each category (smoke)
  // Called after each test cloud with (clouds done, clouds in all).
  std::function<void(int, int)> progress;
};

// Each cloud's name is its PSB model id.
struct PsbEvalResult : RecognitionEvalResult {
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
