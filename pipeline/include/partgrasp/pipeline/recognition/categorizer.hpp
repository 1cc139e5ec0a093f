// Categorisation (spec §4, paper.md eq. (3) and (5)): the category whose prototype views are
// nearest, in BiSH, to the test views.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "partgrasp/kernels/image_search.hpp"
#include "partgrasp/pipeline/recognition/part_dataset.hpp"
#include "partgrasp/pipeline/recognition/search_device.hpp"
#include "partgrasp/pipeline/recognition/test_views.hpp"

namespace partgrasp {

enum class SetDistance : std::uint8_t {
  oneway,     // Σ_{k∈B} min_{G′∈𝒢′_c} BiSH(G_k, G′): the reference (compat), Table II
  symmetric,  // BiSH_s of eq. (3): the min of the one-way sum and the reverse sum
};

// "oneway" / "symmetric"; from_string throws InvalidInput listing the accepted names.
std::string_view to_string(SetDistance distance);
SetDistance set_distance_from_string(std::string_view name);

struct CategorizeOptions {
  SetDistance distance = SetDistance::oneway;
  bool all_images = false;  // compare against every image of a category, not its prototypes
  bool prune = true;        // exact lower-bound pruning (spec §8.2); false = exhaustive
  // Where the searches run, the reverse sum of `symmetric` included; the same scores either way.
  SearchDevice device = SearchDevice::cpu;
};

struct Categorization {
  int category = -1;                 // the winner; ties to the first category by name
  std::vector<std::int64_t> scores;  // per dataset category
  std::int64_t pairs_evaluated = 0, pairs_considered = 0;
  double seconds = 0;
};

// Throws InvalidInput for a dataset without categories or no test views, Unavailable for
// SearchDevice::cuda where the GPU path cannot run (usable_search_device() falls back).
Categorization categorize(const PartDataset& dataset, const TestViews& test,
                          const CategorizeOptions& options = {});

}  // namespace partgrasp
