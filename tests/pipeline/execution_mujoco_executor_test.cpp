// MujocoExecutor and the box decomposition it builds objects from: a cube grasped across its
// faces comes up, jaws closing on air drop nothing, a path through the table collides, a grasp
// on the wrong part of a two-part object says so, and the same run gives the same bits.
#include <gtest/gtest.h>

#include <cmath>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/pipeline/execution/box_decomposition.hpp"
#include "partgrasp/pipeline/execution/mujoco_executor.hpp"
#include "partgrasp/pipeline/motion/kinematics.hpp"
#include "partgrasp/pipeline/motion/trajectory.hpp"
#include "partgrasp/pipeline/motion/urdf_robot.hpp"
#include "partgrasp/pipeline/synth/object_families.hpp"

namespace partgrasp {
namespace {

// A closed box of full size `s`, its bottom centre at `base`, every face labelled `label`.
TriMesh box_mesh(const Eigen::Vector3d& base, const Eigen::Vector3d& s, int label = 0) {
  Table t;
  t.height = base.z() + s.z();
  t.size = s.head<2>();
  t.thickness = s.z();
  TriMesh m = table_mesh(t);
  for (Eigen::Vector3f& v : m.vertices) v += Eigen::Vector3f(float(base.x()), float(base.y()), 0);
  for (std::int32_t& l : m.face_labels) l = label;
  m.label_set.entries.clear();
  for (int i = 0; i <= label; ++i) m.label_set.add("part" + std::to_string(i));
  return m;
}

bool inside(const PartBox& b, const Eigen::Vector3d& p, double grow = 0) {
  return ((p - b.centre).cwiseAbs().array() <= (b.half_size.array() + grow)).all();
}

TEST(BoxDecomposition, CubeIsSolidAndOneLabel) {
  const TriMesh cube = box_mesh({0, 0, 0}, {0.04, 0.04, 0.04}, 3);
  BoxDecompositionOptions o;
  o.voxel = 0.004;
  const std::vector<PartBox> boxes = decompose_into_boxes(cube, o);
  ASSERT_FALSE(boxes.empty());
  double volume = 0;
  for (const PartBox& b : boxes) {
    EXPECT_EQ(b.label, 3);
    volume += 8 * b.half_size.prod();
  }
  // Boxes are disjoint cells of the grid: their volume is the solid's, the cube grown by at most
  // one voxel on every side.
  EXPECT_GE(volume, std::pow(0.04, 3) - 1e-12);
  EXPECT_LE(volume, std::pow(0.04 + 2 * o.voxel, 3) + 1e-12);
  // Solid: the centre is inside a box, and a point just outside the grown cube is in none.
  int holding_centre = 0;
  for (const PartBox& b : boxes) holding_centre += inside(b, {0, 0, 0.02});
  EXPECT_EQ(holding_centre, 1);
  for (const PartBox& b : boxes) EXPECT_FALSE(inside(b, {0.02 + 1.01 * o.voxel, 0, 0.02}));
  // A solid cube merges into very few boxes.
  EXPECT_LE(boxes.size(), 27u);
}

TEST(BoxDecomposition, MugCoversItsSurfaceKeepsTheHandleOpenAndLabelsParts) {
  const TriMesh mug = make_synth_object("cup", 4);
  const int handle = mug.label_set.find("handle");
  ASSERT_GE(handle, 0);
  const BoxDecompositionOptions o;
  const std::vector<PartBox> boxes = decompose_into_boxes(mug, o);
  // Every vertex is in (or on) some box.
  for (const Eigen::Vector3f& v : mug.vertices) {
    bool covered = false;
    for (const PartBox& b : boxes) covered = covered || inside(b, v.cast<double>(), 1e-9);
    ASSERT_TRUE(covered) << v.transpose();
  }
  // The middle of the handle's bounding box is in the loop's hole: no box holds it.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (std::size_t f = 0; f < mug.faces.size(); ++f)
    if (mug.face_labels[f] == handle)
      for (std::int32_t v : mug.faces[f]) {
        lo = lo.cwiseMin(mug.vertices[v].cast<double>());
        hi = hi.cwiseMax(mug.vertices[v].cast<double>());
      }
  // The hole lies between the wall and the handle's far end, at the handle's mid height.
  double wall = 0;
  for (std::size_t f = 0; f < mug.faces.size(); ++f)
    if (mug.face_labels[f] != handle)
      for (std::int32_t v : mug.faces[f]) wall = std::max(wall, double(mug.vertices[v].x()));
  const Eigen::Vector3d hole(0.5 * (wall + hi.x()), 0.5 * (lo.y() + hi.y()),
                             0.5 * (lo.z() + hi.z()));
  for (const PartBox& b : boxes) EXPECT_FALSE(inside(b, hole)) << "box at " << b.centre.transpose();
  // Labels: a box's nearest vertex carries its label (brute force), for all but boundary boxes.
  const std::vector<std::int32_t> vl = vertex_labels_from_faces(mug);
  int agree = 0;
  for (const PartBox& b : boxes) {
    double best = 1e9;
    int label = -2;
    for (std::size_t v = 0; v < mug.vertices.size(); ++v) {
      const double dist = (mug.vertices[v].cast<double>() - b.centre).squaredNorm();
      if (dist < best) best = dist, label = vl[v];
    }
    agree += label == b.label;
  }
  EXPECT_GE(agree, int(0.9 * boxes.size())) << agree << " of " << boxes.size();
  // Deterministic.
  const std::vector<PartBox> again = decompose_into_boxes(mug, o);
  ASSERT_EQ(again.size(), boxes.size());
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    EXPECT_EQ(again[i].centre, boxes[i].centre);
    EXPECT_EQ(again[i].label, boxes[i].label);
  }
}

TEST(BoxDecomposition, RejectsBadInput) {
  EXPECT_THROW(decompose_into_boxes(TriMesh{}), InvalidInput);
  BoxDecompositionOptions tiny;
  tiny.voxel = 1e-6;
  try {
    decompose_into_boxes(box_mesh({0, 0, 0}, {0.1, 0.1, 0.1}), tiny);
    FAIL() << "expected InvalidInput";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("max_cells"), std::string::npos) << e.what();
  }
}

