#include "partgrasp/pipeline/motion/urdf_robot.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <string>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/pipeline/motion/kinematics.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

constexpr double kPi = std::numbers::pi;

// A two-joint arm; `joint2`, `link2_collision` and `extra` let each test break one element.
std::string small_urdf(
    const std::string& joint2_type = "revolute",
    const std::string& joint2_limit = R"(<limit lower="-1" upper="2" velocity="1.5" effort="10"/>)",
    const std::string& link2_geometry = R"(<box size="0.1 0.2 0.3"/>)",
    const std::string& extra = "") {
  return R"(<?xml version="1.0"?>
<robot name="small">
  <link name="base"><collision><geometry><cylinder radius="0.1" length="0.2"/></geometry></collision></link>
  <link name="l1"><collision><origin xyz="0 0 0.5"/><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="l2"><collision><origin xyz="0.2 0 0" rpy="0 0 0.5"/><geometry>)" +
         link2_geometry + R"(</geometry></collision></link>
  <link name="bracket"><collision><origin xyz="0 0 0.1"/><geometry><box size="0.02 0.02 0.02"/></geometry></collision></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 2"/><limit lower="-3" upper="3" velocity="2" effort="10"/></joint>
  <joint name="j2" type=")" +
         joint2_type + R"("><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 1" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>)" +
         joint2_limit + R"(</joint>
  <joint name="bracket_joint" type="fixed"><parent link="l2"/><child link="bracket"/>
    <origin xyz="0.5 0 0" rpy="0 0 1.5707963267948966"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="bracket"/><child link="tip"/>
    <origin xyz="0 0.1 0"/></joint>)" +
         extra + R"(
</robot>)";
}

