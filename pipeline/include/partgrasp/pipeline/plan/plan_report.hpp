// What `partgrasp plan` and `partgrasp demo` write for a PipelineResult: the JSON result, the
// time table, pictures of the segmented target and the chosen grasp, the trajectory files and
// the self-contained HTML viewer (viewer_page.hpp).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "partgrasp/engine/image_io.hpp"
#include "partgrasp/pipeline/plan/pipeline.hpp"

namespace partgrasp {

// The result as JSON: partgrasp_version, the task, success and failure_cause (null on success),
// detail, the clusters (category, surfels, truth, part points), the chosen object, its parts, the
// ranked grasps (pose as a 4×4 row-major X_WG, width, score), the motion (attempts, waypoints,
// trajectory duration), the execution, physics_success and physics (the MuJoCo check: outcome,
// contact log, final pose, frames; null when not run), the parameters and times_s (every stage,
// planning, total).
// `input` names what was planned on (a scene file, a folder, a cloud).
std::string pipeline_result_json(const PipelineResult& result, const PipelineOptions& options,
                                 const std::string& input);

// The time table (the paper's Table IV rows that apply), one line per stage: "fusion   0.276 s".
std::string pipeline_time_table(const PipelineTimes& times);

// The target cluster in its part colours (blank when there is no target).
RgbImage render_target(const PipelineResult& result, int size = 512);
// The target with the chosen grasp's gripper (fingers and palm) drawn around it, or the best
// candidate when none was planned.
RgbImage render_grasp(const PipelineResult& result, int size = 512);

// Writes into `dir` (created): plan.json, target.png, grasp.png, trajectory.json and
// trajectory.csv (when a motion was planned), physics.png (a strip of the physics run's frames,
// when it wrote some) and, when the build has the viewer, plan.html.
// Returns the paths written. Every file is written to a temporary name and renamed.
std::vector<std::filesystem::path> write_plan_outputs(const std::filesystem::path& dir,
                                                      const PipelineResult& result,
                                                      const PipelineOptions& options,
                                                      const std::string& input);

}  // namespace partgrasp
