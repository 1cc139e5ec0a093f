// CollisionWorld over FCL (paper.md §III step 6). See collision_world.hpp.
#include "partgrasp/pipeline/motion/collision_world.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numbers>
#include <sstream>
#include <utility>

#include <fcl/fcl.h>
#include <octomap/OcTree.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/pipeline/motion/kinematics.hpp"

namespace partgrasp {

namespace {

using Geometry = fcl::CollisionGeometry<double>;

bool finite(const Eigen::Isometry3d& X) {
  return X.matrix().allFinite();
}

// The world AABB of a local box of half extents h posed at X_WS (exact for boxes, a bound for
// cylinders and spheres, whose local bounding box is what we pass).
Eigen::AlignedBox3d aabb_of_box(const Eigen::Isometry3d& X_WS, const Eigen::Vector3d& half_S) {
  const Eigen::Vector3d half_W = X_WS.linear().cwiseAbs() * half_S;
  return {X_WS.translation() - half_W, X_WS.translation() + half_W};
}

struct LinkShape {
  std::shared_ptr<Geometry> geometry;
  Eigen::Isometry3d X_LS = Eigen::Isometry3d::Identity();
  Eigen::Vector3d half_extent_S = Eigen::Vector3d::Zero();   // local bounding box
  Eigen::Vector3d closing_axis_L = Eigen::Vector3d::Zero();  // a finger's (CollisionShape)
};

struct Obstacle {
  CollisionContact::Kind kind = CollisionContact::Kind::box;
  int id = -1;  // box index or object id; -1 for octrees
  std::string name;
  std::shared_ptr<Geometry> geometry;
  Eigen::Isometry3d X_WG = Eigen::Isometry3d::Identity();
  Eigen::AlignedBox3d aabb_W;
};

// One robot shape at the queried configuration.
struct PosedShape {
  const LinkShape* shape = nullptr;
  Eigen::Isometry3d X_WS;
  Eigen::AlignedBox3d aabb_W;
};

bool touches(const Geometry& a, const Eigen::Isometry3d& X_WA, const Geometry& b,
             const Eigen::Isometry3d& X_WB) {
  const fcl::CollisionRequest<double> request;  // one contact, no contact points: yes/no only
  fcl::CollisionResult<double> result;
  fcl::collide(&a, X_WA, &b, X_WB, request, result);
  return result.isCollision();
}

}  // namespace

struct CollisionWorld::Impl {
  std::vector<Obstacle> boxes;
  std::vector<Obstacle> objects;
  std::vector<Obstacle> octrees;
  std::size_t octree_voxels = 0;
  std::size_t surfels = 0;

  std::optional<RobotModel> robot;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  std::vector<std::vector<LinkShape>> link_shapes;  // per link
  std::vector<std::uint8_t> allowed;                // links × links, 1 = never checked
  std::vector<std::uint8_t> finger;                 // per link

  mutable std::atomic<std::uint64_t> checks{0};

  bool pair_allowed(int i, int j) const {
    return allowed[std::size_t(i) * link_shapes.size() + j] != 0;
  }

