#include "partgrasp/pipeline/eval/psb_eval.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/psb.hpp"
#include "partgrasp/pipeline/recognition/part_dataset.hpp"
#include "partgrasp/pipeline/recognition/test_views.hpp"
#include "partgrasp/pipeline/version.hpp"

namespace partgrasp {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  // Nearest rank.
  const std::size_t rank = std::size_t(std::ceil(q * double(v.size())));
  return v[std::min(v.size() - 1, rank == 0 ? 0 : rank - 1)];
}

}  // namespace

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
  std::vector<double> times;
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
      auto t0 = std::chrono::steady_clock::now();
      std::vector<LabelledCloud> train;
      for (std::size_t i = 0; i < all.size(); ++i)
        if (fold_of[i] != fold) train.push_back(all[i]);
      const PartDataset dataset = build_part_dataset(std::move(train), options.params);
      result.build_s += seconds_since(t0);

      for (std::size_t i = 0; i < all.size(); ++i) {
        if (fold_of[i] != fold) continue;
        const LabelledCloud& truth = all[i];
        SurfelCloud cloud = truth.cloud;  // the test cloud carries no labels into recognition
        cloud.labels.clear();
        cloud.label_set = {};

        PsbCloudResult r;
        r.category = truth.category;
        r.model = std::stoi(truth.name);
        r.fold = fold;
        r.repeat = repeat;
        r.points = std::int64_t(cloud.size());
        const auto t_cloud = std::chrono::steady_clock::now();
        const TestViews views = make_test_views(cloud, options.params, options.backend);
        r.project_s = views.project_s + views.slabs_s;
        const Categorization cat = categorize(dataset, views, options.categorize);
        r.categorize_s = cat.seconds;
        r.predicted = dataset.categories[cat.category].name;
        auto t_seg = std::chrono::steady_clock::now();
        // Segment with the predicted category, as a user's run would; only correct ones count.
        const Segmentation seg = segment(dataset, cat.category, cloud, views, options.segment);
        r.segment_s = seconds_since(t_seg);
        r.total_s = seconds_since(t_cloud);
        if (r.predicted == r.category) {
          // Dataset label indices -> names -> this category's PSB label indices.
          const std::vector<std::string>& names = dataset.categories[cat.category].labels;
          for (std::size_t j = 0; j < cloud.size(); ++j) {
            const int l = seg.labels[j];
            if (l >= 0 && truth.cloud.labels[j] >= 0 &&
                names[l] == truth.label_names[truth.cloud.labels[j]])
              ++r.correct_points;
          }
        }
        times.push_back(r.total_s);
        result.clouds.push_back(r);
        if (options.progress) options.progress(++done, total);
      }
    }
  }

  // Aggregate (spec §10).
  std::map<std::string, PsbCategoryResult> per;
  std::int64_t correct = 0, points = 0, correct_points = 0;
  double mean_sum = 0;
  for (const PsbCloudResult& r : result.clouds) {
    PsbCategoryResult& c = per[r.category];
    c.category = r.category;
    ++c.clouds;
    if (r.predicted == r.category) {
      ++c.correct;
      ++correct;
      c.points += r.points;
      c.correct_points += r.correct_points;
      points += r.points;
      correct_points += r.correct_points;
      mean_sum += 100.0 * double(r.correct_points) / double(std::max<std::int64_t>(1, r.points));
    }
  }
  for (auto& [name, c] : per) {
    c.categorization_accuracy = 100.0 * c.correct / std::max(1, c.clouds);
    c.segmentation_accuracy = c.points ? 100.0 * double(c.correct_points) / double(c.points) : 0;
    result.per_category.push_back(c);
  }
  result.categorization_accuracy =
      result.clouds.empty() ? 0 : 100.0 * double(correct) / double(result.clouds.size());
  result.segmentation_accuracy = points ? 100.0 * double(correct_points) / double(points) : 0;
  result.segmentation_accuracy_mean = correct ? mean_sum / double(correct) : 0;
  result.time_median_s = percentile(times, 0.5);
  result.time_p90_s = percentile(times, 0.9);
  return result;
}

std::string psb_eval_json(const PsbEvalOptions& o, const PsbEvalResult& r) {
  nlohmann::json j;
  j["partgrasp_version"] = std::string(version());
  j["parameters"] = nlohmann::json::parse(to_json(o.params));
  j["parameters"].update(
      nlohmann::json{{"bish_s", to_string(o.categorize.distance)},
                     {"weights", to_string(o.segment.weights)},
                     {"transfer_compat", o.segment.transfer.compat},
                     {"refine", to_string(o.segment.refine)},
                     {"graphcut_lambda", o.segment.graphcut.lambda},
                     {"graphcut_neighbours", o.segment.graphcut.neighbours},
                     {"all_images", o.categorize.all_images},
                     {"backend", o.backend},
                     {"repeats", o.repeats},
                     {"folds", o.folds.empty() ? std::vector<int>{0, 1, 2, 3} : o.folds}});
  j["categorization_accuracy"] = r.categorization_accuracy;
  j["segmentation_accuracy"] = r.segmentation_accuracy;
  j["segmentation_accuracy_mean_per_cloud"] = r.segmentation_accuracy_mean;
  j["time_per_cloud_s"] = {{"median", r.time_median_s}, {"p90", r.time_p90_s}};
  j["build_s"] = r.build_s;
  j["clouds"] = r.clouds.size();
  j["per_category"] = nlohmann::json::object();
  for (const PsbCategoryResult& c : r.per_category)
    j["per_category"][c.category] = {{"clouds", c.clouds},
                                     {"categorization_accuracy", c.categorization_accuracy},
                                     {"segmentation_accuracy", c.segmentation_accuracy}};
  j["results"] = nlohmann::json::array();
  for (const PsbCloudResult& c : r.clouds)
    j["results"].push_back({{"category", c.category},
                            {"model", c.model},
                            {"fold", c.fold},
                            {"repeat", c.repeat},
                            {"predicted", c.predicted},
                            {"points", c.points},
                            {"correct_points", c.correct_points},
                            {"times_s",
                             {{"project", c.project_s},
                              {"categorize", c.categorize_s},
                              {"segment", c.segment_s},
                              {"total", c.total_s}}}});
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
  s << line << "\n| category | clouds | Cat. % | Segm. % |\n|---|---|---|---|\n";
  for (const PsbCategoryResult& c : r.per_category) {
    std::snprintf(line, sizeof line, "| %s | %d | %.1f | %.1f |\n", c.category.c_str(), c.clouds,
                  c.categorization_accuracy, c.segmentation_accuracy);
    s << line;
  }
  return s.str();
}

}  // namespace partgrasp
