// The built-in robots, as URDF text written for partgrasp (docs/robot.md).
//
// "ur5": a UR5-class arm. Link frames follow the standard UR5 DH table (d1 = 0.089159,
// a2 = -0.425, a3 = -0.39225, d4 = 0.10915, d5 = 0.09465, d6 = 0.0823; alpha = π/2, 0, 0, π/2,
// -π/2, 0): link i's frame is DH frame i-1 turned by q_i about its z, so joint i's origin in
// link i-1 is Tz(d_{i-1}) Tx(a_{i-1}) Rx(alpha_{i-1}) and the flange is Tz(d6) on wrist_3_link.
// The collision shapes are cylinders around the joints and tubes along the arm, offset sideways
// as on the real arm (upper arm 0.13585 m along the shoulder axis, forearm 0.01615 m) so that
// the elbow can fold. The gripper: a palm box on the flange and two finger boxes (1 cm wide along
// the closing direction x, 2 cm high along y, 6 cm deep along the approach z) on prismatic joints
// whose zero is the open hand (8.5 cm between the inner faces); the loader freezes them there.
// The tool link sits at the grasp centre: midway between the finger pads, half the finger depth
// (3 cm) back from the fingertips.
#include <string>
#include <string_view>
#include <vector>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"
#include "partgrasp/pipeline/motion/urdf_robot.hpp"

#include <filesystem>

namespace partgrasp {

namespace {

constexpr std::string_view kUr5Urdf = R"URDF(<?xml version="1.0"?>
<robot name="ur5_parallel_gripper">
  <link name="base_link">
    <collision>
      <origin xyz="0 0 0.025"/>
      <geometry><cylinder radius="0.075" length="0.05"/></geometry>
    </collision>
  </link>
  <link name="shoulder_link">
    <collision>
      <origin xyz="0 0 0.085"/>
      <geometry><cylinder radius="0.06" length="0.11"/></geometry>
    </collision>
  </link>
  <link name="upper_arm_link">
    <collision>
      <origin xyz="0 0 0.13585"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.2125 0 0.13585" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.054" length="0.305"/></geometry>
    </collision>
  </link>
  <link name="forearm_link">
    <collision>
      <origin xyz="0 0 0.08"/>
      <geometry><cylinder radius="0.05" length="0.2"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.19 0 0.01615" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.045" length="0.28"/></geometry>
    </collision>
  </link>
  <link name="wrist_1_link">
    <collision>
      <origin xyz="0 0 0.035"/>
      <geometry><cylinder radius="0.045" length="0.11"/></geometry>
    </collision>
  </link>
  <link name="wrist_2_link">
    <collision>
      <origin xyz="0 0 0.035"/>
      <geometry><cylinder radius="0.045" length="0.1"/></geometry>
    </collision>
  </link>
  <link name="wrist_3_link">
    <collision>
      <origin xyz="0 0 0.05"/>
      <geometry><cylinder radius="0.045" length="0.06"/></geometry>
    </collision>
  </link>
  <link name="flange"/>
  <link name="gripper_palm">
    <collision>
      <origin xyz="0 0 0.02"/>
      <geometry><box size="0.125 0.05 0.04"/></geometry>
    </collision>
  </link>
  <link name="finger_left">
    <collision>
      <origin xyz="0 0 0.03"/>
      <geometry><box size="0.01 0.02 0.06"/></geometry>
    </collision>
  </link>
  <link name="finger_right">
    <collision>
      <origin xyz="0 0 0.03"/>
      <geometry><box size="0.01 0.02 0.06"/></geometry>
    </collision>
  </link>
  <link name="tool"/>

  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/><child link="shoulder_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.15" effort="150"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/><child link="upper_arm_link"/>
    <origin xyz="0 0 0.089159" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.15" effort="150"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/><child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" velocity="3.15" effort="150"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/><child link="wrist_1_link"/>
    <origin xyz="-0.39225 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.2" effort="28"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/><child link="wrist_2_link"/>
    <origin xyz="0 0 0.10915" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.2" effort="28"/>
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/><child link="wrist_3_link"/>
    <origin xyz="0 0 0.09465" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.2" effort="28"/>
  </joint>
  <joint name="flange_joint" type="fixed">
    <parent link="wrist_3_link"/><child link="flange"/>
    <origin xyz="0 0 0.0823" rpy="0 0 0"/>
  </joint>
  <joint name="palm_joint" type="fixed">
    <parent link="flange"/><child link="gripper_palm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="finger_left_joint" type="prismatic">
    <parent link="gripper_palm"/><child link="finger_left"/>
    <origin xyz="-0.0475 0 0.04" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.0425" velocity="0.1" effort="100"/>
  </joint>
  <joint name="finger_right_joint" type="prismatic">
    <parent link="gripper_palm"/><child link="finger_right"/>
    <origin xyz="0.0475 0 0.04" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0" upper="0.0425" velocity="0.1" effort="100"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="flange"/><child link="tool"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
  </joint>
</robot>
)URDF";

}  // namespace

std::vector<std::string> builtin_robot_names() {
  return {"ur5"};
}

std::string builtin_robot_urdf(std::string_view name) {
  if (name == "ur5") return std::string(kUr5Urdf);
  throw InvalidInput("unknown built-in robot '" + std::string(name) +
                     "', expected one of: " + join_names(builtin_robot_names()));
}

RobotModel load_builtin_robot(std::string_view name) {
  const std::string text = builtin_robot_urdf(name);
  UrdfLoadOptions options;
  options.tool_link = "tool";
  options.gripper_opening = 0.085;
  RobotModel robot = parse_robot_urdf(text, "builtin:" + std::string(name), options);
  robot.name = std::string(name);
  return robot;
}

RobotModel load_robot(const std::string& name_or_path) {
  for (const std::string& b : builtin_robot_names())
    if (name_or_path == b) return load_builtin_robot(name_or_path);
  if (!std::filesystem::exists(name_or_path))
    throw InvalidInput("robot '" + name_or_path + "' is neither a built-in robot (" +
                       builtin_robot_names().front() + ") nor a URDF file");
  return load_robot_urdf(name_or_path);
}

}  // namespace partgrasp
