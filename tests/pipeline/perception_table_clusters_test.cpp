// find_table and extract_objects on synthetic tabletop clouds: a noisy plane with outliers and
// sampled builtin shapes placed on it, checked against the known plane and the known owner of
// every surfel.
#include "partgrasp/pipeline/perception/table_clusters.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "partgrasp/engine/builtin_shapes.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/mesh_to_surfels.hpp"
#include "partgrasp/engine/random.hpp"
#include "partgrasp/engine/threads.hpp"

namespace partgrasp {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Standard normal draw (Box-Muller) from the fixed generator.
double gaussian(SplitMix64& rng) {
  const double u1 = 1.0 - rng.uniform(), u2 = rng.uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

// A scene with the owner of every surfel: -1 table, -2 outlier, k >= 0 object k.
struct Scene {
  SurfelCloud cloud;
  std::vector<int> owner;
  void add(const Eigen::Vector3f& p, const Eigen::Vector3f& n, int who) {
    cloud.push_back(p, n, 0.004f);
    owner.push_back(who);
  }
};

// A table of size 2 hx × 2 hy with its top through (0, 0, height) and normal `n_table`, noise
// sigma along the normal.
void add_table(Scene& s, int count, float hx, float hy, float height,
               const Eigen::Vector3f& n_table, float sigma, std::uint64_t seed) {
  SplitMix64 rng(seed, 1);
  const Eigen::Quaternionf q =
      Eigen::Quaternionf::FromTwoVectors(Eigen::Vector3f::UnitZ(), n_table);
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3f local(float(rng.uniform(-hx, hx)), float(rng.uniform(-hy, hy)),
                                float(sigma * gaussian(rng)));
    s.add(q * local + Eigen::Vector3f(0, 0, height), n_table, -1);
  }
}

struct Placed {
  std::string shape;
  float x, y, yaw;
};

void add_object(Scene& s, const Placed& p, int who, float table_z, std::size_t count,
                std::uint64_t seed) {
  const SurfelCloud c = sample_surfels(make_builtin_shape(p.shape), count, seed);
  const Eigen::Matrix3f R = Eigen::AngleAxisf(p.yaw, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  for (std::size_t i = 0; i < c.size(); ++i)
    s.add(R * c.position(i) + Eigen::Vector3f(p.x, p.y, table_z), R * c.normal(i), who);
}

// Footprint radius of each builtin shape about its axis (the mug's handle reaches 8.1 cm).
float footprint(const std::string& shape) {
  if (shape == "box") return 0.05f;
  if (shape == "mug") return 0.082f;
  return 0.05f;  // sphere
}

// Random placements of the shapes on [-0.4, 0.4] × [-0.25, 0.25], at least `gap` apart.
std::vector<Placed> place(const std::vector<std::string>& shapes, float gap, std::uint64_t seed) {
  SplitMix64 rng(seed, 7);
  for (int attempt = 0; attempt < 100000; ++attempt) {
    std::vector<Placed> out;
    for (const std::string& sh : shapes)
      out.push_back({sh, float(rng.uniform(-0.4, 0.4)), float(rng.uniform(-0.25, 0.25)),
                     float(rng.uniform(0, 2 * kPi))});
    bool ok = true;
    for (std::size_t i = 0; i < out.size() && ok; ++i)
      for (std::size_t j = i + 1; j < out.size() && ok; ++j)
        ok = std::hypot(out[i].x - out[j].x, out[i].y - out[j].y) >=
             footprint(out[i].shape) + footprint(out[j].shape) + gap;
    if (ok) return out;
  }
  throw std::runtime_error("no placement");
}

// Outliers in the air around the table, kept only farther than 6 cm from every object's
// footprint cylinder, so that none can join an object's cluster.
void add_outliers(Scene& s, int count, const std::vector<Placed>& objects, float table_z,
                  std::uint64_t seed) {
  SplitMix64 rng(seed, 3);
  int added = 0;
  while (added < count) {
    const Eigen::Vector3f p(float(rng.uniform(-0.6, 0.6)), float(rng.uniform(-0.4, 0.4)),
                            table_z + float(rng.uniform(-0.3, 0.4)));
    bool far = true;
    for (const Placed& o : objects)
      far = far && std::hypot(p.x() - o.x, p.y() - o.y) > footprint(o.shape) + 0.06f;
    if (!far) continue;
    s.add(p, Eigen::Vector3f::UnitX(), -2);
    ++added;
  }
}

double angle_deg(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return std::acos(std::clamp(double(a.normalized().dot(b.normalized())), -1.0, 1.0)) * 180 / kPi;
}

TEST(FindTable, NoisyPlaneWithOutliersAndObjects) {
  for (const Eigen::Vector3f& n_true :
       {Eigen::Vector3f(0, 0, 1), Eigen::Vector3f(0.08f, -0.05f, 1).normalized()}) {
    Scene s;
    const float z = 0.75f;
    add_table(s, 30000, 0.5f, 0.35f, z, n_true, 0.003f, 11);
    const std::vector<Placed> objects = place({"box", "mug"}, 0.05f, 5);
    for (std::size_t k = 0; k < objects.size(); ++k) add_object(s, objects[k], int(k), z, 3000, k);
    add_outliers(s, 3000, objects, z, 13);
    const TableFit fit = find_table(s.cloud);
    EXPECT_LT(angle_deg(fit.plane.normal_W, n_true), 1.0);
    // The true plane passes through (0, 0, z): offset = -n·(0, 0, z).
    EXPECT_NEAR(fit.plane.offset, -n_true.z() * z, 0.002);
    EXPECT_GT(fit.plane.normal_W.z(), 0.f);
    std::size_t table_inliers = 0;
    for (std::int32_t i : fit.inliers) {
      table_inliers += s.owner[std::size_t(i)] == -1;
      // Every inlier is within the threshold of the fitted plane (the definition).
      ASSERT_LE(std::abs(fit.plane.signed_distance(s.cloud.position(std::size_t(i)))), 0.02f);
    }
    EXPECT_GE(double(table_inliers), 0.95 * 30000);
    EXPECT_TRUE(std::is_sorted(fit.inliers.begin(), fit.inliers.end()));
  }
}

TEST(FindTable, ExpectedNormalRejectsAWall) {
  // A wall with more surfels than the table: without the normal test it wins.
  Scene s;
  add_table(s, 10000, 0.5f, 0.35f, 0.f, Eigen::Vector3f::UnitZ(), 0.002f, 1);
  SplitMix64 rng(2);
  for (int i = 0; i < 15000; ++i)
    s.add({float(rng.uniform(-0.5, 0.5)), 0.4f, float(rng.uniform(0, 0.8))},
          -Eigen::Vector3f::UnitY(), -2);
  const TableFit table = find_table(s.cloud);
  EXPECT_LT(angle_deg(table.plane.normal_W, Eigen::Vector3f::UnitZ()), 1.0);
  TableOptions any;
  any.expected_normal_W.reset();
  const TableFit wall = find_table(s.cloud, any);
  EXPECT_LT(angle_deg(wall.plane.normal_W.cwiseAbs(), Eigen::Vector3f::UnitY()), 1.0);
  EXPECT_GE(wall.inliers.size(), 15000u);
}

TEST(FindTable, Errors) {
  SurfelCloud empty;
  EXPECT_THROW(find_table(empty), NoSolution);
  Scene s;
  add_table(s, 1000, 0.5f, 0.5f, 0.f, Eigen::Vector3f::UnitX(), 0.001f, 3);  // a wall only
  EXPECT_THROW(find_table(s.cloud), NoSolution);
  TableOptions bad;
  bad.distance_threshold = 0.f;
  EXPECT_THROW(find_table(s.cloud, bad), InvalidInput);
  SurfelCloud nan = s.cloud;
  nan.positions[4] = std::nanf("");
  EXPECT_THROW(find_table(nan), InvalidInput);
}

// Each object is exactly one cluster, each cluster holds surfels of one object only, and no
// table or outlier surfel is in any cluster.
void expect_one_cluster_per_object(const Scene& s, const ObjectClusters& r, int objects) {
  ASSERT_EQ(int(r.clusters.size()), objects);
  ASSERT_EQ(r.indices.size(), r.clusters.size());
  std::set<int> seen;
  for (std::size_t c = 0; c < r.indices.size(); ++c) {
    const auto& idx = r.indices[c];
    ASSERT_FALSE(idx.empty());
    EXPECT_TRUE(std::is_sorted(idx.begin(), idx.end()));
    const int who = s.owner[std::size_t(idx.front())];
    EXPECT_GE(who, 0) << "cluster " << c;
    for (std::int32_t i : idx) ASSERT_EQ(s.owner[std::size_t(i)], who) << "cluster " << c;
    EXPECT_TRUE(seen.insert(who).second) << "object " << who << " split";
    // The cluster cloud is the indexed subset with its attributes.
    ASSERT_EQ(r.clusters[c].size(), idx.size());
    for (std::size_t k = 0; k < idx.size(); k += 97) {
      EXPECT_EQ(r.clusters[c].position(k), s.cloud.position(std::size_t(idx[k])));
      EXPECT_EQ(r.clusters[c].normal(k), s.cloud.normal(std::size_t(idx[k])));
    }
    // Every surfel of the object that stands clearly above the table is in its cluster.
    std::size_t expected = 0;
    for (std::size_t i = 0; i < s.owner.size(); ++i)
      expected += s.owner[i] == who && r.table.plane.signed_distance(s.cloud.position(i)) > 0.021f;
    EXPECT_GE(idx.size(), expected);
  }
  for (std::size_t c = 1; c < r.indices.size(); ++c)
    EXPECT_GE(r.indices[c - 1].size(), r.indices[c].size());  // sorted by size
}

TEST(ExtractObjects, OneClusterPerObjectOverRandomPlacements) {
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    Scene s;
    const float z = 0.7f;
    add_table(s, 25000, 0.5f, 0.35f, z, Eigen::Vector3f::UnitZ(), 0.002f, seed);
    const std::vector<Placed> objects = place({"box", "mug", "sphere"}, 0.05f, seed);
    for (std::size_t k = 0; k < objects.size(); ++k)
      add_object(s, objects[k], int(k), z, 2500, 100 * seed + k);
    add_outliers(s, 400, objects, z, seed);
    ObjectOptions o;
    o.table.seed = seed;
    const ObjectClusters r = extract_objects(s.cloud, o);
    SCOPED_TRACE("seed " + std::to_string(seed));
    expect_one_cluster_per_object(s, r, 3);
  }
}

TEST(ExtractObjects, TouchingObjectsMerge) {
  // Two boxes 1 cm apart (less than the 2 cm tolerance) come out as one cluster, by design:
  // Euclidean clustering cannot tell touching objects apart.
  Scene s;
  add_table(s, 20000, 0.5f, 0.35f, 0.f, Eigen::Vector3f::UnitZ(), 0.002f, 4);
  add_object(s, {"box", 0.f, 0.f, 0.f}, 0, 0.f, 2000, 1);
  add_object(s, {"box", 0.09f, 0.f, 0.f}, 1, 0.f, 2000, 2);  // boxes are 8 cm long in x
  add_object(s, {"sphere", -0.3f, 0.2f, 0.f}, 2, 0.f, 2000, 3);
  const ObjectClusters r = extract_objects(s.cloud);
  ASSERT_EQ(r.clusters.size(), 2u);
  std::set<int> owners;
  for (std::int32_t i : r.indices[0]) owners.insert(s.owner[std::size_t(i)]);
  EXPECT_EQ(owners, (std::set<int>{0, 1}));
}

TEST(ExtractObjects, SameResultOnAnyThreadCountAndRun) {
  Scene s;
  add_table(s, 20000, 0.5f, 0.35f, 0.f, Eigen::Vector3f::UnitZ(), 0.003f, 9);
  const std::vector<Placed> objects = place({"box", "mug", "sphere"}, 0.05f, 9);
  for (std::size_t k = 0; k < objects.size(); ++k) add_object(s, objects[k], int(k), 0.f, 2000, k);
  add_outliers(s, 300, objects, 0.f, 9);
  std::vector<ObjectClusters> runs;
  for (int threads : {1, 2, 4, 1}) {
    set_thread_count(threads);
    runs.push_back(extract_objects(s.cloud));
  }
  set_thread_count(0);
  for (std::size_t k = 1; k < runs.size(); ++k) {
    EXPECT_EQ(runs[k].indices, runs[0].indices);
    EXPECT_EQ(runs[k].table.inliers, runs[0].table.inliers);
    EXPECT_EQ(runs[k].table.plane.normal_W, runs[0].table.plane.normal_W);
    EXPECT_EQ(runs[k].table.plane.offset, runs[0].table.plane.offset);
    EXPECT_EQ(runs[k].table.iterations, runs[0].table.iterations);
  }
  // Without voxelisation the clusters are the same objects.
  ObjectOptions raw;
  raw.voxel_leaf = 0.f;
  expect_one_cluster_per_object(s, extract_objects(s.cloud, raw), 3);
}

// A flat object (a 2.4 cm tall slab, like a hammer lying on its side) on a table of noise σ:
// the automatic cut is 4 σ̂ (floored), so the cluster keeps the slab's surfels from there up —
// the paper's 2 cm band would keep only its top 4 mm.
TEST(ExtractObjects, FlatObjectsKeepTheirLowerPart) {
  for (const float sigma : {0.0005f, 0.003f}) {
    Scene s;
    add_table(s, 20000, 0.4f, 0.3f, 0.f, Eigen::Vector3f::UnitZ(), sigma, 21);
    // The slab's sides, 12 cm × 4 cm × 2.4 cm, sampled every 2 mm.
    for (float z = 0.001f; z <= 0.024f; z += 0.002f)
      for (float x = -0.06f; x <= 0.06f; x += 0.002f) {
        s.add({x, -0.02f, z}, -Eigen::Vector3f::UnitY(), 0);
        s.add({x, 0.02f, z}, Eigen::Vector3f::UnitY(), 0);
      }
    for (float y = -0.02f; y <= 0.02f; y += 0.002f)
      for (float x = -0.06f; x <= 0.06f; x += 0.002f) s.add({x, y, 0.024f}, {0, 0, 1}, 0);

    const ObjectClusters r = extract_objects(s.cloud);
    SCOPED_TRACE("sigma " + std::to_string(sigma));
    EXPECT_NEAR(r.table_sigma, sigma, 0.25 * sigma);
    const float expected = std::clamp(4.f * r.table_sigma, 0.008f, 0.02f);
    EXPECT_FLOAT_EQ(r.min_height, expected);
    ASSERT_EQ(r.clusters.size(), 1u);
    // Exactly the slab's surfels above the cut, no table surfel.
    std::size_t above = 0;
    for (std::size_t i = 0; i < s.cloud.size(); ++i)
      if (s.owner[i] == 0 && s.cloud.position(i).z() > expected) ++above;
    EXPECT_EQ(r.clusters[0].size(), above);
    for (std::int32_t i : r.indices[0]) EXPECT_EQ(s.owner[std::size_t(i)], 0);

    // An explicit height is taken as given.
    ObjectOptions o;
    o.min_height = 0.02f;
    const ObjectClusters paper = extract_objects(s.cloud, o);
    EXPECT_FLOAT_EQ(paper.min_height, 0.02f);
    ASSERT_EQ(paper.clusters.size(), 1u);
    std::size_t above_2cm = 0;
    for (std::size_t i = 0; i < s.cloud.size(); ++i)
      if (s.owner[i] == 0 && s.cloud.position(i).z() > 0.02f) ++above_2cm;
    EXPECT_EQ(paper.clusters[0].size(), above_2cm);
    EXPECT_LT(above_2cm, above);
  }
}

TEST(ExtractObjects, ObjectsBesideTheTableAreDropped) {
  Scene s;
  add_table(s, 20000, 0.3f, 0.3f, 0.f, Eigen::Vector3f::UnitZ(), 0.002f, 5);
  add_object(s, {"box", 0.f, 0.f, 0.f}, 0, 0.f, 2000, 1);
  add_object(s, {"sphere", 0.5f, 0.f, 0.f}, 1, 0.f, 2000, 2);  // floating beside the table
  ObjectOptions o;
  EXPECT_EQ(extract_objects(s.cloud, o).clusters.size(), 1u);
  o.within_table_extent = false;
  EXPECT_EQ(extract_objects(s.cloud, o).clusters.size(), 2u);
  o.min_cluster_points = 100000;
  EXPECT_TRUE(extract_objects(s.cloud, o).clusters.empty());
}

// A scene of about 200k surfels, the size of a fused tabletop map (its time: bench_perception).
TEST(ExtractObjects, TwoHundredThousandSurfels) {
  Scene s;
  add_table(s, 170000, 0.6f, 0.4f, 0.75f, Eigen::Vector3f::UnitZ(), 0.002f, 21);
  const std::vector<Placed> objects = place({"box", "mug", "sphere"}, 0.05f, 21);
  for (std::size_t k = 0; k < objects.size(); ++k)
    add_object(s, objects[k], int(k), 0.75f, 10000, k);
  const ObjectClusters r = extract_objects(s.cloud);
  expect_one_cluster_per_object(s, r, 3);
}

}  // namespace
}  // namespace partgrasp
