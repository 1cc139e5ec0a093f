#include "partgrasp/pipeline/eval/psb_eval.hpp"

#include <algorithm>
#include <cstdio>
#include <map>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/psb.hpp"
#include "partgrasp/pipeline/recognition/part_dataset.hpp"

namespace partgrasp {

PsbEvalResult evaluate_psb(const PsbEvalOptions& options) {
  validate(options.params);
  if (options.repeats < 1) throw InvalidInput("PSB evaluation: repeats must be >= 1");
  const PsbIndex index = read_psb_index(options.data);
  std::vector<std::string> categories = options.categories;
  if (categories.empty())
    for (const PsbCategory& c : index.categories)
      if (options.all_categories || c.semantic) categories.push_back(c.name);
  std::vector<int> models;
  if (options.models_per_category > 0)
    for (const std::string& c : categories) {
      const std::vector<int> ids = index.model_ids(c);
      for (int i = 0; i < std::min<int>(options.models_per_category, int(ids.size())); ++i)
        models.push_back(ids[i]);
    }
  std::vector<LabelledCloud> all =
      load_psb_clouds(options.data, categories, models, options.params);
  std::vector<int> folds = options.folds;
  if (folds.empty()) folds = {0, 1, 2, 3};
  for (int f : folds)
    if (f < 0 || f > 3)
      throw InvalidInput("PSB evaluation: fold " + std::to_string(f) + " outside 0..3");

  PsbEvalResult result;
  const int total = int(all.size()) * options.repeats * int(folds.size()) / 4;
  int done = 0;
  for (int repeat = 0; repeat < options.repeats; ++repeat) {
    // Fold of each cloud: folds.tsv for repeat 0, else stratified by category, seeded by the
    // repeat (spec §10 Decision): shuffle each category's models, fold = rank % 4.
    std::vector<int> fold_of(all.size());
    std::map<std::string, std::vector<int>> by_category;
    for (std::size_t i = 0; i < all.size(); ++i) by_category[all[i].category].push_back(int(i));
    for (auto& [name, members] : by_category) {
      if (repeat == 0) {
        for (int i : members) fold_of[i] = index.find_model(std::stoi(all[i].name))->fold;
      } else {
        std::mt19937_64 rng(std::uint64_t(repeat) * 7919u + std::hash<std::string>{}(name) % 1000u);
        std::vector<int> order = members;
        std::shuffle(order.begin(), order.end(), rng);
        for (std::size_t r = 0; r < order.size(); ++r) fold_of[order[r]] = int(r % 4);
      }
    }
    std::vector<int> flat;
    for (std::size_t i = 0; i < all.size(); ++i) {
      flat.push_back(std::stoi(all[i].name));
      flat.push_back(fold_of[i]);
    }
    result.fold_models.push_back(flat);

    for (int fold : folds) {
      std::vector<LabelledCloud> train;
      std::vector<const LabelledCloud*> test;
      for (std::size_t i = 0; i < all.size(); ++i) {
        if (fold_of[i] != fold)
          train.push_back(all[i]);
        else
          test.push_back(&all[i]);
      }
      evaluate_split(std::move(train), test, options, fold, repeat, result, [&] {
        if (options.progress) options.progress(++done, total);
      });
    }
  }
  aggregate(result);
  return result;
}

std::string psb_eval_json(const PsbEvalOptions& o, const PsbEvalResult& r) {
  nlohmann::json j = nlohmann::json::parse(recognition_eval_json(o, r));
  j["parameters"]["repeats"] = o.repeats;
  j["parameters"]["folds"] = o.folds.empty() ? std::vector<int>{0, 1, 2, 3} : o.folds;
  for (auto& c : j["results"]) c["model"] = std::stoi(c["model"].get<std::string>());
  nlohmann::json folds = nlohmann::json::array();
  for (const auto& flat : r.fold_models) {
    nlohmann::json f = nlohmann::json::object();
    for (std::size_t i = 0; i + 1 < flat.size(); i += 2) f[std::to_string(flat[i])] = flat[i + 1];
    folds.push_back(f);
  }
  j["fold_of_model"] = folds;
  return j.dump(2);
}

std::string psb_eval_markdown(const PsbEvalOptions& o, const PsbEvalResult& r) {
  // paper.md Table II rows for comparison.
  static const std::map<std::string, std::pair<double, double>> paper = {{"P1", {71.42, 90.38}},
                                                                         {"P2", {70.00, 89.40}},
                                                                         {"P3", {71.75, 90.71}},
                                                                         {"P4", {67.75, 87.76}},
                                                                         {"P5", {72.22, 90.03}}};
  std::ostringstream s;
  char line[256];
  s << "| set | w_g | slabs S/T | views | clouds | Cat. % | Segm. % | median s | p90 s | paper "
       "Cat. % | paper Segm. % |\n";
  s << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  const auto it = paper.find(o.params.name);
  std::snprintf(line, sizeof line,
                "| %s | %d | %d/%d | %s | %zu | %.2f | %.2f | %.3f | %.3f | %s | %s |\n",
                o.params.name.c_str(), o.params.image_size, o.params.dataset_slabs,
                o.params.test_slabs, o.params.views.c_str(), r.clouds.size(),
                r.categorization_accuracy, r.segmentation_accuracy, r.time_median_s, r.time_p90_s,
                it == paper.end() ? "-" : std::to_string(it->second.first).substr(0, 5).c_str(),
                it == paper.end() ? "-" : std::to_string(it->second.second).substr(0, 5).c_str());
  s << line << "\n" << recognition_eval_category_table(r);
  return s.str();
}

}  // namespace partgrasp
