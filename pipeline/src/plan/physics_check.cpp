#include "partgrasp/pipeline/plan/physics_check.hpp"

namespace partgrasp {

std::optional<PhysicsOutcome> physics_check(const PipelineResult& result, const Scene& scene,
                                            const std::filesystem::path& scene_dir,
                                            const MujocoOptions& options) {
  if (!result.motion.found()) return std::nullopt;
  const int target =
      result.target >= 0 ? result.clusters[std::size_t(result.target)].truth_object : -1;
  MujocoExecutor executor(make_physics_scene(scene, scene_dir, result.robot, result.X_WB), options);
  return executor.simulate(result.motion.trajectory, result.task, target);
}

}  // namespace partgrasp
