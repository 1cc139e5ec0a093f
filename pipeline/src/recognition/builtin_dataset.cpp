#include "partgrasp/pipeline/recognition/builtin_dataset.hpp"

#include "partgrasp/engine/builtin_shapes.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/load_input.hpp"
#include "partgrasp/engine/mesh_to_surfels.hpp"

namespace partgrasp {

LabelledCloud builtin_variant(const std::string& shape, int v, const BishPaParams& params) {
  if (v < 0) throw InvalidInput("builtin_variant: variant " + std::to_string(v) + " < 0");
  TriMesh mesh = make_builtin_shape(shape);
  const float sx = 1.f + 0.08f * float(v % 3), sy = 1.f + 0.05f * float((v + 1) % 2),
              sz = 1.f - 0.06f * float(v % 2);
  for (auto& p : mesh.vertices) p = Eigen::Vector3f(sx * p.x(), sy * p.y(), sz * p.z());
  LabelledCloud c;
  c.category = shape;
  c.name = shape + "_" + std::to_string(v);
  c.cloud = vertex_surfels(
      mesh, params.surfel_radius > 0 ? params.surfel_radius : auto_vertex_radius(mesh));
  for (const auto& e : mesh.label_set.entries) c.label_names.push_back(e.name);
  return c;
}

std::vector<LabelledCloud> builtin_clouds(const std::vector<std::string>& shapes, int first,
                                          int count, const BishPaParams& params) {
  std::vector<LabelledCloud> out;
  for (const std::string& s : shapes)
    for (int v = first; v < first + count; ++v) out.push_back(builtin_variant(s, v, params));
  return out;
}

}  // namespace partgrasp
