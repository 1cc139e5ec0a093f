// Closed-form inverse kinematics of Universal-Robots-type arms (UR3/5/10 and their e-series):
// six revolute joints whose link transforms are a standard DH table with
//   alpha = (π/2, 0, 0, π/2, -π/2, ·), a1 = 0, a4 = a5 = 0,
// so joints 2-4 are parallel and joints 5, 6 sit on offsets d5, d6 (no spherical wrist).
// Such an arm has up to 8 solutions per tool pose: shoulder left/right (q1), wrist up/down (q5)
// and elbow up/down (q3). The derivation is in docs/robot.md §IK; it follows Hawkins, "Analytic
// inverse kinematics for the Universal Robots UR-5/UR-10 arms" (2013), but gets q5 from the
// tool's rotation instead of dividing by d6, so a model whose last link carries no d6 works.
#pragma once

#include <array>
#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "partgrasp/pipeline/motion/robot_model.hpp"

namespace partgrasp {

// The geometry the closed form needs, read off a RobotModel.
struct UrGeometry {
  double a2 = 0, a3 = 0;  // upper arm and forearm lengths (signed, as in the DH table)
  // Offset of the arm's plane from joint 1's axis, along joint 2's axis: d2 + d3 + d4.
  double shoulder_offset = 0;
  Eigen::Isometry3d X_J1ToJ2 = Eigen::Isometry3d::Identity();  // joints[1].X_PJ (d1, α1 = π/2)
  Eigen::Isometry3d X_L5J6 = Eigen::Isometry3d::Identity();    // joints[5].X_PJ (d5, α5 = -π/2)
  // Frame 0 of the DH table in the base link: joints[0].X_PJ.
  Eigen::Isometry3d X_B0 = Eigen::Isometry3d::Identity();
  // Last link (joint 6's frame after its rotation) from the tool.
  Eigen::Isometry3d X_6T = Eigen::Isometry3d::Identity();
};

// The robot's UR geometry, or nullopt when its joints do not have the structure above (then only
// the numeric solver applies). Every axis must be +z of its joint frame and each joints[i].X_PJ,
// i >= 1, a DH step Tz(d) Tx(a) Rx(α) (rotation about x only, no y offset), to 1e-9.
std::optional<UrGeometry> ur_geometry(const RobotModel& robot);

// The raw closed-form branches for a tool pose X_BT in the base link B: up to 8 joint vectors with
// angles in (-π, π], not yet checked against joint limits or wrapped; branches whose geometry has
// no real solution (the wrist centre closer to joint 1's axis than the shoulder offset, a forearm
// that cannot reach) are left out. At a wrist singularity (q5 = 0 or π) q6 is free and set to 0.
std::vector<std::array<double, 6>> ur_ik_branches(const UrGeometry& ur,
                                                  const Eigen::Isometry3d& X_BT);

}  // namespace partgrasp