  std::optional<CollisionContact> find_contact(std::span<const double> q,
                                               const CollisionFilter& filter,
                                               bool want_description) const;
};

CollisionWorld::CollisionWorld() : impl_(std::make_unique<Impl>()) {}
CollisionWorld::~CollisionWorld() = default;
CollisionWorld::CollisionWorld(CollisionWorld&&) noexcept = default;
CollisionWorld& CollisionWorld::operator=(CollisionWorld&&) noexcept = default;

std::size_t CollisionWorld::add_octree(const OccupancyMap& map, const WorldBox& box_W,
                                       bool treat_unknown_as_obstacle) {
  // voxel_centres validates the box.
  VoxelCentres occupied = map.voxel_centres(VoxelState::occupied, box_W);
  std::vector<Eigen::Vector3f> centres = std::move(occupied.centres_W);
  if (treat_unknown_as_obstacle) {
    const VoxelCentres unknown = map.voxel_centres(VoxelState::unknown, box_W);
    centres.insert(centres.end(), unknown.centres_W.begin(), unknown.centres_W.end());
  }
  if (centres.empty()) return 0;

  // A fresh tree holding only obstacles, all at the clamping maximum: then every 2×2×2 block of
  // obstacles has equal children and prune() merges it, so a large unknown block becomes a few
  // big cells. Nodes absent from the tree are free for FCL (no collision), which is what we want
  // for every voxel we did not add. Same resolution, so the keys are the map's own voxels.
  const double resolution = double(map.resolution());
  auto tree = std::make_shared<octomap::OcTree>(resolution);
  const float occupied_log = tree->getClampingThresMaxLog();
  Eigen::Vector3f lo = centres.front(), hi = centres.front();
  for (const Eigen::Vector3f& c : centres) {
    octomap::OcTreeKey key;
    if (!tree->coordToKeyChecked(octomap::point3d(c.x(), c.y(), c.z()), key)) continue;
    tree->setNodeValue(key, occupied_log, /*lazy_eval=*/true);
    lo = lo.cwiseMin(c);
    hi = hi.cwiseMax(c);
  }
  tree->updateInnerOccupancy();
  tree->prune();

  Obstacle o;
  o.kind = CollisionContact::Kind::octree;
  o.name = "octree";
  o.geometry = std::make_shared<fcl::OcTree<double>>(std::shared_ptr<const octomap::OcTree>(tree));
  const Eigen::Vector3d half = Eigen::Vector3d::Constant(0.5 * resolution);
  o.aabb_W = Eigen::AlignedBox3d(lo.cast<double>() - half, hi.cast<double>() + half);
  impl_->octrees.push_back(std::move(o));
  impl_->octree_voxels += centres.size();
  return centres.size();
}

void CollisionWorld::add_surfels(const SurfelCloud& cloud, int object_id) {
  if (object_id < 0)
    throw InvalidInput("CollisionWorld::add_surfels: object id " + std::to_string(object_id) +
                       ", expected >= 0");
  for (const Obstacle& o : impl_->objects)
    if (o.id == object_id)
      throw InvalidInput("CollisionWorld::add_surfels: object id " + std::to_string(object_id) +
                         " was already added");
  if (cloud.empty())
    throw InvalidInput("CollisionWorld::add_surfels: object " + std::to_string(object_id) +
                       ": empty cloud, expected at least one surfel");
  validate(cloud, "object " + std::to_string(object_id));

  // Each surfel: 6 vertices on its circle, a fan of 4 triangles.
  const std::size_t n = cloud.size();
  std::vector<fcl::Vector3<double>> vertices;
  std::vector<fcl::Triangle> triangles;
  vertices.reserve(6 * n);
  triangles.reserve(4 * n);
  Eigen::AlignedBox3d aabb;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = cloud.position(i).cast<double>();
    const Eigen::Vector3d normal = cloud.normal(i).cast<double>().normalized();
    // Any unit u ⟂ n: cross with the axis least aligned with n.
    Eigen::Index axis;
    normal.cwiseAbs().minCoeff(&axis);
    const Eigen::Vector3d u = normal.cross(Eigen::Vector3d::Unit(axis)).normalized();
    const Eigen::Vector3d v = normal.cross(u);
    const double r = double(cloud.radii[i]);
    const std::size_t base = vertices.size();
    for (int k = 0; k < 6; ++k) {
      const double angle = k * std::numbers::pi / 3.0;
      vertices.push_back(p + r * (std::cos(angle) * u + std::sin(angle) * v));
      aabb.extend(vertices.back());
    }
    for (int k = 1; k <= 4; ++k) triangles.emplace_back(base, base + k, base + k + 1);
  }
  auto mesh = std::make_shared<fcl::BVHModel<fcl::OBBRSS<double>>>();
  mesh->beginModel(int(triangles.size()), int(vertices.size()));
  mesh->addSubModel(vertices, triangles);
  mesh->endModel();
  mesh->computeLocalAABB();

  Obstacle o;
  o.kind = CollisionContact::Kind::object;
  o.id = object_id;
  o.name = "object " + std::to_string(object_id);
  o.geometry = std::move(mesh);
  o.aabb_W = aabb;
  impl_->objects.push_back(std::move(o));
  impl_->surfels += n;
}

