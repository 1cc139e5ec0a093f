#include "partgrasp/engine/tri_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include <gtest/gtest.h>

#include "partgrasp/engine/builtin_shapes.hpp"
#include "partgrasp/engine/error.hpp"

namespace partgrasp {
namespace {

float angle_deg(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  const double c = std::clamp<double>(a.normalized().dot(b.normalized()), -1.0, 1.0);
  return static_cast<float>(std::acos(c) * 180.0 / M_PI);
}

// A unit cube whose every side is a fan of 4 triangles around the side's centre, so each corner
// meets 2 triangles of equal area on each of its 3 sides: its area-weighted normal is exactly
// the corner diagonal, and each centre's normal is its side's normal.
TriMesh fan_cube() {
  TriMesh mesh;
  for (int i = 0; i < 8; ++i)
    mesh.vertices.emplace_back(i & 1 ? 1.f : -1.f, i & 2 ? 1.f : -1.f, i & 4 ? 1.f : -1.f);
  for (int axis = 0; axis < 3; ++axis)
    for (float sign : {-1.f, 1.f}) {
      Eigen::Vector3f centre = Eigen::Vector3f::Zero();
      centre[axis] = sign;
      const auto c = static_cast<std::int32_t>(mesh.vertices.size());
      mesh.vertices.push_back(centre);
      // The side's corners in cyclic order around its centre.
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      std::vector<std::int32_t> ring;
      for (auto [su, sv] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
        int index = 0;
        if (sign > 0) index |= 1 << axis;
        if (su > 0) index |= 1 << u;
        if (sv > 0) index |= 1 << v;
        ring.push_back(index);
      }
      for (int k = 0; k < 4; ++k) {
        std::array<std::int32_t, 3> f{c, ring[k], ring[(k + 1) % 4]};
        const Eigen::Vector3f n = (mesh.vertices[f[1]] - mesh.vertices[f[0]])
                                      .cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]);
        if (n.dot(centre) < 0) std::swap(f[1], f[2]);  // outward
        mesh.faces.push_back(f);
      }
    }
  return mesh;
}

TEST(VertexNormals, FanCubeCornersAreDiagonalsAndCentresAreSideNormals) {
  const TriMesh mesh = fan_cube();
  const auto normals = vertex_normals(mesh);
  ASSERT_EQ(normals.size(), mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3f expected = mesh.vertices[i].normalized();  // diagonal or side normal
    EXPECT_NEAR((normals[i] - expected).norm(), 0.f, 1e-6f) << "vertex " << i;
  }
}

TEST(VertexNormals, SphereNormalsAreRadial) {
  const TriMesh mesh = make_builtin_shape("sphere");
  const Eigen::Vector3f centre(0, 0, 0.05f);
  const auto normals = vertex_normals(mesh);
  float worst = 0.f;
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    EXPECT_NEAR(normals[i].norm(), 1.f, 1e-5f);
    const float angle = angle_deg(normals[i], mesh.vertices[i] - centre);
    worst = std::max(worst, angle);
    // Equator and poles have mirror-symmetric neighbourhoods: exactly radial.
    if (std::fabs(mesh.vertices[i].z() - centre.z()) < 1e-6f ||
        mesh.vertices[i].head<2>().norm() < 1e-6f) {
      EXPECT_LT(angle, 0.01f) << "vertex " << i;
    }
  }
  // Elsewhere the bands above and below a latitude ring differ in area, which tilts the normal
  // by at most about 2° next to the poles of this 16-band sphere.
  EXPECT_LT(worst, 2.5f);
}

