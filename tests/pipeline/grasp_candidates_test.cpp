// Grasp candidates: every returned grasp is re-checked by brute force over all surfels against
// the gripper's boxes (independent of the grid hash the generator uses): no surfel in a finger
// or the palm, the closing region's counts and part fraction, width within the opening,
// antipodal contacts on the part. Scenes: a box handle on a box body, a generated cup and a
// hammer on a table, a sphere too wide for the hand, a bar above a plane seen by an octree.
#include "partgrasp/pipeline/grasp/grasp_candidates.hpp"

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/threads.hpp"
#include "partgrasp/pipeline/grasp/gripper.hpp"
#include "partgrasp/pipeline/perception/occupancy_map.hpp"
#include "partgrasp/pipeline/synth/synth_dataset.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr float kSpacing = 0.005f;
constexpr float kRadius = 0.003f;

// Surfels on the six faces of an axis-aligned box, outward normals, on a grid of about
// kSpacing; `label` < 0 leaves the cloud unlabelled.
void add_box(SurfelCloud& cloud, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, int label) {
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      const int nu = std::max(1, int(std::round((hi[u] - lo[u]) / kSpacing)));
      const int nv = std::max(1, int(std::round((hi[v] - lo[v]) / kSpacing)));
      for (int i = 0; i <= nu; ++i)
        for (int j = 0; j <= nv; ++j) {
          Eigen::Vector3f p;
          p[axis] = side ? hi[axis] : lo[axis];
          p[u] = lo[u] + (hi[u] - lo[u]) * float(i) / float(nu);
          p[v] = lo[v] + (hi[v] - lo[v]) * float(j) / float(nv);
          Eigen::Vector3f n = Eigen::Vector3f::Zero();
          n[axis] = side ? 1.f : -1.f;
          cloud.push_back(p, n, kRadius);
          if (label < 0) continue;
          cloud.labels.resize(cloud.size(), -1);  // push_back labels only a labelled cloud
          cloud.labels.back() = label;
        }
    }
}

// A table top at height z, a square of half side `half` around (cx, cy), normals up.
void add_table(SurfelCloud& cloud, float z, float cx, float cy, float half) {
  const int n = int(std::round(2.f * half / kSpacing));
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j)
      cloud.push_back({cx - half + kSpacing * float(i), cy - half + kSpacing * float(j), z},
                      Eigen::Vector3f::UnitZ(), 0.004f);
}

// The scene Σ: the target's surfels (without labels) plus `extra`.
SurfelCloud scene_of(const SurfelCloud& target, const SurfelCloud& extra) {
  SurfelCloud scene;
  for (const SurfelCloud* c : {&target, &extra})
    for (std::size_t i = 0; i < c->size(); ++i)
      scene.push_back(c->position(i), c->normal(i), c->radii[i]);
  return scene;
}

SurfelCloud labelled(std::vector<std::string> names) {
  SurfelCloud c;
  for (std::string& n : names) c.label_set.add(std::move(n));
  return c;
}

