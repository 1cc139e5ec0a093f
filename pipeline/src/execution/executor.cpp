#include "partgrasp/pipeline/execution/executor.hpp"

#include <algorithm>
#include <span>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/pipeline/motion/kinematics.hpp"

#include "seconds_text.hpp"

namespace partgrasp {

GraspTask parse_grasp_task(std::string_view text, std::string_view option) {
  const std::size_t colon = text.find(':');
  if (colon == std::string_view::npos || colon == 0 || colon + 1 == text.size() ||
      text.find(':', colon + 1) != std::string_view::npos)
    throw InvalidInput(std::string(option) + " '" + std::string(text) +
                       "': expected CATEGORY:PART, e.g. cup:handle");
  return {std::string(text.substr(0, colon)), std::string(text.substr(colon + 1))};
}

SimulatedExecutor::SimulatedExecutor(const CollisionWorld& world, std::vector<TruthObject> truth,
                                     ParallelJawGripper gripper, SimulatedExecutorOptions options)
    : world_(world), truth_(std::move(truth)), gripper_(gripper), options_(options) {
  if (!world_.has_robot()) throw InvalidInput("SimulatedExecutor: the world has no robot");
  gripper_.validate();
  if (!(options_.max_joint_step > 0) || options_.approach_segments < 0 ||
      !(options_.touch_margin >= 0))
    throw InvalidInput(
        "SimulatedExecutor: max_joint_step must be > 0, approach_segments >= 0, "
        "touch_margin >= 0");
}

ExecutionResult SimulatedExecutor::execute(const TimedTrajectory& trajectory, const GraspTask& task,
                                           int target_object) {
  validate(trajectory);  // also refuses an empty trajectory
  ExecutionResult result;

  // 1. The motion: every sample-to-sample segment re-checked finely. The final approach (the
  //    last `approach_segments` waypoint segments) may let the fingers touch the target.
  if (const auto hit = check_trajectory(world_, trajectory, options_.max_joint_step, target_object,
                                        options_.approach_segments)) {
    result.failure_cause = "collision";
    result.collision_time_s = hit->time_s;
    result.detail = hit->contact.description +
                    (hit->during_approach ? " during the final approach at t = " : " at t = ") +
                    seconds_text(result.collision_time_s) + " s";
    return result;
  }

  // 2. Close the gripper at the final pose: what lies between the fingers, and what they touch.
  const Eigen::Isometry3d X_WG =
      tool_pose(world_.robot(), trajectory.positions.back(), world_.robot_base()) * options_.X_TG;
  const Eigen::Isometry3d X_GW = X_WG.inverse();
  const double opening = trajectory.gripper_opening > 0
                             ? std::min(trajectory.gripper_opening, gripper_.max_aperture)
                             : gripper_.max_aperture;
  const HandBoxes jaws = gripper_.boxes(opening);
  const double m = options_.touch_margin;
  std::vector<int> between(truth_.size(), 0), part_points(truth_.size(), 0);
  for (std::size_t o = 0; o < truth_.size(); ++o) {
    const SurfelCloud& cloud = truth_[o].cloud;
    const int part = cloud.label_set.find(task.part);
    for (std::size_t j = 0; j < cloud.size(); ++j) {
      const Eigen::Vector3d p_G = X_GW * cloud.position(j).cast<double>();
      const bool touched = jaws.closing.contains(p_G, m) || jaws.fingers[0].contains(p_G, m) ||
                           jaws.fingers[1].contains(p_G, m);
      if (!touched) continue;
      ++between[o];
      if (part >= 0 && cloud.has_labels() && cloud.labels[j] == part) ++part_points[o];
    }
  }
  const auto best = std::max_element(between.begin(), between.end());
  if (best == between.end() || *best == 0) {
    result.failure_cause = "empty grasp";
    result.detail = "nothing between the fingers when they close";
    return result;
  }
  const int o = int(best - between.begin());
  result.grasped_object = o;
  result.object_points_touched = between[o];
  result.part_points_touched = part_points[o];
  if (truth_[o].category != task.category) {
    result.failure_cause = "wrong object";
    result.detail = "the gripper closes on a " + truth_[o].category + ", not a " + task.category;
    return result;
  }
  if (part_points[o] == 0) {
    result.failure_cause = "wrong part";
    result.detail =
        "the gripper closes on the " + task.category + " but touches no point of its " + task.part;
    return result;
  }
  result.success = true;
  result.detail = "grasped the " + task.category + " by its " + task.part + " (" +
                  std::to_string(part_points[o]) + " of " + std::to_string(between[o]) +
                  " touched points on the part)";
  return result;
}

TrajectoryFileExecutor::TrajectoryFileExecutor(std::filesystem::path stem)
    : stem_(std::move(stem)) {}

ExecutionResult TrajectoryFileExecutor::execute(const TimedTrajectory& trajectory,
                                                const GraspTask& task, int /*target_object*/) {
  ExecutionResult result;
  const std::filesystem::path json = stem_.string() + ".json", csv = stem_.string() + ".csv";
  write_trajectory_json(trajectory, json);
  write_trajectory_csv(trajectory, csv);
  result.files = {json, csv};
  result.success = true;
  result.detail = "wrote the trajectory for grasping the " + task.category + " by its " +
                  task.part + " to " + json.string() + " and " + csv.string();
  return result;
}

}  // namespace partgrasp
