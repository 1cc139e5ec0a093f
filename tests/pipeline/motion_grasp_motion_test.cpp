// Grasp, motion and execution together on a generated scene: grasps on the cup's handle, the
// first that plans, and the simulated executor's verdict.
#include "partgrasp/pipeline/motion/grasp_motion.hpp"

#include <gtest/gtest.h>

#include "motion_fixtures.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/mesh_to_surfels.hpp"
#include "partgrasp/pipeline/execution/executor.hpp"
#include "partgrasp/pipeline/motion/kinematics.hpp"
#include "partgrasp/pipeline/motion/urdf_robot.hpp"
#include "partgrasp/pipeline/synth/scene_composer.hpp"
#include "partgrasp/pipeline/synth/synth_dataset.hpp"

namespace partgrasp {
namespace {

using test::planar_arm;
using test::translation;

SurfelCloud concat(const std::vector<const SurfelCloud*>& parts) {
  SurfelCloud out;
  for (const SurfelCloud* c : parts) {
    out.positions.insert(out.positions.end(), c->positions.begin(), c->positions.end());
    out.normals.insert(out.normals.end(), c->normals.begin(), c->normals.end());
    out.radii.insert(out.radii.end(), c->radii.begin(), c->radii.end());
  }
  return out;
}

struct Tabletop {
  Scene scene;
  std::vector<TruthObject> truth;
  SurfelCloud sigma;  // every object and the table top, as a full scan would see them
  CollisionWorld world;
  std::vector<double> start;
  int cup = -1;
  Tabletop() {
    ComposeOptions o;
    o.object_count = 2;
    o.categories = {"cup", "hammer"};
    o.seed = 3;
    scene = compose_scene(o);
    std::vector<const SurfelCloud*> parts;
    for (const LabelledCloud& c : scene_object_clouds(scene, ".")) {
      TruthObject t{c.category, c.cloud};
      t.cloud.label_set = {};
      for (const std::string& name : c.label_names) t.cloud.label_set.add(name);
      truth.push_back(std::move(t));
    }
    for (std::size_t i = 0; i < truth.size(); ++i) {
      parts.push_back(&truth[i].cloud);
      if (truth[i].category == "cup") cup = int(i);
    }
    const SurfelCloud table = sample_surfels(table_mesh(scene.table), 40000, 1);
    parts.push_back(&table);
    sigma = concat(parts);

    const double h = scene.table.height;
    Eigen::Isometry3d X_table = Eigen::Isometry3d::Identity();
    X_table.translation() = Eigen::Vector3d(0, 0, h - 0.5 * scene.table.thickness);
    world.add_box(X_table, {scene.table.size.x(), scene.table.size.y(), scene.table.thickness},
                  "table");
    for (std::size_t i = 0; i < truth.size(); ++i) world.add_surfels(truth[i].cloud, int(i));
    const RobotModel robot = load_builtin_robot("ur5");
    Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
    X_WB.translation() = Eigen::Vector3d(0, -0.5 * scene.table.size.y() - 0.15, h);
    world.set_robot(robot, X_WB);
    for (const auto& q : solve_ik(robot, top_down_tool_pose({0, 0, h + 0.45}), X_WB))
      if (!world.in_collision(q)) {
        start = q;
        break;
      }
  }
};

TEST(GraspMotion, TheCupIsGraspedByItsHandleAndTheExecutorSaysSo) {
  Tabletop t;
  ASSERT_GE(t.cup, 0);
  ASSERT_FALSE(t.start.empty());
  const SurfelCloud& cup = t.truth[t.cup].cloud;
  GraspOptions go;
  go.max_grasps = 30;
  const std::vector<GraspCandidate> grasps =
      generate_grasps(cup, cup.label_set.find("handle"), t.sigma, nullptr, go);
  ASSERT_FALSE(grasps.empty());

  const GraspMotion motion = plan_grasp_motion(t.world, t.start, grasps, t.cup);
  ASSERT_TRUE(motion.found()) << (motion.attempts.empty() ? "no attempt"
                                                          : motion.attempts.back().outcome);
  EXPECT_EQ(motion.attempts.back().outcome, "planned");
  ASSERT_GE(motion.waypoints.size(), 2u);
  EXPECT_EQ(motion.waypoints.front(), t.start);
  // Re-check: everything but the final approach is free with no exception; the approach is free
  // when the fingers may touch the cup.
  const std::vector<std::vector<double>> to_pre(motion.waypoints.begin(),
                                                motion.waypoints.end() - 1);
  EXPECT_FALSE(check_path(t.world, to_pre, 0.002).has_value());
  const std::vector<std::vector<double>> approach(motion.waypoints.end() - 2,
                                                  motion.waypoints.end());
  CollisionFilter touch;
  touch.fingers_may_touch_object = t.cup;
  EXPECT_FALSE(check_path(t.world, approach, 0.002, touch).has_value());
  // The tool ends at the chosen grasp.
  const Eigen::Isometry3d X_WT =
      tool_pose(t.world.robot(), motion.waypoints.back(), t.world.robot_base());
  EXPECT_LT((X_WT.translation() - grasps[motion.grasp].X_WG.translation()).norm(), 1e-5);

  // The hand moves opened as wide as the grasp approaches, and the timed trajectory is free as
  // an executor plays it.
  EXPECT_EQ(motion.trajectory.gripper_opening, grasps[motion.grasp].diagnostics.opening);
  EXPECT_FALSE(check_trajectory(t.world, motion.trajectory, 0.005, t.cup).has_value());

  SimulatedExecutor executor(t.world, t.truth);
  const ExecutionResult r = executor.execute(motion.trajectory, {"cup", "handle"}, t.cup);
  EXPECT_TRUE(r.success) << r.failure_cause << ": " << r.detail;
  EXPECT_EQ(r.grasped_object, t.cup);
  // The same motion for "the hammer by its handle" grasps the wrong object.
  EXPECT_EQ(executor.execute(motion.trajectory, {"hammer", "handle"}, t.cup).failure_cause,
            "wrong object");
}

TEST(GraspMotion, GraspsOutOfReachAreReportedNotThrown) {
  Tabletop t;
  GraspCandidate far;
  far.X_WG = top_down_tool_pose({3.0, 0.0, 0.2});
  const std::vector<GraspCandidate> grasps = {far, far};
  const GraspMotion motion = plan_grasp_motion(t.world, t.start, grasps, t.cup);
  EXPECT_FALSE(motion.found());
  ASSERT_EQ(motion.attempts.size(), 2u);
  EXPECT_EQ(motion.attempts[0].outcome, "no IK for the grasp");
  EXPECT_THROW(plan_grasp_motion(t.world, std::vector<double>{0.0}, grasps, t.cup), InvalidInput);
}

// Grasps rejected by IK cost microseconds and do not use up the planner budget: 25 unreachable
// grasps ahead of a reachable one, and a budget of one planner call.
TEST(GraspMotion, UnreachableGraspsDoNotCountAgainstThePlannerBudget) {
  Tabletop t;
  ASSERT_GE(t.cup, 0);
  const SurfelCloud& cup = t.truth[t.cup].cloud;
  const std::vector<GraspCandidate> cup_grasps =
      generate_grasps(cup, cup.label_set.find("handle"), t.sigma, nullptr);
  ASSERT_FALSE(cup_grasps.empty());
  const GraspMotion reference = plan_grasp_motion(t.world, t.start, cup_grasps, t.cup);
  ASSERT_TRUE(reference.found());

  GraspCandidate far;
  far.X_WG = top_down_tool_pose({3.0, 0.0, 0.2});
  std::vector<GraspCandidate> grasps(25, far);
  grasps.push_back(cup_grasps[std::size_t(reference.grasp)]);
  GraspMotionOptions o;
  o.max_planned_grasps = 1;
  const GraspMotion motion = plan_grasp_motion(t.world, t.start, grasps, t.cup, o);
  ASSERT_TRUE(motion.found());
  EXPECT_EQ(motion.grasp, 25);
  ASSERT_EQ(motion.attempts.size(), 26u);
  EXPECT_EQ(motion.attempts[24].outcome, "no IK for the grasp");
  EXPECT_EQ(motion.attempts[25].outcome, "planned");
}

}  // namespace
}  // namespace partgrasp
