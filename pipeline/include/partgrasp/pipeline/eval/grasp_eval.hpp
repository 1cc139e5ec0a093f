// The paper's grasp trials (paper.md §IV-B, Figs. 11-12): for each task "category c* by part l*",
// scenes of two generated objects (the target's category and one other), scanned at several
// completeness levels with the viewpoint filter on and off, planned and executed by the
// simulated executor; successes and failures by cause, and per-stage medians.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "partgrasp/engine/image_io.hpp"
#include "partgrasp/pipeline/plan/pipeline.hpp"

namespace partgrasp {

struct GraspEvalOptions {
  std::vector<GraspTask> tasks = {
      {"cup", "handle"}, {"jug", "handle"}, {"hammer", "handle"}, {"pan", "handle"}};
  int scenes_per_task = 6;
  std::vector<double> completeness = {0.25, 0.5, 0.75, 1.0};
  std::vector<bool> viewpoint_filter = {true, false};
  std::uint64_t seed = 0;
  // The part dataset: generated objects of every family, seeds 0..train_per_category-1 (the
  // scenes' objects have other seeds), with these BiSH-PA parameters.
  int train_per_category = 10;
  std::string params = "P1";
  PipelineOptions
      pipeline;  // the base options of every trial (filter and completeness set per trial)
  // Also judge every planned trial by physics (plan/physics_check.hpp, MuJoCo), beside the
  // paper's criterion. With physics_options.frames_dir set, each trial's frames go into a
  // folder of it named "<category>_scene<k>_<completeness %>_filter-on|off".
  bool physics = false;
  MujocoOptions physics_options;
  std::function<void(int done, int total)> progress;
};

struct GraspTrial {
  std::string category, part;
  int scene = 0;  // 0..scenes_per_task-1
  std::uint64_t scene_seed = 0;
  std::string other_category;  // the scene's second object
  double completeness = 1;
  bool viewpoint_filter = true;
  bool success = false;
  std::string failure_cause;  // "" on success
  std::string detail;
  // The physics check (when GraspEvalOptions::physics), absent when it did not run (physics
  // off, or nothing was planned).
  std::optional<PhysicsOutcome> physics;
  // times.planning: clusters → motion plan (the JSON's planning_time_s); times.scan: the scene's
  // one simulated scan, prorated by the frames this trial used.
  PipelineTimes times;
};

struct GraspEvalResult {
  std::vector<GraspTrial> trials;
  double dataset_s = 0, seconds = 0;
};

// Throws InvalidInput for a task whose category is not a generated family or whose part the
// family lacks, or empty lists.
GraspEvalResult evaluate_grasps(const GraspEvalOptions& options);

// JSON (`partgrasp_version`, options, `trials` [{category, part, scene, completeness,
// viewpoint_filter, success, failure_cause (null on success), physics_success (null when the
// physics check did not run), physics_outcome, planning_time_s, times}], `summary` per
// (completeness, filter): successes and failures by cause, physics successes and outcomes, and
// `stage_medians_s`).
std::string grasp_eval_json(const GraspEvalOptions& options, const GraspEvalResult& result);
std::string grasp_eval_markdown(const GraspEvalOptions& options, const GraspEvalResult& result);
// Stacked bars per completeness, filter on and off side by side: successes and each failure
// cause (the paper's Figs. 11-12 in one picture).
RgbImage grasp_eval_plot(const GraspEvalOptions& options, const GraspEvalResult& result);

}  // namespace partgrasp
