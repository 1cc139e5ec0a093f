// Small robots and poses shared by the motion tests.
#pragma once

#include <numbers>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "partgrasp/engine/random.hpp"
#include "partgrasp/pipeline/motion/robot_model.hpp"

namespace partgrasp::test {

inline Eigen::Isometry3d translation(double x, double y, double z) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

// max |A - B| over the 4×4 matrices: one number for "the same pose".
inline double pose_distance(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B) {
  return (A.matrix() - B.matrix()).cwiseAbs().maxCoeff();
}

// Joint values uniform within the robot's limits.
inline std::vector<double> random_q(const RobotModel& robot, SplitMix64& rng) {
  std::vector<double> q(robot.dof());
  for (int i = 0; i < robot.dof(); ++i)
    q[i] = rng.uniform(robot.joints[i].lower, robot.joints[i].upper);
  return q;
}

// A robot of `n` box links along x (length `length`, square section `width`), every joint about
// z at the end of the previous link, limits ±π; links[0] is an empty base. Adjacent links are
// allowed to touch.
inline RobotModel planar_arm(int n, double length, double width) {
  RobotModel robot;
  robot.name = "planar" + std::to_string(n);
  robot.links.push_back({"base", {}});
  for (int i = 0; i < n; ++i) {
    RobotJoint j;
    j.name = "joint" + std::to_string(i + 1);
    j.X_PJ = translation(i == 0 ? 0.0 : length, 0, 0);
    j.lower = -std::numbers::pi;
    j.upper = std::numbers::pi;
    j.max_velocity = 1;
    j.max_acceleration = 2;
    robot.joints.push_back(j);
    CollisionShape box;
    box.kind = CollisionShape::Kind::box;
    box.size = Eigen::Vector3d(length, width, width);
    box.X_LS = translation(length / 2, 0, 0);
    robot.links.push_back({"link" + std::to_string(i + 1), {box}});
  }
  robot.X_LT = translation(length, 0, 0);
  for (int i = 0; i < n; ++i) robot.allowed_collisions.push_back({i, i + 1});
  return robot;
}

}  // namespace partgrasp::test
