// BiSH-PA on generated objects (issue 4): a dataset built from `train_per_category` members of
// each synthetic family, tested on `test_per_category` other members, complete clouds. The
// counterpart of the paper's small real-object dataset (RD, Table II: 100 % / 93.12 %).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "partgrasp/pipeline/eval/recognition_eval.hpp"

namespace partgrasp {

struct SynthEvalOptions : RecognitionEvalOptions {
  std::vector<std::string> categories;  // empty: all synth_categories()
  int train_per_category = 10;
  int test_per_category = 10;
  // Training members have seeds seed .. seed + train - 1, test members the next test ones, so
  // the two sets never share an object.
  std::uint64_t seed = 0;
  std::function<void(int, int)> progress;  // (test clouds done, test clouds in all)
};

// Throws InvalidInput for counts below 1 or an unknown category.
RecognitionEvalResult evaluate_synth(const SynthEvalOptions& options);

// JSON with the keys of eval psb (recognition_eval_json) and the split; Markdown beside the
// paper's RD row.
std::string synth_eval_json(const SynthEvalOptions& options, const RecognitionEvalResult& result);
std::string synth_eval_markdown(const SynthEvalOptions& options,
                                const RecognitionEvalResult& result);

}  // namespace partgrasp
