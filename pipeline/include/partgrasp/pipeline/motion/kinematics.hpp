// Forward and inverse kinematics of a RobotModel.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "partgrasp/pipeline/motion/robot_model.hpp"

namespace partgrasp {

// X_WL for every link (links.size() poses) at joint values q (dof() values, rad), the base at
// X_WB. Throws InvalidInput for a q of the wrong size or non-finite values.
std::vector<Eigen::Isometry3d> link_poses(
    const RobotModel& robot, std::span<const double> q,
    const Eigen::Isometry3d& X_WB = Eigen::Isometry3d::Identity());

// X_WT, the tool frame, at q.
Eigen::Isometry3d tool_pose(const RobotModel& robot, std::span<const double> q,
                            const Eigen::Isometry3d& X_WB = Eigen::Isometry3d::Identity());

// The geometric Jacobian of the tool frame at q in W: column i maps joint i's rate to the tool
// origin's linear velocity (rows 0-2) and the tool's angular velocity (rows 3-5), both in W.
// 6 × dof(). Same errors as link_poses.
Eigen::Matrix<double, 6, Eigen::Dynamic> tool_jacobian(
    const RobotModel& robot, std::span<const double> q,
    const Eigen::Isometry3d& X_WB = Eigen::Isometry3d::Identity());

// The tool pointing straight down (approach z_T = −z_W), the jaws closing along x_W, its origin
// at p_W: a top grasp, or the pipeline's home pose above the table.
Eigen::Isometry3d top_down_tool_pose(const Eigen::Vector3d& p_W);

// The pose error (6): goal position minus current (m, W) and the rotation vector (rad, W) that
// turns the current orientation into the goal one, log(R_WGoal R_WT^T).
Eigen::Matrix<double, 6, 1> pose_error(const Eigen::Isometry3d& X_WT,
                                       const Eigen::Isometry3d& X_WGoal);

enum class IkMethod {
  automatic,  // closed form when the arm has one (a UR-type arm, ur_kinematics.hpp), else numeric
  analytic,   // closed form only; InvalidInput for an arm without one
  numeric,    // damped least squares from many seeds, for any arm
};

struct IkOptions {
  IkMethod method = IkMethod::automatic;
  double position_tolerance = 1e-6;     // m, |p_goal - p_tool|
  double orientation_tolerance = 1e-6;  // rad, angle of R_goal R_tool^T
  // Numeric method: damped least squares (Levenberg-Marquardt) runs from deterministic seeds: the
  // flips of every solution found so far (elbow, wrist, shoulder), then SplitMix64 draws in the
  // limits, in batches of `seed_batch`, until a whole batch finds nothing new after `min_seeds`
  // draws, or `max_seeds` draws are spent.
  int min_seeds = 48;
  int max_seeds = 192;
  int seed_batch = 16;
  int max_iterations = 100;  // per seed
  std::uint64_t seed = 1;
  // Solutions closer than this (max |Δq_i|, rad, after wrapping) are one solution.
  double duplicate_distance = 1e-4;
  // false: each solution once, every angle moved by whole turns into its limits as close to 0 as
  // possible. true: also every 2π-equivalent that stays inside the limits (a UR joint with ±2π
  // limits has two values for most angles, so up to 2^6 per solution).
  bool all_turn_equivalents = false;
};

// All distinct joint vectors within the limits that put the tool frame at X_WT_goal (within the
// tolerances), the base at X_WB, sorted lexicographically (deterministic: the same goal, robot and
// options give the same bits). Empty when the goal is out of reach or its only solutions violate
// the limits.
// Closed form (a UR-type arm): the up-to-8 branches, each checked by forward kinematics (and
// polished by a few Gauss-Newton steps where rounding near a singularity left it just outside the
// tolerances); at a wrist singularity, where q4 + q6 is all that matters, the one with q6 = 0.
// Numeric: also empty when no seed converged (a goal at the edge of the workspace that the seeds
// miss); near singularities, the distinct points the seeds converged to.
// Throws InvalidInput for non-finite poses, options out of range, or method = analytic for an arm
// without a closed form.
std::vector<std::vector<double>> solve_ik(
    const RobotModel& robot, const Eigen::Isometry3d& X_WT_goal,
    const Eigen::Isometry3d& X_WB = Eigen::Isometry3d::Identity(), const IkOptions& options = {});

// solve_ik, throwing NoSolution with the reason when there is none: "out of reach (distance D m
// > max reach R m)" when the goal's origin is farther from joint 1 than max_reach(), else "no
// joint solution within the limits found".
std::vector<std::vector<double>> solve_ik_or_throw(
    const RobotModel& robot, const Eigen::Isometry3d& X_WT_goal,
    const Eigen::Isometry3d& X_WB = Eigen::Isometry3d::Identity(), const IkOptions& options = {});

// q with every angle moved by whole turns into [lower, upper] as close to 0 as possible (values
// that fit no turn are left as they are). Same size as q.
std::vector<double> wrap_into_limits(const RobotModel& robot, std::span<const double> q);

// max_i |q_i - r_i| with each difference wrapped into (-π, π]: the distance up to whole turns.
double joint_distance_mod_turns(std::span<const double> q, std::span<const double> r);

}  // namespace partgrasp
