// One entry point from "what the user named" to a surfel cloud ready for projection: a mesh
// file (.off, .obj, .ply with faces), a cloud file (.pcd, .ply without faces), any of them
// gzip-compressed, or a built-in shape ("builtin:mug"). Used by the CLI and the Python module.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "partgrasp/engine/cloud_io.hpp"
#include "partgrasp/engine/surfel_cloud.hpp"
#include "partgrasp/engine/tri_mesh.hpp"

namespace partgrasp {

struct LoadOptions {
  // Meshes: "vertex" (one surfel per vertex, spec §1.2, the paper's choice) or "area" (uniform
  // by area, `samples` points drawn with `seed`).
  std::string surfels = "vertex";
  std::size_t samples = 20000;
  std::uint64_t seed = 1;
  // Vertex surfels' radius in metres; 0 = automatic: 1.5 sqrt(A / (pi V)) for a mesh of area A
  // and V vertices, so neighbouring discs overlap (the paper used 1 cm on PSB models).
  float surfel_radius = 0.f;
  // Clouds: radius when the file has none, colours as labels.
  float default_radius = 0.005f;
  LabelColorMode label_colors = LabelColorMode::none;
  // Clouds without normals get them from estimate_normals() (PCL, k = 10) instead of an error.
  bool estimate_missing_normals = true;
};

struct LoadedInput {
  SurfelCloud cloud;
  std::string kind;  // "mesh", "cloud", "builtin" or (load_query) "synth"
  std::size_t mesh_vertices = 0, mesh_faces = 0;
  bool normals_estimated = false;
  bool radii_from_file = false;  // a cloud file with a radius field (meshes: false)
  float surfel_radius = 0.f;     // the radius used for mesh surfels
};

// Throws ParseError / InvalidInput from the readers (naming the file), InvalidInput for an
// unknown extension or built-in name.
LoadedInput load_surfels(std::string_view input, const LoadOptions& options = {});

// The automatic vertex-surfel radius described in LoadOptions::surfel_radius.
float auto_vertex_radius(const TriMesh& mesh);

}  // namespace partgrasp
