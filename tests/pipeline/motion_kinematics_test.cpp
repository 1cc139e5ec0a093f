#include "partgrasp/pipeline/motion/kinematics.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "motion_fixtures.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/random.hpp"
#include "partgrasp/pipeline/motion/urdf_robot.hpp"

namespace partgrasp {
namespace {

using test::pose_distance;
using test::random_q;

constexpr double kPi = std::numbers::pi;

// The standard UR5 DH table (d, a, alpha), written here independently of the URDF.
constexpr std::array<std::array<double, 3>, 6> kUr5Dh{{{0.089159, 0, kPi / 2},
                                                       {0, -0.425, 0},
                                                       {0, -0.39225, 0},
                                                       {0.10915, 0, kPi / 2},
                                                       {0.09465, 0, -kPi / 2},
                                                       {0.0823, 0, 0}}};
constexpr double kToolOffset = 0.07;  // flange to grasp centre along the approach (docs/robot.md)

Eigen::Isometry3d dh(double theta, double d, double a, double alpha) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.rotate(Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()));
  X.translate(Eigen::Vector3d(a, 0, d));
  X.rotate(Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitX()));
  return X;
}

// DH frames 0..6 (T_00 = identity) at q.
std::vector<Eigen::Isometry3d> dh_frames(std::span<const double> q) {
  std::vector<Eigen::Isometry3d> T{Eigen::Isometry3d::Identity()};
  for (int i = 0; i < 6; ++i) {
    T.push_back(T.back() * dh(q[i], kUr5Dh[i][0], kUr5Dh[i][1], kUr5Dh[i][2]));
  }
  return T;
}

Eigen::Isometry3d translation_z(double z) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation().z() = z;
  return X;
}

Eigen::Isometry3d some_base() {
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  X_WB.translation() = Eigen::Vector3d(0.3, -0.2, 0.75);
  X_WB.rotate(Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.1, 0.2, 1).normalized()));
  return X_WB;
}

class Ur5Kinematics : public ::testing::Test {
 protected:
  RobotModel robot = load_builtin_robot("ur5");
};

TEST_F(Ur5Kinematics, ForwardKinematicsMatchesTheDhTable) {
  SplitMix64 rng(7);
  std::vector<std::vector<double>> configs{{0, 0, 0, 0, 0, 0},
                                           {kPi / 2, -kPi / 2, kPi / 2, -kPi / 2, -kPi / 2, 0},
                                           {0.1, -1.2, 2.0, 0.3, -0.4, 3.0},
                                           {-6.0, 5.5, -3.0, 6.2, -6.2, 1.0}};
  for (int k = 0; k < 50; ++k) configs.push_back(random_q(robot, rng));
  for (const auto& q : configs) {
    const auto T = dh_frames(q);
    const auto X_BL = link_poses(robot, q);
    ASSERT_EQ(X_BL.size(), 7u);
    EXPECT_LT(pose_distance(X_BL[0], Eigen::Isometry3d::Identity()), 1e-12);
    // Link i's frame is DH frame i-1 turned by q_i about its z (builtin_robot.cpp).
    for (int i = 1; i <= 6; ++i) {
      const Eigen::Isometry3d expected =
          T[i - 1] * Eigen::AngleAxisd(q[i - 1], Eigen::Vector3d::UnitZ());
      EXPECT_LT(pose_distance(X_BL[i], expected), 1e-9) << "link " << i;
    }
    EXPECT_LT(pose_distance(tool_pose(robot, q), T[6] * translation_z(kToolOffset)), 1e-9);
  }
}

TEST_F(Ur5Kinematics, ZeroConfigurationIsTheKnownUr5Pose) {
  // UR5 at q = 0: arm stretched along -x, flange at (a2 + a3, -(d4 + d6), d1 - d5), its z along
  // -y, so the grasp centre is 7 cm further along -y.
  const std::vector<double> q(6, 0.0);
  const Eigen::Isometry3d X_BT = tool_pose(robot, q);
  EXPECT_NEAR(X_BT.translation().x(), -0.425 - 0.39225, 1e-12);
  EXPECT_NEAR(X_BT.translation().y(), -(0.10915 + 0.0823 + 0.07), 1e-12);
  EXPECT_NEAR(X_BT.translation().z(), 0.089159 - 0.09465, 1e-12);
  EXPECT_LT((X_BT.linear().col(2) - Eigen::Vector3d(0, -1, 0)).norm(), 1e-12);
}

