// CollisionWorld: robot shapes against boxes, surfel hexagons, octree voxels and themselves,
// checked against exact geometry written here (box-box separating axes, voxel states).
#include "partgrasp/pipeline/motion/collision_world.hpp"

#include <cmath>
#include <memory>
#include <numbers>

#include <gtest/gtest.h>

#include "motion_fixtures.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/random.hpp"
#include "partgrasp/pipeline/motion/kinematics.hpp"
#include "partgrasp/pipeline/motion/urdf_robot.hpp"
#include "partgrasp/pipeline/perception/occupancy_map.hpp"

namespace partgrasp {
namespace {

using test::planar_arm;
using test::translation;

// One link: a box of `size` centred at the joint origin (the robot's pose comes from X_WB).
RobotModel one_box_robot(const Eigen::Vector3d& size) {
  RobotModel robot = planar_arm(1, 1.0, 1.0);
  robot.links[1].shapes[0].size = size;
  robot.links[1].shapes[0].X_LS = Eigen::Isometry3d::Identity();
  return robot;
}

Eigen::Vector3d random_unit(SplitMix64& rng) {
  while (true) {
    const Eigen::Vector3d v(2 * rng.uniform() - 1, 2 * rng.uniform() - 1, 2 * rng.uniform() - 1);
    if (v.norm() > 0.1 && v.norm() < 1) return v.normalized();
  }
}

Eigen::Isometry3d random_pose(SplitMix64& rng, double spread) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() =
      Eigen::AngleAxisd(std::numbers::pi * rng.uniform(), random_unit(rng)).toRotationMatrix();
  X.translation() =
      spread * Eigen::Vector3d(2 * rng.uniform() - 1, 2 * rng.uniform() - 1, 2 * rng.uniform() - 1);
  return X;
}

// The largest gap between two boxes' projections over the 15 separating-axis candidates: > 0
// exactly when they are disjoint (Gottschalk et al. 1996); half = half extents.
double sat_gap(const Eigen::Isometry3d& X_WA, const Eigen::Vector3d& half_a,
               const Eigen::Isometry3d& X_WB, const Eigen::Vector3d& half_b) {
  std::vector<Eigen::Vector3d> axes;
  for (int i = 0; i < 3; ++i) {
    axes.push_back(X_WA.linear().col(i));
    axes.push_back(X_WB.linear().col(i));
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector3d c = X_WA.linear().col(i).cross(X_WB.linear().col(j));
      if (c.norm() > 1e-6) axes.push_back(c.normalized());
    }
  const Eigen::Vector3d d = X_WB.translation() - X_WA.translation();
  double gap = -INFINITY;
  for (const Eigen::Vector3d& n : axes) {
    const double ra = (X_WA.linear().transpose() * n).cwiseAbs().dot(half_a);
    const double rb = (X_WB.linear().transpose() * n).cwiseAbs().dot(half_b);
    gap = std::max(gap, std::abs(d.dot(n)) - ra - rb);
  }
  return gap;
}

TEST(CollisionWorld, LinkBoxAgainstBoxMatchesSeparatingAxes) {
  SplitMix64 rng(7);
  const Eigen::Vector3d link_size(0.3, 0.1, 0.05);
  const RobotModel robot = one_box_robot(link_size);
  const Eigen::Vector3d obstacle_size(0.2, 0.15, 0.1);
  int hits = 0, misses = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const Eigen::Isometry3d X_WO = random_pose(rng, 0.2);
    const Eigen::Isometry3d X_WB = random_pose(rng, 0.2);
    const double q = std::numbers::pi * (2 * rng.uniform() - 1);
    // The link box in W, written out: base, joint rotation about z, no offsets.
    const Eigen::Isometry3d X_WL = X_WB * Eigen::AngleAxisd(q, Eigen::Vector3d::UnitZ());
    const double gap = sat_gap(X_WL, link_size / 2, X_WO, obstacle_size / 2);
    if (std::abs(gap) < 1e-4) continue;  // grazing: either answer is fine

    CollisionWorld world;
    world.add_box(X_WO, obstacle_size, "obstacle");
    world.set_robot(robot, X_WB);
    const double qs[] = {q};
    EXPECT_EQ(world.in_collision(qs), gap < 0) << "trial " << trial << " gap " << gap;
    const auto contact = world.first_contact(qs);
    EXPECT_EQ(contact.has_value(), gap < 0);
    if (contact) {
      EXPECT_EQ(contact->link, 1);
      EXPECT_EQ(contact->other_kind, CollisionContact::Kind::box);
      EXPECT_EQ(contact->description, "link link1 vs box 'obstacle'");
    }
    (gap < 0 ? hits : misses)++;
  }
  EXPECT_GT(hits, 50);  // both outcomes well represented
  EXPECT_GT(misses, 50);
}