// ---- The executor ----

constexpr double kTable = 0.0;

struct Bench {
  RobotModel robot = load_builtin_robot("ur5");
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  Bench() { X_WB.translation() = Eigen::Vector3d(0, -0.45, kTable); }

  PhysicsScene scene(std::vector<PhysicsObject> objects) const {
    PhysicsScene s;
    s.table.height = kTable;
    s.table.size = {0.8, 0.6};
    s.objects = std::move(objects);
    s.robot = robot;
    s.X_WB = X_WB;
    return s;
  }

  // IK solution of X_WT nearest (mod turns) to `near`, unwrapped next to it.
  std::vector<double> ik_near(const Eigen::Isometry3d& X_WT,
                              const std::vector<double>& near) const {
    const std::vector<std::vector<double>> all = solve_ik_or_throw(robot, X_WT, X_WB);
    const std::vector<double>* best = &all.front();
    for (const std::vector<double>& q : all)
      if (joint_distance_mod_turns(q, near) < joint_distance_mod_turns(*best, near)) best = &q;
    std::vector<double> q = *best;
    for (std::size_t i = 0; i < q.size(); ++i)
      q[i] = near[i] + std::remainder(q[i] - near[i], 2 * M_PI);
    return q;
  }

  // Home 40 cm above `p_W`, then 12 cm above, then down to the grasp centre at p_W, tool
  // pointing down, jaws closing along `closing_W` (horizontal).
  TimedTrajectory top_down(const Eigen::Vector3d& p_W, double yaw = 0) const {
    const auto pose = [&](double dz) {
      Eigen::Isometry3d X = top_down_tool_pose(p_W + Eigen::Vector3d(0, 0, dz));
      X.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * X.linear();
      return X;
    };
    const std::vector<double> home = solve_ik_or_throw(robot, pose(0.4), X_WB).front();
    std::vector<std::vector<double>> waypoints{home};
    waypoints.push_back(ik_near(pose(0.12), waypoints.back()));
    waypoints.push_back(ik_near(pose(0.0), waypoints.back()));
    TimedTrajectory t = time_parameterize(waypoints, joint_limits(robot, 0.5, 0.5));
    t.gripper_opening = 0.085;
    return t;
  }
};