TEST_F(Ur5Kinematics, BasePoseIsAppliedOnTheLeft) {
  const std::vector<double> q{0.3, -1.0, 1.2, -0.5, 0.7, 0.2};
  const Eigen::Isometry3d X_WB = some_base();
  EXPECT_LT(pose_distance(tool_pose(robot, q, X_WB), X_WB * tool_pose(robot, q)), 1e-12);
  const auto X_WL = link_poses(robot, q, X_WB);
  const auto X_BL = link_poses(robot, q);
  for (std::size_t i = 0; i < X_WL.size(); ++i)
    EXPECT_LT(pose_distance(X_WL[i], X_WB * X_BL[i]), 1e-12);
}

TEST_F(Ur5Kinematics, JacobianMatchesFiniteDifferences) {
  SplitMix64 rng(11);
  const Eigen::Isometry3d X_WB = some_base();
  for (int k = 0; k < 20; ++k) {
    const std::vector<double> q = random_q(robot, rng);
    const auto J = tool_jacobian(robot, q, X_WB);
    ASSERT_EQ(J.rows(), 6);
    ASSERT_EQ(J.cols(), 6);
    const double h = 1e-6;
    for (int i = 0; i < 6; ++i) {
      std::vector<double> qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      const Eigen::Isometry3d Xp = tool_pose(robot, qp, X_WB), Xm = tool_pose(robot, qm, X_WB);
      const Eigen::Vector3d v = (Xp.translation() - Xm.translation()) / (2 * h);
      const Eigen::AngleAxisd dR(Eigen::Matrix3d(Xp.linear() * Xm.linear().transpose()));
      const Eigen::Vector3d w = dR.angle() * dR.axis() / (2 * h);
      EXPECT_LT((J.block<3, 1>(0, i) - v).norm(), 1e-6) << "column " << i;
      EXPECT_LT((J.block<3, 1>(3, i) - w).norm(), 1e-6) << "column " << i;
    }
  }
}

TEST_F(Ur5Kinematics, WrongInputsThrow) {
  const std::vector<double> five(5, 0.0);
  EXPECT_THROW(link_poses(robot, five), InvalidInput);
  EXPECT_THROW(tool_pose(robot, five), InvalidInput);
  std::vector<double> nan_q(6, 0.0);
  nan_q[3] = std::nan("");
  EXPECT_THROW(tool_jacobian(robot, nan_q), InvalidInput);
  IkOptions bad;
  bad.min_seeds = 0;
  EXPECT_THROW(solve_ik(robot, tool_pose(robot, std::vector<double>(6, 0.1)), {}, bad),
               InvalidInput);
}

TEST_F(Ur5Kinematics, WrapIntoLimits) {
  const std::vector<double> q{7.0, -7.0, 3.5, 0.1, -2 * kPi, 12.0};
  const auto w = wrap_into_limits(robot, q);
  EXPECT_NEAR(w[0], 7.0 - 2 * kPi, 1e-12);
  EXPECT_NEAR(w[1], -7.0 + 2 * kPi, 1e-12);
  EXPECT_NEAR(w[2], 3.5 - 2 * kPi, 1e-12);  // the elbow's limits are ±π
  EXPECT_NEAR(w[3], 0.1, 1e-15);
  EXPECT_NEAR(w[4], 0.0, 1e-12);
  EXPECT_NEAR(w[5], 12.0 - 4 * kPi, 1e-12);
  EXPECT_NEAR(joint_distance_mod_turns(q, w), 0.0, 1e-12);
}