SurfelCloud one_surfel(const Eigen::Vector3f& p, const Eigen::Vector3f& n, float r) {
  SurfelCloud c;
  c.push_back(p, n, r);
  return c;
}

// A thin vertical rod (2 mm square, 20 cm long) centred at (x, y, z).
struct Rod {
  RobotModel robot = one_box_robot(Eigen::Vector3d(0.002, 0.002, 0.2));
};

TEST(CollisionWorld, SurfelHexagonBlocksALinkThroughItAndNotBesideIt) {
  const Rod rod;
  const float r = 0.05f;  // hexagon: vertices at 5 cm, edges at 5 cos 30° = 4.33 cm
  const double q[] = {0.0};
  // Discs in three orientations; the rod always along the disc's normal through the given
  // in-plane offset.
  const Eigen::Vector3f normals[] = {Eigen::Vector3f::UnitZ(),
                                     Eigen::Vector3f(1, 1, 0).normalized(),
                                     Eigen::Vector3f(0.3f, -0.2f, 0.9f).normalized()};
  for (const Eigen::Vector3f& n : normals) {
    CollisionWorld world;
    const Eigen::Vector3f centre(0.1f, -0.2f, 0.3f);
    world.add_surfels(one_surfel(centre, n, r), 4);
    // Rod pose: its z along n, through centre + offset·t where t ⟂ n.
    Eigen::Isometry3d X_WR = Eigen::Isometry3d::Identity();
    X_WR.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), n.cast<double>())
                        .toRotationMatrix();
    const Eigen::Vector3d t = X_WR.linear().col(0);
    for (const double offset : {0.0, 0.02, 0.04}) {
      X_WR.translation() = centre.cast<double>() + offset * t;
      world.set_robot(rod.robot, X_WR);
      EXPECT_TRUE(world.in_collision(q)) << "offset " << offset << " normal " << n.transpose();
    }
    for (const double offset : {0.052, 0.08}) {  // beyond the circle: beside the disc
      X_WR.translation() = centre.cast<double>() + offset * t;
      world.set_robot(rod.robot, X_WR);
      EXPECT_FALSE(world.in_collision(q)) << "offset " << offset;
    }
    // Parallel to the disc, 1 cm in front of it: no contact although it crosses the disc's extent.
    Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
    X_WP.linear() =
        Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), t).toRotationMatrix();
    X_WP.translation() = centre.cast<double>() + 0.01 * n.cast<double>();
    world.set_robot(rod.robot, X_WP);
    EXPECT_FALSE(world.in_collision(q));
    X_WP.translation() = centre.cast<double>();  // in the plane: through the hexagon
    world.set_robot(rod.robot, X_WP);
    const auto contact = world.first_contact(q);
    ASSERT_TRUE(contact.has_value());
    EXPECT_EQ(contact->other_kind, CollisionContact::Kind::object);
    EXPECT_EQ(contact->other, 4);
    EXPECT_EQ(contact->description, "link link1 vs object 4");
  }
}

