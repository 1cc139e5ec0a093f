// A serial arm with a parallel gripper, loaded from URDF (urdfdom): the kinematic chain from the
// base link to the tool frame, joint limits, and simple collision shapes per link.
//
// Frames: W (world, z up, the table top at z = table height), B (the robot's base link), links
// L_i, T (the tool frame at the gripper's grasp centre: z = approach direction, x = the closing
// direction of the jaws, y = z × x). X_WB places the robot in the world.
#pragma once

#include <array>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

namespace partgrasp {

// A collision primitive in its link's frame.
struct CollisionShape {
  enum class Kind { box, cylinder, sphere };
  Kind kind = Kind::box;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // box: full extents; cylinder: (r, r, length)
                                                   // along its z; sphere: (r, r, r)
  Eigen::Isometry3d X_LS = Eigen::Isometry3d::Identity();  // link from shape
  // A finger's shape: the unit direction, in the link frame, it moves in as the jaws close (zero
  // for every other shape). A hand of opening w has it shifted by (gripper_opening − w) / 2
  // along this axis (CollisionFilter::gripper_opening).
  Eigen::Vector3d closing_axis_L = Eigen::Vector3d::Zero();
};

struct RobotLink {
  std::string name;
  std::vector<CollisionShape> shapes;
};

struct RobotJoint {
  std::string name;
  Eigen::Isometry3d X_PJ = Eigen::Isometry3d::Identity();  // parent link from joint (origin)
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();         // unit, in the joint frame
  double lower = 0, upper = 0;                             // rad
  double max_velocity = 0, max_acceleration = 0;           // rad/s, rad/s² (> 0)
};

// The arm: links[0] is the base, joints[i] moves links[i + 1]; the tool frame hangs off the last
// link at X_LT. Gripper fingers are collision shapes of the last link(s), posed for an open hand
// of `gripper_opening` (m); shapes with a closing axis can be posed for a narrower one.
struct RobotModel {
  std::string name;
  std::vector<RobotLink> links;    // joints.size() + 1 (fixed links are merged into their parent)
  std::vector<RobotJoint> joints;  // the revolute joints of the chain, base to tool
  Eigen::Isometry3d X_LT = Eigen::Isometry3d::Identity();  // last link from tool
  // Pairs of link indices never checked against each other (adjacent links, and pairs the URDF
  // or the model declares always in contact).
  // Each pair is stored once as {i, j} with i < j, sorted.
  std::vector<std::array<int, 2>> allowed_collisions;
  // The jaw aperture (m) the finger shapes are posed for; 0 when the model does not say.
  double gripper_opening = 0;

  int dof() const { return int(joints.size()); }
};

// Index of the link named `name`, or -1.
int find_link(const RobotModel& robot, std::string_view name);

// Whether links i and j are never checked against each other (i == j counts as allowed).
bool collision_allowed(const RobotModel& robot, int i, int j);

// Checks the invariants above: at least one joint, links.size() == joints.size() + 1, unit axes,
// finite poses, lower < upper, velocity and acceleration > 0, shape sizes > 0, allowed pairs in
// range. Throws InvalidInput naming the robot and the joint, link or pair that is wrong.
void validate_robot_model(const RobotModel& robot);

// An upper bound on how far the tool origin can get from joint 1's origin (m): the sum of the
// distances between consecutive joint origins and from the last joint to the tool origin (each is
// rigid within its link). Joint 1's origin is fixed in B, so a goal farther than this from it is
// out of reach whatever the joint values.
double max_reach(const RobotModel& robot);
// Joint 1's origin in B (p_BJ1), the centre of the reach bound.
Eigen::Vector3d reach_centre(const RobotModel& robot);

// Half the extents of the shape's bounding box in its own frame: a box's half size, a cylinder's
// (r, r, length / 2), a sphere's (r, r, r).
Eigen::Vector3d half_extents(const CollisionShape& shape);

// A conservative overlap test of two collision primitives posed in a common frame: boxes and
// spheres exactly (separating axes / closest point), a cylinder as its bounding box. True may be
// a false positive for cylinders, false is never a miss. `margin` (m) grows every shape.
bool shapes_may_overlap(const CollisionShape& a, const Eigen::Isometry3d& X_FA,
                        const CollisionShape& b, const Eigen::Isometry3d& X_FB, double margin = 0);

// Link pairs (i < j) with shapes that may overlap (shapes_may_overlap) at joint values q.
std::vector<std::array<int, 2>> overlapping_link_pairs(const RobotModel& robot,
                                                       std::span<const double> q,
                                                       double margin = 0);

// Sets robot.allowed_collisions to the adjacent links (i, i + 1), the pairs overlapping at the
// zero configuration (q = 0 clamped into the limits; as MoveIt's setup assistant disables
// "default" collisions), and `extra` (deduplicated and sorted).
void set_default_allowed_collisions(RobotModel& robot,
                                    std::span<const std::array<int, 2>> extra = {});

}  // namespace partgrasp
