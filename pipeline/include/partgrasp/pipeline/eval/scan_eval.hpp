// Perception on simulated scans (issue 5, paper.md §IV-B and Fig. 10-12): generated two-object
// scenes scanned along the default path, for scan completeness 25/50/75/100 %, with the
// viewpoint-aware filter on and off. Per level: the fraction of scene objects perception finds
// as a cluster, and BiSH-PA's categorisation and segmentation accuracy on those clusters
// against the scene's ground truth.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "partgrasp/pipeline/eval/recognition_eval.hpp"
#include "partgrasp/pipeline/perception/perceive.hpp"
#include "partgrasp/pipeline/scan/depth_sensor.hpp"

namespace partgrasp {

struct ScanEvalOptions : RecognitionEvalOptions {
  int scenes = 5;
  std::uint64_t seed = 0;  // scene i is compose_scene(seed + i)
  int objects_per_scene = 2;
  std::vector<std::string> categories;  // families to draw from; empty: all
  std::vector<double> completeness{0.25, 0.5, 0.75, 1.0};
  // The dataset: members 0 .. train_per_category - 1 of each family (the scenes' objects have
  // 64-bit seeds drawn from the scene seed, so they are not among them).
  int train_per_category = 10;
  DepthSensor sensor;
  PerceptionOptions perception;
  std::function<void(int, int)> progress;  // (scenes done, scenes)
};

struct ScanLevelResult {
  double completeness = 0;
  bool viewpoint_filter = false;
  int objects = 0;  // scene objects at this level, over all scenes
  int found = 0;    // of them, those with a cluster that is mostly theirs (> 50 % of its points)
  int categorized = 0, correct = 0;             // found objects recognised; correctly categorised
  std::int64_t points = 0, correct_points = 0;  // their own points in correctly categorised ones
  int no_views = 0;  // clusters the filter left without views (recognised with all of A)
  double objects_found_fraction = 0, categorization_accuracy = 0, segmentation_accuracy = 0;
};

struct ScanEvalResult {
  std::vector<ScanLevelResult> levels;  // completeness-major, filter on before off
  struct StageTimes {
    double fusion = 0, octree = 0, clusters = 0, viewpoint_filter = 0, occluders = 0;
  } median_s;                     // medians over every perception run (Perception::Times)
  double scan_median_s = 0;       // simulating one full scan
  double recognize_median_s = 0;  // per cluster: project + categorise + segment
  double total_s = 0;
};

// Throws InvalidInput for bad counts or completeness levels, and what the stages throw.
ScanEvalResult evaluate_scans(const ScanEvalOptions& options);

// JSON: partgrasp_version, parameters, levels [{completeness, viewpoint_filter, objects, found,
// objects_found_fraction, categorization_accuracy, segmentation_accuracy, ...}], stage_times_s
// {fusion, octree, clusters, viewpoint_filter} (medians), and the other times.
std::string scan_eval_json(const ScanEvalOptions& options, const ScanEvalResult& result);
std::string scan_eval_markdown(const ScanEvalOptions& options, const ScanEvalResult& result);

}  // namespace partgrasp