TEST(CollisionWorld, FiltersIgnoreAnObjectOrLetFingersTouchIt) {
  const Rod rod;
  CollisionWorld world;
  world.add_surfels(one_surfel({0, 0, 0}, {0, 0, 1}, 0.05f), 0);
  world.add_surfels(one_surfel({0, 0, 0.05f}, {0, 0, 1}, 0.05f), 1);  // the rod crosses both
  world.set_robot(rod.robot, Eigen::Isometry3d::Identity());          // rod z in [-0.1, 0.1]
  const double q[] = {0.0};
  EXPECT_TRUE(world.in_collision(q));
  EXPECT_TRUE(world.in_collision(q, {.ignore_object = 0}));  // object 1 still hit
  EXPECT_TRUE(world.in_collision(q, {.fingers_may_touch_object = 1}));
  EXPECT_EQ(world.first_contact(q, {.ignore_object = 0})->other, 1);

  // Only object 0 left in the way.
  CollisionWorld single;
  single.add_surfels(one_surfel({0, 0, 0}, {0, 0, 1}, 0.05f), 0);
  single.add_box(translation(0, 0, -0.5), Eigen::Vector3d(1, 1, 0.2), "table");  // not touched
  single.set_robot(rod.robot, Eigen::Isometry3d::Identity());  // default finger link: the last
  EXPECT_TRUE(single.in_collision(q));
  EXPECT_FALSE(single.in_collision(q, {.ignore_object = 0}));
  EXPECT_FALSE(single.in_collision(q, {.fingers_may_touch_object = 0}));
  EXPECT_TRUE(single.in_collision(q, {.fingers_may_touch_object = 3}));  // another id
  // When the link is not a finger, the touch permission does not apply to it.
  single.set_robot(rod.robot, Eigen::Isometry3d::Identity(), {.finger_links = {0}});
  EXPECT_TRUE(single.in_collision(q, {.fingers_may_touch_object = 0}));
  // The table is never ignored.
  single.set_robot(rod.robot, translation(0, 0, -0.45));
  EXPECT_TRUE(single.in_collision(q, {.ignore_object = 0, .fingers_may_touch_object = 0}));
}

// The built-in ur5's fingers (frozen open at 8.5 cm) posed for a narrower hand: a small cube
// where an open finger sits blocks the open hand only, a cube where a half-open finger sits
// blocks the half-open hand only.
TEST(CollisionWorld, FingersFollowTheGripperOpening) {
  const RobotModel robot = load_builtin_robot("ur5");
  ASSERT_DOUBLE_EQ(robot.gripper_opening, 0.085);
  // Two finger shapes, each sliding along the tool's x towards the tool axis; no other shape
  // slides.
  const Eigen::Isometry3d X_TL = robot.X_LT.inverse();
  int fingers = 0;
  for (std::size_t l = 0; l < robot.links.size(); ++l)
    for (const CollisionShape& s : robot.links[l].shapes) {
      if (s.closing_axis_L.isZero()) continue;
      ++fingers;
      EXPECT_EQ(l + 1, robot.links.size());
      const Eigen::Vector3d axis_T = X_TL.linear() * s.closing_axis_L;
      const double centre_x = (X_TL * s.X_LS.translation()).x();
      EXPECT_NEAR(std::abs(axis_T.x()), 1.0, 1e-9);
      EXPECT_LT(axis_T.x() * centre_x, 0.0) << "the axis points away from the tool axis";
    }
  EXPECT_EQ(fingers, 2);

  const Eigen::Isometry3d X_WT = top_down_tool_pose({0.45, 0.1, 0.3});
  const std::vector<std::vector<double>> qs = solve_ik(robot, X_WT, Eigen::Isometry3d::Identity());
  ASSERT_FALSE(qs.empty());
  const std::vector<double>& q = qs.front();
  const auto world_with_cube_at = [&](double x_T) {
    auto world = std::make_unique<CollisionWorld>();
    Eigen::Isometry3d X_WC = X_WT;
    X_WC.translation() = X_WT * Eigen::Vector3d(x_T, 0, 0);
    world->add_box(X_WC, Eigen::Vector3d::Constant(0.008), "cube");
    world->set_robot(robot, Eigen::Isometry3d::Identity());
    return world;
  };
  // Finger centres: ±(opening / 2 + 0.005) along the tool's x.
  const auto open_finger = world_with_cube_at(0.0475);
  const auto half_finger = world_with_cube_at(0.02625);
  const CollisionFilter half{.gripper_opening = 0.0425};
  EXPECT_TRUE(open_finger->in_collision(q));
  EXPECT_TRUE(open_finger->in_collision(q, {.gripper_opening = 0.085}));
  EXPECT_FALSE(open_finger->in_collision(q, half));
  EXPECT_FALSE(half_finger->in_collision(q));
  EXPECT_TRUE(half_finger->in_collision(q, half));
  EXPECT_EQ(half_finger->first_contact(q, half)->other_kind, CollisionContact::Kind::box);
  EXPECT_THROW(open_finger->in_collision(q, {.gripper_opening = -0.01}), InvalidInput);
  EXPECT_THROW(open_finger->in_collision(q, {.gripper_opening = std::nan("")}), InvalidInput);
}

