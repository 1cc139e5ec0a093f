// CollisionWorld: the collision environment of the motion planner (paper.md §III step 6, Fig. 5).
//
// The world holds
//  * the occupancy octree Ω: occupied AND unknown voxels are obstacles (the planner must not
//    sweep through space no sensor has seen), limited to a box of interest; voxels near the
//    objects to grasp should already be set free with OccupancyMap::clear_near (the paper's
//    "any voxel closer than 2 R_octree to a point in T_i is set to empty");
//  * the object clouds T_i: every surfel becomes a hexagon of the surfel's radius (vertices on
//    the surfel's circle), one triangle mesh per object, each with a caller-chosen object id;
//  * boxes (the table);
//  * the robot: the collision shapes of a RobotModel at joint values q, placed at X_WB.
// A configuration collides when some robot shape touches a world obstacle, or two robot links
// touch that are not an allowed pair of the model (self-collision).
//
// Frames and units: world frame W, metres, radians. FCL and OctoMap types stay in the .cpp file
// (architecture.md §1); the geometry is copied in, so the arguments need not outlive the calls.
//
// Thread contract: build first (add_* and set_robot), then query. The const queries may run from
// many threads at once (each check builds its link poses on the stack); add_* and set_robot must
// not run concurrently with anything else on the same world.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "partgrasp/engine/surfel_cloud.hpp"
#include "partgrasp/pipeline/motion/robot_model.hpp"
#include "partgrasp/pipeline/motion/trajectory.hpp"
#include "partgrasp/pipeline/perception/occupancy_map.hpp"

namespace partgrasp {

// Which obstacles a query ignores, and how far the hand is open.
struct CollisionFilter {
  // The surfels of this object id are no obstacle for any robot link (-1: none ignored).
  int ignore_object = -1;
  // The surfels of this object id are no obstacle for the finger links (see RobotCollisionOptions)
  // — for the last segment into a grasp, where the paper counts touching the part as success.
  // The other links, the table, the octree and all other objects still count. -1: none.
  int fingers_may_touch_object = -1;
  // The jaw aperture (m) to pose the fingers for: the shapes with a closing axis
  // (CollisionShape::closing_axis_L) move in by (RobotModel::gripper_opening − this) / 2.
  // 0: as the model has them (open at gripper_opening).
  double gripper_opening = 0;
};

struct RobotCollisionOptions {
  // Link indices that are "fingers" for CollisionFilter::fingers_may_touch_object. Empty: the
  // last link only (RobotModel merges the gripper's fixed fingers into the last link).
  std::vector<int> finger_links;
};

// What a colliding configuration touches, for messages ("link forearm vs octree").
struct CollisionContact {
  enum class Kind { link, octree, object, box };
  int link = -1;  // the robot link (index into RobotModel::links)
  Kind other_kind = Kind::link;
  int other = -1;           // link index, object id, box index; -1 for the octree
  std::string description;  // "link forearm vs link base", "link tool vs object 2", ...
};

class CollisionWorld {
 public:
  CollisionWorld();
  ~CollisionWorld();
  CollisionWorld(CollisionWorld&&) noexcept;
  CollisionWorld& operator=(CollisionWorld&&) noexcept;
  CollisionWorld(const CollisionWorld&) = delete;
  CollisionWorld& operator=(const CollisionWorld&) = delete;

  // Adds the obstacle voxels of `map` whose centre lies in `box_W`: the occupied ones, and with
  // treat_unknown_as_obstacle also the unknown ones. Unknown space is unbounded (everything
  // outside the workspace is unknown), so the box is what keeps the obstacle set finite: choose
  // it around the table and objects and keep the robot's own body out of it. Obstacles are
  // stored as one pruned octree of voxel cubes, so large unknown blocks cost little. May be
  // called more than once (each call adds one more octree). Returns the number of obstacle
  // voxels added. Throws InvalidInput for an inverted or non-finite box (OccupancyMap's rules).
  std::size_t add_octree(const OccupancyMap& map, const WorldBox& box_W,
                         bool treat_unknown_as_obstacle = true);