int CollisionWorld::add_box(const Eigen::Isometry3d& X_WB, const Eigen::Vector3d& size,
                            std::string name) {
  if (!finite(X_WB))
    throw InvalidInput("CollisionWorld::add_box '" + name + "': pose is not finite");
  if (!size.allFinite() || (size.array() <= 0).any()) {
    std::ostringstream s;
    s << "CollisionWorld::add_box '" << name << "': size (" << size.transpose()
      << ") m, expected finite and > 0 on every axis";
    throw InvalidInput(s.str());
  }
  Obstacle o;
  o.kind = CollisionContact::Kind::box;
  o.id = int(impl_->boxes.size());
  o.name = std::move(name);
  o.geometry = std::make_shared<fcl::Box<double>>(size.x(), size.y(), size.z());
  o.X_WG = X_WB;
  o.aabb_W = aabb_of_box(X_WB, 0.5 * size);
  impl_->boxes.push_back(std::move(o));
  return impl_->boxes.back().id;
}

void CollisionWorld::set_robot(const RobotModel& robot, const Eigen::Isometry3d& X_WB,
                               const RobotCollisionOptions& options) {
  validate_robot_model(robot);  // link count, shape poses and sizes, allowed pairs
  const std::string what = "CollisionWorld::set_robot '" + robot.name + "': ";
  if (!finite(X_WB)) throw InvalidInput(what + "base pose X_WB is not finite");
  const int link_count = int(robot.links.size());

  std::vector<std::vector<LinkShape>> link_shapes(robot.links.size());
  for (int l = 0; l < link_count; ++l) {
    const RobotLink& link = robot.links[l];
    for (std::size_t s = 0; s < link.shapes.size(); ++s) {
      const CollisionShape& shape = link.shapes[s];
      LinkShape out;
      out.X_LS = shape.X_LS;
      out.closing_axis_L = shape.closing_axis_L;
      out.half_extent_S = half_extents(shape);
      switch (shape.kind) {
        case CollisionShape::Kind::box:
          out.geometry =
              std::make_shared<fcl::Box<double>>(shape.size.x(), shape.size.y(), shape.size.z());
          break;
        case CollisionShape::Kind::cylinder:
          out.geometry = std::make_shared<fcl::Cylinder<double>>(shape.size.x(), shape.size.z());
          break;
        case CollisionShape::Kind::sphere:
          out.geometry = std::make_shared<fcl::Sphere<double>>(shape.size.x());
          break;
      }
      link_shapes[l].push_back(std::move(out));
    }
  }

  std::vector<std::uint8_t> allowed(robot.links.size() * robot.links.size(), 0);
  for (std::size_t k = 0; k < robot.allowed_collisions.size(); ++k) {
    const auto [a, b] = robot.allowed_collisions[k];
    allowed[std::size_t(a) * link_count + b] = allowed[std::size_t(b) * link_count + a] = 1;
  }

  std::vector<std::uint8_t> finger(robot.links.size(), 0);
  if (options.finger_links.empty()) {
    finger.back() = 1;
  } else {
    for (const int l : options.finger_links) {
      if (l < 0 || l >= link_count)
        throw InvalidInput(what + "finger link " + std::to_string(l) + ", expected [0, " +
                           std::to_string(link_count) + ")");
      finger[l] = 1;
    }
  }

  impl_->robot = robot;
  impl_->X_WB = X_WB;
  impl_->link_shapes = std::move(link_shapes);
  impl_->allowed = std::move(allowed);
  impl_->finger = std::move(finger);
}

bool CollisionWorld::has_robot() const {
  return impl_->robot.has_value();
}

const RobotModel& CollisionWorld::robot() const {
  if (!impl_->robot) throw InvalidInput("CollisionWorld: no robot set (call set_robot first)");
  return *impl_->robot;
}

const Eigen::Isometry3d& CollisionWorld::robot_base() const {
  return impl_->X_WB;
}

