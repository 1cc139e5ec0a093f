#include "partgrasp/pipeline/motion/ur_kinematics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace partgrasp {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kStructureTolerance = 1e-9;

struct DhStep {
  double d, a, alpha;
};

// joints[i].X_PJ as a DH step Tz(d) Tx(a) Rx(α), or nullopt when it is not one.
std::optional<DhStep> as_dh_step(const Eigen::Isometry3d& X) {
  const Eigen::Matrix3d& R = X.linear();
  const Eigen::Vector3d& t = X.translation();
  if (std::abs(R(0, 0) - 1) > kStructureTolerance || std::abs(R(0, 1)) > kStructureTolerance ||
      std::abs(R(0, 2)) > kStructureTolerance || std::abs(R(1, 0)) > kStructureTolerance ||
      std::abs(R(2, 0)) > kStructureTolerance || std::abs(t.y()) > kStructureTolerance) {
    return std::nullopt;
  }
  return DhStep{t.z(), t.x(), std::atan2(R(2, 1), R(1, 1))};
}

bool near(double value, double expected) {
  return std::abs(value - expected) <= 1e-9;
}

double wrap_pi(double angle) {
  return std::remainder(angle, 2 * kPi);
}

Eigen::Isometry3d rot_z(double angle) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return X;
}

}  // namespace

std::optional<UrGeometry> ur_geometry(const RobotModel& robot) {
  if (robot.dof() != 6) return std::nullopt;
  for (const RobotJoint& joint : robot.joints) {
    if ((joint.axis - Eigen::Vector3d::UnitZ()).norm() > kStructureTolerance) return std::nullopt;
  }
  // joints[i].X_PJ is DH row i (1-based): the step from joint i's rotated frame to joint i + 1.
  std::optional<DhStep> row[6];
  for (int i = 1; i < 6; ++i) {
    row[i] = as_dh_step(robot.joints[i].X_PJ);
    if (!row[i]) return std::nullopt;
  }
  const bool ur_pattern = near(row[1]->alpha, kPi / 2) && near(row[1]->a, 0) &&
                          near(row[2]->alpha, 0) && near(row[3]->alpha, 0) &&
                          near(row[4]->alpha, kPi / 2) && near(row[4]->a, 0) &&
                          near(row[5]->alpha, -kPi / 2) && near(row[5]->a, 0) &&
                          std::abs(row[2]->a) > 1e-6 && std::abs(row[3]->a) > 1e-6;
  if (!ur_pattern) return std::nullopt;
  UrGeometry ur;
  ur.a2 = row[2]->a;
  ur.a3 = row[3]->a;
  ur.shoulder_offset = row[2]->d + row[3]->d + row[4]->d;
  ur.X_J1ToJ2 = robot.joints[1].X_PJ;
  ur.X_L5J6 = robot.joints[5].X_PJ;
  ur.X_B0 = robot.joints[0].X_PJ;
  ur.X_6T = robot.X_LT;
  return ur;
}

std::vector<std::array<double, 6>> ur_ik_branches(const UrGeometry& ur,
                                                  const Eigen::Isometry3d& X_BT) {
  std::vector<std::array<double, 6>> branches;
  // T_06: the last link in DH frame 0. Its origin is also frame 5's (joint 6 adds no offset of its
  // own in this model; the flange and tool offsets are in X_6T).
  const Eigen::Isometry3d T_06 = ur.X_B0.inverse() * X_BT * ur.X_6T.inverse();
  const Eigen::Vector3d p_05 = T_06.translation();
  const Eigen::Vector3d x_6 = T_06.linear().col(0), y_6 = T_06.linear().col(1),
                        z_6 = T_06.linear().col(2);

  // q1: the wrist centre p_05 lies in the plane that is shoulder_offset along joint 2's axis
  // z_1 = (sin q1, -cos q1, 0) from joint 1's axis: r sin(q1 - ψ) = shoulder_offset.
  const double r = std::hypot(p_05.x(), p_05.y());
  if (r < std::abs(ur.shoulder_offset) || r < 1e-12) return branches;
  const double psi = std::atan2(p_05.y(), p_05.x());
  const double phi = std::asin(std::clamp(ur.shoulder_offset / r, -1.0, 1.0));
  for (const double q1 : {wrap_pi(psi + phi), wrap_pi(psi + kPi - phi)}) {
    const Eigen::Vector3d z_1(std::sin(q1), -std::cos(q1), 0);
    // q5: joint 6's axis seen from joint 2's axis, z_1 · z_6 = cos q5 (docs/robot.md).
    const double c5 = std::clamp(z_1.dot(z_6), -1.0, 1.0);
    for (const double q5 : {std::acos(c5), -std::acos(c5)}) {
      const double s5 = std::sin(q5);
      // q6: z_1 in frame 6 is (s5 cos q6, -s5 sin q6, cos q5); free at a wrist singularity.
      double q6 = 0;
      if (std::abs(s5) > 1e-10) q6 = std::atan2(-y_6.dot(z_1) / s5, x_6.dot(z_1) / s5);
      // The planar 3R arm of joints 2-4 in frame 1: strip joint 1, 5 and 6 off T_06.
      const Eigen::Isometry3d T_01 = rot_z(q1) * ur.X_J1ToJ2;
      const Eigen::Isometry3d T_46 = rot_z(q5) * ur.X_L5J6 * rot_z(q6);
      const Eigen::Isometry3d T_14 = T_01.inverse() * T_06 * T_46.inverse();
      const double x = T_14.translation().x(), y = T_14.translation().y();
      const double c3 = (x * x + y * y - ur.a2 * ur.a2 - ur.a3 * ur.a3) / (2 * ur.a2 * ur.a3);
      if (std::abs(c3) > 1 + 1e-9) continue;  // the forearm cannot reach the wrist
      for (const double q3 :
           {std::acos(std::clamp(c3, -1.0, 1.0)), -std::acos(std::clamp(c3, -1.0, 1.0))}) {
        const double q2 =
            std::atan2(y, x) - std::atan2(ur.a3 * std::sin(q3), ur.a2 + ur.a3 * std::cos(q3));
        // R_14 = Rz(q2 + q3 + q4) Rx(π/2): its x column is (cos q234, sin q234, 0).
        const double q234 = std::atan2(T_14.linear()(1, 0), T_14.linear()(0, 0));
        branches.push_back({q1, wrap_pi(q2), q3, wrap_pi(q234 - q2 - q3), q5, q6});
      }
    }
  }
  return branches;
}

}  // namespace partgrasp
