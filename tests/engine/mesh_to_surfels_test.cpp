#include "partgrasp/engine/mesh_to_surfels.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <vector>

#include <Eigen/Geometry>

#include <gtest/gtest.h>

#include "partgrasp/engine/builtin_shapes.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/threads.hpp"

namespace partgrasp {
namespace {

double face_area(const TriMesh& mesh, std::size_t f) {
  const auto& t = mesh.faces[f];
  const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>();
  return 0.5 * (mesh.vertices[t[1]].cast<double>() - a)
                   .cross(mesh.vertices[t[2]].cast<double>() - a)
                   .norm();
}

// Barycentric weights (w0, w1, w2) of p's projection onto face f, and p's distance to its plane.
struct OnFace {
  Eigen::Vector3d weights;
  double plane_distance;
};
OnFace locate(const TriMesh& mesh, std::size_t f, const Eigen::Vector3f& p_f) {
  const auto& t = mesh.faces[f];
  const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>();
  const Eigen::Vector3d e1 = mesh.vertices[t[1]].cast<double>() - a;
  const Eigen::Vector3d e2 = mesh.vertices[t[2]].cast<double>() - a;
  const Eigen::Vector3d d = p_f.cast<double>() - a;
  Eigen::Matrix<double, 3, 2> E;
  E << e1, e2;
  const Eigen::Vector2d uv = (E.transpose() * E).ldlt().solve(E.transpose() * d);
  return {{1.0 - uv.x() - uv.y(), uv.x(), uv.y()}, (E * uv - d).norm()};
}

TriMesh one_triangle() {
  TriMesh mesh;
  mesh.vertices = {{0, 0, 0}, {0.3f, 0, 0}, {0.05f, 0.2f, 0.1f}};
  mesh.faces = {{0, 1, 2}};
  return mesh;
}

template <typename T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

// --- vertex_surfels
// -------------------------------------------------------------------------------

TEST(VertexSurfels, OneSurfelPerVertexWithVertexNormalAndFaceDerivedLabel) {
  const TriMesh mesh = make_builtin_shape("mug");
  const SurfelCloud cloud = vertex_surfels(mesh, 0.004f);
  ASSERT_EQ(cloud.size(), mesh.num_vertices());
  EXPECT_NO_THROW(validate(cloud));
  const auto normals = vertex_normals(mesh);
  const auto labels = vertex_labels_from_faces(mesh);
  EXPECT_EQ(cloud.labels, labels);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    EXPECT_EQ(cloud.position(i), mesh.vertices[i]);
    EXPECT_EQ(cloud.normal(i), normals[i]);
    EXPECT_EQ(cloud.radii[i], 0.004f);
  }
  ASSERT_EQ(cloud.label_set.size(), 2);
  EXPECT_EQ(cloud.label_set.entries[1].name, "handle");
  EXPECT_FALSE(cloud.has_colors());
}

TEST(VertexSurfels, PrefersVertexLabelsAndCopiesColours) {
  TriMesh mesh = one_triangle();
  mesh.face_labels = {0};
  mesh.vertex_labels = {1, -1, 0};
  mesh.vertex_colors = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  const SurfelCloud cloud = vertex_surfels(mesh);
  EXPECT_EQ(cloud.labels, mesh.vertex_labels);
  EXPECT_EQ(cloud.colors, mesh.vertex_colors);
  EXPECT_EQ(cloud.radii[0], 0.01f);  // the paper's default radius
}

TEST(VertexSurfels, NoLabelsWithoutMeshLabels) {
  EXPECT_FALSE(vertex_surfels(one_triangle()).has_labels());
}

TEST(VertexSurfels, RejectsBadRadius) {
  EXPECT_THROW(vertex_surfels(one_triangle(), 0.f), InvalidInput);
  EXPECT_THROW(vertex_surfels(one_triangle(), -1.f), InvalidInput);
  EXPECT_THROW(vertex_surfels(one_triangle(), std::numeric_limits<float>::quiet_NaN()),
               InvalidInput);
}

// --- sample_surfels
// -------------------------------------------------------------------------------

TEST(SampleSurfels, CountsPerSideAndPerFaceFollowArea) {
  const TriMesh box = make_builtin_shape("box");
  constexpr std::size_t M = 60000;
  const SurfelSamples s = sample_surfels_with_faces(box, M, 7);
  ASSERT_EQ(s.cloud.size(), M);
  ASSERT_EQ(s.faces.size(), M);

  double total = 0.0;
  std::vector<double> side_area(6, 0.0), face_area_of(box.num_faces());
  for (std::size_t f = 0; f < box.num_faces(); ++f) {
    face_area_of[f] = face_area(box, f);
    total += face_area_of[f];
    side_area[box.face_labels[f]] += face_area_of[f];
  }
  // The box's sides, analytically: 2·(0.06·0.04 + 0.08·0.04 + 0.08·0.06) m².
  EXPECT_NEAR(total, 0.0208, 1e-7);

  std::vector<double> side_count(6, 0.0), face_count(box.num_faces(), 0.0);
  for (std::size_t i = 0; i < M; ++i) {
    ASSERT_GE(s.faces[i], 0);
    ASSERT_LT(std::size_t(s.faces[i]), box.num_faces());
    EXPECT_EQ(s.cloud.labels[i], box.face_labels[s.faces[i]]);
    side_count[s.cloud.labels[i]] += 1;
    face_count[s.faces[i]] += 1;
  }
  auto chi_square = [&](const std::vector<double>& observed, const std::vector<double>& area) {
    double chi2 = 0.0;
    for (std::size_t g = 0; g < observed.size(); ++g) {
      const double expected = M * area[g] / total;
      chi2 += (observed[g] - expected) * (observed[g] - expected) / expected;
    }
    return chi2;
  };
  // 5 degrees of freedom: P(chi² > 25) ≈ 1e-4. 415: mean 415, sd ≈ 29, bound ≈ mean + 6 sd.
  EXPECT_LT(chi_square(side_count, side_area), 25.0);
  EXPECT_LT(chi_square(face_count, face_area_of), 590.0);
}

TEST(SampleSurfels, PointsLieOnTheirFacesWithFaceNormalAndRadiusRule) {
  const TriMesh mug = make_builtin_shape("mug");
  constexpr std::size_t M = 20000;
  const SurfelSamples s = sample_surfels_with_faces(mug, M, 123, 1.5f);
  EXPECT_NO_THROW(validate(s.cloud));
  double total = 0.0;
  for (std::size_t f = 0; f < mug.num_faces(); ++f) total += face_area(mug, f);
  const float radius = static_cast<float>(1.5 * std::sqrt(total / (std::numbers::pi * M)));
  for (std::size_t i = 0; i < M; ++i) {
    const std::size_t f = s.faces[i];
    const OnFace on = locate(mug, f, s.cloud.position(i));
    EXPECT_LT(on.plane_distance, 1e-6) << "sample " << i;
    EXPECT_GE(on.weights.minCoeff(), -1e-4) << "sample " << i;
    EXPECT_LE(on.weights.maxCoeff(), 1.0 + 1e-4) << "sample " << i;
    const auto& t = mug.faces[f];
    const Eigen::Vector3f n = (mug.vertices[t[1]] - mug.vertices[t[0]])
                                  .cross(mug.vertices[t[2]] - mug.vertices[t[0]])
                                  .normalized();
    EXPECT_LT((s.cloud.normal(i) - n).norm(), 1e-5f) << "sample " << i;
    EXPECT_FLOAT_EQ(s.cloud.radii[i], radius);
    EXPECT_EQ(s.cloud.labels[i], mug.face_labels[f]);
  }
  EXPECT_EQ(s.cloud.label_set.size(), 2);
}

TEST(SampleSurfels, UniformWithinATriangle) {
  // Uniform on the triangle: each barycentric weight has mean 1/3 (sd 1/sqrt(18)), and the corner
  // triangle where a weight exceeds 1/2 holds a quarter of the area. The naive (u, v) rule
  // without the square root would crowd corner 0.
  const TriMesh mesh = one_triangle();
  constexpr std::size_t M = 20000;
  const SurfelCloud cloud = sample_surfels(mesh, M, 99);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d corner_fraction = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < M; ++i) {
    const Eigen::Vector3d w = locate(mesh, 0, cloud.position(i)).weights;
    mean += w / double(M);
    for (int k = 0; k < 3; ++k) corner_fraction[k] += w[k] > 0.5 ? 1.0 / M : 0.0;
  }
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(mean[k], 1.0 / 3.0, 0.01) << "corner " << k;        // 6 sd
    EXPECT_NEAR(corner_fraction[k], 0.25, 0.02) << "corner " << k;  // 6.5 sd
  }
}

