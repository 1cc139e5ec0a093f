#include "partgrasp/pipeline/recognition/query_input.hpp"

#include <algorithm>
#include <charconv>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/normals.hpp"
#include "partgrasp/pipeline/synth/object_families.hpp"
#include "partgrasp/pipeline/synth/synth_dataset.hpp"

namespace partgrasp {

namespace {

// "synth:CATEGORY:SEED" -> the generated object's vertex surfels, as load_surfels does meshes.
LoadedInput load_synth(std::string_view input, const BishPaParams& params) {
  const std::string_view spec = input.substr(6);
  const std::size_t colon = spec.rfind(':');
  std::uint64_t seed = 0;
  const char* end = spec.data() + spec.size();
  if (colon == std::string_view::npos ||
      std::from_chars(spec.data() + colon + 1, end, seed).ptr != end || colon + 1 == spec.size())
    throw InvalidInput("input '" + std::string(input) +
                       "': expected synth:CATEGORY:SEED, e.g. synth:cup:12");
  const std::string_view category = spec.substr(0, colon);
  const TriMesh mesh = make_synth_object(category, seed);
  LoadedInput in;
  in.kind = "synth";
  in.mesh_vertices = mesh.num_vertices();
  in.mesh_faces = mesh.num_faces();
  in.cloud = synth_cloud(category, seed, mesh, params).cloud;  // as the dataset's synth clouds are
  in.surfel_radius = in.cloud.radii.front();
  return in;
}

}  // namespace

LoadedInput load_query(std::string_view input, const BishPaParams& params) {
  if (input.substr(0, 6) == "synth:") {
    LoadedInput in = load_synth(input, params);
    in.cloud.labels.clear();
    in.cloud.label_set = {};
    return in;
  }
  LoadOptions lo;
  lo.surfel_radius = params.surfel_radius;
  LoadedInput in = load_surfels(input, lo);
  if (in.kind == "cloud" && !in.radii_from_file) {
    // r_eff = ½ max distance to the tangential 5-NN (reference_radii) from a negligible base,
    // so the discs close the gaps between neighbouring points.
    reference_radii(in.cloud, 1e-4f * std::max(bounds(in.cloud).half_diagonal(), 1e-6f));
  }
  in.cloud.labels.clear();  // a query's own labels (if any) play no part
  in.cloud.label_set = {};
  return in;
}

}  // namespace partgrasp