TEST(VertexNormals, WeightsByAreaIgnoresDegenerateAndIsolated) {
  TriMesh mesh;
  // Vertex 0 is shared by a face in the xy plane (area 2, normal +z) and one in the xz plane
  // (area 1, normal -y), and by a degenerate face (collinear corners). Vertex 5 is isolated.
  mesh.vertices = {{0, 0, 0}, {2, 0, 0}, {0, 2, 0}, {0, 0, 1}, {4, 0, 0}, {7, 7, 7}};
  mesh.faces = {{0, 1, 2}, {0, 1, 3}, {0, 1, 4}};
  const auto normals = vertex_normals(mesh);
  // Normal of (0,1,3): (2,0,0)x(0,0,1) = (0,-2,0), i.e. -y with area 1.
  const Eigen::Vector3f expected0 = Eigen::Vector3f(0, -1, 2).normalized();  // 2·(+z) + 1·(-y)
  EXPECT_NEAR((normals[0] - expected0).norm(), 0.f, 1e-6f);
  EXPECT_NEAR((normals[2] - Eigen::Vector3f::UnitZ()).norm(), 0.f, 1e-6f);
  EXPECT_NEAR((normals[3] - -Eigen::Vector3f::UnitY()).norm(), 0.f, 1e-6f);
  // Vertex 4 only touches the degenerate face: no area, so the fallback.
  EXPECT_EQ(normals[4], Eigen::Vector3f::UnitZ());
  EXPECT_EQ(normals[5], Eigen::Vector3f::UnitZ());
}

TEST(VertexLabelsFromFaces, LargestIncidentAreaWinsTiesGoLow) {
  TriMesh mesh;
  // A fan around vertex 0 in the plane z = 0; face areas are |x_k y_{k+1} − x_{k+1} y_k| / 2.
  mesh.vertices = {{0, 0, 0},  {2, 0, 0},  {0, 1, 0},  {-3, 0, 0}, {0, -1, 0},
                   {10, 0, 0}, {11, 0, 0}, {10, 1, 0}, {10, 2, 0}, {50, 0, 0}};
  mesh.faces = {
      {0, 1, 2},  // area 1.0, label 1
      {0, 2, 3},  // area 1.5, label 0
      {0, 3, 4},  // area 1.5, label 2
      {0, 4, 1},  // area 1.0, label 2 -> label 2 has 2.5 at vertex 0
      {5, 6, 7},  // area 0.5, label 1
      {5, 7, 8},  // area 0.0 (collinear), label 0
      {6, 8, 7},  // area 0.5, label -1
  };
  mesh.face_labels = {1, 0, 2, 2, 1, 0, -1};
  const auto labels = vertex_labels_from_faces(mesh);
  ASSERT_EQ(labels.size(), mesh.vertices.size());
  EXPECT_EQ(labels[0], 2);  // 2.5 beats 1.5 and 1.0
  EXPECT_EQ(labels[1], 1);  // label 1 (1.0) and label 2 (1.0) tie: the lower index
  EXPECT_EQ(labels[2], 0);  // 1.5 beats 1.0
  EXPECT_EQ(labels[3], 0);  // 1.5 each for labels 0 and 2: the lower index
  EXPECT_EQ(labels[4], 2);
  EXPECT_EQ(labels[5], 1);   // 0.5 beats the degenerate face's 0
  EXPECT_EQ(labels[6], 1);   // the unlabelled face does not count
  EXPECT_EQ(labels[8], 0);   // only a degenerate labelled face: still its label
  EXPECT_EQ(labels[9], -1);  // isolated
}

TEST(VertexLabelsFromFaces, NoFaceLabelsGivesMinusOne) {
  TriMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.faces = {{0, 1, 2}};
  EXPECT_EQ(vertex_labels_from_faces(mesh), (std::vector<std::int32_t>{-1, -1, -1}));
  mesh.face_labels = {-1};
  EXPECT_EQ(vertex_labels_from_faces(mesh), (std::vector<std::int32_t>{-1, -1, -1}));
}

// --- validate: one test per error path --------------------------------------------------------

TriMesh good_mesh() {
  TriMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  mesh.faces = {{0, 1, 2}, {0, 1, 3}, {0, 2, 3}, {1, 2, 3}};
  mesh.face_labels = {0, 0, 1, 1};
  mesh.vertex_labels = {0, 0, 1, -1};
  mesh.vertex_colors.assign(12, 100);
  mesh.label_set.add("a");
  mesh.label_set.add("b");
  return mesh;
}

