// Loading a RobotModel from URDF (urdfdom), and the built-in robots shipped as URDF text.
// The URDF subset read is described in docs/robot.md.
#pragma once

#include <array>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "partgrasp/pipeline/motion/robot_model.hpp"

namespace partgrasp {

struct UrdfLoadOptions {
  // The link the tool frame T hangs off. The chain is the path from the URDF's root link to it.
  std::string tool_link = "tool";
  // T in the tool link's frame K (z = approach, x = closing direction).
  Eigen::Isometry3d X_KT = Eigen::Isometry3d::Identity();
  // Values (rad or m) for movable joints that are not on the chain, e.g. gripper fingers: such
  // joints are frozen, their links merged into the chain link they hang from. A joint not listed
  // is frozen at 0 clamped into its limits (a gripper drawn open in its URDF stays open).
  std::map<std::string, double> frozen_joint_positions;
  // URDF has no acceleration limit: every joint gets this (rad/s², > 0).
  double max_acceleration = 8.0;
  // The aperture the fingers are posed for (copied into RobotModel::gripper_opening).
  double gripper_opening = 0;
  // Link pairs (by URDF link name; merged links count as the chain link they went into) never
  // checked, on top of the adjacent links and those overlapping at the zero configuration.
  std::vector<std::array<std::string, 2>> allowed_collisions;
};

// Parses `urdf_text`; `source_name` names it in errors (a path or "builtin:ur5").
// Throws ParseError (file = source_name) when urdfdom rejects the text, with urdfdom's message;
// InvalidInput naming the element for: an unknown tool link, a chain joint that is not revolute,
// continuous or fixed (prismatic, floating, planar), a revolute joint without <limit> or with
// lower >= upper, velocity <= 0 or non-finite values, mesh collision geometry, a frozen joint
// name that is not in the URDF. Continuous joints get limits ±2π.
RobotModel parse_robot_urdf(std::string_view urdf_text, std::string_view source_name,
                            const UrdfLoadOptions& options = {});

// Reads the file (ParseError "cannot open" when missing) and parses it as above.
RobotModel load_robot_urdf(const std::filesystem::path& path, const UrdfLoadOptions& options = {});

// Names of the built-in robots ("ur5").
std::vector<std::string> builtin_robot_names();

// The URDF text of a built-in robot: "ur5", a UR5-class 6-DOF arm (UR5 DH parameters) with a
// parallel gripper on its flange, the tool link "tool" at the grasp centre (docs/robot.md).
// Throws InvalidInput for an unknown name, listing the known ones.
std::string builtin_robot_urdf(std::string_view name);

// parse_robot_urdf(builtin_robot_urdf(name), "builtin:" + name) with the robot's own options
// (tool link, gripper opening).
RobotModel load_builtin_robot(std::string_view name);

// A built-in robot by name, else a URDF file (what the CLI's robot arguments take). Throws
// InvalidInput "robot 'X' is neither a built-in robot (ur5) nor a URDF file" when it is neither,
// else what load_robot_urdf throws.
RobotModel load_robot(const std::string& name_or_path);

}  // namespace partgrasp
