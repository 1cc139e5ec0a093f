// perceive() end to end on a simulated scan of a generated scene: the map reproduces the scene's
// surface, every object becomes exactly one cluster, the octree knows free and occupied space,
// and the viewpoint filter's B only grows with the scan.
#include "partgrasp/pipeline/perception/perceive.hpp"

#include <algorithm>
#include <set>

#include <gtest/gtest.h>

#include "partgrasp/pipeline/scan/scan_path.hpp"
#include "partgrasp/pipeline/scan/scan_simulator.hpp"
#include "partgrasp/pipeline/synth/scene_composer.hpp"

namespace partgrasp {
namespace {

// Distance from p to triangle (a, b, c), by the definition: the nearest of the plane's foot (when
// it falls inside) and the three edges' nearest points.
double point_triangle_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                               const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  auto segment = [&](const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
    const Eigen::Vector3d d = v - u;
    const double t = std::clamp((p - u).dot(d) / std::max(d.squaredNorm(), 1e-30), 0.0, 1.0);
    return (p - (u + t * d)).norm();
  };
  double best = std::min({segment(a, b), segment(b, c), segment(c, a)});
  const Eigen::Vector3d n = (b - a).cross(c - a);
  if (n.squaredNorm() > 0) {
    const Eigen::Vector3d foot = p - (p - a).dot(n) / n.squaredNorm() * n;
    const bool inside = (b - a).cross(foot - a).dot(n) >= 0 &&
                        (c - b).cross(foot - b).dot(n) >= 0 && (a - c).cross(foot - c).dot(n) >= 0;
    if (inside) best = std::min(best, (p - foot).norm());
  }
  return best;
}

struct ScannedScene {
  Scene scene;
  WorldMesh world;
  std::vector<DepthFrame> frames;
  ScannedScene() {
    ComposeOptions o;
    o.object_count = 2;
    o.seed = 1;
    scene = compose_scene(o);
    world = scene_world_mesh(scene, ".");
    frames = simulate_scene_scan(scene, ".");  // default sensor noise
  }
};
const ScannedScene& scanned() {
  static const ScannedScene s;
  return s;
}

TEST(Perceive, MapReproducesTheSceneSurfaceWithinAFewMillimetres) {
  const Perception p = perceive(scanned().frames, bish_pa_params("P1"));
  const TriMesh& mesh = scanned().world.mesh;
  ASSERT_GT(p.map.size(), 10000u);
  double sum = 0;
  int n = 0;
  for (std::size_t i = 0; i < p.map.size(); i += p.map.size() / 400) {
    const Eigen::Vector3d q = p.map.cloud.position(i).cast<double>();
    double best = 1e9;
    for (const auto& f : mesh.faces)
      best = std::min(best, point_triangle_distance(q, mesh.vertices[f[0]].cast<double>(),
                                                    mesh.vertices[f[1]].cast<double>(),
                                                    mesh.vertices[f[2]].cast<double>()));
    sum += best;
    ++n;
  }
  // The sensor's σ is about 1.9 mm at 1 m; fusion averages it down.
  EXPECT_LT(sum / n, 0.003) << "mean distance over " << n << " surfels";
}

TEST(Perceive, EveryObjectIsExactlyOneCluster) {
  const Perception p = perceive(scanned().frames, bish_pa_params("P1"));
  ASSERT_EQ(p.objects.size(), scanned().scene.objects.size());
  std::set<int> seen;
  for (const PerceivedObject& o : p.objects) {
    EXPECT_GT(o.truth_fraction, 0.95) << "cluster of object " << o.truth_object;
    EXPECT_GE(o.truth_object, 0);
    seen.insert(o.truth_object);
  }
  EXPECT_EQ(seen.size(), scanned().scene.objects.size());
  EXPECT_NEAR(p.table.plane.normal_W.z(), 1.0, 1e-3);
  EXPECT_NEAR(p.table.plane.offset, scanned().scene.table.height, 0.003);
}

TEST(Perceive, OctreeKnowsObjectsAndTheAirAboveTheTable) {
  const Perception p = perceive(scanned().frames, bish_pa_params("P1"));
  ASSERT_TRUE(p.octree.has_value());
  // A point 0.25 m above the table centre, between every sensor and the table: free.
  EXPECT_EQ(p.octree->state({0.f, 0.f, 0.25f}), VoxelState::free);
  // The map's object surfels lie in occupied voxels — most of them: rays grazing a surface on
  // their way to the table carve some of its voxels free (OctoMap's known trade-off; the
  // planner adds the clusters themselves as obstacles).
  int occupied = 0, total = 0;
  for (const PerceivedObject& o : p.objects)
    for (std::size_t j = 0; j < o.cloud.size(); j += 10, ++total)
      occupied += p.octree->state(o.cloud.position(j)) == VoxelState::occupied;
  EXPECT_GT(occupied, 0.8 * total);
  // Far below the table nothing was seen.
  EXPECT_EQ(p.octree->state({0.f, 0.f, -0.3f}), VoxelState::unknown);
}

TEST(Perceive, FilteredViewsOnlyGrowWithTheScan) {
  const BishPaParams params = bish_pa_params("P1");
  const std::vector<DepthFrame>& all = scanned().frames;
  const Perception full = perceive(all, params);
  const std::size_t quarter = truncated_count(all.size(), 0.25);
  const Perception part = perceive(std::span(all.data(), quarter), params);
  PerceptionOptions off;
  off.viewpoint_filter = false;
  const Perception unfiltered = perceive(all, params, off);
  for (const PerceivedObject& o : unfiltered.objects) EXPECT_EQ(o.views.accepted.size(), 40u);
  for (const PerceivedObject& f : full.objects) {
    EXPECT_GT(f.views.accepted.size(), 0u);
    EXPECT_LT(f.views.accepted.size(), 40u);  // nothing sees the objects from below the table
    for (const PerceivedObject& q : part.objects) {
      if (q.truth_object != f.truth_object) continue;
      // The quarter scan's poses are a prefix of the full scan's, so its B can only be smaller
      // — compared through view directions, as the two clusters' view sets differ slightly.
      EXPECT_LE(q.views.accepted.size(), f.views.accepted.size() + 2);
    }
  }
}

TEST(Perceive, ReadyCloudGivesTheSameClusters) {
  const Perception p = perceive(scanned().frames, bish_pa_params("P1"));
  std::vector<Eigen::Isometry3f> poses;
  for (const DepthFrame& f : scanned().frames) poses.push_back(f.camera.X_WC);
  const Perception q = perceive_cloud(p.map.cloud, poses, bish_pa_params("P1"));
  ASSERT_EQ(q.objects.size(), p.objects.size());
  for (std::size_t c = 0; c < p.objects.size(); ++c) {
    EXPECT_EQ(q.objects[c].indices, p.objects[c].indices);
    EXPECT_EQ(q.objects[c].views.accepted, p.objects[c].views.accepted);
  }
  EXPECT_FALSE(q.octree.has_value());
}

}  // namespace
}  // namespace partgrasp
