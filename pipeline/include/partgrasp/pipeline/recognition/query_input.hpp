// A query for categorisation or segmentation, loaded the way the dataset's clouds were made:
// a mesh as vertex surfels with the dataset's radius rule, a cloud with its own radii or, when
// the file has none, discs sized by the point spacing (spec §1.2, the reference renderer's rule).
#pragma once

#include <string_view>

#include "partgrasp/engine/load_input.hpp"
#include "partgrasp/pipeline/recognition/bish_pa_params.hpp"

namespace partgrasp {

// load_surfels() with the parameters' surfel radius, or, for "synth:CATEGORY:SEED", that generated
// object (synth/object_families.hpp) as vertex surfels; any labels in the input are dropped.
// Throws as load_surfels() does, InvalidInput for a malformed synth: name or unknown category.
LoadedInput load_query(std::string_view input, const BishPaParams& params);

}  // namespace partgrasp
