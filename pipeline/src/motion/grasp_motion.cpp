#include "partgrasp/pipeline/motion/grasp_motion.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/stopwatch.hpp"

namespace partgrasp {

GraspMotion plan_grasp_motion(const CollisionWorld& world, std::span<const double> start,
                              std::span<const GraspCandidate> grasps, int target_object,
                              const GraspMotionOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!world.has_robot()) throw InvalidInput("plan_grasp_motion: the world has no robot");
  const RobotModel& robot = world.robot();
  if (int(start.size()) != robot.dof())
    throw InvalidInput("plan_grasp_motion: start has " + std::to_string(start.size()) +
                       " joint values, the robot " + std::to_string(robot.dof()));
  const Eigen::Isometry3d X_GT = options.X_TG.inverse();

  GraspMotion out;
  int planner_calls = 0;
  for (int g = 0;
       g < int(grasps.size()) && !out.found() && planner_calls < options.max_planned_grasps; ++g) {
    GraspAttempt attempt{g, "", ""};
    // The hand moves open as wide as the grasp approaches (its pre-grasp opening).
    const double opening = grasps[g].diagnostics.opening;
    CollisionFilter hand;
    hand.gripper_opening = opening;
    CollisionFilter touch_target = hand;
    touch_target.fingers_may_touch_object = target_object;
    const Eigen::Isometry3d X_WT_grasp = grasps[g].X_WG * X_GT;
    Eigen::Isometry3d X_WG_pre = grasps[g].X_WG;
    X_WG_pre.translation() -= options.pregrasp_distance * grasps[g].X_WG.linear().col(2);
    const Eigen::Isometry3d X_WT_pre = X_WG_pre * X_GT;

    std::vector<std::vector<double>> at_grasp;
    std::optional<CollisionContact> first_blocked;  // of the first solution in collision
    for (auto& q : solve_ik(robot, X_WT_grasp, world.robot_base(), options.ik)) {
      if (!world.in_collision(q, touch_target))
        at_grasp.push_back(std::move(q));
      else if (!first_blocked)
        first_blocked = world.first_contact(q, touch_target);
    }
    if (at_grasp.empty()) {
      attempt.outcome = "no IK for the grasp";
      if (first_blocked)
        attempt.detail = "every solution collides; first: " + first_blocked->description;
      out.attempts.push_back(attempt);
      continue;
    }
    const std::vector<std::vector<double>> at_pre =
        solve_ik(robot, X_WT_pre, world.robot_base(), options.ik);
    // Pair each grasp solution with its nearest pre-grasp solution (the same arm branch) and
    // keep the pairs whose straight final approach is free but for finger contact with the
    // target.
    std::vector<std::vector<double>> goals, finals;
    for (const auto& qg : at_grasp) {
      const std::vector<double>* nearest = nullptr;
      double best = std::numeric_limits<double>::infinity();
      for (const auto& qp : at_pre) {
        double d = 0;
        for (std::size_t j = 0; j < qp.size(); ++j) d = std::max(d, std::abs(qp[j] - qg[j]));
        if (d < best) best = d, nearest = &qp;
      }
      if (!nearest || best > 1.0 || world.in_collision(*nearest, hand)) continue;
      const std::vector<std::vector<double>> approach = {*nearest, qg};
      if (check_path(world, approach, options.planner.max_joint_step_recheck, touch_target))
        continue;
      goals.push_back(*nearest);
      finals.push_back(qg);
    }
    if (goals.empty()) {
      attempt.outcome = at_pre.empty() ? "no IK for the pre-grasp" : "the approach collides";
      out.attempts.push_back(attempt);
      continue;
    }
    ++planner_calls;
    PlannerOptions planner = options.planner;
    planner.filter.gripper_opening = opening;
    const PlanResult plan = plan_motion(world, start, goals, planner);
    if (!plan.solved()) {
      attempt.outcome = plan.reason;
      out.attempts.push_back(attempt);
      continue;
    }
    std::vector<std::vector<double>> waypoints = plan.path.waypoints;
    waypoints.push_back(finals[std::size_t(plan.goal_index)]);
    TimedTrajectory trajectory = time_parameterize(
        waypoints, joint_limits(robot, options.velocity_scale, options.acceleration_scale));
    trajectory.gripper_opening = opening;
    // The samples an executor plays, checked as SimulatedExecutor checks them: a path checked at
    // one discretisation can graze an obstacle at another.
    if (const auto hit = check_trajectory(world, trajectory, options.planner.max_joint_step_recheck,
                                          target_object)) {
      attempt.outcome = "the timed trajectory collides";
      attempt.detail = hit->contact.description;
      out.attempts.push_back(attempt);
      continue;
    }
    attempt.outcome = "planned";
    out.attempts.push_back(attempt);
    out.grasp = g;
    out.waypoints = std::move(waypoints);
    out.trajectory = std::move(trajectory);
  }
  out.seconds = seconds_since(t0);
  return out;
}

}  // namespace partgrasp