// Brute force: everything a returned grasp promises, checked over every surfel.
void check_grasp(const GraspCandidate& grasp, const SurfelCloud& target, int label,
                 const SurfelCloud& scene, const GraspOptions& options) {
  const ParallelJawGripper& g = options.gripper;
  const Eigen::Matrix3d R = grasp.X_WG.linear();
  ASSERT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-9);
  ASSERT_NEAR(R.determinant(), 1.0, 1e-9);
  const double opening = grasp.diagnostics.opening;
  ASSERT_GT(opening, 0.0);
  ASSERT_LE(opening, g.max_aperture);
  const HandBoxes hand = g.boxes(opening);
  const Eigen::Isometry3d X_GW = grasp.X_WG.inverse();
  // No point of any surfel disc (its centre, and rings at r/2 and r) comes within the clearance
  // of a finger or the palm.
  const double margin = g.clearance - 1e-9;
  for (const SurfelCloud* cloud : {&scene, &target})
    for (std::size_t i = 0; i < cloud->size(); ++i) {
      const Eigen::Vector3d c = cloud->position(i).cast<double>();
      const Eigen::Vector3d n = cloud->normal(i).cast<double>();
      const Eigen::Vector3d a = n.unitOrthogonal(), b = n.cross(a);
      const double r = cloud->radii[i];
      for (int k = 0; k <= 16; ++k) {
        const double angle = 2.0 * kPi * k / 8.0;
        const double rho = k == 16 ? 0.0 : (k < 8 ? r : 0.5 * r);
        const Eigen::Vector3d p_G = X_GW * (c + rho * (std::cos(angle) * a + std::sin(angle) * b));
        ASSERT_FALSE(hand.fingers[0].contains(p_G, margin) ||
                     hand.fingers[1].contains(p_G, margin) || hand.palm.contains(p_G, margin))
            << "surfel " << i << " reaches into the hand at p_G " << p_G.transpose();
      }
    }
  int points = 0, part = 0;
  double lo = 1e9, hi = -1e9;
  for (std::size_t i = 0; i < target.size(); ++i) {
    const Eigen::Vector3d p_G = X_GW * target.position(i).cast<double>();
    if (!hand.closing.contains(p_G)) continue;
    ++points;
    part += target.labels[i] == label;
    lo = std::min(lo, p_G.x());
    hi = std::max(hi, p_G.x());
  }
  EXPECT_EQ(points, grasp.points_in_closing_region);
  EXPECT_EQ(part, grasp.part_points_in_closing_region);
  EXPECT_GE(points, options.min_points);
  EXPECT_GE(double(part), options.min_part_fraction * points);
  EXPECT_NEAR(grasp.width, hi - lo, 1e-9);
  EXPECT_LE(grasp.width, opening - 2.0 * g.clearance);
  const double cos_cone = 1.0 / std::sqrt(1.0 + options.friction * options.friction);
  for (int side = 0; side < 2; ++side) {
    const int found = grasp.diagnostics.contact_surfel[side];
    ASSERT_TRUE(found >= 0 && found < int(target.size())) << "contact " << side;
    EXPECT_EQ(target.position(std::size_t(found)).cast<double>(), grasp.contact_W[side]);
    EXPECT_EQ(target.labels[std::size_t(found)], label);
    const Eigen::Vector3d n_G = R.transpose() * target.normal(std::size_t(found)).cast<double>();
    EXPECT_GE(side == 0 ? -n_G.x() : n_G.x(), cos_cone - 1e-9) << "contact " << side;
  }
  EXPECT_TRUE(std::isfinite(grasp.score));
}

void check_ranked(const std::vector<GraspCandidate>& grasps) {
  for (std::size_t i = 1; i < grasps.size(); ++i) EXPECT_GE(grasps[i - 1].score, grasps[i].score);
}

// A 2 × 3 × 12 cm box handle (label 1) sticking out of a 10 cm box body (label 0), like a pan,
// over a table.
struct PanScene {
  SurfelCloud target = labelled({"body", "handle"});
  SurfelCloud scene;
  PanScene() {
    add_box(target, {-0.05f, -0.05f, 0.f}, {0.05f, 0.05f, 0.08f}, 0);
    add_box(target, {0.05f, -0.015f, 0.04f}, {0.17f, 0.015f, 0.06f}, 1);
    SurfelCloud table;
    add_table(table, -0.004f, 0.05f, 0.f, 0.2f);
    scene = scene_of(target, table);
  }
};

TEST(Gripper, BoxesFollowTheFrame) {
  const ParallelJawGripper g;
  g.validate();
  const HandBoxes h = g.boxes(0.08);
  EXPECT_DOUBLE_EQ(h.fingers[1].min_G.x(), 0.04);
  EXPECT_DOUBLE_EQ(h.fingers[1].max_G.x(), 0.05);
  EXPECT_DOUBLE_EQ(h.fingers[0].max_G.x(), -0.04);
  EXPECT_DOUBLE_EQ(h.closing.max_G.z(), 0.03);  // fingertips at +depth/2
  EXPECT_DOUBLE_EQ(h.palm.max_G.z(), -0.03);
  EXPECT_DOUBLE_EQ(h.palm.min_G.z(), -0.05);
  EXPECT_DOUBLE_EQ(h.closing.max_G.y(), 0.01);
  EXPECT_EQ(g.classify({0, 0, 0}, 0.08), HandRegion::closing);
  EXPECT_EQ(g.classify({0.045, 0, 0.02}, 0.08), HandRegion::finger);
  EXPECT_EQ(g.classify({-0.045, 0, -0.02}, 0.08), HandRegion::finger);
  EXPECT_EQ(g.classify({0, 0, -0.04}, 0.08), HandRegion::palm);
  EXPECT_EQ(g.classify({0, 0, 0.031}, 0.08), HandRegion::outside);
  EXPECT_EQ(g.classify({0, 0, 0.031}, 0.08, 0.002), HandRegion::outside);
  EXPECT_EQ(g.classify({0.039, 0, 0}, 0.08, 0.002), HandRegion::finger);  // grown by 2 mm
  EXPECT_THROW(g.boxes(0.09), InvalidInput);
  EXPECT_THROW(g.boxes(0.0), InvalidInput);
  ParallelJawGripper bad;
  bad.finger_depth = -1;
  try {
    bad.validate();
    FAIL() << "no throw";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("finger_depth"), std::string::npos) << e.what();
  }
  bad = {};
  bad.palm_width = 0.09;
  EXPECT_THROW(bad.validate(), InvalidInput);
}

