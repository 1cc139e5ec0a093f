#include "partgrasp/engine/normalize.hpp"

#include <algorithm>
#include <limits>

#include <gtest/gtest.h>

#include "partgrasp/engine/builtin_shapes.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/mesh_to_surfels.hpp"

namespace partgrasp {
namespace {

float max_distance(const SurfelCloud& cloud, const Eigen::Vector3f& centre) {
  float d = 0.f;
  for (std::size_t i = 0; i < cloud.size(); ++i)
    d = std::max(d, (cloud.position(i) - centre).norm());
  return d;
}

// An off-centre mug, so centroid and box centre differ and the translation matters.
SurfelCloud test_cloud() {
  TriMesh mug = make_builtin_shape("mug");
  for (auto& v : mug.vertices) v += Eigen::Vector3f(0.3f, -0.2f, 0.75f);
  return vertex_surfels(mug, 0.002f);
}

TEST(Normalize, CentroidAndUnitBoundingSphere) {
  const SurfelCloud original = test_cloud();
  SurfelCloud cloud = original;
  const Similarity s = normalize(cloud);
  EXPECT_LT(centroid(cloud).norm(), 1e-6f);
  EXPECT_NEAR(max_distance(cloud, Eigen::Vector3f::Zero()), 1.f, 1e-5f);
  // Radii scale with the points; normals keep their direction.
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    EXPECT_NEAR(cloud.radii[i], original.radii[i] * s.scale, 1e-7f);
    EXPECT_EQ(cloud.normal(i), original.normal(i));
  }
  EXPECT_NO_THROW(validate(cloud));
}

TEST(Normalize, BoxCentreAndHalfDiagonalTarget) {
  SurfelCloud cloud = test_cloud();
  NormalizeOptions options;
  options.centre = NormalizeCentre::kBoxCentre;
  options.size = NormalizeSize::kHalfDiagonal;
  options.target = 0.25f;
  normalize(cloud, options);
  const Aabb box = bounds(cloud);
  EXPECT_LT(box.centre().norm(), 1e-6f);
  EXPECT_NEAR(box.half_diagonal(), 0.25f, 1e-6f);
}

TEST(Normalize, BoxCentreWithMaxDistance) {
  SurfelCloud cloud = test_cloud();
  NormalizeOptions options;
  options.centre = NormalizeCentre::kBoxCentre;
  options.target = 2.f;
  normalize(cloud, options);
  EXPECT_LT(bounds(cloud).centre().norm(), 1e-5f);
  EXPECT_NEAR(max_distance(cloud, Eigen::Vector3f::Zero()), 2.f, 1e-5f);
}

TEST(Normalize, InverseRestoresTheCloud) {
  const SurfelCloud original = test_cloud();
  SurfelCloud cloud = original;
  const Similarity s = normalize(cloud);
  apply(invert(s), cloud);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    EXPECT_LT((cloud.position(i) - original.position(i)).norm(), 1e-6f) << "surfel " << i;
    EXPECT_NEAR(cloud.radii[i], original.radii[i], 1e-9f);
  }
}

TEST(Normalize, MeshMatchesItsVertexCloud) {
  TriMesh mesh = make_builtin_shape("torus");
  SurfelCloud cloud = vertex_surfels(mesh);
  const Similarity from_mesh = normalize(mesh);
  const Similarity from_cloud = normalize(cloud);
  EXPECT_FLOAT_EQ(from_mesh.scale, from_cloud.scale);
  EXPECT_LT((from_mesh.translation - from_cloud.translation).norm(), 1e-6f);
  for (std::size_t i = 0; i < mesh.num_vertices(); ++i)
    EXPECT_EQ(mesh.vertices[i], cloud.position(i));
  // The torus vertices are symmetric about (0, 0, 0.015), and the farthest are those of the
  // outer equator, at 0.04 + 0.015 m from it.
  EXPECT_NEAR(1.f / from_mesh.scale, 0.055f, 1e-6f);
}

TEST(Normalize, ComposeAndApplyAgree) {
  Similarity a{{1.f, 2.f, 3.f}, 2.f}, b{{-0.5f, 0.f, 4.f}, 0.25f};
  const Eigen::Vector3f p(0.3f, -0.7f, 1.1f);
  EXPECT_LT((compose(a, b).apply(p) - b.apply(a.apply(p))).norm(), 1e-6f);
  EXPECT_LT((compose(a, invert(a)).apply(p) - p).norm(), 1e-6f);
  const Similarity identity = compose(invert(b), b);
  EXPECT_NEAR(identity.scale, 1.f, 1e-7f);
  EXPECT_LT(identity.translation.norm(), 1e-6f);
}

TEST(Normalize, RejectsEmptyDegenerateAndBadTargets) {
  SurfelCloud empty_cloud;
  TriMesh empty_mesh;
  EXPECT_THROW(normalize(empty_cloud), InvalidInput);
  EXPECT_THROW(normalize(empty_mesh), InvalidInput);
  SurfelCloud point;
  point.push_back({1, 2, 3}, Eigen::Vector3f::UnitZ(), 0.01f);
  point.push_back({1, 2, 3}, Eigen::Vector3f::UnitZ(), 0.01f);
  EXPECT_THROW(normalize(point), InvalidInput);  // size 0
  SurfelCloud cloud = test_cloud();
  NormalizeOptions options;
  options.target = 0.f;
  EXPECT_THROW(normalize(cloud, options), InvalidInput);
  options.target = std::numeric_limits<float>::infinity();
  EXPECT_THROW(normalize(cloud, options), InvalidInput);
  cloud.positions[7] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(normalize(cloud), InvalidInput);
}

TEST(Normalize, RejectsBadSimilarity) {
  SurfelCloud cloud = test_cloud();
  EXPECT_THROW(apply(Similarity{Eigen::Vector3f::Zero(), 0.f}, cloud), InvalidInput);
  EXPECT_THROW(apply(Similarity{Eigen::Vector3f::Zero(), -1.f}, cloud), InvalidInput);
  EXPECT_THROW(invert(Similarity{Eigen::Vector3f::Constant(NAN), 1.f}), InvalidInput);
}

}  // namespace
}  // namespace partgrasp
