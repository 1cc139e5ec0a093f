// Small labelled training sets for recognition tests that need no PSB copy: the built-in shapes
// (engine/builtin_shapes.hpp), each in a few anisotropically scaled variants, as vertex surfels.
#pragma once

#include <string>
#include <vector>

#include "partgrasp/engine/builtin_shapes.hpp"
#include "partgrasp/engine/load_input.hpp"
#include "partgrasp/engine/mesh_to_surfels.hpp"
#include "partgrasp/pipeline/recognition/part_dataset.hpp"

namespace partgrasp::test {

// Variant v of a built-in shape: scaled by (sx, sy, sz) that differ per variant, so that a
// category has several different members.
inline LabelledCloud builtin_variant(const std::string& shape, int v) {
  TriMesh mesh = make_builtin_shape(shape);
  const float sx = 1.f + 0.08f * float(v % 3), sy = 1.f + 0.05f * float((v + 1) % 2),
              sz = 1.f - 0.06f * float(v % 2);
  for (auto& p : mesh.vertices) p = Eigen::Vector3f(sx * p.x(), sy * p.y(), sz * p.z());
  LabelledCloud c;
  c.category = shape;
  c.name = shape + "_" + std::to_string(v);
  c.cloud = vertex_surfels(mesh, auto_vertex_radius(mesh));
  for (const auto& e : mesh.label_set.entries) c.label_names.push_back(e.name);
  return c;
}

// `variants` variants of each shape, leaving out variant `skip` (-1: none).
inline std::vector<LabelledCloud> builtin_training_set(const std::vector<std::string>& shapes,
                                                       int variants, int skip = -1) {
  std::vector<LabelledCloud> out;
  for (const std::string& s : shapes)
    for (int v = 0; v < variants; ++v)
      if (v != skip) out.push_back(builtin_variant(s, v));
  return out;
}

}  // namespace partgrasp::test
