#include "partgrasp/engine/mesh_components.hpp"

#include <array>
#include <numeric>

#include "partgrasp/engine/ray_scene.hpp"

namespace partgrasp {

namespace {

// Union-find with path halving.
std::int32_t find_root(std::vector<std::int32_t>& parent, std::int32_t v) {
  while (parent[v] != v) v = parent[v] = parent[parent[v]];
  return v;
}

}  // namespace

std::vector<std::int32_t> face_components(const TriMesh& mesh, int* count) {
  std::vector<std::int32_t> parent(mesh.num_vertices());
  std::iota(parent.begin(), parent.end(), 0);
  for (const auto& f : mesh.faces)
    for (int k = 1; k < 3; ++k) {
      const std::int32_t a = find_root(parent, f[0]), b = find_root(parent, f[k]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  std::vector<std::int32_t> id_of_root(mesh.num_vertices(), -1), component(mesh.num_faces());
  int next = 0;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    std::int32_t& id = id_of_root[find_root(parent, mesh.faces[f][0])];
    if (id < 0) id = next++;
    component[f] = id;
  }
  if (count) *count = next;
  return component;
}

std::vector<std::uint8_t> vertices_inside_other_components(const TriMesh& mesh, float margin) {
  validate(mesh);
  int count = 0;
  const std::vector<std::int32_t> component = face_components(mesh, &count);
  std::vector<std::int32_t> vertex_component(mesh.num_vertices(), -1);
  for (std::size_t f = 0; f < mesh.num_faces(); ++f)
    for (std::int32_t v : mesh.faces[f]) vertex_component[v] = component[f];
  std::vector<std::uint8_t> inside(mesh.num_vertices(), 0);
  if (count < 2) return inside;

  // Skew directions, so that no test ray runs along the axes the generators build along.
  const std::array<Eigen::Vector3f, 3> directions = {
      Eigen::Vector3f(0.3122f, 0.5409f, 0.7810f).normalized(),
      Eigen::Vector3f(-0.7071f, 0.1903f, -0.6813f).normalized(),
      Eigen::Vector3f(0.4387f, -0.8762f, 0.1990f).normalized()};
  for (int c = 0; c < count; ++c) {
    TriMesh part;
    part.vertices = mesh.vertices;
    for (std::size_t f = 0; f < mesh.num_faces(); ++f)
      if (component[f] == c) part.faces.push_back(mesh.faces[f]);
    RayScene scene;
    scene.add_mesh(part);
    scene.commit();

    std::vector<Eigen::Vector3f> origins;
    std::vector<std::int32_t> tested;
    for (std::size_t v = 0; v < mesh.num_vertices(); ++v)
      if (vertex_component[v] >= 0 && vertex_component[v] != c && !inside[v]) {
        origins.push_back(mesh.vertices[v]);
        tested.push_back(std::int32_t(v));
      }
    std::vector<int> votes(tested.size(), 0);
    std::vector<RayScene::Hit> hits(tested.size());
    for (const Eigen::Vector3f& d : directions) {
      const std::vector<Eigen::Vector3f> dirs(tested.size(), d);
      scene.intersect(origins, dirs, hits, margin);
      for (std::size_t i = 0; i < tested.size(); ++i)
        if (hits[i].primitive >= 0 && hits[i].normal_W.dot(d) > 0.f) ++votes[i];
    }
    for (std::size_t i = 0; i < tested.size(); ++i)
      if (votes[i] >= 2) inside[tested[i]] = 1;
  }
  return inside;
}

}  // namespace partgrasp