void expect_invalid(const TriMesh& mesh, const std::vector<std::string>& fragments) {
  try {
    validate(mesh, "cup.off");
    ADD_FAILURE() << "validate accepted the mesh";
  } catch (const InvalidInput& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind("cup.off: ", 0), 0u) << message;
    for (const auto& fragment : fragments)
      EXPECT_NE(message.find(fragment), std::string::npos) << message << " lacks " << fragment;
  }
}

TEST(ValidateMesh, AcceptsAGoodMesh) {
  EXPECT_NO_THROW(validate(good_mesh()));
}

TEST(ValidateMesh, AcceptsAnyNonNegativeLabelWithoutLabelSet) {
  TriMesh mesh = good_mesh();
  mesh.label_set = {};
  mesh.face_labels = {7, 0, -1, 3};
  EXPECT_NO_THROW(validate(mesh));
}

TEST(ValidateMesh, RejectsNoVertices) {
  TriMesh mesh;
  expect_invalid(mesh, {"no vertices"});
}

TEST(ValidateMesh, RejectsNoFaces) {
  TriMesh mesh = good_mesh();
  mesh.faces.clear();
  mesh.face_labels.clear();
  expect_invalid(mesh, {"no faces"});
}

TEST(ValidateMesh, RejectsNonFiniteVertex) {
  TriMesh mesh = good_mesh();
  mesh.vertices[3].y() = std::numeric_limits<float>::quiet_NaN();
  expect_invalid(mesh, {"vertex 3", "nan", "finite"});
}

TEST(ValidateMesh, RejectsInfiniteVertex) {
  TriMesh mesh = good_mesh();
  mesh.vertices[1].x() = std::numeric_limits<float>::infinity();
  expect_invalid(mesh, {"vertex 1", "inf"});
}

TEST(ValidateMesh, RejectsFaceIndexPastEnd) {
  TriMesh mesh = good_mesh();
  mesh.faces[2][1] = 4;
  expect_invalid(mesh, {"face 2", "vertex 4", "[0, 4)"});
}

TEST(ValidateMesh, RejectsNegativeFaceIndex) {
  TriMesh mesh = good_mesh();
  mesh.faces[1][0] = -1;
  expect_invalid(mesh, {"face 1", "vertex -1"});
}

TEST(ValidateMesh, RejectsFaceLabelsOfWrongSize) {
  TriMesh mesh = good_mesh();
  mesh.face_labels.pop_back();
  expect_invalid(mesh, {"face_labels", "3 values", "expected 4"});
}

TEST(ValidateMesh, RejectsVertexLabelsOfWrongSize) {
  TriMesh mesh = good_mesh();
  mesh.vertex_labels.push_back(0);
  expect_invalid(mesh, {"vertex_labels", "5 values", "expected 4"});
}

TEST(ValidateMesh, RejectsVertexColorsOfWrongSize) {
  TriMesh mesh = good_mesh();
  mesh.vertex_colors.resize(4);
  expect_invalid(mesh, {"vertex_colors", "4 values", "expected 12"});
}

TEST(ValidateMesh, RejectsFaceLabelOutsideLabelSet) {
  TriMesh mesh = good_mesh();
  mesh.face_labels[3] = 2;
  expect_invalid(mesh, {"face 3", "label 2", "below 2"});
}

TEST(ValidateMesh, RejectsFaceLabelBelowMinusOne) {
  TriMesh mesh = good_mesh();
  mesh.label_set = {};
  mesh.face_labels[0] = -2;
  expect_invalid(mesh, {"face 0", "label -2"});
}

TEST(ValidateMesh, RejectsVertexLabelOutsideLabelSet) {
  TriMesh mesh = good_mesh();
  mesh.vertex_labels[2] = 5;
  expect_invalid(mesh, {"vertex 2", "label 5"});
}

TEST(ValidateMesh, FunctionsValidateTheirInput) {
  TriMesh mesh = good_mesh();
  mesh.faces[0][2] = 9;
  EXPECT_THROW(vertex_normals(mesh), InvalidInput);
  EXPECT_THROW(vertex_labels_from_faces(mesh), InvalidInput);
}

}  // namespace
}  // namespace partgrasp
