// The executors: the simulated one judges a grasp as the paper does (the gripper touches points
// of part l* of an object of category c*) and reports collisions on the way; the file executor
// writes what a controller reads.
#include "partgrasp/pipeline/execution/executor.hpp"

#include <gtest/gtest.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/pipeline/motion/kinematics.hpp"
#include "partgrasp/pipeline/motion/urdf_robot.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

const std::vector<double> kStart = {0.0, -1.2, 1.2, -1.57, -1.57, 0.0};
const std::vector<double> kGrasp = {0.6, -1.0, 1.5, -2.1, -1.57, 0.3};

// Surfels on a segment from a to b (gripper frame G of the final pose), labelled `label`.
void add_bar(SurfelCloud& cloud, const Eigen::Isometry3d& X_WG, const Eigen::Vector3d& a_G,
             const Eigen::Vector3d& b_G, int label) {
  for (int i = 0; i <= 20; ++i) {
    const Eigen::Vector3d p = X_WG * (a_G + (b_G - a_G) * (i / 20.0));
    cloud.positions.insert(cloud.positions.end(), {float(p.x()), float(p.y()), float(p.z())});
    cloud.normals.insert(cloud.normals.end(), {0.f, 0.f, 1.f});
    cloud.radii.push_back(0.002f);
    cloud.labels.push_back(label);
  }
}

struct ArmAtGrasp {
  RobotModel robot = load_builtin_robot("ur5");
  CollisionWorld world;
  TimedTrajectory trajectory;
  Eigen::Isometry3d X_WG;
  ArmAtGrasp() {
    world.set_robot(robot);
    const std::vector<std::vector<double>> waypoints = {kStart, kGrasp};
    trajectory = time_parameterize(waypoints, joint_limits(robot));
    X_WG = tool_pose(robot, kGrasp);
  }
  // A "mug" whose handle (label 1) runs across the closing region and whose body (label 0) is
  // outside the hand, beyond the fingertips.
  TruthObject mug(bool handle_between_fingers) const {
    TruthObject t;
    t.category = "cup";
    t.cloud.label_set.add("body");
    t.cloud.label_set.add("handle");
    const double y = handle_between_fingers ? 0.0 : 0.2;
    add_bar(t.cloud, X_WG, {0, y - 0.008, 0}, {0, y + 0.008, 0}, 1);
    add_bar(t.cloud, X_WG, {-0.05, 0.0, 0.12}, {0.05, 0.0, 0.12}, 0);
    return t;
  }
};

TEST(SimulatedExecutor, TouchingTheRequestedPartSucceeds) {
  ArmAtGrasp s;
  SimulatedExecutor executor(s.world, {s.mug(true)});
  const ExecutionResult r = executor.execute(s.trajectory, {"cup", "handle"}, 0);
  EXPECT_TRUE(r.success) << r.failure_cause << ": " << r.detail;
  EXPECT_EQ(r.grasped_object, 0);
  EXPECT_GT(r.part_points_touched, 0);
  EXPECT_EQ(r.part_points_touched, r.object_points_touched);  // the body is out of reach
}

TEST(SimulatedExecutor, OtherPartOtherObjectAndEmptyHandsFailWithTheirCause) {
  ArmAtGrasp s;
  {
    SimulatedExecutor executor(s.world, {s.mug(true)});
    const ExecutionResult r = executor.execute(s.trajectory, {"cup", "body"}, 0);
    EXPECT_FALSE(r.success);
    EXPECT_EQ(r.failure_cause, "wrong part");
  }
  {
    SimulatedExecutor executor(s.world, {s.mug(true)});
    const ExecutionResult r = executor.execute(s.trajectory, {"hammer", "handle"}, 0);
    EXPECT_EQ(r.failure_cause, "wrong object");
    EXPECT_NE(r.detail.find("cup"), std::string::npos) << r.detail;
  }
  {
    SimulatedExecutor executor(s.world, {s.mug(false)});
    const ExecutionResult r = executor.execute(s.trajectory, {"cup", "handle"}, 0);
    EXPECT_EQ(r.failure_cause, "empty grasp");
  }
}

TEST(SimulatedExecutor, AnObstacleOnTheWayIsACollisionWithItsTime) {
  ArmAtGrasp s;
  // A box where the tool passes halfway along the motion.
  const std::vector<double> mid = {0.3, -1.1, 1.35, -1.835, -1.57, 0.15};
  s.world.add_box(Eigen::Isometry3d(Eigen::Translation3d(tool_pose(s.robot, mid).translation())),
                  Eigen::Vector3d::Constant(0.05), "obstacle");
  SimulatedExecutor executor(s.world, {s.mug(true)});
  const ExecutionResult r = executor.execute(s.trajectory, {"cup", "handle"}, 0);
  EXPECT_EQ(r.failure_cause, "collision");
  EXPECT_NE(r.detail.find("obstacle"), std::string::npos) << r.detail;
  EXPECT_GT(r.collision_time_s, 0.0);
  EXPECT_LT(r.collision_time_s, s.trajectory.duration());
}

TEST(SimulatedExecutor, FingersMayTouchOnlyTheTargetDuringTheApproach) {
  ArmAtGrasp s;
  // A handle across the whole hand, through both fingers (x = ±4.75 cm) at mid depth.
  TruthObject mug = s.mug(true);
  add_bar(mug.cloud, s.X_WG, {-0.06, 0.0, 0.0}, {0.06, 0.0, 0.0}, 1);
  s.world.add_surfels(mug.cloud, 7);
  SimulatedExecutor executor(s.world, {mug});
  // Target 7: the fingers may touch it on the final approach — a success. Another target id:
  // the same contact is a collision.
  EXPECT_TRUE(executor.execute(s.trajectory, {"cup", "handle"}, 7).success);
  const ExecutionResult r = executor.execute(s.trajectory, {"cup", "handle"}, 3);
  EXPECT_EQ(r.failure_cause, "collision");
}

TEST(TrajectoryFileExecutor, WritesWhatTheReadersReadBack) {
  ArmAtGrasp s;
  test::TempDir dir;
  TrajectoryFileExecutor executor(dir / "grasp");
  const ExecutionResult r = executor.execute(s.trajectory, {"cup", "handle"}, 0);
  ASSERT_TRUE(r.success);
  ASSERT_EQ(r.files.size(), 2u);
  const TimedTrajectory json = read_trajectory_json(r.files[0]);
  const TimedTrajectory csv = read_trajectory_csv(r.files[1]);
  EXPECT_EQ(json.times, s.trajectory.times);
  EXPECT_EQ(json.positions, s.trajectory.positions);
  EXPECT_EQ(csv.positions, s.trajectory.positions);
}

TEST(SimulatedExecutor, NeedsARobot) {
  CollisionWorld world;
  EXPECT_THROW(SimulatedExecutor(world, {}), InvalidInput);
}

}  // namespace
}  // namespace partgrasp

namespace partgrasp {
namespace {

TEST(GraspTask, ParsesCategoryColonPartAndNamesTheOptionOtherwise) {
  const GraspTask t = parse_grasp_task("cup:handle");
  EXPECT_EQ(t.category, "cup");
  EXPECT_EQ(t.part, "handle");
  for (const char* bad : {"cup", "cup:", ":handle", "a:b:c", ""}) {
    const std::string m = test::error_of<InvalidInput>([&] { parse_grasp_task(bad, "--tasks"); });
    EXPECT_EQ(m, "--tasks '" + std::string(bad) + "': expected CATEGORY:PART, e.g. cup:handle");
  }
}

}  // namespace
}  // namespace partgrasp
