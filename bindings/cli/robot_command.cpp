#include "robot_command.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "partgrasp/engine/atomic_file.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/pipeline/motion/kinematics.hpp"
#include "partgrasp/pipeline/motion/ur_kinematics.hpp"
#include "partgrasp/pipeline/motion/urdf_robot.hpp"

namespace partgrasp::cli {

struct RobotCommand::State {
  CLI::App* app = nullptr;
  std::string robot = "ur5";
  std::string export_path;
  std::vector<double> fk, ik;
  std::string ik_method = "auto";
};

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

void print_pose(const Eigen::Isometry3d& X) {
  const Eigen::Vector3d p = X.translation();
  // Roll-pitch-yaw about fixed x, y, z (R = Rz Ry Rx), as in scene files.
  const Eigen::Matrix3d& R = X.linear();
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2)), yaw = std::atan2(R(1, 0), R(0, 0));
  std::printf("tool xyz %.6f %.6f %.6f m, rpy %.4f %.4f %.4f deg\n", p.x(), p.y(), p.z(),
              roll / kDeg, pitch / kDeg, yaw / kDeg);
}

int run_robot(const RobotCommand::State& s) {
  if (!s.export_path.empty()) {
    const std::string text = builtin_robot_urdf(s.robot);
    write_atomically(s.export_path, [&](std::ostream& out) { out << text; });
    std::printf("wrote %s\n", s.export_path.c_str());
  }
  const RobotModel robot = load_robot(s.robot);
  std::printf("%s: %d joints, %zu links, reach %.3f m\n", robot.name.c_str(), robot.dof(),
              robot.links.size(), max_reach(robot));
  for (const RobotJoint& j : robot.joints)
    std::printf("  %-22s [%8.2f, %8.2f] deg, %.2f rad/s, %.2f rad/s2\n", j.name.c_str(),
                j.lower / kDeg, j.upper / kDeg, j.max_velocity, j.max_acceleration);
  if (!s.fk.empty()) {
    if (int(s.fk.size()) != robot.dof())
      throw InvalidInput("--fk: " + std::to_string(s.fk.size()) + " joint values, the robot has " +
                         std::to_string(robot.dof()));
    std::vector<double> q;
    for (double d : s.fk) q.push_back(d * kDeg);
    print_pose(tool_pose(robot, q));
  }
  if (!s.ik.empty()) {
    if (s.ik.size() != 6)
      throw InvalidInput("--ik: expected x,y,z (m),roll,pitch,yaw (deg), got " +
                         std::to_string(s.ik.size()) + " values");
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = Eigen::Vector3d(s.ik[0], s.ik[1], s.ik[2]);
    X.linear() = (Eigen::AngleAxisd(s.ik[5] * kDeg, Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(s.ik[4] * kDeg, Eigen::Vector3d::UnitY()) *
                  Eigen::AngleAxisd(s.ik[3] * kDeg, Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
    IkOptions options;
    options.method = s.ik_method == "numeric"    ? IkMethod::numeric
                     : s.ik_method == "analytic" ? IkMethod::analytic
                                                 : IkMethod::automatic;
    const auto solutions = solve_ik_or_throw(robot, X, Eigen::Isometry3d::Identity(), options);
    const bool closed_form = options.method != IkMethod::numeric && ur_geometry(robot).has_value();
    std::printf("%zu IK solutions (deg, %s):\n", solutions.size(),
                closed_form ? "closed form" : "numeric");
    for (const auto& q : solutions) {
      for (double v : q) std::printf(" %9.3f", v / kDeg);
      std::printf("\n");
    }
  }
  return 0;
}

}  // namespace

RobotCommand::RobotCommand() : state_(std::make_unique<State>()) {}
RobotCommand::~RobotCommand() = default;

void RobotCommand::add_to(CLI::App& app) {
  State& s = *state_;
  s.app = app.add_subcommand(
      "robot", "Describe a robot (built-in or URDF), export the built-in URDF, run FK and IK");
  s.app->add_option("robot", s.robot, "A built-in robot (ur5) or a URDF file")
      ->capture_default_str();
  s.app->add_option("--export", s.export_path, "Write the built-in robot's URDF to this file");
  s.app->add_option("--fk", s.fk, "Joint values in degrees: print the tool pose")->delimiter(',');
  s.app->add_option("--ik", s.ik, "Tool pose x,y,z (m),roll,pitch,yaw (deg): print every solution")
      ->delimiter(',');
  s.app
      ->add_option("--ik-method", s.ik_method,
                   "auto (closed form for a UR-type arm, else numeric), analytic or numeric")
      ->check(CLI::IsMember({"auto", "analytic", "numeric"}))
      ->capture_default_str();
}

int RobotCommand::run() {
  if (!state_->app->parsed()) return -1;
  return run_robot(*state_);
}

}  // namespace partgrasp::cli
