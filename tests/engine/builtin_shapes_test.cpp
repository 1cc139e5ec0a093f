#include "partgrasp/engine/builtin_shapes.hpp"

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include <gtest/gtest.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/mesh_builder.hpp"

namespace partgrasp {
namespace {

constexpr double kPi = std::numbers::pi;

// Signed volume of the faces with label `label` (all faces when label is -2).
double signed_volume(const TriMesh& mesh, std::int32_t label = -2) {
  double sum = 0.0;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    if (label != -2 && mesh.face_labels[f] != label) continue;
    const auto& t = mesh.faces[f];
    sum += mesh.vertices[t[0]].cast<double>().dot(
        mesh.vertices[t[1]].cast<double>().cross(mesh.vertices[t[2]].cast<double>()));
  }
  return sum / 6.0;
}

TEST(BuiltinShapes, NamesAreSortedAndComplete) {
  EXPECT_EQ(builtin_shape_names(), (std::vector<std::string>{"box", "mug", "sphere", "torus"}));
}

TEST(BuiltinShapes, UnknownNameListsTheKnownOnes) {
  try {
    make_builtin_shape("bunny");
    ADD_FAILURE() << "made a bunny";
  } catch (const InvalidInput& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("bunny"), std::string::npos) << message;
    for (const auto& name : builtin_shape_names())
      EXPECT_NE(message.find(name), std::string::npos) << message << " lacks " << name;
  }
}

class EveryShape : public testing::TestWithParam<std::string> {};

TEST_P(EveryShape, IsValidAndFullyLabelled) {
  const TriMesh mesh = make_builtin_shape(GetParam());
  EXPECT_NO_THROW(validate(mesh, GetParam()));
  ASSERT_EQ(mesh.face_labels.size(), mesh.num_faces());
  ASSERT_GE(mesh.label_set.size(), 2);
  std::vector<int> used(mesh.label_set.size(), 0);
  for (std::int32_t l : mesh.face_labels) {
    ASSERT_GE(l, 0);
    ASSERT_LT(l, mesh.label_set.size());
    used[l] = 1;
  }
  for (int l = 0; l < mesh.label_set.size(); ++l) EXPECT_TRUE(used[l]) << "label " << l;
}

TEST_P(EveryShape, ClosedConsistentlyWoundNoDegenerateOrIsolated) {
  // The smallest real faces are about 1e-6 m², so 1e-8 m² flags only slivers.
  const MeshCheck check = check_closed_mesh(make_builtin_shape(GetParam()), 1e-8);
  EXPECT_TRUE(check.ok()) << check.problem;
}

TEST_P(EveryShape, RestsOnTheTableCentredOnTheAxis) {
  const TriMesh mesh = make_builtin_shape(GetParam());
  Eigen::Vector3f lo = mesh.vertices[0], hi = mesh.vertices[0];
  for (const auto& v : mesh.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  EXPECT_NEAR(lo.z(), 0.f, 1e-7f);
  EXPECT_GT(hi.z(), 0.025f);
  EXPECT_LT(hi.z(), 0.15f);  // object sizes, in metres
  EXPECT_NEAR(lo.y(), -hi.y(), 1e-6f);
}

INSTANTIATE_TEST_SUITE_P(Builtin, EveryShape, testing::Values("box", "mug", "sphere", "torus"));

TEST(BuiltinShapes, VolumesMatchTheDocumentedDimensions) {
  EXPECT_NEAR(signed_volume(make_builtin_shape("box")), 0.08 * 0.06 * 0.04, 1e-10);
  // Inscribed polygons lose a little volume: (sin x / x) factors of well under 3 %.
  const double sphere = 4.0 / 3.0 * kPi * std::pow(0.05, 3);
  EXPECT_NEAR(signed_volume(make_builtin_shape("sphere")), sphere, 0.03 * sphere);
  const double torus = 2.0 * kPi * kPi * 0.04 * 0.015 * 0.015;
  EXPECT_NEAR(signed_volume(make_builtin_shape("torus")), torus, 0.03 * torus);
}

TEST(BuiltinShapes, MugBodyAndHandle) {
  const TriMesh mug = make_builtin_shape("mug");
  ASSERT_EQ(mug.label_set.size(), 2);
  EXPECT_EQ(mug.label_set.entries[0].name, "body");
  EXPECT_EQ(mug.label_set.entries[1].name, "handle");
  // Each label is one closed component, so each has its own volume.
  const double body = kPi * (0.04 * 0.04 * 0.10 - 0.035 * 0.035 * (0.10 - 0.006));
  const double arc = 2.0 * 0.03 * std::acos((0.04 - 0.0025 - 0.045) / 0.03);
  const double handle = kPi * 0.006 * 0.006 * arc;
  EXPECT_NEAR(signed_volume(mug, 0), body, 0.03 * body);
  EXPECT_NEAR(signed_volume(mug, 1), handle, 0.03 * handle);

  float top = 0.f, handle_reach = 0.f;
  for (std::size_t f = 0; f < mug.num_faces(); ++f)
    for (std::int32_t v : mug.faces[f]) {
      const Eigen::Vector3f& p = mug.vertices[v];
      top = std::max(top, p.z());
      if (mug.face_labels[f] != 1) continue;
      handle_reach = std::max(handle_reach, p.x());
      // The handle never reaches into the cup's cavity.
      const float axis_distance = std::hypot(p.x(), p.y());
      EXPECT_TRUE(axis_distance > 0.035f || p.z() < 0.006f) << "handle vertex " << v;
      EXPECT_GT(p.x(), 0.f);
    }
  EXPECT_NEAR(top, 0.10f, 1e-6f);
  EXPECT_NEAR(handle_reach, 0.045f + 0.03f + 0.006f, 1e-4f);
}

}  // namespace
}  // namespace partgrasp