UrdfLoadOptions tip_options() {
  UrdfLoadOptions o;
  o.tool_link = "tip";
  return o;
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(UrdfRobot, SmallArmChainFixedLinksMerged) {
  const RobotModel robot = parse_robot_urdf(small_urdf(), "small.urdf", tip_options());
  EXPECT_EQ(robot.name, "small");
  ASSERT_EQ(robot.dof(), 2);
  ASSERT_EQ(robot.links.size(), 3u);
  EXPECT_EQ(robot.links[0].name, "base");
  EXPECT_EQ(robot.links[2].name, "l2");
  EXPECT_EQ(robot.joints[0].name, "j1");
  EXPECT_LT((robot.joints[0].axis - Eigen::Vector3d::UnitZ()).norm(), 1e-15);  // normalised
  EXPECT_EQ(robot.joints[1].lower, -1);
  EXPECT_EQ(robot.joints[1].upper, 2);
  EXPECT_EQ(robot.joints[1].max_velocity, 1.5);
  EXPECT_EQ(robot.joints[1].max_acceleration, 8.0);
  // l2 holds its own box and the bracket's, the latter at Tx(0.5) Rz(π/2) Tz(0.1).
  ASSERT_EQ(robot.links[2].shapes.size(), 2u);
  const CollisionShape& bracket = robot.links[2].shapes[1];
  EXPECT_EQ(bracket.kind, CollisionShape::Kind::box);
  EXPECT_LT((bracket.X_LS.translation() - Eigen::Vector3d(0.5, 0, 0.1)).norm(), 1e-12);
  // The tool: Tx(0.5) Rz(π/2) Ty(0.1) = translation (0.5 - 0.1, 0, 0), rotated π/2 about z.
  EXPECT_LT((robot.X_LT.translation() - Eigen::Vector3d(0.4, 0, 0)).norm(), 1e-12);
  EXPECT_LT((robot.X_LT.linear().col(0) - Eigen::Vector3d(0, 1, 0)).norm(), 1e-12);
  const CollisionShape& cylinder = robot.links[0].shapes[0];
  EXPECT_EQ(cylinder.kind, CollisionShape::Kind::cylinder);
  EXPECT_EQ(cylinder.size, Eigen::Vector3d(0.1, 0.1, 0.2));
  // FK of the tool by hand: Tz(0.1) Rz(q1) Tz(1) Rx(π/2) Rz(q2) X_LT.
  const std::vector<double> q{0.3, -0.6};
  const Eigen::Isometry3d expected =
      Eigen::Translation3d(0, 0, 0.1) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
      Eigen::Translation3d(0, 0, 1) * Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitX()) *
      Eigen::AngleAxisd(-0.6, Eigen::Vector3d::UnitZ()) * robot.X_LT;
  EXPECT_LT((tool_pose(robot, q).matrix() - expected.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  // Adjacent pairs are always allowed.
  EXPECT_TRUE(collision_allowed(robot, 0, 1));
  EXPECT_TRUE(collision_allowed(robot, 1, 2));
}

TEST(UrdfRobot, ContinuousJointsGetFullTurnLimits) {
  const RobotModel robot = parse_robot_urdf(
      small_urdf("continuous", R"(<limit velocity="3" effort="1"/>)"), "c.urdf", tip_options());
  EXPECT_EQ(robot.joints[1].lower, -2 * kPi);
  EXPECT_EQ(robot.joints[1].upper, 2 * kPi);
  EXPECT_EQ(robot.joints[1].max_velocity, 3);
  const std::string msg = test::error_of<InvalidInput>(
      [] { parse_robot_urdf(small_urdf("continuous", ""), "c.urdf", tip_options()); });
  EXPECT_TRUE(contains(msg, "c.urdf: joint 'j2': no <limit>")) << msg;
}

TEST(UrdfRobot, MalformedXmlIsAParseErrorNamingTheFile) {
  try {
    parse_robot_urdf("<robot name='x'><link name='a'>", "broken.urdf", tip_options());
    FAIL() << "expected ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), "broken.urdf");
    EXPECT_TRUE(contains(e.what(), "broken.urdf")) << e.what();
    EXPECT_TRUE(contains(e.what(), "not a valid URDF")) << e.what();
  }
  EXPECT_TRUE(contains(test::error_of<ParseError>([] { parse_robot_urdf("", "empty.urdf"); }),
                       "empty.urdf"));
  // Where TinyXML knows the place, the line and column.
  try {
    parse_robot_urdf("<robot name='x'>\n\n<link name='a' name='b'/>\n</robot>\n", "twice.urdf",
                     tip_options());
    FAIL() << "expected ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_TRUE(contains(e.what(), "twice.urdf line 3: column 16: not a valid URDF")) << e.what();
  }
}

TEST(UrdfRobot, ElementErrorsNameTheElement) {
  const UrdfLoadOptions o = tip_options();
  std::string msg = test::error_of<InvalidInput>(
      [&] { parse_robot_urdf(small_urdf("revolute", ""), "a.urdf", o); });
  EXPECT_TRUE(contains(msg, "a.urdf: joint 'j2': revolute joint without <limit>")) << msg;

  msg = test::error_of<InvalidInput>([&] {
    parse_robot_urdf(
        small_urdf("revolute", R"(<limit lower="1" upper="-1" velocity="1" effort="1"/>)"),
        "b.urdf", o);
  });
  EXPECT_TRUE(contains(msg, "b.urdf: joint 'j2'") && contains(msg, "expected finite lower < upper"))
      << msg;

  msg = test::error_of<InvalidInput>([&] {
    parse_robot_urdf(
        small_urdf("revolute", R"(<limit lower="-1" upper="1" velocity="0" effort="1"/>)"),
        "v.urdf", o);
  });
  EXPECT_TRUE(contains(msg, "v.urdf: joint 'j2'") && contains(msg, "velocity")) << msg;

  msg = test::error_of<InvalidInput>([&] {
    parse_robot_urdf(
        small_urdf("revolute", R"(<limit lower="-1" upper="2" velocity="1" effort="1"/>)",
                   R"(<mesh filename="package://arm/l2.stl"/>)"),
        "m.urdf", o);
  });
  EXPECT_TRUE(
      contains(msg, "m.urdf: link 'l2': mesh collision geometry is not supported; use primitives"))
      << msg;

  msg = test::error_of<InvalidInput>([&] {
    parse_robot_urdf(
        small_urdf("prismatic", R"(<limit lower="0" upper="0.5" velocity="1" effort="1"/>)"),
        "p.urdf", o);
  });
  EXPECT_TRUE(contains(msg, "p.urdf: joint 'j2' is prismatic on the chain")) << msg;

  UrdfLoadOptions unknown = o;
  unknown.tool_link = "gripper_tcp";
  msg = test::error_of<InvalidInput>([&] { parse_robot_urdf(small_urdf(), "t.urdf", unknown); });
  EXPECT_TRUE(contains(msg, "t.urdf: tool link 'gripper_tcp' is not a link") &&
              contains(msg, "base, bracket, l1, l2, tip"))
      << msg;

  UrdfLoadOptions frozen = o;
  frozen.frozen_joint_positions["nope"] = 0.1;
  msg = test::error_of<InvalidInput>([&] { parse_robot_urdf(small_urdf(), "f.urdf", frozen); });
  EXPECT_TRUE(contains(msg, "f.urdf: frozen joint 'nope'")) << msg;

  // A tool link whose chain has no revolute joint (the root itself).
  UrdfLoadOptions root_tool = o;
  root_tool.tool_link = "base";
  msg = test::error_of<InvalidInput>([&] { parse_robot_urdf(small_urdf(), "r.urdf", root_tool); });
  EXPECT_TRUE(contains(msg, "r.urdf: no revolute joint")) << msg;
}

TEST(UrdfRobot, AJointLoopIsRefusedNotWalkedForever) {
  // Found by fuzzing: urdfdom accepts a joint whose parent is its own child.
  const std::filesystem::path loop =
      test::test_data_dir() / "fuzz-regressions" / "urdf" / "joint-loop.urdf";
  UrdfLoadOptions o;
  o.tool_link = "tool";
  const std::string msg = test::error_of<InvalidInput>([&] { load_robot_urdf(loop, o); });
  EXPECT_TRUE(contains(msg, "joint-loop.urdf: link 'tool' is its own ancestor")) << msg;
}

TEST(UrdfRobot, TextThatIsNotUtf8IsAParseErrorAtItsLine) {
  // Found by fuzzing: a UTF-8 lead byte at the very end walks TinyXML (under urdfdom) past the
  // end of the text. Checked before urdfdom sees it.
  const std::filesystem::path lead =
      test::test_data_dir() / "fuzz-regressions" / "urdf" / "utf8-lead-byte-at-end.urdf";
  std::string msg = test::error_of<ParseError>([&] { load_robot_urdf(lead, tip_options()); });
  EXPECT_TRUE(contains(msg,
                       "utf8-lead-byte-at-end.urdf line 3: byte 0xd4 does not start a "
                       "complete UTF-8 character"))
      << msg;
  const std::string good =
      small_urdf("revolute", R"(<limit lower="-1" upper="2" velocity="1" effort="1"/>)",
                 R"(<box size="0.1 0.2 0.3"/>)", "");
  msg = test::error_of<ParseError>(
      [&] { parse_robot_urdf(good + std::string(1, '\0'), "nul.urdf", tip_options()); });
  EXPECT_TRUE(contains(msg, "nul.urdf line")) << msg;
  EXPECT_TRUE(contains(msg, "a NUL byte")) << msg;
  // Valid multi-byte text (a name in UTF-8) still loads.
  std::string accented = good;
  accented.insert(accented.find("<robot") + 6, " note=\"caf\xc3\xa9\"");
  EXPECT_NO_THROW(parse_robot_urdf(accented, "ok.urdf", tip_options()));
}

TEST(UrdfRobot, JointsOffTheChainAreFrozen) {
  // A prismatic finger on l1, off the chain to "tip": frozen at 0 clamped into [0.01, 0.05], or
  // at the value given.
  const std::string finger = R"(
  <link name="finger"><collision><geometry><sphere radius="0.01"/></geometry></collision></link>
  <joint name="finger_joint" type="prismatic"><parent link="l1"/><child link="finger"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 1 0"/><limit lower="0.01" upper="0.05" velocity="1" effort="1"/></joint>)";
  const std::string text =
      small_urdf("revolute", R"(<limit lower="-1" upper="2" velocity="1" effort="1"/>)",
                 R"(<box size="0.1 0.2 0.3"/>)", finger);
  const RobotModel a = parse_robot_urdf(text, "g.urdf", tip_options());
  ASSERT_EQ(a.links[1].shapes.size(), 2u);
  EXPECT_LT((a.links[1].shapes[1].X_LS.translation() - Eigen::Vector3d(0.3, 0.01, 0)).norm(),
            1e-12);
  UrdfLoadOptions o = tip_options();
  o.frozen_joint_positions["finger_joint"] = 0.04;
  const RobotModel b = parse_robot_urdf(text, "g.urdf", o);
  EXPECT_LT((b.links[1].shapes[1].X_LS.translation() - Eigen::Vector3d(0.3, 0.04, 0)).norm(),
            1e-12);
}

TEST(UrdfRobot, LoadFromFileAndMissingFile) {
  test::TempDir dir("partgrasp-urdf");
  test::write_text(dir / "ur5.urdf", builtin_robot_urdf("ur5"));
  UrdfLoadOptions o;
  o.tool_link = "tool";
  const RobotModel from_file = load_robot_urdf(dir / "ur5.urdf", o);
  const RobotModel builtin = load_builtin_robot("ur5");
  ASSERT_EQ(from_file.dof(), builtin.dof());
  const std::vector<double> q{0.1, -0.5, 1.0, 0.2, -0.3, 0.4};
  EXPECT_EQ(tool_pose(from_file, q).matrix(), tool_pose(builtin, q).matrix());
  const std::string msg =
      test::error_of<ParseError>([&] { load_robot_urdf(dir / "absent.urdf", o); });
  EXPECT_TRUE(contains(msg, "absent.urdf") && contains(msg, "cannot open")) << msg;
}

TEST(UrdfRobot, BuiltinUr5) {
  EXPECT_EQ(builtin_robot_names(), std::vector<std::string>{"ur5"});
  const std::string msg = test::error_of<InvalidInput>([] { builtin_robot_urdf("kuka"); });
  EXPECT_TRUE(contains(msg, "'kuka'") && contains(msg, "ur5")) << msg;

  const RobotModel robot = load_builtin_robot("ur5");
  EXPECT_EQ(robot.name, "ur5");
  ASSERT_EQ(robot.dof(), 6);
  const char* names[] = {"shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                         "wrist_1_joint",      "wrist_2_joint",       "wrist_3_joint"};
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(robot.joints[i].name, names[i]);
    const double limit = i == 2 ? kPi : 2 * kPi;
    EXPECT_NEAR(robot.joints[i].lower, -limit, 1e-15);
    EXPECT_NEAR(robot.joints[i].upper, limit, 1e-15);
    EXPECT_NEAR(robot.joints[i].max_velocity, i < 3 ? 3.15 : 3.2, 1e-15);
    EXPECT_EQ(robot.joints[i].max_acceleration, 8.0);
  }
  EXPECT_EQ(robot.gripper_opening, 0.085);
  // The tool: flange (d6 = 0.0823) + 0.07 along its z, axes those of the flange.
  EXPECT_LT((robot.X_LT.translation() - Eigen::Vector3d(0, 0, 0.1523)).norm(), 1e-12);
  EXPECT_LT((robot.X_LT.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  // The last link: wrist 3 housing, palm, two fingers 8.5 cm apart (inner faces) along the tool's
  // x, 1 × 2 × 6 cm, their pads centred on the tool frame's z = 0.
  const RobotLink& hand = robot.links[6];
  ASSERT_EQ(hand.shapes.size(), 4u);
  const CollisionShape& left = hand.shapes[2];
  const CollisionShape& right = hand.shapes[3];
  EXPECT_EQ(left.size, Eigen::Vector3d(0.01, 0.02, 0.06));
  EXPECT_EQ(right.size, Eigen::Vector3d(0.01, 0.02, 0.06));
  const Eigen::Vector3d p_TL = robot.X_LT.inverse() * left.X_LS.translation();
  const Eigen::Vector3d p_TR = robot.X_LT.inverse() * right.X_LS.translation();
  EXPECT_NEAR((p_TR.x() - 0.005) - (p_TL.x() + 0.005), 0.085, 1e-12);
  EXPECT_NEAR(p_TL.z(), 0.0, 1e-12);
  EXPECT_NEAR(p_TR.z(), 0.0, 1e-12);
  EXPECT_NEAR(p_TL.y(), 0.0, 1e-12);
  // Allowed pairs: the adjacent links (and nothing far apart, e.g. base vs hand).
  for (int i = 0; i < 6; ++i) EXPECT_TRUE(collision_allowed(robot, i, i + 1));
  EXPECT_FALSE(collision_allowed(robot, 0, 6));
  EXPECT_FALSE(collision_allowed(robot, 2, 6));
  EXPECT_TRUE(std::is_sorted(robot.allowed_collisions.begin(), robot.allowed_collisions.end()));
  EXPECT_NO_THROW(validate_robot_model(robot));
  EXPECT_NEAR(max_reach(robot), 0.089159 + 0.425 + 0.39225 + 0.10915 + 0.09465 + 0.1523, 1e-12);
}

TEST(UrdfRobot, ExtraAllowedPairsByLinkName) {
  UrdfLoadOptions o;
  o.tool_link = "tool";
  o.allowed_collisions.push_back({"finger_left", "upper_arm_link"});  // finger merged into wrist 3
  const RobotModel robot = parse_robot_urdf(builtin_robot_urdf("ur5"), "builtin:ur5", o);
  EXPECT_TRUE(collision_allowed(robot, 2, 6));
  o.allowed_collisions = {{"nope", "base_link"}};
  const std::string msg =
      test::error_of<InvalidInput>([&] { parse_robot_urdf(builtin_robot_urdf("ur5"), "x", o); });
  EXPECT_TRUE(contains(msg, "'nope'")) << msg;
}

TEST(ShapeOverlap, BoxesSpheresCylinders) {
  CollisionShape box;
  box.kind = CollisionShape::Kind::box;
  box.size = Eigen::Vector3d(1, 1, 1);
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  auto at = [](double x, double y, double z, double yaw = 0) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = Eigen::Vector3d(x, y, z);
    X.rotate(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
    return X;
  };
  EXPECT_FALSE(shapes_may_overlap(box, I, box, at(1.01, 0, 0)));
  EXPECT_TRUE(shapes_may_overlap(box, I, box, at(0.99, 0, 0)));
  EXPECT_TRUE(shapes_may_overlap(box, I, box, at(1.01, 0, 0), 0.01));  // margins close the gap
  // Turned 45°: its corner reaches 0.5 √2 ≈ 0.707 towards the other box.
  EXPECT_TRUE(shapes_may_overlap(box, I, box, at(1.2, 0, 0, kPi / 4)));
  EXPECT_FALSE(shapes_may_overlap(box, I, box, at(1.21, 0, 0, kPi / 4)));
  // Diagonal neighbours: separated only along an edge-edge cross axis or a face axis.
  EXPECT_FALSE(shapes_may_overlap(box, I, box, at(1.05, 1.05, 0)));
  CollisionShape sphere;
  sphere.kind = CollisionShape::Kind::sphere;
  sphere.size = Eigen::Vector3d::Constant(0.3);
  // Sphere by a box corner: the closest point is the corner (0.5, 0.5, 0.5).
  const double corner = 0.5 + 0.3 / std::sqrt(3.0);
  EXPECT_TRUE(shapes_may_overlap(box, I, sphere, at(corner - 0.01, corner - 0.01, corner - 0.01)));
  EXPECT_FALSE(shapes_may_overlap(box, I, sphere, at(corner + 0.01, corner + 0.01, corner + 0.01)));
  EXPECT_TRUE(shapes_may_overlap(sphere, I, sphere, at(0.59, 0, 0)));
  EXPECT_FALSE(shapes_may_overlap(sphere, I, sphere, at(0.61, 0, 0)));
  CollisionShape cylinder;
  cylinder.kind = CollisionShape::Kind::cylinder;
  cylinder.size = Eigen::Vector3d(0.5, 0.5, 1.0);  // bounded by a 1 × 1 × 1 box: conservative
  EXPECT_TRUE(shapes_may_overlap(cylinder, I, box, at(0.99, 0, 0)));
  EXPECT_FALSE(shapes_may_overlap(cylinder, I, box, at(1.01, 0, 0)));
}

}  // namespace
}  // namespace partgrasp
