// plan_motion / plan_joint_path on planar arms around walls: paths rechecked densely with the
// world's own collision test, failure reasons, determinism for a fixed seed.
#include "partgrasp/pipeline/motion/motion_planner.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "motion_fixtures.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/pipeline/motion/kinematics.hpp"

namespace partgrasp {
namespace {

using test::planar_arm;
using test::translation;

// A two-link arm (0.3 m + 0.3 m) and a wall block at x ∈ [0.45, 0.55], |y| <= 0.05: the
// stretched arm cannot swing from below the wall to above it; it has to fold its elbow.
struct WallScene {
  CollisionWorld world;
  std::vector<double> start{-0.6, 0.0}, goal{0.6, 0.0};
  WallScene() {
    world.add_box(translation(0.5, 0, 0), Eigen::Vector3d(0.1, 0.1, 0.1), "wall");
    world.set_robot(planar_arm(2, 0.3, 0.02));
  }
};

void expect_valid_path(const CollisionWorld& world, const JointPath& path,
                       std::span<const double> start, std::span<const double> goal) {
  ASSERT_GE(path.waypoints.size(), 2u);
  EXPECT_EQ(path.waypoints.front(), std::vector<double>(start.begin(), start.end()));
  for (std::size_t j = 0; j < goal.size(); ++j)
    EXPECT_NEAR(path.waypoints.back()[j], goal[j], 1e-12);
  for (const std::vector<double>& w : path.waypoints)
    for (std::size_t j = 0; j < w.size(); ++j) {
      EXPECT_GE(w[j], world.robot().joints[j].lower);
      EXPECT_LE(w[j], world.robot().joints[j].upper);
    }
  // Every configuration 1 mrad apart along the straight segments, with the world's own test.
  std::size_t checked = 0;
  for (std::size_t w = 0; w + 1 < path.waypoints.size(); ++w) {
    const std::vector<double>& a = path.waypoints[w];
    const std::vector<double>& b = path.waypoints[w + 1];
    double largest = 0;
    for (std::size_t j = 0; j < a.size(); ++j) largest = std::max(largest, std::abs(b[j] - a[j]));
    const int steps = std::max(1, int(std::ceil(largest / 0.001)));
    std::vector<double> q(a.size());
    for (int k = 0; k <= steps; ++k) {
      for (std::size_t j = 0; j < a.size(); ++j) q[j] = a[j] + (b[j] - a[j]) * double(k) / steps;
      ASSERT_FALSE(world.in_collision(q)) << "segment " << w << " step " << k;
      ++checked;
    }
  }
  EXPECT_GT(checked, 100u);
}

TEST(MotionPlanner, FindsACollisionFreePathAroundAWall) {
  const WallScene s;
  // The direct joint-space line is blocked (it passes the stretched arm through the wall).
  EXPECT_TRUE(
      check_path(s.world, std::vector<std::vector<double>>{s.start, s.goal}, 0.005).has_value());
  for (const std::string planner : {"rrtconnect", "rrt"}) {
    PlannerOptions o;
    o.planner = planner;
    const PlanResult r = plan_motion(s.world, s.start, std::vector<std::vector<double>>{s.goal}, o);
    ASSERT_TRUE(r.solved()) << planner << ": " << r.reason;
    EXPECT_EQ(r.reason, "");
    EXPECT_EQ(r.goal_index, 0);
    EXPECT_GT(r.collision_checks, 0u);
    expect_valid_path(s.world, r.path, s.start, s.goal);
  }
  // Unsimplified paths are rechecked the same way.
  PlannerOptions raw;
  raw.simplify = false;
  expect_valid_path(s.world, plan_joint_path(s.world, s.start, s.goal, raw), s.start, s.goal);
}

TEST(MotionPlanner, ThreeLinkArmPastTwoBlocks) {
  // Two blocks in front of the arm with a 14 cm gap between them; the arm swings from beside one
  // to beside the other.
  CollisionWorld world;
  world.add_box(translation(0.45, 0.2, 0), Eigen::Vector3d(0.1, 0.26, 0.1), "left");
  world.add_box(translation(0.45, -0.2, 0), Eigen::Vector3d(0.1, 0.26, 0.1), "right");
  world.set_robot(planar_arm(3, 0.2, 0.02));
  const std::vector<double> start{1.5, -0.6, -0.6}, goal{-1.5, 0.6, 0.6};
  ASSERT_FALSE(world.in_collision(start));
  ASSERT_FALSE(world.in_collision(goal));
  const PlanResult r = plan_motion(world, start, std::vector<std::vector<double>>{goal});
  ASSERT_TRUE(r.solved()) << r.reason;
  expect_valid_path(world, r.path, start, goal);
}

TEST(MotionPlanner, SameSeedSamePath) {
  const WallScene s;
  PlannerOptions o;
  o.seed = 42;
  const JointPath a = plan_joint_path(s.world, s.start, s.goal, o);
  const JointPath b = plan_joint_path(s.world, s.start, s.goal, o);
  EXPECT_EQ(a.waypoints, b.waypoints);  // bit for bit
  o.simplify = false;
  const JointPath c = plan_joint_path(s.world, s.start, s.goal, o);
  const JointPath d = plan_joint_path(s.world, s.start, s.goal, o);
  EXPECT_EQ(c.waypoints, d.waypoints);
  // ... and the seed matters: other seeds give other raw paths.
  int different = 0;
  for (std::uint32_t seed = 1; seed <= 4; ++seed) {
    o.seed = seed;
    different += plan_joint_path(s.world, s.start, s.goal, o).waypoints != c.waypoints;
  }
  EXPECT_GE(different, 3);
}

TEST(MotionPlanner, StartOrGoalInCollisionIsNamed) {
  const WallScene s;
  const std::vector<double> in_wall{0.0, 0.0};  // stretched through the wall
  PlanResult r = plan_motion(s.world, in_wall, std::vector<std::vector<double>>{s.goal});
  EXPECT_EQ(r.status, PlanStatus::start_in_collision);
  EXPECT_EQ(r.reason, "start in collision: link link2 vs box 'wall'");
  EXPECT_TRUE(r.path.waypoints.empty());

  r = plan_motion(s.world, s.start, std::vector<std::vector<double>>{in_wall});
  EXPECT_EQ(r.status, PlanStatus::goal_in_collision);
  EXPECT_EQ(r.reason, "goal in collision: goal 0: link link2 vs box 'wall'");

  try {
    plan_joint_path(s.world, in_wall, s.goal);
    FAIL() << "expected NoSolution";
  } catch (const NoSolution& e) {
    EXPECT_STREQ(e.what(), "plan_joint_path: start in collision: link link2 vs box 'wall'");
  }

  const std::vector<double> outside{0.0, 4.0};
  r = plan_motion(s.world, outside, std::vector<std::vector<double>>{s.goal});
  EXPECT_EQ(r.status, PlanStatus::start_outside_limits);
  EXPECT_NE(r.reason.find("joint 1 (joint2) = 4 rad"), std::string::npos) << r.reason;
  r = plan_motion(s.world, s.start, std::vector<std::vector<double>>{outside});
  EXPECT_EQ(r.status, PlanStatus::goal_outside_limits);
}

TEST(MotionPlanner, SkipsGoalsInCollisionAndReportsWhichGoalItReached) {
  const WallScene s;
  const std::vector<std::vector<double>> goals{{0.0, 0.0}, {0.0, 5.0}, s.goal};
  const PlanResult r = plan_motion(s.world, s.start, goals);
  ASSERT_TRUE(r.solved()) << r.reason;
  EXPECT_EQ(r.goal_index, 2);
  expect_valid_path(s.world, r.path, s.start, s.goal);
}

TEST(MotionPlanner, NoPathWithinTheTimeLimit) {
  // One link, a wall at angle 0 from the joint out past the tip: from -0.5 to 0.5 the link would
  // have to pass through it or through ±π, the edge of the (non-wrapping) joint range.
  CollisionWorld world;
  world.add_box(translation(0.25, 0, 0), Eigen::Vector3d(0.3, 0.01, 0.1), "wall");
  world.set_robot(planar_arm(1, 0.3, 0.02));
  PlannerOptions o;
  o.time_limit = 0.1;
  const PlanResult r =
      plan_motion(world, std::vector<double>{-0.5}, std::vector<std::vector<double>>{{0.5}}, o);
  EXPECT_EQ(r.status, PlanStatus::no_path);
  EXPECT_EQ(r.reason.rfind("no path within 0.1 s", 0), 0u) << r.reason;
  EXPECT_THROW(plan_joint_path(world, std::vector<double>{-0.5}, std::vector<double>{0.5}, o),
               NoSolution);
}

TEST(MotionPlanner, RejectsBadOptionsAndInput) {
  const WallScene s;
  const std::vector<std::vector<double>> goals{s.goal};
  PlannerOptions o;
  o.planner = "prm";
  EXPECT_THROW(plan_motion(s.world, s.start, goals, o), InvalidInput);
  o = {};
  o.seed = 0;
  EXPECT_THROW(plan_motion(s.world, s.start, goals, o), InvalidInput);
  o = {};
  o.max_joint_step = 0;
  EXPECT_THROW(plan_motion(s.world, s.start, goals, o), InvalidInput);
  EXPECT_THROW(plan_motion(s.world, s.start, std::vector<std::vector<double>>{}), InvalidInput);
  EXPECT_THROW(plan_motion(s.world, std::vector<double>{0.0}, goals), InvalidInput);
  EXPECT_THROW(plan_motion(s.world, s.start, std::vector<std::vector<double>>{{0.1, NAN}}),
               InvalidInput);
  const CollisionWorld no_robot;
  EXPECT_THROW(plan_motion(no_robot, s.start, goals), InvalidInput);
}

}  // namespace
}  // namespace partgrasp
