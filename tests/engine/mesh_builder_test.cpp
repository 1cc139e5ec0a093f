#include "partgrasp/engine/mesh_builder.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

#include <gtest/gtest.h>

namespace partgrasp {
namespace {

constexpr double kPi = std::numbers::pi;

// A closed cylinder of radius 0.02 m and height 0.05 m, 24 segments, as add_revolved makes it.
TriMesh cylinder() {
  TriMesh mesh;
  mesh.label_set.add("body");
  add_revolved(mesh, {{0.02, 0.0}, {0.02, 0.025}, {0.02, 0.05}}, 0.0, 0.05, 24, 0);
  return mesh;
}

TEST(MeshBuilder, RevolvedCylinderIsClosedWithTheInscribedPrismVolume) {
  const TriMesh mesh = cylinder();
  const MeshCheck check = check_closed_mesh(mesh);
  EXPECT_TRUE(check.ok()) << check.problem;
  EXPECT_EQ(check.degenerate_faces, 0u);
  EXPECT_EQ(check.unmatched_edges, 0u);
  // The inscribed 24-gon prism: (n/2) r² sin(2π/n) h.
  const double prism = 12.0 * 0.02 * 0.02 * std::sin(2.0 * kPi / 24.0) * 0.05;
  EXPECT_NEAR(check.volume, prism, 1e-6 * prism);  // float vertices
}

TEST(MeshBuilder, AStripWoundInwardIsFlippedOutward) {
  // Rings in the opposite sense give inward winding before add_ring_strip's flip.
  std::vector<Ring> rings;
  for (double z : {0.0, 0.05}) {
    Ring ring = ring_around_z(0.02, z, 16);
    std::reverse(ring.begin(), ring.end());
    rings.push_back(ring);
  }
  TriMesh mesh;
  add_ring_strip(mesh, rings, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, 0.05), false, 0);
  const MeshCheck check = check_closed_mesh(mesh);
  EXPECT_TRUE(check.ok()) << check.problem;
  EXPECT_GT(check.volume, 0.0);
}

TEST(MeshBuilder, MissingFaceLeavesUnmatchedEdges) {
  TriMesh mesh = cylinder();
  mesh.faces.pop_back();
  mesh.face_labels.pop_back();
  const MeshCheck check = check_closed_mesh(mesh);
  EXPECT_FALSE(check.ok());
  EXPECT_EQ(check.unmatched_edges, 3u);  // the removed triangle's three reverse edges
  EXPECT_NE(check.problem.find("has no face running it the other way"), std::string::npos)
      << check.problem;
}

TEST(MeshBuilder, OneFlippedFaceUsesItsEdgesTwiceInOneDirection) {
  TriMesh mesh = cylinder();
  std::swap(mesh.faces[5][1], mesh.faces[5][2]);
  const MeshCheck check = check_closed_mesh(mesh);
  EXPECT_FALSE(check.ok());
  // Each of its 3 edges now runs the same way as its neighbour's: 3 directed edges used twice
  // (their reverses are used by no face at all).
  EXPECT_EQ(check.unmatched_edges, 3u);
  EXPECT_NE(check.problem.find("used by 2 faces in one direction"), std::string::npos)
      << check.problem;
}

TEST(MeshBuilder, EveryFaceFlippedGivesANegativeVolume) {
  TriMesh mesh = cylinder();
  for (auto& f : mesh.faces) std::swap(f[1], f[2]);
  const MeshCheck check = check_closed_mesh(mesh);
  EXPECT_EQ(check.unmatched_edges, 0u);
  EXPECT_LT(check.volume, 0.0);
  EXPECT_NE(check.problem.find("not positive"), std::string::npos) << check.problem;
}

TEST(MeshBuilder, RepeatedIndexAndTinyFacesAreDegenerate) {
  TriMesh mesh = cylinder();
  mesh.faces.push_back({0, 0, 1});
  mesh.face_labels.push_back(0);
  const MeshCheck repeated = check_closed_mesh(mesh);
  EXPECT_EQ(repeated.degenerate_faces, 1u);
  EXPECT_NE(repeated.problem.find("face " + std::to_string(mesh.num_faces() - 1)),
            std::string::npos)
      << repeated.problem;
  // A sliver of 1e-12 m² is below the default bound of 1e-10 m².
  TriMesh sliver = cylinder();
  const auto a = add_vertex(sliver, {1.0, 0.0, 0.0});
  const auto b = add_vertex(sliver, {1.0 + 1e-6, 0.0, 0.0});
  const auto c = add_vertex(sliver, {1.0, 2e-6, 0.0});
  add_face(sliver, a, b, c, 0);
  EXPECT_EQ(check_closed_mesh(sliver).degenerate_faces, 1u);
  EXPECT_EQ(check_closed_mesh(sliver, 1e-13).degenerate_faces, 0u);
}

TEST(MeshBuilder, UnreferencedVertexAndBadIndexAreReported) {
  TriMesh mesh = cylinder();
  add_vertex(mesh, {0.5, 0.5, 0.5});
  const MeshCheck loose = check_closed_mesh(mesh);
  EXPECT_EQ(loose.unreferenced_vertices, 1u);
  EXPECT_FALSE(loose.ok());
  TriMesh bad = cylinder();
  bad.faces[0][2] = 100000;
  const MeshCheck out_of_range = check_closed_mesh(bad);
  EXPECT_NE(out_of_range.problem.find("out of range"), std::string::npos) << out_of_range.problem;
}

TEST(MeshBuilder, LabelByPlaneSplitsByCentroidSide) {
  TriMesh mesh = cylinder();
  label_by_plane(mesh, {0, 0, 0.025}, Eigen::Vector3d::UnitZ(), 1, 0);
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    double z = 0;
    for (int k = 0; k < 3; ++k) z += mesh.vertices[mesh.faces[f][k]].z() / 3.0;
    EXPECT_EQ(mesh.face_labels[f], z > 0.025 ? 1 : 0) << "face " << f;
  }
}

}  // namespace
}  // namespace partgrasp