TEST(GraspCandidates, BoxHandleGraspsAreOnTheHandleAndCollisionFree) {
  const PanScene s;
  GraspOptions o;
  GraspStats stats;
  const auto grasps = generate_grasps(s.target, 1, s.scene, nullptr, o, &stats);
  ASSERT_FALSE(grasps.empty());
  EXPECT_GT(stats.candidates, 1000);
  EXPECT_EQ(stats.accepted, std::int64_t(grasps.size()) + stats.duplicates);
  check_ranked(grasps);
  for (const GraspCandidate& grasp : grasps) check_grasp(grasp, s.target, 1, s.scene, o);
  // Approach from above is preferred: the best grasp points down.
  EXPECT_LT(grasps.front().X_WG.linear().col(2).z(), -0.5);
}

TEST(GraspCandidates, CupByItsHandleOnATable) {
  const LabelledCloud cup = synth_cloud("cup", 3);
  int handle = cup.cloud.label_set.find("handle");
  ASSERT_GE(handle, 0);
  const Aabb box = bounds(cup.cloud);
  SurfelCloud table;
  add_table(table, box.min.z() - 0.004f, box.centre().x(), box.centre().y(), 0.15f);
  const SurfelCloud scene = scene_of(cup.cloud, table);
  GraspOptions o;
  const auto grasps = generate_grasps(cup.cloud, handle, scene, nullptr, o);
  ASSERT_FALSE(grasps.empty());
  check_ranked(grasps);
  for (const GraspCandidate& grasp : grasps) check_grasp(grasp, cup.cloud, handle, scene, o);
}

TEST(GraspCandidates, HammerByItsHandle) {
  const LabelledCloud hammer = synth_cloud("hammer", 1);
  const int handle = hammer.cloud.label_set.find("handle");
  ASSERT_GE(handle, 0);
  const Aabb box = bounds(hammer.cloud);
  SurfelCloud table;
  add_table(table, box.min.z() - 0.004f, box.centre().x(), box.centre().y(), 0.2f);
  const SurfelCloud scene = scene_of(hammer.cloud, table);
  GraspOptions o;
  const auto grasps = generate_grasps(hammer.cloud, handle, scene, nullptr, o);
  ASSERT_FALSE(grasps.empty());
  for (const GraspCandidate& grasp : grasps) check_grasp(grasp, hammer.cloud, handle, scene, o);
}

TEST(GraspCandidates, TooWideObjectGivesNoGrasp) {
  SurfelCloud ball = test::sphere_cloud(3000, 0.06f, 0.003f, {0.f, 0.f, 0.06f});
  ball.labels.assign(ball.size(), 0);
  ball.label_set.add("body");
  SurfelCloud table;
  add_table(table, -0.004f, 0.f, 0.f, 0.15f);
  const SurfelCloud scene = scene_of(ball, table);
  GraspStats stats;
  const auto grasps = generate_grasps(ball, 0, scene, nullptr, GraspOptions{}, &stats);
  EXPECT_TRUE(grasps.empty());
  EXPECT_GT(stats.candidates, 0);
  EXPECT_EQ(stats.accepted, 0);
}

