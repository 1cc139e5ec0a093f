#include "partgrasp/engine/load_input.hpp"

#include <cmath>
#include <numbers>

#include "partgrasp/engine/builtin_shapes.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"
#include "partgrasp/engine/mesh_io.hpp"
#include "partgrasp/engine/mesh_to_surfels.hpp"
#include "partgrasp/engine/normals.hpp"

namespace partgrasp {

float auto_vertex_radius(const TriMesh& mesh) {
  double area = 0;
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3f& a = mesh.vertices[f[0]];
    area += 0.5 * double((mesh.vertices[f[1]] - a).cross(mesh.vertices[f[2]] - a).norm());
  }
  if (mesh.vertices.empty() || !(area > 0))
    throw InvalidInput("mesh has no area: cannot choose a surfel radius, give one");
  return float(1.5 * std::sqrt(area / (std::numbers::pi * double(mesh.vertices.size()))));
}

namespace {

// A PLY file holds a mesh when its header declares a face element with at least one face.
bool ply_has_faces(std::string_view bytes) {
  const auto end = bytes.find("end_header");
  const std::string_view header = bytes.substr(0, end);
  std::size_t pos = 0;
  while ((pos = header.find("element face", pos)) != std::string_view::npos) {
    pos += 12;
    while (pos < header.size() && header[pos] == ' ') ++pos;
    if (pos < header.size() && header[pos] >= '1' && header[pos] <= '9') return true;
  }
  return false;
}

LoadedInput from_mesh(const TriMesh& mesh, const LoadOptions& o, std::string kind) {
  LoadedInput in;
  in.kind = std::move(kind);
  in.mesh_vertices = mesh.num_vertices();
  in.mesh_faces = mesh.num_faces();
  if (o.surfels == "vertex") {
    in.surfel_radius = o.surfel_radius > 0 ? o.surfel_radius : auto_vertex_radius(mesh);
    in.cloud = vertex_surfels(mesh, in.surfel_radius);
  } else if (o.surfels == "area") {
    in.cloud = sample_surfels(mesh, o.samples, o.seed);
    in.surfel_radius = in.cloud.empty() ? 0.f : in.cloud.radii[0];
  } else {
    throw InvalidInput("surfels '" + o.surfels + "': expected vertex or area");
  }
  return in;
}

}  // namespace

LoadedInput load_surfels(std::string_view input, const LoadOptions& o) {
  if (input.starts_with("builtin:"))
    return from_mesh(make_builtin_shape(input.substr(8)), o, "builtin");

  const std::filesystem::path path{std::string(input)};
  const std::string ext = format_extension(path);
  if (ext != ".off" && ext != ".obj" && ext != ".ply" && ext != ".pcd")
    throw InvalidInput(path.string() + ": unknown format '" + ext +
                       "', expected .off, .obj, .ply or .pcd (optionally .gz) or builtin:NAME");
  const std::string bytes = read_file_bytes(path);
  if (ext == ".off" || ext == ".obj" || (ext == ".ply" && ply_has_faces(bytes)))
    return from_mesh(parse_mesh(bytes, ext, path.string()), o, "mesh");

  CloudReadOptions ro;
  ro.default_radius = o.default_radius;
  ro.label_colors = o.label_colors;
  ro.allow_missing_normals = o.estimate_missing_normals;
  CloudFile file = parse_cloud(bytes, ext, path.string(), ro);
  LoadedInput in;
  in.kind = "cloud";
  in.radii_from_file = file.had_radius;
  in.cloud = std::move(file.cloud);
  if (!file.had_normals) {
    estimate_normals(in.cloud, {});
    in.normals_estimated = true;
  }
  validate(in.cloud, path.string());
  return in;
}

}  // namespace partgrasp