TEST(SampleSurfels, SameSeedSameBytesOnAnyThreadCount) {
  const TriMesh mug = make_builtin_shape("mug");
  set_thread_count(1);
  const SurfelSamples one = sample_surfels_with_faces(mug, 5000, 42);
  set_thread_count(2);
  const SurfelSamples two = sample_surfels_with_faces(mug, 5000, 42);
  set_thread_count(0);
  const SurfelSamples all = sample_surfels_with_faces(mug, 5000, 42);
  for (const SurfelSamples* other : {&two, &all}) {
    EXPECT_TRUE(same_bytes(one.cloud.positions, other->cloud.positions));
    EXPECT_TRUE(same_bytes(one.cloud.normals, other->cloud.normals));
    EXPECT_TRUE(same_bytes(one.cloud.radii, other->cloud.radii));
    EXPECT_TRUE(same_bytes(one.cloud.labels, other->cloud.labels));
    EXPECT_TRUE(same_bytes(one.faces, other->faces));
  }
  const SurfelCloud different = sample_surfels(mug, 5000, 43);
  EXPECT_FALSE(same_bytes(one.cloud.positions, different.positions));
  // The plain overload is the same cloud.
  EXPECT_TRUE(same_bytes(sample_surfels(mug, 5000, 42).positions, one.cloud.positions));
}

