// The physics check of a planned grasp (docs/physics.md): MuJoCo plays the result's trajectory
// against the scene's real objects and judges whether the object comes up, held by its part,
// beside the paper's own criterion (the simulated executor's verdict in PipelineResult).
#pragma once

#include <filesystem>
#include <optional>

#include "partgrasp/pipeline/execution/mujoco_executor.hpp"
#include "partgrasp/pipeline/plan/pipeline.hpp"
#include "partgrasp/pipeline/synth/scene.hpp"

namespace partgrasp {

// MujocoExecutor on `scene` (the scene the result was planned on; relative mesh paths are taken
// from `scene_dir`) with the result's robot at its X_WB, playing its trajectory for its task;
// the target is the scene object the target cluster mostly came from. nullopt when the result
// has no motion plan (nothing to play).
std::optional<PhysicsOutcome> physics_check(const PipelineResult& result, const Scene& scene,
                                            const std::filesystem::path& scene_dir,
                                            const MujocoOptions& options = {});

}  // namespace partgrasp
