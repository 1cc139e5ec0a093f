#include "partgrasp/pipeline/recognition/query_input.hpp"

#include <algorithm>

#include "partgrasp/engine/normals.hpp"

namespace partgrasp {

LoadedInput load_query(std::string_view input, const BishPaParams& params) {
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