PhysicsObject cube_object(const Eigen::Vector3d& base, double size) {
  PhysicsObject o;
  o.name = "cube_1";
  o.category = "cube";
  o.parts = {"body"};
  o.mesh = box_mesh(base, {size, size, size}, 0);
  o.mesh.label_set.entries.clear();
  o.mesh.label_set.add("body");
  return o;
}

TEST(MujocoExecutor, LiftsACubeGraspedAcrossItsFaces) {
  const Bench bench;
  MujocoExecutor ex(bench.scene({cube_object({0, 0, kTable}, 0.05)}));
  const TimedTrajectory t = bench.top_down({0, 0, kTable + 0.045});
  const PhysicsOutcome out = ex.simulate(t, {"cube", "body"}, 0);
  EXPECT_EQ(out.outcome, "success") << out.detail;
  EXPECT_EQ(out.grasped_object, 0);
  EXPECT_GE(out.object_rise_m, 0.08);
  EXPECT_LE(out.object_rise_m, 0.12);
  EXPECT_NEAR(out.hand_rise_m, 0.10, 0.005);  // the arm tracks the lift
  ASSERT_EQ(out.touched_parts.size(), 1u);
  EXPECT_EQ(out.touched_parts[0], "body");
  // The cube's frame (its mesh is given in W) rose with it.
  EXPECT_NEAR(out.X_WO_final.translation().z(), 0.1, 0.02);
  EXPECT_GT(out.simulated_s, t.duration() + 2.0);
  // The fingers' contacts with the cube are in the log, during the close.
  bool finger_contact = false;
  for (const ContactEvent& c : out.contacts)
    finger_contact =
        finger_contact ||
        (c.phase == "close" && c.a.find("finger") != std::string::npos && c.b == "cube_1/body");
  EXPECT_TRUE(finger_contact);
}

TEST(MujocoExecutor, JawsClosingInTheAirDropNothing) {
  const Bench bench;
  MujocoExecutor ex(bench.scene({cube_object({0, 0, kTable}, 0.05)}));
  const PhysicsOutcome out =
      ex.simulate(bench.top_down({0, 0, kTable + 0.25}), {"cube", "body"}, 0);
  EXPECT_EQ(out.outcome, "dropped") << out.detail;
  EXPECT_EQ(out.grasped_object, -1);
  // The cube stayed where it was.
  EXPECT_LE(out.X_WO_final.translation().norm(), 0.002);
}

TEST(MujocoExecutor, APathThroughTheTableCollides) {
  const Bench bench;
  MujocoExecutor ex(bench.scene({cube_object({0.15, 0, kTable}, 0.05)}));
  // The grasp centre 1 cm below the table top: the fingertips (3 cm further) go into it.
  const PhysicsOutcome out =
      ex.simulate(bench.top_down({0, 0, kTable - 0.01}), {"cube", "body"}, 0);
  EXPECT_EQ(out.outcome, "collided") << out.detail;
  EXPECT_NE(out.detail.find("table"), std::string::npos) << out.detail;
  EXPECT_GT(out.collision_time_s, 0);
}