// Every solution reaches the goal, lies in the limits, and the configuration the goal came from
// is among them (up to whole turns) for at least 95 % of the goals. A UR5 has at most 8
// solutions modulo 2π, so more would mean the deduplication failed.
// Both methods: the closed form (the default for this arm) and the numeric solver.
class Ur5RoundTrips : public ::testing::TestWithParam<IkMethod> {
 protected:
  RobotModel robot = load_builtin_robot("ur5");
};

TEST_P(Ur5RoundTrips, OnRandomConfigurations) {
  SplitMix64 rng(2024);
  const Eigen::Isometry3d X_WB = some_base();
  IkOptions options;
  options.method = GetParam();
  int recovered = 0, total_solutions = 0;
  const int trials = 200;
  for (int k = 0; k < trials; ++k) {
    const std::vector<double> q = random_q(robot, rng);
    const Eigen::Isometry3d goal = tool_pose(robot, q, X_WB);
    const auto solutions = solve_ik(robot, goal, X_WB, options);
    ASSERT_FALSE(solutions.empty()) << "trial " << k;
    EXPECT_LE(solutions.size(), 8u) << "trial " << k;
    bool found = false;
    for (const auto& s : solutions) {
      ASSERT_EQ(s.size(), 6u);
      for (int i = 0; i < 6; ++i) {
        EXPECT_GE(s[i], robot.joints[i].lower);
        EXPECT_LE(s[i], robot.joints[i].upper);
        EXPECT_LE(std::abs(s[i]), kPi + 1e-9) << "not the wrap closest to 0";
      }
      const auto e = pose_error(tool_pose(robot, s, X_WB), goal);
      EXPECT_LE(e.head<3>().norm(), options.position_tolerance);
      EXPECT_LE(e.tail<3>().norm(), options.orientation_tolerance);
      if (joint_distance_mod_turns(s, q) < 1e-4) found = true;
    }
    for (std::size_t a = 0; a < solutions.size(); ++a) {
      for (std::size_t b = a + 1; b < solutions.size(); ++b) {
        EXPECT_GE(joint_distance_mod_turns(solutions[a], solutions[b]), options.duplicate_distance);
      }
    }
    for (std::size_t a = 1; a < solutions.size(); ++a) {
      EXPECT_LE(solutions[a - 1][0], solutions[a][0] + 1e-6);  // sorted by q1 first
    }
    recovered += found;
    total_solutions += int(solutions.size());
  }
  // The closed form has no seeds to miss a branch with.
  EXPECT_GE(recovered, GetParam() == IkMethod::numeric ? trials * 95 / 100 : trials);
  std::printf("IK round trips (%s): original recovered in %d/%d, %.2f solutions per goal\n",
              GetParam() == IkMethod::numeric ? "numeric" : "closed form", recovered, trials,
              double(total_solutions) / trials);
}

INSTANTIATE_TEST_SUITE_P(Methods, Ur5RoundTrips,
                         ::testing::Values(IkMethod::automatic, IkMethod::numeric),
                         [](const auto& info) {
                           return info.param == IkMethod::numeric ? "Numeric" : "ClosedForm";
                         });

// The numeric solver's default seeding finds every solution that a brute-force run with 1500
// random seeds finds.
TEST_F(Ur5Kinematics, DefaultSeedsFindWhatManySeedsFind) {
  SplitMix64 rng(99);
  IkOptions numeric;
  numeric.method = IkMethod::numeric;
  IkOptions brute = numeric;
  brute.min_seeds = brute.max_seeds = 1500;
  brute.seed = 12345;
  for (int k = 0; k < 6; ++k) {
    const Eigen::Isometry3d goal = tool_pose(robot, random_q(robot, rng));
    const auto fast = solve_ik(robot, goal, Eigen::Isometry3d::Identity(), numeric);
    const auto slow = solve_ik(robot, goal, Eigen::Isometry3d::Identity(), brute);
    ASSERT_EQ(fast.size(), slow.size()) << "goal " << k;
    for (std::size_t i = 0; i < fast.size(); ++i) {
      EXPECT_LT(joint_distance_mod_turns(fast[i], slow[i]), 1e-6) << "same order, goal " << k;
    }
    for (const auto& f : fast) {
      int matches = 0;
      for (const auto& s : slow) matches += joint_distance_mod_turns(f, s) < 1e-6;
      EXPECT_EQ(matches, 1) << "goal " << k;
    }
  }
}

