#include "partgrasp/engine/builtin_shapes.hpp"

#include <array>
#include <cmath>
#include <numbers>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/mesh_builder.hpp"

namespace partgrasp {
namespace {

constexpr double kPi = std::numbers::pi;

TriMesh make_box() {
  // 1 cm cells on a lattice; surface lattice points are shared by the sides that meet there.
  constexpr int nx = 8, ny = 6, nz = 4;
  constexpr double cell = 0.01;
  TriMesh mesh;
  for (const char* name : {"+x", "-x", "+y", "-y", "+z", "-z"}) mesh.label_set.add(name);
  std::vector<std::int32_t> index((nx + 1) * (ny + 1) * (nz + 1), -1);
  auto vertex = [&](int i, int j, int k) {
    std::int32_t& v = index[(k * (ny + 1) + j) * (nx + 1) + i];
    if (v < 0)
      v = add_vertex(
          mesh, Eigen::Vector3d(cell * i - 0.5 * cell * nx, cell * j - 0.5 * cell * ny, cell * k));
    return v;
  };
  const std::array<int, 3> n{nx, ny, nz};
  // Side (axis, high): the cells of the two other axes u, v at coordinate 0 or n[axis].
  for (int axis = 0; axis < 3; ++axis)
    for (int high = 1; high >= 0; --high) {
      const std::int32_t label = 2 * axis + (high ? 0 : 1);
      const int u_axis = (axis + 1) % 3, v_axis = (axis + 2) % 3;
      Eigen::Vector3d outward = Eigen::Vector3d::Zero();
      outward[axis] = high ? 1.0 : -1.0;
      for (int u = 0; u < n[u_axis]; ++u)
        for (int v = 0; v < n[v_axis]; ++v) {
          std::int32_t quad[4];
          const int du[4] = {0, 1, 1, 0}, dv[4] = {0, 0, 1, 1};
          for (int q = 0; q < 4; ++q) {
            std::array<int, 3> ijk{};
            ijk[axis] = high ? n[axis] : 0;
            ijk[u_axis] = u + du[q];
            ijk[v_axis] = v + dv[q];
            quad[q] = vertex(ijk[0], ijk[1], ijk[2]);
          }
          // (u, v, outward) is right-handed for the cyclic order, so the quad order is
          // counter-clockwise seen from outside on the high side and clockwise on the low side.
          if (high) {
            add_face(mesh, quad[0], quad[1], quad[2], label);
            add_face(mesh, quad[0], quad[2], quad[3], label);
          } else {
            add_face(mesh, quad[0], quad[2], quad[1], label);
            add_face(mesh, quad[0], quad[3], quad[2], label);
          }
        }
    }
  return mesh;
}

TriMesh make_sphere() {
  constexpr double radius = 0.05;
  constexpr int bands = 16, segments = 32;  // an even band count puts a ring on the equator
  TriMesh mesh;
  mesh.label_set.add("north");
  mesh.label_set.add("south");
  std::vector<Eigen::Vector2d> profile;
  for (int k = 1; k < bands; ++k) {
    const double polar = kPi * k / bands;  // from the south pole
    profile.emplace_back(radius * std::sin(polar), radius - radius * std::cos(polar));
  }
  add_revolved(mesh, profile, 0.0, 2.0 * radius, segments, 0);
  label_by_plane(mesh, {0, 0, radius}, Eigen::Vector3d::UnitZ(), 0, 1);
  return mesh;
}

TriMesh make_torus() {
  constexpr double major = 0.04, minor = 0.015;
  constexpr int tube_segments = 24, ring_segments = 48;  // even: y = 0 falls on ring points
  TriMesh mesh;
  mesh.label_set.add("front");
  mesh.label_set.add("back");
  std::vector<Ring> rings;
  for (int k = 0; k < tube_segments; ++k) {
    const double v = 2.0 * kPi * k / tube_segments;
    rings.push_back(
        ring_around_z(major + minor * std::cos(v), minor + minor * std::sin(v), ring_segments));
  }
  add_ring_strip(mesh, rings, std::nullopt, std::nullopt, true, 0);
  label_by_plane(mesh, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY(), 0, 1);
  return mesh;
}

TriMesh make_mug() {
  constexpr double height = 0.10, r_out = 0.04, wall = 0.005, floor = 0.006;
  constexpr double r_in = r_out - wall;
  constexpr int segments = 48;
  TriMesh mesh;
  const std::int32_t body = mesh.label_set.add("body");
  const std::int32_t handle = mesh.label_set.add("handle");

  // Body profile from the bottom centre outward, up the outside, over the rim, down the inside
  // and in to the floor centre; the two ends are poles on the axis.
  std::vector<Eigen::Vector2d> profile;
  for (int i = 1; i <= 4; ++i) profile.emplace_back(r_out * i / 4.0, 0.0);
  for (int i = 1; i <= 10; ++i) profile.emplace_back(r_out, height * i / 10.0);
  for (int i = 0; i <= 10; ++i) profile.emplace_back(r_in, height - (height - floor) * i / 10.0);
  for (int i = 1; i <= 3; ++i) profile.emplace_back(r_in * (1.0 - i / 4.0), floor);
  add_revolved(mesh, profile, 0.0, floor, segments, body);

  // Handle: a tube along an arc in the xz plane, ends 2.5 mm inside the outer wall, where the
  // caps (about ±1.5 mm radially) stay within the 5 mm wall.
  constexpr double tube = 0.006, arc_radius = 0.03, depth = 0.0025;
  const Eigen::Vector3d arc_centre(r_out + 0.005, 0.0, 0.5 * height);
  const double end_angle = std::acos((r_out - depth - arc_centre.x()) / arc_radius);
  constexpr int arc_rings = 24, tube_segments = 16;
  auto centreline = [&](double phi) {
    return Eigen::Vector3d(arc_centre +
                           arc_radius * Eigen::Vector3d(std::cos(phi), 0, std::sin(phi)));
  };
  std::vector<Ring> rings;
  for (int k = 0; k <= arc_rings; ++k) {
    const double phi = -end_angle + 2.0 * end_angle * k / arc_rings;
    const Eigen::Vector3d radial(std::cos(phi), 0, std::sin(phi));
    Ring ring(tube_segments);
    for (int j = 0; j < tube_segments; ++j) {
      const double psi = 2.0 * kPi * j / tube_segments;
      ring[j] = (centreline(phi) +
                 tube * (std::cos(psi) * radial + std::sin(psi) * Eigen::Vector3d::UnitY()))
                    .cast<float>();
    }
    rings.push_back(std::move(ring));
  }
  add_ring_strip(mesh, rings, centreline(-end_angle), centreline(end_angle), false, handle);
  return mesh;
}

struct Shape {
  const char* name;
  TriMesh (*make)();
};
// Sorted by name.
constexpr Shape kShapes[] = {
    {"box", make_box}, {"mug", make_mug}, {"sphere", make_sphere}, {"torus", make_torus}};

}  // namespace

std::vector<std::string> builtin_shape_names() {
  std::vector<std::string> names;
  for (const Shape& s : kShapes) names.emplace_back(s.name);
  return names;
}

TriMesh make_builtin_shape(std::string_view name) {
  for (const Shape& s : kShapes)
    if (name == s.name) return s.make();
  std::string known;
  for (const Shape& s : kShapes) known += (known.empty() ? "" : ", ") + std::string(s.name);
  throw InvalidInput("builtin shape '" + std::string(name) +
                     "' is unknown, expected one of: " + known);
}

}  // namespace partgrasp
