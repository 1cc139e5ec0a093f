#include "partgrasp/pipeline/motion/robot_model.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/pipeline/motion/kinematics.hpp"

namespace partgrasp {

namespace {

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

bool finite_pose(const Eigen::Isometry3d& X) {
  return X.matrix().allFinite();
}

// A shape as an oriented box in frame F (a sphere keeps its radius separately).
struct Obb {
  Eigen::Vector3d centre;
  Eigen::Matrix3d axes;  // columns: the box axes in F
  Eigen::Vector3d half;
};

Obb to_obb(const CollisionShape& s, const Eigen::Isometry3d& X_FS, double margin) {
  Obb b;
  b.centre = X_FS.translation();
  b.axes = X_FS.linear();
  b.half = half_extents(s).array() + margin;
  return b;
}

// Separating axis test (Gottschalk et al., OBBTree 1996): 3 + 3 face normals, 9 edge crosses.
bool obbs_overlap(const Obb& a, const Obb& b) {
  const Eigen::Vector3d d = b.centre - a.centre;
  auto separated_along = [&](const Eigen::Vector3d& axis) {
    const double n = axis.norm();
    if (n < 1e-9) return false;  // parallel edges: the face axes already cover this direction
    const Eigen::Vector3d u = axis / n;
    const double ra = (a.axes.transpose() * u).cwiseAbs().dot(a.half);
    const double rb = (b.axes.transpose() * u).cwiseAbs().dot(b.half);
    return std::abs(d.dot(u)) > ra + rb;
  };
  for (int i = 0; i < 3; ++i) {
    if (separated_along(a.axes.col(i)) || separated_along(b.axes.col(i))) return false;
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (separated_along(a.axes.col(i).cross(b.axes.col(j)))) return false;
    }
  }
  return true;
}

double point_box_distance(const Eigen::Vector3d& p_F, const Obb& box) {
  const Eigen::Vector3d p_box = box.axes.transpose() * (p_F - box.centre);
  const Eigen::Vector3d outside = (p_box.cwiseAbs() - box.half).cwiseMax(0.0);
  return outside.norm();
}

}  // namespace

Eigen::Vector3d half_extents(const CollisionShape& shape) {
  switch (shape.kind) {
    case CollisionShape::Kind::box:
      return 0.5 * shape.size;
    case CollisionShape::Kind::cylinder:
      return {shape.size.x(), shape.size.x(), 0.5 * shape.size.z()};
    case CollisionShape::Kind::sphere:
      return Eigen::Vector3d::Constant(shape.size.x());
  }
  return Eigen::Vector3d::Zero();
}

int find_link(const RobotModel& robot, std::string_view name) {
  for (int i = 0; i < int(robot.links.size()); ++i) {
    if (robot.links[i].name == name) return i;
  }
  return -1;
}

bool collision_allowed(const RobotModel& robot, int i, int j) {
  if (i == j) return true;
  const std::array<int, 2> key{std::min(i, j), std::max(i, j)};
  return std::find(robot.allowed_collisions.begin(), robot.allowed_collisions.end(), key) !=
         robot.allowed_collisions.end();
}

void validate_robot_model(const RobotModel& robot) {
  const std::string who = "robot '" + robot.name + "'";
  if (robot.joints.empty()) throw InvalidInput(who + ": no joints, expected at least one");
  if (robot.links.size() != robot.joints.size() + 1) {
    throw InvalidInput(who + ": " + std::to_string(robot.links.size()) + " links for " +
                       std::to_string(robot.joints.size()) + " joints, expected joints + 1");
  }
  for (const RobotJoint& j : robot.joints) {
    const std::string where = who + ": joint '" + j.name + "'";
    if (!finite_pose(j.X_PJ)) throw InvalidInput(where + ": origin is not finite");
    if (!j.axis.allFinite() || std::abs(j.axis.norm() - 1) > 1e-9) {
      throw InvalidInput(where + ": axis is not a unit vector");
    }
    if (!std::isfinite(j.lower) || !std::isfinite(j.upper) || !(j.lower < j.upper)) {
      throw InvalidInput(where + ": limits [" + fmt(j.lower) + ", " + fmt(j.upper) +
                         "], expected finite lower < upper");
    }
    if (!(j.max_velocity > 0) || !std::isfinite(j.max_velocity)) {
      throw InvalidInput(where + ": velocity " + fmt(j.max_velocity) + ", expected > 0");
    }
    if (!(j.max_acceleration > 0) || !std::isfinite(j.max_acceleration)) {
      throw InvalidInput(where + ": acceleration " + fmt(j.max_acceleration) + ", expected > 0");
    }
  }
  for (const RobotLink& l : robot.links) {
    for (const CollisionShape& s : l.shapes) {
      if (!finite_pose(s.X_LS) || !s.size.allFinite() || !(s.size.minCoeff() > 0)) {
        throw InvalidInput(who + ": link '" + l.name +
                           "': collision shape with non-finite pose or size <= 0");
      }
      const double axis = s.closing_axis_L.norm();
      if (!std::isfinite(axis) || (axis != 0 && std::abs(axis - 1) > 1e-9)) {
        throw InvalidInput(who + ": link '" + l.name +
                           "': collision shape closing axis is neither zero nor a unit vector");
      }
    }
  }
  if (!finite_pose(robot.X_LT)) throw InvalidInput(who + ": tool frame X_LT is not finite");
  const int n = int(robot.links.size());
  for (const auto& [a, b] : robot.allowed_collisions) {
    if (a < 0 || b < 0 || a >= n || b >= n || a >= b) {
      throw InvalidInput(who + ": allowed collision pair (" + std::to_string(a) + ", " +
                         std::to_string(b) + "), expected 0 <= i < j < " + std::to_string(n));
    }
  }
}