TEST_F(Ur5Kinematics, AllTurnEquivalentsExpandEachSolution) {
  const std::vector<double> q{0.5, -1.1, 1.3, -0.7, 1.2, -0.4};
  const Eigen::Isometry3d goal = tool_pose(robot, q);
  const auto canonical = solve_ik(robot, goal);
  IkOptions all;
  all.all_turn_equivalents = true;
  const auto expanded = solve_ik(robot, goal, Eigen::Isometry3d::Identity(), all);
  // Joints 1, 2, 4, 5, 6 have two values in ±2π for an angle not 0, the elbow one: 2^5 each.
  EXPECT_EQ(expanded.size(), canonical.size() * 32);
  for (const auto& s : expanded) {
    EXPECT_LT(pose_distance(tool_pose(robot, s), goal), 1e-5);
  }
  for (const auto& c : canonical) {
    EXPECT_TRUE(std::find(expanded.begin(), expanded.end(), c) != expanded.end());
  }
}

TEST_F(Ur5Kinematics, UnreachableGoalsGiveNothing) {
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(2.0, 0.5, 0.3);
  EXPECT_TRUE(solve_ik(robot, far).empty());
  try {
    solve_ik_or_throw(robot, far);
    FAIL() << "expected NoSolution";
  } catch (const NoSolution& e) {
    EXPECT_NE(std::string(e.what()).find("out of reach (distance 2.083 m > max reach 1.263 m"),
              std::string::npos)
        << e.what();
  }
  // Inside the crude reach bound (1.26 m) but beyond the arm's true reach (the grasp centre gets
  // at most about 1.09 m from B's origin, by sampling 300k configurations): the seeds all fail.
  Eigen::Isometry3d beyond = Eigen::Isometry3d::Identity();
  beyond.translation() = Eigen::Vector3d(1.15, 0, 0.1);
  IkOptions quick;
  quick.max_seeds = quick.min_seeds;
  EXPECT_TRUE(solve_ik(robot, beyond, Eigen::Isometry3d::Identity(), quick).empty());
  try {
    solve_ik_or_throw(robot, beyond, Eigen::Isometry3d::Identity(), quick);
    FAIL() << "expected NoSolution";
  } catch (const NoSolution& e) {
    EXPECT_NE(std::string(e.what()).find("no joint solution within the limits"), std::string::npos)
        << e.what();
  }
}

TEST_F(Ur5Kinematics, TighterLimitsDropSolutions) {
  // The same goal with the shoulder lift limited to [-π, 0]: only solutions with q2 <= 0 survive
  // and each still reaches the goal.
  const std::vector<double> q{0.5, -1.1, 1.3, -0.7, 1.2, -0.4};
  const Eigen::Isometry3d goal = tool_pose(robot, q);
  const auto all = solve_ik(robot, goal);
  RobotModel limited = robot;
  limited.joints[1].lower = -kPi;
  limited.joints[1].upper = 0;
  const auto some = solve_ik(limited, goal);
  int expected = 0;
  for (const auto& s : all) expected += s[1] <= 0;
  EXPECT_EQ(int(some.size()), expected);
  EXPECT_LT(some.size(), all.size());
  for (const auto& s : some) {
    EXPECT_LE(s[1], 0.0);
    EXPECT_LT(pose_distance(tool_pose(limited, s), goal), 1e-5);
  }
}

TEST_F(Ur5Kinematics, IkIsDeterministic) {
  SplitMix64 rng(5);
  for (int k = 0; k < 5; ++k) {
    const Eigen::Isometry3d goal = tool_pose(robot, random_q(robot, rng));
    const auto a = solve_ik(robot, goal);
    const auto b = solve_ik(robot, goal);
    EXPECT_EQ(a, b);  // bit for bit
  }
}

}  // namespace
}  // namespace partgrasp
