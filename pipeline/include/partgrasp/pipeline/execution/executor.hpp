// Executing a planned grasp (architecture.md §7): an Executor takes the timed joint trajectory
// that ends at the grasp pose and carries it out. A new robot or controller is a new Executor,
// not a change to the planner.
//
//   SimulatedExecutor       plays the trajectory against the collision world, closes the
//                           gripper, and judges the grasp as the paper does (paper.md §IV-B: a
//                           trial succeeds when the gripper touches points of part l* of an
//                           object of category c*), or reports the failure cause.
//   TrajectoryFileExecutor  writes the trajectory (JSON and CSV of timed joint positions) for a
//                           real controller to play.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "partgrasp/engine/surfel_cloud.hpp"
#include "partgrasp/pipeline/grasp/gripper.hpp"
#include "partgrasp/pipeline/motion/collision_world.hpp"
#include "partgrasp/pipeline/motion/trajectory.hpp"

namespace partgrasp {

// "grasp an object of category c* by its part l*".
struct GraspTask {
  std::string category;
  std::string part;
};

// "CATEGORY:PART" (e.g. "cup:handle") as a task. InvalidInput "<option> '<text>': expected
// CATEGORY:PART, e.g. cup:handle" for anything else; `option` names where the text came from.
GraspTask parse_grasp_task(std::string_view text, std::string_view option = "--task");

struct ExecutionResult {
  bool success = false;
  // Empty on success, else one of: "collision" (during the motion; `contact` says what),
  // "empty grasp" (nothing between the fingers when they close), "wrong object" (the object
  // between the fingers is not of the task's category), "wrong part" (it is, but no point of
  // part l* is touched), "not executed" (a file executor's write failed).
  std::string failure_cause;
  std::string detail;  // a sentence for people: "link forearm vs octree at t = 1.20 s", ...
  double collision_time_s = -1;   // when the first collision happens, -1 if none
  int grasped_object = -1;        // index into the executor's truth objects, -1 if none
  int part_points_touched = 0;    // points of part l* in the closing region or on the fingers
  int object_points_touched = 0;  // points of the grasped object there
  std::vector<std::filesystem::path> files;  // what a file executor wrote
};

class Executor {
 public:
  virtual ~Executor() = default;
  // Carries out `trajectory` for `task`. `target_object` is the world's object id of the object
  // planned for (its surfels may touch the fingers during the final approach), -1 if unknown.
  virtual ExecutionResult execute(const TimedTrajectory& trajectory, const GraspTask& task,
                                  int target_object) = 0;
};

// One object of the simulated world as it really is: category and labelled surfels (world frame;
// cloud.label_set names the parts).
struct TruthObject {
  std::string category;
  SurfelCloud cloud;
};

struct SimulatedExecutorOptions {
  // The motion is re-checked at configurations no more than this far apart on every joint.
  double max_joint_step = 0.005;  // rad
  // The last `approach_waypoints` segments of the trajectory's waypoints (the final approach
  // into the grasp) may let the fingers touch the target object.
  int approach_segments = 1;
  // The gripper frame G of the grasp relative to the robot's tool frame T (identity: the
  // built-in robot's tool frame is the grasp centre, docs/robot.md).
  Eigen::Isometry3d X_TG = Eigen::Isometry3d::Identity();
  // The closing region and fingers are grown by this much when looking for touched points.
  double touch_margin = 0.003;  // m
};

class SimulatedExecutor : public Executor {
 public:
  // `world` must have the robot set and outlive the executor; `truth` are the scene's objects.
  SimulatedExecutor(const CollisionWorld& world, std::vector<TruthObject> truth,
                    ParallelJawGripper gripper = {}, SimulatedExecutorOptions options = {});
  ExecutionResult execute(const TimedTrajectory& trajectory, const GraspTask& task,
                          int target_object) override;

 private:
  const CollisionWorld& world_;
  std::vector<TruthObject> truth_;
  ParallelJawGripper gripper_;
  SimulatedExecutorOptions options_;
};

class TrajectoryFileExecutor : public Executor {
 public:
  // Writes `stem`.json and `stem`.csv (read_trajectory_json / read_trajectory_csv read them).
  explicit TrajectoryFileExecutor(std::filesystem::path stem);
  ExecutionResult execute(const TimedTrajectory& trajectory, const GraspTask& task,
                          int target_object) override;

 private:
  std::filesystem::path stem_;
};

}  // namespace partgrasp
