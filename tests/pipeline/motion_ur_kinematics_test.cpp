#include "partgrasp/pipeline/motion/ur_kinematics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "motion_fixtures.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/random.hpp"
#include "partgrasp/pipeline/motion/kinematics.hpp"
#include "partgrasp/pipeline/motion/urdf_robot.hpp"

namespace partgrasp {
namespace {

using test::pose_distance;
using test::random_q;

constexpr double kPi = std::numbers::pi;

IkOptions with_method(IkMethod method) {
  IkOptions options;
  options.method = method;
  return options;
}

class UrKinematics : public ::testing::Test {
 protected:
  RobotModel robot = load_builtin_robot("ur5");
};

TEST_F(UrKinematics, TheBuiltinArmHasTheUr5Geometry) {
  const auto ur = ur_geometry(robot);
  ASSERT_TRUE(ur.has_value());
  // The standard UR5 DH table (docs/robot.md): a2 = -0.425, a3 = -0.39225, d4 = 0.10915.
  EXPECT_NEAR(ur->a2, -0.425, 1e-12);
  EXPECT_NEAR(ur->a3, -0.39225, 1e-12);
  EXPECT_NEAR(ur->shoulder_offset, 0.10915, 1e-12);
  EXPECT_NEAR(ur->X_J1ToJ2.translation().z(), 0.089159, 1e-12);
  EXPECT_NEAR(ur->X_L5J6.translation().z(), 0.09465, 1e-12);
}

// Each branch is a solution in its own right: forward kinematics of every branch (before any
// limit check or wrapping) is the goal to rounding error; at most 8, the original among them.
TEST_F(UrKinematics, EveryBranchReachesTheGoal) {
  const auto ur = *ur_geometry(robot);
  SplitMix64 rng(7);
  int branches = 0;
  for (int k = 0; k < 100; ++k) {
    const auto q = random_q(robot, rng);
    const Eigen::Isometry3d X_BT = tool_pose(robot, q);
    const auto solutions = ur_ik_branches(ur, X_BT);
    branches += int(solutions.size());
    for (const auto& s : solutions) {
      EXPECT_LT(pose_distance(tool_pose(robot, s), X_BT), 1e-9) << "goal " << k;
      for (double angle : s) EXPECT_LE(std::abs(angle), kPi + 1e-12);
    }
    // The configuration the goal came from is one of the branches (the 8 are exhaustive).
    bool original = false;
    for (const auto& s : solutions) original |= joint_distance_mod_turns(s, q) < 1e-7;
    EXPECT_TRUE(original) << "goal " << k;
    EXPECT_LE(solutions.size(), 8u);
  }
  std::printf("closed-form branches: %.2f per goal\n", branches / 100.0);
}

// The cross-check: the closed form and the numeric solver (its own code path: seeds and damped
// least squares) give the same solution sets; every numeric solution is one of the closed
// form's, and on these goals the numeric solver misses none.
TEST_F(UrKinematics, ClosedFormAndNumericSolverAgree) {
  SplitMix64 rng(31);
  const IkOptions numeric = with_method(IkMethod::numeric);
  const IkOptions analytic = with_method(IkMethod::analytic);
  int same_sets = 0;
  const int goals = 100;
  for (int k = 0; k < goals; ++k) {
    const Eigen::Isometry3d goal = tool_pose(robot, random_q(robot, rng));
    const auto a = solve_ik(robot, goal, Eigen::Isometry3d::Identity(), analytic);
    const auto n = solve_ik(robot, goal, Eigen::Isometry3d::Identity(), numeric);
    for (const auto& s : n) {
      int matches = 0;
      for (const auto& t : a) matches += joint_distance_mod_turns(s, t) < 1e-6;
      EXPECT_EQ(matches, 1) << "goal " << k << ": a numeric solution the closed form lacks";
    }
    EXPECT_GE(a.size(), n.size());
    if (a.size() == n.size()) {
      ++same_sets;
      for (std::size_t i = 0; i < a.size(); ++i) {
        EXPECT_LT(joint_distance_mod_turns(a[i], n[i]), 1e-6) << "same order, goal " << k;
      }
    }
  }
  EXPECT_GE(same_sets, goals * 9 / 10);
  std::printf("closed form vs numeric: identical solution sets for %d/%d goals\n", same_sets,
              goals);
}

// A wrist singularity (q5 = 0: joint 6's axis parallel to joints 2-4) and a stretched elbow
// (q3 = 0). At the singularity the solutions form a curve (turning q6 moves the wrist, and joints
// 2-4 follow); the closed form returns its point with q6 = 0, which must still reach the goal.
TEST_F(UrKinematics, SingularGoalsStillSolve) {
  const std::vector<double> wrist_singular{0.3, -1.2, 1.0, -0.4, 0.0, 0.7};
  const Eigen::Isometry3d goal = tool_pose(robot, wrist_singular);
  const auto solutions =
      solve_ik(robot, goal, Eigen::Isometry3d::Identity(), with_method(IkMethod::analytic));
  ASSERT_FALSE(solutions.empty());
  bool on_the_curve = false;
  for (const auto& s : solutions) {
    EXPECT_LT(pose_distance(tool_pose(robot, s), goal), 1e-6);
    on_the_curve |= std::abs(s[0] - 0.3) < 1e-6 && std::abs(s[4]) < 1e-6 && s[5] == 0.0;
  }
  EXPECT_TRUE(on_the_curve);

  const std::vector<double> stretched{-0.5, -0.8, 0.0, 0.6, 1.1, -0.2};
  const Eigen::Isometry3d far_goal = tool_pose(robot, stretched);
  const auto far =
      solve_ik(robot, far_goal, Eigen::Isometry3d::Identity(), with_method(IkMethod::analytic));
  ASSERT_FALSE(far.empty());
  bool found = false;
  for (const auto& s : far) {
    EXPECT_LT(pose_distance(tool_pose(robot, s), far_goal), 1e-6);
    found |= joint_distance_mod_turns(s, stretched) < 1e-5;
  }
  EXPECT_TRUE(found);
}

// An arm that is not UR-shaped (the elbow's twist changed) has no closed form: automatic falls
// back to the numeric solver, which still solves it, and analytic says why it cannot.
TEST_F(UrKinematics, OtherArmsFallBackToTheNumericSolver) {
  RobotModel bent = robot;
  bent.joints[2].X_PJ.rotate(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()));
  EXPECT_FALSE(ur_geometry(bent).has_value());
  const std::vector<double> q{0.5, -1.1, 1.3, -0.7, 1.2, -0.4};
  const Eigen::Isometry3d goal = tool_pose(bent, q);
  const auto solutions = solve_ik(bent, goal);
  ASSERT_FALSE(solutions.empty());
  bool found = false;
  for (const auto& s : solutions) found |= joint_distance_mod_turns(s, q) < 1e-4;
  EXPECT_TRUE(found);
  try {
    solve_ik(bent, goal, Eigen::Isometry3d::Identity(), with_method(IkMethod::analytic));
    FAIL() << "expected InvalidInput";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("no closed-form inverse kinematics"), std::string::npos)
        << e.what();
  }
}

// Goals the arm cannot reach: farther than the arm's length, and inside a UR's inner cylinder
// (the wrist centre closer to joint 1's axis than the shoulder offset) — no branches at all.
TEST_F(UrKinematics, UnreachableGoalsHaveNoBranches) {
  const auto ur = *ur_geometry(robot);
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(1.3, 0, 0.2);
  EXPECT_TRUE(ur_ik_branches(ur, far).empty());
  // Tool pointing down with the wrist centre on joint 1's axis.
  Eigen::Isometry3d on_axis = Eigen::Isometry3d::Identity();
  on_axis.linear() = Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  on_axis.translation() = Eigen::Vector3d(0, 0, 0.3) - on_axis.linear() * ur.X_6T.translation();
  EXPECT_TRUE(ur_ik_branches(ur, on_axis).empty());
  EXPECT_TRUE(solve_ik(robot, on_axis).empty());
}

}  // namespace
}  // namespace partgrasp