Eigen::Vector3d reach_centre(const RobotModel& robot) {
  if (robot.joints.empty()) return Eigen::Vector3d::Zero();
  return robot.joints.front().X_PJ.translation();
}

double max_reach(const RobotModel& robot) {
  // Link i + 1's frame is joint i's frame, whose origin lies on joint i's axis, so the distance
  // from joint i's origin to joint i + 1's origin is |joints[i + 1].X_PJ.translation()| for
  // every q; the triangle inequality along the chain bounds the tool's distance from joint 1.
  double reach = 0;
  for (std::size_t i = 1; i < robot.joints.size(); ++i)
    reach += robot.joints[i].X_PJ.translation().norm();
  return reach + robot.X_LT.translation().norm();
}

bool shapes_may_overlap(const CollisionShape& a, const Eigen::Isometry3d& X_FA,
                        const CollisionShape& b, const Eigen::Isometry3d& X_FB, double margin) {
  using Kind = CollisionShape::Kind;
  if (a.kind == Kind::sphere && b.kind == Kind::sphere) {
    return (X_FA.translation() - X_FB.translation()).norm() <= a.size.x() + b.size.x() + 2 * margin;
  }
  if (a.kind == Kind::sphere || b.kind == Kind::sphere) {
    const bool a_is_sphere = a.kind == Kind::sphere;
    const CollisionShape& sphere = a_is_sphere ? a : b;
    const Eigen::Isometry3d& X_FS = a_is_sphere ? X_FA : X_FB;
    const Obb box = a_is_sphere ? to_obb(b, X_FB, margin) : to_obb(a, X_FA, margin);
    return point_box_distance(X_FS.translation(), box) <= sphere.size.x() + margin;
  }
  return obbs_overlap(to_obb(a, X_FA, margin), to_obb(b, X_FB, margin));
}

std::vector<std::array<int, 2>> overlapping_link_pairs(const RobotModel& robot,
                                                       std::span<const double> q, double margin) {
  const std::vector<Eigen::Isometry3d> X_WL = link_poses(robot, q);
  std::vector<std::array<int, 2>> pairs;
  const int n = int(robot.links.size());
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      bool overlap = false;
      for (const CollisionShape& sa : robot.links[i].shapes) {
        for (const CollisionShape& sb : robot.links[j].shapes) {
          if (shapes_may_overlap(sa, X_WL[i] * sa.X_LS, sb, X_WL[j] * sb.X_LS, margin)) {
            overlap = true;
            break;
          }
        }
        if (overlap) break;
      }
      if (overlap) pairs.push_back({i, j});
    }
  }
  return pairs;
}

void set_default_allowed_collisions(RobotModel& robot, std::span<const std::array<int, 2>> extra) {
  std::vector<std::array<int, 2>> pairs;
  for (int i = 0; i + 1 < int(robot.links.size()); ++i) pairs.push_back({i, i + 1});
  std::vector<double> q0(robot.joints.size());
  for (std::size_t i = 0; i < q0.size(); ++i) {
    q0[i] = std::clamp(0.0, robot.joints[i].lower, robot.joints[i].upper);
  }
  for (const auto& p : overlapping_link_pairs(robot, q0)) pairs.push_back(p);
  for (const auto& [a, b] : extra) {
    if (a != b) pairs.push_back({std::min(a, b), std::max(a, b)});
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  robot.allowed_collisions = std::move(pairs);
}

}  // namespace partgrasp
