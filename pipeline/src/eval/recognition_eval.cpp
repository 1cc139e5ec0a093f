#include "partgrasp/pipeline/eval/recognition_eval.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>

#include <nlohmann/json.hpp>

#include "partgrasp/engine/stopwatch.hpp"
#include "partgrasp/pipeline/recognition/test_views.hpp"
#include "partgrasp/pipeline/version.hpp"

namespace partgrasp {

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t rank = std::size_t(std::ceil(q * double(v.size())));
  return v[std::min(v.size() - 1, rank == 0 ? 0 : rank - 1)];
}

EvalCloudResult recognize_and_score(const PartDataset& dataset, const LabelledCloud& truth,
                                    const RecognitionEvalOptions& options,
                                    std::vector<int>* labels) {
  SurfelCloud cloud = truth.cloud;  // the test cloud carries no labels into recognition
  cloud.labels.clear();
  cloud.label_set = {};

  EvalCloudResult r;
  r.category = truth.category;
  r.name = truth.name;
  r.points = std::int64_t(cloud.size());
  const auto t_cloud = std::chrono::steady_clock::now();
  const TestViews views = make_test_views(cloud, options.params, options.backend);
  r.project_s = views.project_s + views.slabs_s;
  const Categorization cat = categorize(dataset, views, options.categorize);
  r.categorize_s = cat.seconds;
  r.predicted = dataset.categories[cat.category].name;
  const auto t_seg = std::chrono::steady_clock::now();
  Segmentation seg = segment(dataset, cat.category, cloud, views, options.segment);
  r.segment_s = seconds_since(t_seg);
  r.total_s = seconds_since(t_cloud);
  if (r.predicted == r.category) {
    // Dataset label indices -> names -> the test cloud's label indices.
    const std::vector<std::string>& names = dataset.categories[cat.category].labels;
    for (std::size_t j = 0; j < cloud.size(); ++j) {
      const int l = seg.labels[j];
      if (l >= 0 && truth.cloud.labels[j] >= 0 &&
          names[l] == truth.label_names[truth.cloud.labels[j]])
        ++r.correct_points;
    }
  }
  if (labels) *labels = std::move(seg.labels);
  return r;
}

void evaluate_split(std::vector<LabelledCloud> train, const std::vector<const LabelledCloud*>& test,
                    const RecognitionEvalOptions& options, int fold, int repeat,
                    RecognitionEvalResult& result, const std::function<void()>& on_cloud) {
  const auto t0 = std::chrono::steady_clock::now();
  const PartDataset dataset = build_part_dataset(std::move(train), options.params);
  result.build_s += seconds_since(t0);
  for (const LabelledCloud* truth : test) {
    EvalCloudResult r = recognize_and_score(dataset, *truth, options);
    r.fold = fold;
    r.repeat = repeat;
    result.clouds.push_back(r);
    if (on_cloud) on_cloud();
  }
}

void aggregate(RecognitionEvalResult& result) {
  std::map<std::string, EvalCategoryResult> per;
  std::int64_t correct = 0, points = 0, correct_points = 0;
  double mean_sum = 0;
  std::vector<double> times;
  for (const EvalCloudResult& r : result.clouds) {
    times.push_back(r.total_s);
    EvalCategoryResult& c = per[r.category];
    c.category = r.category;
    ++c.clouds;
    if (r.predicted != r.category) continue;
    ++c.correct;
    ++correct;
    c.points += r.points;
    c.correct_points += r.correct_points;
    points += r.points;
    correct_points += r.correct_points;
    mean_sum += 100.0 * double(r.correct_points) / double(std::max<std::int64_t>(1, r.points));
  }
  result.per_category.clear();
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
}

std::string recognition_eval_json(const RecognitionEvalOptions& o, const RecognitionEvalResult& r) {
  nlohmann::json j;
  j["partgrasp_version"] = std::string(version());
  j["parameters"] = nlohmann::json::parse(to_json(o.params));
  j["parameters"].update(nlohmann::json{{"bish_s", to_string(o.categorize.distance)},
                                        {"weights", to_string(o.segment.weights)},
                                        {"transfer_compat", o.segment.transfer.compat},
                                        {"refine", to_string(o.segment.refine)},
                                        {"graphcut_lambda", o.segment.graphcut.lambda},
                                        {"graphcut_neighbours", o.segment.graphcut.neighbours},
                                        {"all_images", o.categorize.all_images},
                                        {"backend", o.backend},
                                        {"search_device", to_string(o.categorize.device)}});
  j["categorization_accuracy"] = r.categorization_accuracy;
  j["segmentation_accuracy"] = r.segmentation_accuracy;
  j["segmentation_accuracy_mean_per_cloud"] = r.segmentation_accuracy_mean;
  j["time_per_cloud_s"] = {{"median", r.time_median_s}, {"p90", r.time_p90_s}};
  j["build_s"] = r.build_s;
  j["clouds"] = r.clouds.size();
  j["per_category"] = nlohmann::json::object();
  for (const EvalCategoryResult& c : r.per_category)
    j["per_category"][c.category] = {{"clouds", c.clouds},
                                     {"categorization_accuracy", c.categorization_accuracy},
                                     {"segmentation_accuracy", c.segmentation_accuracy}};
  j["results"] = nlohmann::json::array();
  for (const EvalCloudResult& c : r.clouds)
    j["results"].push_back({{"category", c.category},
                            {"model", c.name},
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
  return j.dump(2);
}

std::string recognition_eval_category_table(const RecognitionEvalResult& r) {
  std::string s = "| category | clouds | Cat. % | Segm. % |\n|---|---|---|---|\n";
  char line[256];
  for (const EvalCategoryResult& c : r.per_category) {
    std::snprintf(line, sizeof line, "| %s | %d | %.1f | %.1f |\n", c.category.c_str(), c.clouds,
                  c.categorization_accuracy, c.segmentation_accuracy);
    s += line;
  }
  return s;
}

}  // namespace partgrasp
