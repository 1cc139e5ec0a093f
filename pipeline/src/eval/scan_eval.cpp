#include "partgrasp/pipeline/eval/scan_eval.hpp"

#include <chrono>
#include <cstdio>
#include <sstream>

#include <nlohmann/json.hpp>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/stopwatch.hpp"
#include "partgrasp/pipeline/recognition/test_views.hpp"
#include "partgrasp/pipeline/scan/scan_path.hpp"
#include "partgrasp/pipeline/scan/scan_simulator.hpp"
#include "partgrasp/pipeline/synth/object_families.hpp"
#include "partgrasp/pipeline/synth/scene_composer.hpp"
#include "partgrasp/pipeline/synth/synth_dataset.hpp"
#include "partgrasp/pipeline/version.hpp"

namespace partgrasp {

namespace {

// The lower median, as the other evaluations report it.
double median(std::vector<double> v) {
  return percentile(std::move(v), 0.5);
}

double percent(double part, double whole) {
  return whole > 0 ? 100.0 * part / whole : 0;
}

// Scores one cluster of scene object `o` recognised with the views `keep`.
void recognize_cluster(const PartDataset& dataset, const Scene& scene, const Perception& p,
                       const PerceivedObject& object, std::span<const int> keep,
                       const ScanEvalOptions& options, ScanLevelResult& level,
                       std::vector<double>& recognize_s) {
  const auto t0 = std::chrono::steady_clock::now();
  const int o = object.truth_object;
  const SceneObject& truth = scene.objects[o];
  const TestViews views =
      make_partial_test_views(object.cloud, dataset.params, keep, options.backend);
  const Categorization cat = categorize(dataset, views, options.categorize);
  ++level.categorized;
  if (dataset.categories[cat.category].name != truth.category) {
    recognize_s.push_back(seconds_since(t0));
    return;
  }
  ++level.correct;
  const Segmentation seg = segment(dataset, cat.category, object.cloud, views, options.segment);
  recognize_s.push_back(seconds_since(t0));
  // Score the cluster's own points: surfels whose ground truth is this object.
  const std::vector<std::string>& names = dataset.categories[cat.category].labels;
  for (std::size_t j = 0; j < object.indices.size(); ++j) {
    const std::int32_t i = object.indices[j];
    if (p.map.object[i] != o || p.map.part[i] < 0) continue;
    ++level.points;
    const int l = seg.labels[j];
    if (l >= 0 && names[l] == truth.parts[p.map.part[i]]) ++level.correct_points;
  }
}

}  // namespace

ScanEvalResult evaluate_scans(const ScanEvalOptions& options) {
  validate(options.params);
  if (options.scenes < 1 || options.objects_per_scene < 1 || options.train_per_category < 1)
    throw InvalidInput(
        "scan evaluation: --scenes, --objects and --train-per-category must be "
        ">= 1");
  for (double c : options.completeness)
    if (!(c > 0 && c <= 1))
      throw InvalidInput("scan evaluation: completeness " + std::to_string(c) + " outside (0, 1]");
  const auto t_start = std::chrono::steady_clock::now();
  const PartDataset dataset = build_part_dataset(
      synth_clouds(options.categories, 0, options.train_per_category, options.params),
      options.params);

  ScanEvalResult result;
  for (double c : options.completeness)
    for (bool filter : {true, false}) {
      ScanLevelResult level;
      level.completeness = c;
      level.viewpoint_filter = filter;
      result.levels.push_back(level);
    }
  std::vector<double> fusion, octree, clusters, filter_s, occluders, scan_s, recognize_s;
  for (int s = 0; s < options.scenes; ++s) {
    ComposeOptions compose;
    compose.seed = options.seed + std::uint64_t(s);
    compose.object_count = options.objects_per_scene;
    compose.categories = options.categories;
    const Scene scene = compose_scene(compose);
    auto t0 = std::chrono::steady_clock::now();
    DepthSensor sensor = options.sensor;
    sensor.seed = options.sensor.seed + std::uint64_t(s);
    const std::vector<DepthFrame> all = simulate_scene_scan(scene, ".", sensor, 1.0);
    scan_s.push_back(seconds_since(t0));

    PerceptionOptions perception = options.perception;
    perception.octree.workspace_W = table_workspace(scene.table);
    for (std::size_t ci = 0; ci < options.completeness.size(); ++ci) {
      const std::size_t n = truncated_count(all.size(), options.completeness[ci]);
      const Perception p = perceive(std::span(all.data(), n), dataset.params, perception);
      fusion.push_back(p.times.fusion);
      octree.push_back(p.times.octree);
      clusters.push_back(p.times.clusters);
      filter_s.push_back(p.times.viewpoint_filter);
      occluders.push_back(p.times.occluders);
      for (int filter = 0; filter < 2; ++filter) {
        ScanLevelResult& level = result.levels[2 * ci + filter];
        level.objects += int(scene.objects.size());
        for (int o = 0; o < int(scene.objects.size()); ++o) {
          // The object's cluster: the largest one that is mostly its points.
          const PerceivedObject* best = nullptr;
          for (const PerceivedObject& object : p.objects)
            if (object.truth_object == o && object.truth_fraction > 0.5 &&
                (!best || object.indices.size() > best->indices.size()))
              best = &object;
          if (!best) continue;
          ++level.found;
          // Filter on: B, or all of A when the filter left nothing; off: all of A.
          std::vector<int> keep;
          if (filter == 0) {
            if (best->views.accepted.empty()) ++level.no_views;
            keep = best->views.recognition_views();
          } else {
            keep.resize(best->views.reason.size());
            for (int k = 0; k < int(keep.size()); ++k) keep[k] = k;
          }
          recognize_cluster(dataset, scene, p, *best, keep, options, level, recognize_s);
        }
      }
    }
    if (options.progress) options.progress(s + 1, options.scenes);
  }
  for (ScanLevelResult& level : result.levels) {
    level.objects_found_fraction = level.objects ? double(level.found) / level.objects : 0;
    level.categorization_accuracy = percent(level.correct, level.categorized);
    level.segmentation_accuracy = percent(double(level.correct_points), double(level.points));
  }
  result.median_s = {median(fusion), median(octree), median(clusters), median(filter_s),
                     median(occluders)};
  result.scan_median_s = median(scan_s);
  result.recognize_median_s = median(recognize_s);
  result.total_s = seconds_since(t_start);
  return result;
}

std::string scan_eval_json(const ScanEvalOptions& o, const ScanEvalResult& r) {
  nlohmann::json j;
  j["partgrasp_version"] = std::string(version());
  j["parameters"] = nlohmann::json::parse(to_json(o.params));
  j["parameters"].update(
      nlohmann::json{{"scenes", o.scenes},
                     {"seed", o.seed},
                     {"objects_per_scene", o.objects_per_scene},
                     {"train_per_category", o.train_per_category},
                     {"categories", o.categories.empty() ? synth_categories() : o.categories},
                     {"backend", o.backend}});
  j["levels"] = nlohmann::json::array();
  for (const ScanLevelResult& l : r.levels)
    j["levels"].push_back({{"completeness", l.completeness},
                           {"viewpoint_filter", l.viewpoint_filter},
                           {"objects", l.objects},
                           {"found", l.found},
                           {"objects_found_fraction", l.objects_found_fraction},
                           {"categorized", l.categorized},
                           {"categorization_accuracy", l.categorization_accuracy},
                           {"points", l.points},
                           {"correct_points", l.correct_points},
                           {"segmentation_accuracy", l.segmentation_accuracy},
                           {"clusters_without_views", l.no_views}});
  j["stage_times_s"] = {{"fusion", r.median_s.fusion},
                        {"octree", r.median_s.octree},
                        {"clusters", r.median_s.clusters},
                        {"viewpoint_filter", r.median_s.viewpoint_filter},
                        {"occluder_scene", r.median_s.occluders}};
  j["scan_simulation_median_s"] = r.scan_median_s;
  j["recognize_median_s"] = r.recognize_median_s;
  j["total_s"] = r.total_s;
  return j.dump(2);
}

std::string scan_eval_markdown(const ScanEvalOptions& o, const ScanEvalResult& r) {
  std::ostringstream s;
  char line[256];
  std::snprintf(line, sizeof line, "%d scenes of %d objects, seed %llu, %s\n\n", o.scenes,
                o.objects_per_scene, static_cast<unsigned long long>(o.seed),
                o.params.name.c_str());
  s << line
    << "| completeness | filter | objects found | Cat. % | Segm. % |\n|---|---|---|---|---|\n";
  for (const ScanLevelResult& l : r.levels) {
    std::snprintf(line, sizeof line, "| %.0f %% | %s | %d / %d | %.1f | %.1f |\n",
                  100 * l.completeness, l.viewpoint_filter ? "on" : "off", l.found, l.objects,
                  l.categorization_accuracy, l.segmentation_accuracy);
    s << line;
  }
  std::snprintf(line, sizeof line,
                "\nmedian s: fusion %.3f, octree %.3f, clusters %.3f, viewpoint filter %.4f "
                "(+ occluder scene %.3f); scan simulation %.3f; recognition per cluster %.3f; "
                "total %.1f s\n",
                r.median_s.fusion, r.median_s.octree, r.median_s.clusters,
                r.median_s.viewpoint_filter, r.median_s.occluders, r.scan_median_s,
                r.recognize_median_s, r.total_s);
  s << line;
  return s.str();
}

}  // namespace partgrasp