std::optional<CollisionContact> CollisionWorld::Impl::find_contact(std::span<const double> q,
                                                                   const CollisionFilter& filter,
                                                                   bool want_description) const {
  if (!robot) throw InvalidInput("CollisionWorld: no robot set (call set_robot first)");
  checks.fetch_add(1, std::memory_order_relaxed);
  // link_poses validates q (size, finiteness).
  const std::vector<Eigen::Isometry3d> X_WL = link_poses(*robot, q, X_WB);

  if (!std::isfinite(filter.gripper_opening) || filter.gripper_opening < 0)
    throw InvalidInput("CollisionFilter.gripper_opening: " +
                       std::to_string(filter.gripper_opening) + ", expected a finite value >= 0");
  // How far each finger moves in from the model's open hand.
  const double finger_shift = filter.gripper_opening > 0 && robot->gripper_opening > 0
                                  ? 0.5 * (robot->gripper_opening - filter.gripper_opening)
                                  : 0.0;

  const int link_count = int(link_shapes.size());
  std::vector<std::vector<PosedShape>> posed(link_shapes.size());
  for (int l = 0; l < link_count; ++l) {
    posed[l].reserve(link_shapes[l].size());
    for (const LinkShape& s : link_shapes[l]) {
      PosedShape p;
      p.shape = &s;
      p.X_WS = X_WL[l] * s.X_LS;
      if (finger_shift != 0.0)
        p.X_WS.pretranslate(X_WL[l].linear() * (finger_shift * s.closing_axis_L));
      p.aabb_W = aabb_of_box(p.X_WS, s.half_extent_S);
      posed[l].push_back(p);
    }
  }

  const auto contact = [&](int link, CollisionContact::Kind kind, int other,
                           const std::string& other_name) {
    CollisionContact c;
    c.link = link;
    c.other_kind = kind;
    c.other = other;
    if (want_description) c.description = "link " + robot->links[link].name + " vs " + other_name;
    return c;
  };
  const auto hits = [](const PosedShape& s, const Obstacle& o) {
    return s.aabb_W.intersects(o.aabb_W) &&
           touches(*s.shape->geometry, s.X_WS, *o.geometry, o.X_WG);
  };

  for (int l = 0; l < link_count; ++l) {
    for (const PosedShape& s : posed[l]) {
      // Self-collision with later links (each pair once).
      for (int m = l + 1; m < link_count; ++m) {
        if (pair_allowed(l, m)) continue;
        for (const PosedShape& t : posed[m])
          if (s.aabb_W.intersects(t.aabb_W) &&
              touches(*s.shape->geometry, s.X_WS, *t.shape->geometry, t.X_WS))
            return contact(l, CollisionContact::Kind::link, m, "link " + robot->links[m].name);
      }
      for (const Obstacle& o : boxes)
        if (hits(s, o)) return contact(l, o.kind, o.id, "box '" + o.name + "'");
      for (const Obstacle& o : objects) {
        if (o.id == filter.ignore_object) continue;
        if (o.id == filter.fingers_may_touch_object && finger[l]) continue;
        if (hits(s, o)) return contact(l, o.kind, o.id, o.name);
      }
      for (const Obstacle& o : octrees)
        if (hits(s, o)) return contact(l, o.kind, -1, o.name);
    }
  }
  return std::nullopt;
}

bool CollisionWorld::in_collision(std::span<const double> q, const CollisionFilter& filter) const {
  return impl_->find_contact(q, filter, false).has_value();
}

std::optional<CollisionContact> CollisionWorld::first_contact(std::span<const double> q,
                                                              const CollisionFilter& filter) const {
  return impl_->find_contact(q, filter, true);
}

std::uint64_t CollisionWorld::check_count() const {
  return impl_->checks.load(std::memory_order_relaxed);
}
void CollisionWorld::reset_check_count() const {
  impl_->checks.store(0, std::memory_order_relaxed);
}

