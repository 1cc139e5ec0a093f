#include "partgrasp/pipeline/eval/synth_eval.hpp"

#include <cstdio>
#include <sstream>

#include <nlohmann/json.hpp>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/pipeline/synth/object_families.hpp"
#include "partgrasp/pipeline/synth/synth_dataset.hpp"

namespace partgrasp {

RecognitionEvalResult evaluate_synth(const SynthEvalOptions& options) {
  validate(options.params);
  if (options.train_per_category < 1 || options.test_per_category < 1)
    throw InvalidInput(
        "synth evaluation: --train-per-category and --test-per-category must be "
        ">= 1 (got " +
        std::to_string(options.train_per_category) + " and " +
        std::to_string(options.test_per_category) + ")");
  const std::vector<std::string> categories =
      options.categories.empty() ? synth_categories() : options.categories;
  std::vector<LabelledCloud> train =
      synth_clouds(categories, options.seed, options.train_per_category, options.params);
  const std::vector<LabelledCloud> test =
      synth_clouds(categories, options.seed + std::uint64_t(options.train_per_category),
                   options.test_per_category, options.params);
  std::vector<const LabelledCloud*> test_ptrs;
  for (const LabelledCloud& c : test) test_ptrs.push_back(&c);

  RecognitionEvalResult result;
  int done = 0;
  evaluate_split(std::move(train), test_ptrs, options, 0, 0, result, [&] {
    if (options.progress) options.progress(++done, int(test.size()));
  });
  aggregate(result);
  return result;
}

std::string synth_eval_json(const SynthEvalOptions& o, const RecognitionEvalResult& r) {
  nlohmann::json j = nlohmann::json::parse(recognition_eval_json(o, r));
  j["parameters"]["train_per_category"] = o.train_per_category;
  j["parameters"]["test_per_category"] = o.test_per_category;
  j["parameters"]["seed"] = o.seed;
  j["parameters"]["categories"] = o.categories.empty() ? synth_categories() : o.categories;
  return j.dump(2);
}

std::string synth_eval_markdown(const SynthEvalOptions& o, const RecognitionEvalResult& r) {
  std::ostringstream s;
  char line[256];
  s << "| set | train/test per category | clouds | Cat. % | Segm. % | median s | p90 s | paper "
       "RD Cat. % | paper RD Segm. % |\n|---|---|---|---|---|---|---|---|---|\n";
  std::snprintf(line, sizeof line,
                "| %s | %d/%d | %zu | %.2f | %.2f | %.3f | %.3f | 100 | 93.12 |\n",
                o.params.name.c_str(), o.train_per_category, o.test_per_category, r.clouds.size(),
                r.categorization_accuracy, r.segmentation_accuracy, r.time_median_s, r.time_p90_s);
  s << line << "\n" << recognition_eval_category_table(r);
  return s.str();
}

}  // namespace partgrasp
