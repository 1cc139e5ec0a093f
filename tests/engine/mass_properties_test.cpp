// Mass properties of closed meshes against closed-form solids: a turned and moved box, a
// sphere, two disjoint boxes (the parallel-axis theorem); open and inside-out meshes refused.
#include "partgrasp/engine/mass_properties.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/mesh_builder.hpp"

namespace partgrasp {
namespace {

using Vec3 = Eigen::Vector3d;

// A closed box of half extents h at pose X, wound outward.
void add_box(TriMesh& mesh, const Eigen::Isometry3d& X, const Vec3& h) {
  const std::int32_t base = std::int32_t(mesh.vertices.size());
  for (int c = 0; c < 8; ++c)
    add_vertex(mesh,
               X * Vec3(c & 1 ? h.x() : -h.x(), c & 2 ? h.y() : -h.y(), c & 4 ? h.z() : -h.z()));
  // Corner bits: 1 x, 2 y, 4 z; each side counter-clockwise from outside.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    add_face(mesh, base + q[0], base + q[1], base + q[2], 0);
    add_face(mesh, base + q[0], base + q[2], base + q[3], 0);
  }
}

TEST(MassProperties, TurnedBoxMatchesTheClosedForm) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(0.8, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  X.translation() = Vec3(0.4, -0.2, 1.1);
  const Vec3 h(0.05, 0.02, 0.03);
  TriMesh mesh;
  add_box(mesh, X, h);
  const double density = 700;
  const MassProperties mp = mesh_mass_properties(mesh, density);
  const double mass = density * 8 * h.prod();
  EXPECT_NEAR(mp.mass, mass, 2e-6 * mass);  // the vertices are floats
  EXPECT_NEAR((mp.com - X.translation()).norm(), 0, 1e-6);
  // I = m/3 diag(hy² + hz², hx² + hz², hx² + hy²) in the box's axes, turned into the mesh's.
  const Eigen::Matrix3d I_box = (mass / 3.0 *
                                 Vec3(h.y() * h.y() + h.z() * h.z(), h.x() * h.x() + h.z() * h.z(),
                                      h.x() * h.x() + h.y() * h.y()))
                                    .asDiagonal();
  const Eigen::Matrix3d expected = X.linear() * I_box * X.linear().transpose();
  EXPECT_LT((mp.inertia - expected).norm(), 1e-5 * expected.norm());
}

TEST(MassProperties, SphereApproachesTheClosedForm) {
  TriMesh mesh;
  const double r = 0.04;
  add_ellipsoid(mesh, {0.1, 0.2, 0.3}, Eigen::Matrix3d::Identity(), Vec3::Constant(r), 64, 128, 0);
  const MassProperties mp = mesh_mass_properties(mesh, 1000);
  const double mass = 1000 * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  EXPECT_NEAR(mp.mass, mass, 0.01 * mass);  // the polyhedron is a little smaller
  EXPECT_LT(mp.mass, mass);
  EXPECT_NEAR((mp.com - Vec3(0.1, 0.2, 0.3)).norm(), 0, 1e-6);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(mp.inertia(i, i), 0.4 * mass * r * r, 0.02 * 0.4 * mass * r * r);
  EXPECT_NEAR(mp.inertia(0, 1), 0, 1e-6 * mass * r * r);
}

TEST(MassProperties, TwoBoxesFollowTheParallelAxisTheorem) {
  TriMesh mesh;
  const Vec3 h(0.01, 0.01, 0.01);
  Eigen::Isometry3d A = Eigen::Isometry3d::Identity(), B = A;
  A.translation() = Vec3(-0.1, 0, 0);
  B.translation() = Vec3(0.1, 0, 0);
  add_box(mesh, A, h);
  add_box(mesh, B, h);
  const MassProperties mp = mesh_mass_properties(mesh, 1000);
  const double m = 1000 * 8 * h.prod() * 2;
  EXPECT_NEAR(mp.com.norm(), 0, 1e-9);
  const double own = m / 3.0 * 2 * h.x() * h.x();  // each cube about its own centre, summed
  EXPECT_NEAR(mp.inertia(0, 0), own, 1e-6 * own);
  EXPECT_NEAR(mp.inertia(1, 1), own + m * 0.01, 1e-6 * (own + m * 0.01));
  EXPECT_NEAR(mp.inertia(2, 2), own + m * 0.01, 1e-6 * (own + m * 0.01));
}

TEST(MassProperties, RefusesOpenInsideOutAndEmptyMeshes) {
  TriMesh box;
  add_box(box, Eigen::Isometry3d::Identity(), {0.01, 0.01, 0.01});
  TriMesh inside_out = box;
  for (auto& f : inside_out.faces) std::swap(f[1], f[2]);
  EXPECT_THROW(mesh_mass_properties(inside_out, 1000), InvalidInput);
  TriMesh one_face;
  add_vertex(one_face, {0, 0, 0});
  add_vertex(one_face, {1, 0, 0});
  add_vertex(one_face, {0, 1, 0});
  add_face(one_face, 0, 1, 2, 0);
  EXPECT_THROW(mesh_mass_properties(one_face, 1000), InvalidInput);
  EXPECT_THROW(mesh_mass_properties(TriMesh{}, 1000), InvalidInput);
  EXPECT_THROW(mesh_mass_properties(box, 0), InvalidInput);
}

}  // namespace
}  // namespace partgrasp