// One frame from 1 m straight above a plane at z = 0.01 (a voxel centre): above the plane is
// free, the plane's voxel layer occupied, below it unknown. The bar floats above it and is not
// in the frame (its voxels are free, as clear_near would make them).
TEST(GraspCandidates, OctreeRejectsFingersInUnknownSpace) {
  SurfelCloud bar = labelled({"body", "handle"});
  add_box(bar, {-0.01f, -0.015f, 0.04f}, {0.01f, 0.015f, 0.10f}, 1);
  const SurfelCloud scene = scene_of(bar, SurfelCloud{});

  OccupancyMapOptions mo;
  mo.resolution = 0.02f;
  mo.workspace_W = WorldBox{{-0.3f, -0.3f, -0.1f}, {0.3f, 0.3f, 0.4f}};
  OccupancyMap octree(mo);
  DepthFrame frame;
  frame.camera =
      look_at(Intrinsics{}, {0.f, 0.f, 1.01f}, {0.f, 0.f, 0.f}, Eigen::Vector3f::UnitY());
  frame.depth.assign(frame.pixels(), 1.0f);  // the plane is 1 m along the camera axis
  InsertOptions io;
  io.stride = 1;
  octree.insert(frame, io);
  ASSERT_EQ(octree.state({0.f, 0.f, 0.1f}), VoxelState::free);
  ASSERT_EQ(octree.state({0.f, 0.f, 0.01f}), VoxelState::occupied);
  ASSERT_EQ(octree.state({0.f, 0.f, -0.03f}), VoxelState::unknown);

  GraspOptions o;
  o.seeds = 100000;  // every surfel: the few on the bar's bottom face must be seeds
  o.tilts = {0.0};   // fewer hands per seed keep the test fast
  o.offsets = {0.0};
  // Whether any sample of the hand's solid boxes (the documented grid: at most half a voxel
  // apart, faces included) is not free.
  const auto blocked = [&](const GraspCandidate& grasp) {
    const HandBoxes hand = o.gripper.boxes(grasp.diagnostics.opening);
    const double step = 0.5 * octree.resolution();
    for (const GripperBox* b : {&hand.fingers[0], &hand.fingers[1], &hand.palm}) {
      const Eigen::Vector3d e = b->max_G - b->min_G;
      const Eigen::Vector3i n = (e / step).array().ceil().cast<int>() + 1;
      for (int i = 0; i < n.x(); ++i)
        for (int j = 0; j < n.y(); ++j)
          for (int k = 0; k < n.z(); ++k) {
            const Eigen::Vector3d f(double(i) / std::max(1, n.x() - 1),
                                    double(j) / std::max(1, n.y() - 1),
                                    double(k) / std::max(1, n.z() - 1));
            const Eigen::Vector3d p_W = grasp.X_WG * (b->min_G + e.cwiseProduct(f));
            if (octree.state(p_W.cast<float>()) != VoxelState::free) return true;
          }
    }
    return false;
  };
  const auto without = generate_grasps(bar, 1, scene, nullptr, o);
  int entering = 0;
  for (const GraspCandidate& grasp : without) entering += blocked(grasp);
  ASSERT_GT(entering, 0) << "the test needs grasps that reach below the plane";

  GraspStats stats;
  const auto with = generate_grasps(bar, 1, scene, &octree, o, &stats);
  ASSERT_FALSE(with.empty());
  EXPECT_GT(stats.octree_blocked, 0);
  for (const GraspCandidate& grasp : with) {
    EXPECT_FALSE(blocked(grasp));
    check_grasp(grasp, bar, 1, scene, o);
  }
}

TEST(GraspCandidates, SameResultOnAnyThreadCountAndRun) {
  const PanScene s;
  GraspOptions o;
  o.seed = 7;
  set_thread_count(1);
  const auto one = generate_grasps(s.target, 1, s.scene, nullptr, o);
  set_thread_count(4);
  const auto four = generate_grasps(s.target, 1, s.scene, nullptr, o);
  const auto again = generate_grasps(s.target, 1, s.scene, nullptr, o);
  set_thread_count(0);
  ASSERT_FALSE(one.empty());
  for (const auto* other : {&four, &again}) {
    ASSERT_EQ(one.size(), other->size());
    for (std::size_t i = 0; i < one.size(); ++i) {
      EXPECT_EQ(one[i].score, (*other)[i].score);
      EXPECT_EQ(one[i].X_WG.matrix(), (*other)[i].X_WG.matrix());
      EXPECT_EQ(one[i].diagnostics.seed_surfel, (*other)[i].diagnostics.seed_surfel);
    }
  }
}

TEST(GraspCandidates, AbsentLabelIsEmptyAndBadLabelThrows) {
  PanScene s;
  s.target.label_set.add("spout");  // a valid label no surfel carries
  EXPECT_TRUE(generate_grasps(s.target, 2, s.scene, nullptr).empty());
  try {
    generate_grasps(s.target, 3, s.scene, nullptr);
    FAIL() << "no throw";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("target_label"), std::string::npos) << e.what();
  }
  EXPECT_THROW(generate_grasps(s.target, -1, s.scene, nullptr), InvalidInput);
  SurfelCloud unlabelled = s.scene;
  EXPECT_THROW(generate_grasps(unlabelled, 0, s.scene, nullptr), InvalidInput);
  GraspOptions o;
  o.friction = 0;
  EXPECT_THROW(generate_grasps(s.target, 1, s.scene, nullptr, o), InvalidInput);
}

}  // namespace
}  // namespace partgrasp