// An 80×60 frame from (0, 0, 1) looking straight down, every pixel at depth 0.59: a floor at
// z = 0.41 (occupied, mid-voxel), free space above it inside the frustum, unknown below and
// outside.
OccupancyMap floor_map() {
  Intrinsics K;
  K.width = 80;
  K.height = 60;
  K.fx = K.fy = 60.f;
  K.cx = 40.f;
  K.cy = 30.f;
  DepthFrame frame;
  frame.camera =
      look_at(K, Eigen::Vector3f(0, 0, 1), Eigen::Vector3f(0, 0, 0), Eigen::Vector3f::UnitY());
  frame.depth.assign(frame.pixels(), 0.59f);
  OccupancyMap map;  // 2 cm voxels
  InsertOptions o;
  o.stride = 1;
  map.insert(frame, o);
  return map;
}

TEST(CollisionWorld, OctreeOccupiedAndUnknownVoxelsBlockFreeOnesDoNot) {
  OccupancyMap map = floor_map();
  // A 8 mm cube placed at voxel centres: it lies inside one voxel, so it collides exactly when
  // that voxel is an obstacle.
  const RobotModel cube = one_box_robot(Eigen::Vector3d::Constant(0.008));
  const double q[] = {0.0};
  const WorldBox box{Eigen::Vector3f(-0.1f, -0.1f, 0.0f), Eigen::Vector3f(0.1f, 0.1f, 0.9f)};

  const auto run = [&](const OccupancyMap& m, bool unknown_blocks, int& seen_occupied,
                       int& seen_unknown, int& seen_free) {
    CollisionWorld world;
    EXPECT_GT(world.add_octree(m, box, unknown_blocks), 0u);
    for (const float x : {-0.05f, 0.01f, 0.07f})
      for (float z = -0.19f; z < 1.0f; z += 0.02f) {
        const Eigen::Vector3f p(x, 0.03f, z);  // voxel centres (odd multiples of 1 cm)
        const VoxelState s = m.state(p);
        const bool inside =
            (p.array() >= box.min_W.array()).all() && (p.array() <= box.max_W.array()).all();
        const bool obstacle =
            inside && (s == VoxelState::occupied || (unknown_blocks && s == VoxelState::unknown));
        world.set_robot(cube, translation(p.x(), p.y(), p.z()));
        EXPECT_EQ(world.in_collision(q), obstacle) << "p " << p.transpose() << " state " << int(s);
        if (inside)
          (s == VoxelState::occupied  ? seen_occupied
           : s == VoxelState::unknown ? seen_unknown
                                      : seen_free)++;
      }
  };
  int occupied = 0, unknown = 0, free = 0;
  run(map, true, occupied, unknown, free);
  EXPECT_GT(occupied, 0);  // the column crosses every kind of voxel
  EXPECT_GT(unknown, 0);
  EXPECT_GT(free, 0);
  run(map, false, occupied, unknown, free);

  // The floor voxel under an object's surfel, and its neighbours, cleared: no longer blocking.
  const Eigen::Vector3f on_floor(0.01f, 0.03f, 0.41f);
  ASSERT_EQ(map.state(on_floor), VoxelState::occupied);
  CollisionWorld before;
  before.add_octree(map, box);
  before.set_robot(cube, translation(0.01, 0.03, 0.41));
  EXPECT_TRUE(before.in_collision(q));
  SurfelCloud object;
  object.push_back(on_floor, Eigen::Vector3f::UnitZ(), 0.01f);
  EXPECT_GT(map.clear_near(object, 0.05f), 0u);
  ASSERT_EQ(map.state(on_floor), VoxelState::free);
  for (const float z : {0.39f, 0.41f, 0.43f}) {  // below (was unknown), on, above the floor
    CollisionWorld after;
    after.add_octree(map, box);
    after.set_robot(cube, translation(0.01, 0.03, z));
    EXPECT_FALSE(after.in_collision(q)) << "z " << z;
  }
}

