// From ranked grasps to an arm motion (paper.md §III step 6: "Path planning is performed for each
// grasp pose, in decreasing order of score ..., and the first successful grasp is selected"):
// for each grasp, IK of the grasp pose and of a pre-grasp pose backed off along the approach, a
// straight final approach the fingers may make touching only the target, and an OMPL path from
// the start to the pre-grasp. The first grasp that plans wins. The hand moves opened as wide as
// the grasp approaches (GraspDiagnostics::opening; 0 leaves it as the robot model has it).
#pragma once

#include <span>
#include <string>
#include <vector>

#include "partgrasp/pipeline/grasp/grasp_candidates.hpp"
#include "partgrasp/pipeline/motion/collision_world.hpp"
#include "partgrasp/pipeline/motion/kinematics.hpp"
#include "partgrasp/pipeline/motion/motion_planner.hpp"
#include "partgrasp/pipeline/motion/trajectory.hpp"

namespace partgrasp {

struct GraspMotionOptions {
  double pregrasp_distance = 0.10;  // m, back from the grasp along −approach (−z_G)
  // Call the motion planner for at most this many grasps, best first. A grasp with no
  // collision-free IK solution or no free straight approach is rejected in microseconds and
  // does not count; only grasps that reach the planner do.
  int max_planned_grasps = 20;
  PlannerOptions planner;
  IkOptions ik;
  // The gripper frame G relative to the tool frame T (identity for the built-in robot).
  Eigen::Isometry3d X_TG = Eigen::Isometry3d::Identity();
  double velocity_scale = 0.5, acceleration_scale = 0.5;  // of the robot's limits
};

// What happened to one grasp.
struct GraspAttempt {
  int grasp = -1;
  std::string outcome;  // "planned", "no IK for the grasp", "no IK for the pre-grasp",
                        // "the approach collides", or the planner's reason
  std::string detail;   // what blocked it, when known ("every solution collides; first: link
                        // wrist_3 vs box table")
};

struct GraspMotion {
  int grasp = -1;  // index into the grasps, -1 when none planned
  // start, the planned path to the pre-grasp, then the grasp configuration (the last segment
  // is the straight final approach).
  std::vector<std::vector<double>> waypoints;
  TimedTrajectory trajectory;
  std::vector<GraspAttempt> attempts;
  double seconds = 0;
  bool found() const { return grasp >= 0; }
};

// `world` has the robot set; `target_object` is the world's object id of the grasped object.
// Never throws for grasps that cannot be reached (see `attempts`); throws InvalidInput for a
// world without a robot or a start of the wrong size.
GraspMotion plan_grasp_motion(const CollisionWorld& world, std::span<const double> start,
                              std::span<const GraspCandidate> grasps, int target_object,
                              const GraspMotionOptions& options = {});

}  // namespace partgrasp