TEST(MujocoExecutor, SaysWhenTheFingersHoldTheWrongPart) {
  const Bench bench;
  // A two-part bar along y: part "a" at y < 0, part "b" at y > 0; the grasp is on "a".
  PhysicsObject bar;
  bar.name = "bar_1";
  bar.category = "bar";
  bar.parts = {"a", "b"};
  TriMesh a = box_mesh({0, -0.04, kTable}, {0.04, 0.08, 0.04}, 0);
  const TriMesh b = box_mesh({0, 0.04, kTable}, {0.04, 0.08, 0.04}, 1);
  const std::int32_t offset = std::int32_t(a.vertices.size());
  a.vertices.insert(a.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (auto f : b.faces) a.faces.push_back({f[0] + offset, f[1] + offset, f[2] + offset});
  a.face_labels.insert(a.face_labels.end(), b.face_labels.begin(), b.face_labels.end());
  a.label_set.entries.clear();
  a.label_set.add("a");
  a.label_set.add("b");
  bar.mesh = a;
  MujocoExecutor ex(bench.scene({bar}));
  const TimedTrajectory t = bench.top_down({0, -0.05, kTable + 0.04});
  const PhysicsOutcome on_a = ex.simulate(t, {"bar", "a"}, 0);
  EXPECT_EQ(on_a.outcome, "success") << on_a.detail;
  const PhysicsOutcome on_b = ex.simulate(t, {"bar", "b"}, 0);
  EXPECT_EQ(on_b.outcome, "wrong_part") << on_b.detail;
}

TEST(MujocoExecutor, SameRunSameBits) {
  const Bench bench;
  const PhysicsScene scene = bench.scene({cube_object({0, 0, kTable}, 0.05)});
  const TimedTrajectory t = bench.top_down({0, 0, kTable + 0.045}, 0.3);
  MujocoExecutor ex1(scene), ex2(scene);
  const PhysicsOutcome a = ex1.simulate(t, {"cube", "body"}, 0);
  const PhysicsOutcome b = ex1.simulate(t, {"cube", "body"}, 0);  // the same executor again
  const PhysicsOutcome c = ex2.simulate(t, {"cube", "body"}, 0);
  for (const PhysicsOutcome* o : {&b, &c}) {
    EXPECT_EQ(o->outcome, a.outcome);
    EXPECT_EQ(o->X_WO_final.matrix(), a.X_WO_final.matrix());
    ASSERT_EQ(o->contacts.size(), a.contacts.size());
    for (std::size_t i = 0; i < a.contacts.size(); ++i) {
      EXPECT_EQ(o->contacts[i].time_s, a.contacts[i].time_s);
      EXPECT_EQ(o->contacts[i].a + o->contacts[i].b, a.contacts[i].a + a.contacts[i].b);
    }
  }
}

// A scene of generated objects on the bench's table, built as the pipeline builds it.
PhysicsScene family_scene(const Bench& bench, const std::vector<SceneObject>& objects) {
  Scene scene;
  scene.table.height = kTable;
  scene.table.size = {0.8, 0.6};
  scene.objects = objects;
  return make_physics_scene(scene, ".", bench.robot, bench.X_WB);
}

SceneObject family(const std::string& name, const std::string& category, std::uint64_t seed,
                   const Eigen::Vector3d& p_W, double yaw) {
  SceneObject o;
  o.name = name;
  o.category = o.family = category;
  o.seed = seed;
  o.parts = synth_parts(category);
  o.X_WO.translation() = p_W;
  o.X_WO.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return o;
}

TEST(MujocoExecutor, GeneratedObjectsAreBuiltFromTheirPiecesAndRestStill) {
  const Bench bench;
  const PhysicsScene scene =
      family_scene(bench, {family("cup_1", "cup", 4, {0.12, 0.05, kTable}, 0.7),
                           family("pan_1", "pan", 2, {-0.15, 0.08, kTable}, -0.4)});
  ASSERT_FALSE(scene.objects[0].pieces.empty());
  // The family's pieces (capsule chains for the handle), not voxel boxes, unless asked.
  EXPECT_NE(physics_mjcf(scene).find("type=\"capsule\""), std::string::npos);
  MujocoOptions boxes_only;
  boxes_only.family_pieces = false;
  EXPECT_EQ(physics_mjcf(scene, boxes_only).find("type=\"capsule\""), std::string::npos);

  // The arm closes its jaws high above the table: nothing is touched, and the objects stand
  // where they were put through the whole run (settle, approach, close, lift, hold).
  MujocoExecutor ex(scene);
  const TimedTrajectory t = bench.top_down({0.1, -0.2, kTable + 0.3});
  for (int target = 0; target < 2; ++target) {
    const PhysicsOutcome out = ex.simulate(t, {"cup", "handle"}, target);
    EXPECT_EQ(out.outcome, "dropped") << out.detail;
    const Eigen::Isometry3d& X0 = scene.objects[std::size_t(target)].X_WO;
    EXPECT_LE((out.X_WO_final.translation() - X0.translation()).norm(), 0.002)
        << scene.objects[std::size_t(target)].name;
    const double turned =
        Eigen::AngleAxisd(out.X_WO_final.linear() * X0.linear().transpose()).angle();
    EXPECT_LE(turned, 0.02) << scene.objects[std::size_t(target)].name;
  }
}

TEST(MujocoExecutor, EveryFamilysPiecesMakeAModelMujocoAccepts) {
  // Six objects of every family side by side, for a few seeds: the model compiles (MuJoCo
  // rejects, e.g., a capsule of zero length), and every object has its own pieces.
  const Bench bench;
  for (std::uint64_t seed = 0; seed < 6; ++seed) {
    std::vector<SceneObject> objects;
    int k = 0;
    for (const std::string& category : synth_categories())
      objects.push_back(family(category + "_1", category, seed, {-0.3 + 0.12 * k++, 0.1, kTable},
                               0.3 * double(seed)));
    const PhysicsScene scene = family_scene(bench, objects);
    for (const PhysicsObject& o : scene.objects) EXPECT_FALSE(o.pieces.empty()) << o.name;
    EXPECT_NO_THROW(MujocoExecutor{scene}) << "seed " << seed;
  }
}

TEST(MujocoExecutor, LiftsAGeneratedMugByItsHandle) {
  const Bench bench;
  const PhysicsScene scene = family_scene(bench, {family("cup_1", "cup", 4, {0, 0, kTable}, 0)});
  // The handle's far end, just below its top (the wrist then stays above the rim): the jaws
  // close across it, along y.
  const PhysicsObject& cup = scene.objects[0];
  const std::int32_t handle = cup.mesh.label_set.find("handle");
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (std::size_t f = 0; f < cup.mesh.faces.size(); ++f)
    if (cup.mesh.face_labels[f] == handle)
      for (std::int32_t v : cup.mesh.faces[f]) {
        lo = lo.cwiseMin(cup.mesh.vertices[std::size_t(v)].cast<double>());
        hi = hi.cwiseMax(cup.mesh.vertices[std::size_t(v)].cast<double>());
      }
  MujocoExecutor ex(scene);
  const TimedTrajectory t = bench.top_down({hi.x() - 0.005, 0, hi.z() - 0.008}, 0.5 * M_PI);
  const PhysicsOutcome out = ex.simulate(t, {"cup", "handle"}, 0);
  EXPECT_EQ(out.outcome, "success") << out.detail;
  ASSERT_EQ(out.touched_parts.size(), 1u);
  EXPECT_EQ(out.touched_parts[0], "handle");
  EXPECT_GE(out.object_rise_m, 0.05);
  // The same grasp judged for the body is the wrong part.
  EXPECT_EQ(ex.simulate(t, {"cup", "body"}, 0).outcome, "wrong_part");
}

TEST(MujocoExecutor, RejectsAMismatchedTrajectory) {
  const Bench bench;
  MujocoExecutor ex(bench.scene({cube_object({0, 0, kTable}, 0.05)}));
  TimedTrajectory t = bench.top_down({0, 0, kTable + 0.045});
  for (auto& q : t.positions) q.pop_back();
  for (auto& v : t.velocities) v.pop_back();
  EXPECT_THROW(ex.simulate(t, {"cube", "body"}, 0), InvalidInput);
}

}  // namespace
}  // namespace partgrasp