  // Adds object `object_id` (>= 0, unique in this world) as one triangle mesh: a hexagon of
  // radius r_i in the surfel's plane per surfel. Throws InvalidInput for a negative or repeated
  // id, an empty cloud, or a cloud that fails validate().
  void add_surfels(const SurfelCloud& cloud, int object_id);

  // Adds a box of full extents `size` (> 0) centred at X_WB's origin, axes X_WB's; `name` appears
  // in contact descriptions. Returns its box index. Throws InvalidInput for a non-positive or
  // non-finite size or a non-finite pose.
  int add_box(const Eigen::Isometry3d& X_WB, const Eigen::Vector3d& size, std::string name = "box");

  // The robot, its base at X_WB. Replaces an earlier robot. Throws InvalidInput for a model with
  // links.size() != joints.size() + 1, a shape with non-positive size, an allowed pair or finger
  // link out of range.
  void set_robot(const RobotModel& robot,
                 const Eigen::Isometry3d& X_WB = Eigen::Isometry3d::Identity(),
                 const RobotCollisionOptions& options = {});

  bool has_robot() const;
  const RobotModel& robot() const;  // throws InvalidInput when no robot is set
  const Eigen::Isometry3d& robot_base() const;

  // True when the robot at q touches an obstacle (under `filter`) or itself. Throws InvalidInput
  // when no robot is set or q has the wrong size or non-finite values. Joint limits are NOT
  // checked here (the planner's bounds do that).
  bool in_collision(std::span<const double> q, const CollisionFilter& filter = {}) const;
  // The first contact found at q (links in order; per link: self, boxes, objects, octree), or
  // nullopt when q is collision free. Same throws as in_collision.
  std::optional<CollisionContact> first_contact(std::span<const double> q,
                                                const CollisionFilter& filter = {}) const;

  // Number of in_collision / first_contact calls so far (for benchmarks; atomic, relaxed).
  std::uint64_t check_count() const;
  void reset_check_count() const;

  // Sizes of what was added.
  std::size_t octree_voxel_count() const;  // obstacle voxels over all add_octree calls
  std::size_t surfel_count() const;        // over all objects
  std::vector<int> object_ids() const;     // in the order added
  std::size_t box_count() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Checks the straight joint-space segments between consecutive waypoints at configurations no
// more than `max_joint_step` rad apart on every joint (both ends included). Returns the first
// colliding configuration's segment index, configuration and contact, or nullopt when all are
// free. Throws InvalidInput for waypoints of the wrong size, a max_joint_step that is not > 0.
struct PathCollision {
  std::size_t segment = 0;  // waypoints[segment] -> waypoints[segment + 1]
  std::vector<double> q;
  CollisionContact contact;
};
std::optional<PathCollision> check_path(const CollisionWorld& world,
                                        std::span<const std::vector<double>> waypoints,
                                        double max_joint_step, const CollisionFilter& filter = {});

// Checks a timed trajectory as it is played: its samples, sample to sample at `max_joint_step`
// (check_path), the hand opened to trajectory.gripper_opening. The samples from the waypoint
// `approach_segments` before the last on (the final approach into the grasp) may let the fingers
// touch `target_object` (-1: none may). Returns the first collision's time, whether it is
// during the approach, and the contact; nullopt when the trajectory is free. Throws
// InvalidInput as check_path does, and for an invalid trajectory.
struct TrajectoryCollision {
  double time_s = 0;             // the sample the colliding segment starts at
  bool during_approach = false;  // in the final approach
  CollisionContact contact;
};
std::optional<TrajectoryCollision> check_trajectory(const CollisionWorld& world,
                                                    const TimedTrajectory& trajectory,
                                                    double max_joint_step, int target_object,
                                                    int approach_segments = 1);

}  // namespace partgrasp