TEST(CollisionWorld, SelfCollisionRespectsAllowedPairs) {
  RobotModel arm = planar_arm(3, 0.2, 0.04);
  CollisionWorld world;
  world.set_robot(arm);
  const double straight[] = {0.3, 0.0, 0.0};
  EXPECT_FALSE(world.in_collision(straight));  // adjacent links touch at the joints: allowed
  const double folded[] = {0.0, 2.8, 2.8};     // link 3 folds back across link 1
  const auto contact = world.first_contact(folded);
  ASSERT_TRUE(contact.has_value());
  EXPECT_EQ(contact->link, 1);
  EXPECT_EQ(contact->other_kind, CollisionContact::Kind::link);
  EXPECT_EQ(contact->other, 3);
  EXPECT_EQ(contact->description, "link link1 vs link link3");

  arm.allowed_collisions.push_back({1, 3});
  world.set_robot(arm);
  EXPECT_FALSE(world.in_collision(folded));

  // Adjacent pairs are only skipped because the model lists them.
  RobotModel strict = planar_arm(3, 0.2, 0.04);
  strict.allowed_collisions.clear();
  world.set_robot(strict);
  EXPECT_TRUE(world.in_collision(straight));
}

TEST(CollisionWorld, CheckPathFindsTheFirstCollidingConfiguration) {
  const RobotModel arm = planar_arm(1, 0.3, 0.02);
  CollisionWorld world;
  // A wall at angle 0.5 rad: the link sweeps into it on the way from 0 to 1.
  Eigen::Isometry3d X_WW = Eigen::Isometry3d::Identity();
  X_WW.linear() = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X_WW.translation() = X_WW.linear() * Eigen::Vector3d(0.2, 0, 0);
  world.add_box(X_WW, Eigen::Vector3d(0.05, 0.01, 0.1), "wall");
  world.set_robot(arm);
  const std::vector<std::vector<double>> path{{0.0}, {0.2}, {1.0}};
  const auto c = check_path(world, path, 0.001);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->segment, 1u);
  // The link (half width 1 cm) reaches the wall (half thickness 5 mm) at angle 0.5 minus
  // about (0.01 + 0.005) / distance; the link tip is 0.3 m out, the wall spans 0.175..0.225 m.
  EXPECT_LT(c->q[0], 0.5);
  EXPECT_GT(c->q[0], 0.5 - 0.016 / 0.175 - 0.002);
  EXPECT_TRUE(world.in_collision(c->q));
  EXPECT_FALSE(world.in_collision(std::vector<double>{c->q[0] - 0.0011}));
  EXPECT_FALSE(
      check_path(world, std::vector<std::vector<double>>{{0.0}, {-1.0}}, 0.001).has_value());
}

TEST(CollisionWorld, RejectsBadInput) {
  CollisionWorld world;
  const double q[] = {0.0};
  EXPECT_THROW(world.in_collision(q), InvalidInput);  // no robot
  EXPECT_THROW(world.add_surfels(SurfelCloud{}, 0), InvalidInput);
  EXPECT_THROW(world.add_surfels(one_surfel({0, 0, 0}, {0, 0, 1}, 0.01f), -2), InvalidInput);
  world.add_surfels(one_surfel({0, 0, 0}, {0, 0, 1}, 0.01f), 2);
  EXPECT_THROW(world.add_surfels(one_surfel({0, 0, 0}, {0, 0, 1}, 0.01f), 2), InvalidInput);
  EXPECT_THROW(world.add_surfels(one_surfel({0, 0, 0}, {0, 0, 1}, -0.01f), 3), InvalidInput);
  EXPECT_THROW(world.add_box(Eigen::Isometry3d::Identity(), Eigen::Vector3d(1, 0, 1)),
               InvalidInput);
  world.set_robot(planar_arm(2, 0.2, 0.02));
  EXPECT_THROW(world.in_collision(q), InvalidInput);  // 1 value for 2 joints
  const double nan_q[] = {0.0, NAN};
  EXPECT_THROW(world.in_collision(nan_q), InvalidInput);
  EXPECT_THROW(world.set_robot(planar_arm(2, 0.2, 0.02), Eigen::Isometry3d::Identity(),
                               {.finger_links = {5}}),
               InvalidInput);
  EXPECT_THROW(check_path(world, std::vector<std::vector<double>>{{0.0, 0.0}}, 0.0), InvalidInput);
  EXPECT_EQ(world.object_ids(), std::vector<int>{2});
  EXPECT_EQ(world.surfel_count(), 1u);
}

}  // namespace
}  // namespace partgrasp
