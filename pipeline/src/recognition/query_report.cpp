#include "partgrasp/pipeline/recognition/query_report.hpp"

#include <chrono>

#include <nlohmann/json.hpp>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"
#include "partgrasp/engine/stopwatch.hpp"
#include "partgrasp/pipeline/recognition/query_input.hpp"
#include "partgrasp/pipeline/version.hpp"

namespace partgrasp {

namespace {

QueryRun load_and_project(const PartDataset& ds, const std::string& input,
                          const QueryOptions& options) {
  QueryRun run;
  const auto t0 = std::chrono::steady_clock::now();
  run.input = load_query(input, ds.params);
  run.load_s = seconds_since(t0);
  run.views = make_test_views(run.input.cloud, ds.params, options.backend);
  return run;
}

}  // namespace

QueryRun categorize_query(const PartDataset& ds, const std::string& input,
                          const QueryOptions& options) {
  QueryRun run = load_and_project(ds, input, options);
  run.categorization = categorize(ds, run.views, options.categorize);
  run.category = run.categorization->category;
  return run;
}

QueryRun segment_query(const PartDataset& ds, const std::string& input,
                       const QueryOptions& options) {
  int known = -1;
  if (!options.category.empty()) {
    known = ds.find_category(options.category);
    if (known < 0) {
      std::vector<std::string> names;
      for (const auto& c : ds.categories) names.push_back(c.name);
      throw InvalidInput("category '" + options.category + "': the dataset has " +
                         join_names(names));
    }
  }
  QueryRun run = load_and_project(ds, input, options);
  if (known >= 0) {
    run.category = known;
  } else {
    run.categorization = categorize(ds, run.views, options.categorize);
    run.category = run.categorization->category;
  }
  run.segmentation = segment(ds, run.category, run.input.cloud, run.views, options.segment);
  run.segmented = true;
  return run;
}

std::string query_report_json(const PartDataset& ds, const QueryRun& run, const std::string& input,
                              const std::string& dataset_path, const QueryOptions& options) {
  const DatasetCategory& cat = ds.categories[run.category];
  nlohmann::json j = {{"partgrasp_version", std::string(version())},
                      {"command", run.segmented ? "segment" : "categorize"},
                      {"input", input},
                      {"dataset", dataset_path},
                      {"points", run.input.cloud.size()},
                      {"category", cat.name}};
  nlohmann::json times = {{"load", run.load_s},
                          {"project", run.views.project_s},
                          {"slabs", run.views.slabs_s},
                          {"categorize", run.categorization ? run.categorization->seconds : 0.0}};
  if (run.categorization) {
    nlohmann::json scores = nlohmann::json::object();
    for (std::size_t i = 0; i < ds.categories.size(); ++i)
      scores[ds.categories[i].name] = run.categorization->scores[i];
    j["scores"] = scores;
    j["pairs_evaluated"] = run.categorization->pairs_evaluated;
    j["pairs_considered"] = run.categorization->pairs_considered;
  }
  j["options"] = {{"bish_s", std::string(to_string(options.categorize.distance))},
                  {"search_device", std::string(to_string(options.categorize.device))}};
  if (run.segmented) {
    const Segmentation& seg = run.segmentation;
    j["labels"] = cat.labels;
    std::vector<std::string> point_labels(seg.labels.size());
    for (std::size_t p = 0; p < seg.labels.size(); ++p) point_labels[p] = cat.labels[seg.labels[p]];
    j["point_labels"] = point_labels;
    j["voted_points"] = seg.voted_points;
    j["options"]["refine"] = std::string(to_string(options.segment.refine));
    j["options"]["weights"] = std::string(to_string(options.segment.weights));
    j["options"]["transfer"] = options.segment.transfer.compat ? "compat" : "clean";
    times["match"] = seg.match_s;
    times["transfer"] = seg.transfer_s;
    times["refine"] = seg.refine_s;
  }
  j["times_s"] = times;
  return j.dump(2);
}

}  // namespace partgrasp