std::size_t CollisionWorld::octree_voxel_count() const {
  return impl_->octree_voxels;
}
std::size_t CollisionWorld::surfel_count() const {
  return impl_->surfels;
}
std::size_t CollisionWorld::box_count() const {
  return impl_->boxes.size();
}
std::vector<int> CollisionWorld::object_ids() const {
  std::vector<int> ids;
  for (const Obstacle& o : impl_->objects) ids.push_back(o.id);
  return ids;
}

std::optional<PathCollision> check_path(const CollisionWorld& world,
                                        std::span<const std::vector<double>> waypoints,
                                        double max_joint_step, const CollisionFilter& filter) {
  if (!(max_joint_step > 0) || !std::isfinite(max_joint_step))
    throw InvalidInput("check_path: max_joint_step " + std::to_string(max_joint_step) +
                       " rad, expected finite and > 0");
  const std::size_t dof = std::size_t(world.robot().dof());
  for (std::size_t w = 0; w < waypoints.size(); ++w)
    if (waypoints[w].size() != dof)
      throw InvalidInput("check_path: waypoint " + std::to_string(w) + " has " +
                         std::to_string(waypoints[w].size()) + " values, expected " +
                         std::to_string(dof));

  std::vector<double> q(dof);
  const auto check = [&](std::size_t segment) -> std::optional<PathCollision> {
    if (auto c = world.first_contact(q, filter)) return PathCollision{segment, q, std::move(*c)};
    return std::nullopt;
  };
  if (waypoints.empty()) return std::nullopt;
  q = waypoints.front();
  if (auto c = check(0)) return c;
  for (std::size_t w = 0; w + 1 < waypoints.size(); ++w) {
    const std::vector<double>& a = waypoints[w];
    const std::vector<double>& b = waypoints[w + 1];
    double largest = 0;
    for (std::size_t j = 0; j < dof; ++j) largest = std::max(largest, std::abs(b[j] - a[j]));
    const std::size_t steps =
        std::max<std::size_t>(1, std::size_t(std::ceil(largest / max_joint_step)));
    for (std::size_t k = 1; k <= steps; ++k) {
      const double s = double(k) / double(steps);
      for (std::size_t j = 0; j < dof; ++j) q[j] = k == steps ? b[j] : a[j] + s * (b[j] - a[j]);
      if (auto c = check(w)) return c;
    }
  }
  return std::nullopt;
}

std::optional<TrajectoryCollision> check_trajectory(const CollisionWorld& world,
                                                    const TimedTrajectory& trajectory,
                                                    double max_joint_step, int target_object,
                                                    int approach_segments) {
  validate(trajectory);
  if (approach_segments < 0)
    throw InvalidInput("check_trajectory: approach_segments " + std::to_string(approach_segments) +
                       ", expected >= 0");
  // The moving part is the samples up to the approach's start, the approach those from it on
  // (a prefix and a suffix of the samples, sharing the one at the start).
  const std::vector<double>& times = trajectory.times;
  const std::vector<double>& wt = trajectory.waypoint_times;
  double approach_start = times.back() + 1.0;  // none
  if (approach_segments > 0 && int(wt.size()) > approach_segments)
    approach_start = wt[wt.size() - 1 - std::size_t(approach_segments)];
  const std::span<const std::vector<double>> samples(trajectory.positions);
  const std::size_t moving_end =
      std::size_t(std::upper_bound(times.begin(), times.end(), approach_start) - times.begin());
  const std::size_t approach_begin =
      std::size_t(std::lower_bound(times.begin(), times.end(), approach_start) - times.begin());

  CollisionFilter hand;
  hand.gripper_opening = trajectory.gripper_opening;
  if (auto hit = check_path(world, samples.first(moving_end), max_joint_step, hand))
    return TrajectoryCollision{times[hit->segment], false, std::move(hit->contact)};
  const std::span<const std::vector<double>> approach = samples.subspan(approach_begin);
  if (approach.size() >= 2) {
    CollisionFilter touch = hand;
    touch.fingers_may_touch_object = target_object;
    if (auto hit = check_path(world, approach, max_joint_step, touch))
      return TrajectoryCollision{times[approach_begin + hit->segment], true,
                                 std::move(hit->contact)};
  }
  return std::nullopt;
}

}  // namespace partgrasp
