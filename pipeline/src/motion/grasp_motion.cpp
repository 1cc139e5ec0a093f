#include "partgrasp/pipeline/motion/grasp_motion.hpp"

#include <chrono>
#include <cmath>
#include <limits>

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
  CollisionFilter touch_target;
  touch_target.fingers_may_touch_object = target_object;

  GraspMotion out;
  const int n = std::min<int>(int(grasps.size()), options.max_grasps);
  for (int g = 0; g < n && !out.found(); ++g) {
    GraspAttempt attempt{g, ""};
    const Eigen::Isometry3d X_WT_grasp = grasps[g].X_WG * X_GT;
    Eigen::Isometry3d X_WG_pre = grasps[g].X_WG;
    X_WG_pre.translation() -= options.pregrasp_distance * grasps[g].X_WG.linear().col(2);
    const Eigen::Isometry3d X_WT_pre = X_WG_pre * X_GT;

    std::vector<std::vector<double>> at_grasp;
    for (auto& q : solve_ik(robot, X_WT_grasp, world.robot_base(), options.ik))
      if (!world.in_collision(q, touch_target)) at_grasp.push_back(std::move(q));
    if (at_grasp.empty()) {
      attempt.outcome = "no IK for the grasp";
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
      if (!nearest || best > 1.0 || world.in_collision(*nearest)) continue;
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
    const PlanResult plan = plan_motion(world, start, goals, options.planner);
    if (!plan.solved()) {
      attempt.outcome = plan.reason;
      out.attempts.push_back(attempt);
      continue;
    }
    attempt.outcome = "planned";
    out.attempts.push_back(attempt);
    out.grasp = g;
    out.waypoints = plan.path.waypoints;
    out.waypoints.push_back(finals[std::size_t(plan.goal_index)]);
    out.trajectory = time_parameterize(
        out.waypoints, joint_limits(robot, options.velocity_scale, options.acceleration_scale));
  }
  out.seconds = seconds_since(t0);
  return out;
}

}  // namespace partgrasp
