#include "partgrasp/engine/mesh_components.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "partgrasp/engine/builtin_shapes.hpp"

namespace partgrasp {
namespace {

struct Box {
  Eigen::Vector3f lo, hi;
  bool strictly_contains(const Eigen::Vector3f& p) const {
    return (p.array() > lo.array()).all() && (p.array() < hi.array()).all();
  }
};

// The built-in box (x ±0.04, y ±0.03, z 0..0.04, 1 cm lattice) and a half-size copy pushed into
// its +x side. No lattice point of either lies on the other's boundary, so "inside" is never a
// matter of rounding.
TriMesh two_boxes(Box& a, Box& b) {
  TriMesh mesh = make_builtin_shape("box");
  a = {{-0.04f, -0.03f, 0.f}, {0.04f, 0.03f, 0.04f}};
  const Eigen::Vector3f shift(0.0475f, 0.0025f, 0.0125f);
  const TriMesh small = make_builtin_shape("box");
  const auto offset = static_cast<std::int32_t>(mesh.vertices.size());
  for (const auto& v : small.vertices) mesh.vertices.push_back(0.5f * v + shift);
  for (std::size_t f = 0; f < small.num_faces(); ++f) {
    const auto& t = small.faces[f];
    mesh.faces.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
    mesh.face_labels.push_back(small.face_labels[f]);
  }
  b = {0.5f * a.lo + shift, 0.5f * a.hi + shift};
  return mesh;
}

TEST(MeshComponents, ConnectedComponentsInFirstFaceOrder) {
  Box a, b;
  const TriMesh mesh = two_boxes(a, b);
  int count = 0;
  const std::vector<std::int32_t> component = face_components(mesh, &count);
  EXPECT_EQ(count, 2);
  const std::size_t first = make_builtin_shape("box").num_faces();
  for (std::size_t f = 0; f < mesh.num_faces(); ++f)
    EXPECT_EQ(component[f], f < first ? 0 : 1) << "face " << f;
}

TEST(MeshComponents, InsideMatchesTheBoxesAnalytically) {
  Box a, b;
  const TriMesh mesh = two_boxes(a, b);
  const std::vector<std::uint8_t> inside = vertices_inside_other_components(mesh);
  ASSERT_EQ(inside.size(), mesh.num_vertices());
  const std::size_t first = make_builtin_shape("box").num_vertices();
  int inside_a = 0, inside_b = 0;
  for (std::size_t v = 0; v < mesh.num_vertices(); ++v) {
    const Box& other = v < first ? b : a;
    const bool expected = other.strictly_contains(mesh.vertices[v]);
    EXPECT_EQ(inside[v] != 0, expected) << "vertex " << v << " at " << mesh.vertices[v].transpose();
    (v < first ? inside_a : inside_b) += expected;
  }
  // Both kinds occur: the small box's left end sinks into the big one, and the big box's +x
  // side has lattice points inside the small one.
  EXPECT_GT(inside_a, 0);
  EXPECT_GT(inside_b, 0);
}

TEST(MeshComponents, OneComponentHasNothingInside) {
  const TriMesh sphere = make_builtin_shape("sphere");
  for (std::uint8_t f : vertices_inside_other_components(sphere)) EXPECT_EQ(f, 0);
}

TEST(MeshComponents, MugHandleEndsSitInTheWall) {
  // The built-in mug's handle (a 6 mm tube) ends 2.5 mm deep in the 5 mm wall: handle vertices
  // there are inside the body (within the wall), and the patches of outer wall the tube covers
  // are inside the handle (on the outer radius, on the +x side, near the tube's ends).
  const TriMesh mug = make_builtin_shape("mug");
  const std::vector<std::uint8_t> inside = vertices_inside_other_components(mug);
  const std::vector<std::int32_t> component = face_components(mug);
  std::vector<std::int32_t> vertex_component(mug.num_vertices(), -1);
  for (std::size_t f = 0; f < mug.num_faces(); ++f)
    for (std::int32_t v : mug.faces[f]) vertex_component[v] = component[f];
  int handle_inside = 0, body_inside = 0;
  for (std::size_t v = 0; v < mug.num_vertices(); ++v) {
    if (!inside[v]) continue;
    const Eigen::Vector3f& p = mug.vertices[v];
    const float r = std::hypot(p.x(), p.y());
    if (vertex_component[v] == 1) {
      EXPECT_GT(r, 0.035f) << "handle vertex " << v;  // between the inner and outer radius
      EXPECT_LT(r, 0.04f) << "handle vertex " << v;
      ++handle_inside;
    } else {
      EXPECT_NEAR(r, 0.04f, 1e-4f) << "body vertex " << v;
      EXPECT_GT(p.x(), 0.03f) << "body vertex " << v;
      ++body_inside;
    }
  }
  EXPECT_GT(handle_inside, 0);
  EXPECT_GT(body_inside, 0);
}

}  // namespace
}  // namespace partgrasp