TEST(SampleSurfels, VertexLabelsOnlyGiveTheDominantCornersLabel) {
  TriMesh mesh = one_triangle();
  mesh.vertex_labels = {0, 1, 2};
  const SurfelCloud cloud = sample_surfels(mesh, 2000, 5);
  ASSERT_TRUE(cloud.has_labels());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d w = locate(mesh, 0, cloud.position(i)).weights;
    int dominant = 0;
    w.maxCoeff(&dominant);
    EXPECT_EQ(cloud.labels[i], dominant) << "sample " << i;
  }
}

TEST(SampleSurfels, ColoursAreBarycentricBlends) {
  TriMesh mesh = one_triangle();
  mesh.vertex_colors = {255, 0, 0, 0, 255, 0, 0, 0, 255};
  const SurfelCloud cloud = sample_surfels(mesh, 500, 11);
  ASSERT_TRUE(cloud.has_colors());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d w = locate(mesh, 0, cloud.position(i)).weights;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(cloud.colors[3 * i + c], 255.0 * w[c], 1.01);
  }
}

TEST(SampleSurfels, NeverDrawsDegenerateFaces) {
  TriMesh mesh = one_triangle();
  mesh.vertices.emplace_back(1.f, 1.f, 1.f);   // 3
  mesh.vertices.emplace_back(0.6f, 0.f, 0.f);  // 4, on the line through 0 and 1
  // Faces 1 (repeated corner), 3 (one point) and 4 (collinear) have zero area.
  mesh.faces = {{0, 1, 3}, {0, 0, 1}, {0, 1, 2}, {3, 3, 3}, {0, 1, 4}};
  const SurfelSamples s = sample_surfels_with_faces(mesh, 3000, 1);
  std::size_t on_face0 = 0;
  for (std::int32_t f : s.faces) {
    EXPECT_TRUE(f == 0 || f == 2) << "face " << f;
    on_face0 += f == 0;
  }
  EXPECT_GT(on_face0, 0u);
  EXPECT_LT(on_face0, s.faces.size());
}

TEST(SampleSurfels, RejectsBadArguments) {
  const TriMesh mesh = one_triangle();
  EXPECT_THROW(sample_surfels(mesh, 0, 1), InvalidInput);
  EXPECT_THROW(sample_surfels(mesh, 10, 1, 0.f), InvalidInput);
  EXPECT_THROW(sample_surfels(mesh, 10, 1, std::numeric_limits<float>::infinity()), InvalidInput);
  TriMesh flat;
  flat.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  flat.faces = {{0, 1, 2}};
  EXPECT_THROW(sample_surfels(flat, 10, 1), InvalidInput);
  TriMesh broken = mesh;
  broken.faces[0][0] = 3;
  EXPECT_THROW(sample_surfels(broken, 10, 1), InvalidInput);
}

// --- labels_to_vertices_nearest
// -------------------------------------------------------------------

TEST(LabelsToVertices, MatchesBruteForceNearestSample) {
  const TriMesh mug = make_builtin_shape("mug");
  const SurfelCloud samples = sample_surfels(mug, 3000, 77);
  const auto labels = labels_to_vertices_nearest(mug, samples);
  ASSERT_EQ(labels.size(), mug.num_vertices());
  std::size_t checked = 0;
  for (std::size_t v = 0; v < mug.num_vertices(); ++v) {
    double best = INFINITY, second = INFINITY;
    std::size_t best_index = 0;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const double d = (samples.position(i) - mug.vertices[v]).cast<double>().norm();
      if (d < best) {
        second = best;
        best = d;
        best_index = i;
      } else if (d < second) {
        second = d;
      }
    }
    if (second - best < 1e-6) continue;  // too close to call in float arithmetic
    ++checked;
    EXPECT_EQ(labels[v], samples.labels[best_index]) << "vertex " << v;
  }
  EXPECT_GT(checked, mug.num_vertices() * 9 / 10);
}

TEST(LabelsToVertices, VertexCloudGivesBackVertexLabels) {
  const TriMesh mug = make_builtin_shape("mug");
  const SurfelCloud vertices = vertex_surfels(mug);
  EXPECT_EQ(labels_to_vertices_nearest(mug, vertices), vertices.labels);
}

TEST(LabelsToVertices, RejectsUnlabelledOrEmptySamples) {
  const TriMesh mesh = one_triangle();
  EXPECT_THROW(labels_to_vertices_nearest(mesh, vertex_surfels(mesh)), InvalidInput);
  EXPECT_THROW(labels_to_vertices_nearest(mesh, SurfelCloud{}), InvalidInput);
}

}  // namespace
}  // namespace partgrasp
