// Joint-space motion planning over OMPL (paper.md §III step 6: "Path planning is performed for
// each grasp pose, in decreasing order of score, and the first successful grasp is selected").
//
// The planning space is the robot's joint box (RobotJoint::lower/upper), a configuration is
// valid when CollisionWorld::in_collision is false under the options' filter, and motions are
// straight joint-space segments checked at a fixed step. Every returned path has been checked
// again, independently of OMPL, at max_joint_step_recheck (0.005 rad by default) on every joint;
// a path that fails that check is refused, never returned.
//
// Determinism: OMPL draws its samples from a process-wide seed generator (ompl::RNG::setSeed).
// Each call reseeds it with options.seed before creating its planner, so the same world, start,
// goals and options give the same path — provided no other thread uses OMPL during the call
// (planning calls must not run concurrently) and the planner finds its path before the time
// limit (a run cut off by the clock depends on the machine's speed). Each call also silences
// OMPL's console output for its duration (options.ompl_log) and restores the previous level.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "partgrasp/pipeline/motion/collision_world.hpp"

namespace partgrasp {

struct PlannerOptions {
  std::string planner = "rrtconnect";  // "rrtconnect" or "rrt"
  double time_limit = 2.0;             // seconds of planning (simplification not counted), > 0
  // Motions are checked at steps of at most this much on every joint (rad), > 0. OMPL's
  // resolution is a fraction of the space's extent; we set it to max_joint_step / extent.
  double max_joint_step = 0.01;
  double max_joint_step_recheck = 0.005;  // the final independent check of the path, > 0
  std::uint32_t seed = 1;                 // OMPL's RNG seed, > 0 (OMPL treats 0 as "no seed")
  bool simplify = true;                   // shortcut and smooth (deterministic, to convergence)
  double range = 0;  // RRT step length in rad (L2 over joints); 0 = OMPL's default (20 % extent)
  CollisionFilter filter;  // applied to every configuration of the path
  bool ompl_log = false;   // let OMPL print (its info and warnings) during the call
};

struct JointPath {
  std::vector<std::vector<double>> waypoints;  // start first, goal last; dof values each, rad
};

enum class PlanStatus {
  solved,
  start_outside_limits,
  start_in_collision,
  goal_outside_limits,  // every goal is outside the joint limits
  goal_in_collision,    // every goal within the limits collides
  no_path,              // the planner found none within the time limit
  path_rejected,        // found, but the fine recheck found a collision (kept as a reason)
};

struct PlanResult {
  PlanStatus status = PlanStatus::no_path;
  // Empty when solved; else what went wrong, e.g. "start in collision: link forearm vs octree",
  // "goal in collision: goal 0: link tool vs box 'table'", "no path within 2 s".
  std::string reason;
  JointPath path;                      // empty unless solved
  int goal_index = -1;                 // which of the goals the path reaches
  double planning_seconds = 0;         // wall time of the whole call
  std::uint64_t collision_checks = 0;  // in_collision calls made by this call
  bool solved() const { return status == PlanStatus::solved; }
};

// Plans from `start` to the first reachable of `goals` (e.g. all IK solutions of one grasp pose,
// best first; OMPL's GoalStates samples them in this order). Goals outside the limits or in
// collision are dropped first (and named in the reason if none is left). Never throws for an
// unreachable problem — that is a PlanResult status. Throws InvalidInput when the world has no
// robot, a configuration has the wrong size or non-finite values, `goals` is empty, or the
// options are out of range (unknown planner, non-positive time or step, seed 0).
PlanResult plan_motion(const CollisionWorld& world, std::span<const double> start,
                       std::span<const std::vector<double>> goals,
                       const PlannerOptions& options = {});

// One goal, path or exception: returns the path, throws NoSolution with PlanResult::reason when
// there is none (and InvalidInput as plan_motion).
JointPath plan_joint_path(const CollisionWorld& world, std::span<const double> start,
                          std::span<const double> goal, const PlannerOptions& options = {});

const char* to_string(PlanStatus status);

}  // namespace partgrasp
