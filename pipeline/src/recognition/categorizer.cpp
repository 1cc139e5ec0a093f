#include "partgrasp/pipeline/recognition/categorizer.hpp"

#include <algorithm>
#include <chrono>

#include <tbb/parallel_for.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/stopwatch.hpp"

namespace partgrasp {

namespace {

// Σ_{G′ ∈ bank} min_k BiSH(G_k, G′): the reverse half of eq. (3), the test image first as
// always (spec §4). Pruned per G′ by the lower bound, exactly.
std::int64_t reverse_sum(std::span<const SlabImage* const> test,
                         std::span<const SlabImage* const> bank, const SearchOptions& search,
                         std::int64_t& evaluated) {
  std::int64_t sum = 0;
  SearchStats stats;
  for (const SlabImage* g : bank) sum += nearest_query(test, *g, search, &stats).value;
  evaluated += stats.evaluated;
  return sum;
}

}  // namespace

std::string_view to_string(SetDistance distance) {
  return distance == SetDistance::oneway ? "oneway" : "symmetric";
}

SetDistance set_distance_from_string(std::string_view name) {
  if (name == "oneway") return SetDistance::oneway;
  if (name == "symmetric") return SetDistance::symmetric;
  throw InvalidInput("unknown set distance '" + std::string(name) +
                     "' (expected oneway or symmetric)");
}

Categorization categorize(const PartDataset& ds, const TestViews& test,
                          const CategorizeOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const int categories = int(ds.categories.size());
  if (categories == 0) throw InvalidInput("categorize: the dataset has no categories");
  if (test.slabs.empty()) throw InvalidInput("categorize: no test views");

  std::vector<std::vector<std::int32_t>> bank_ids(categories);
  std::vector<std::vector<const SlabImage*>> banks(categories);
  for (int c = 0; c < categories; ++c) {
    // A category without prototypes is searched whole (as the reference does).
    bank_ids[c] = options.all_images || ds.categories[c].prototypes.empty()
                      ? ds.category_image_ids(c)
                      : ds.prototype_image_ids(c);
    banks[c] = ds.bank(bank_ids[c]);
  }
  SearchOptions search;
  search.bish = ds.params.bish_options();
  search.prune = options.prune;
  search.parallel = false;  // parallel over (category, view) instead

  const int views = int(test.slabs.size());
  std::vector<std::int64_t> nearest(std::size_t(categories) * views, 0);
  std::vector<SearchStats> stats(std::size_t(categories) * views);
  // On the GPU, all categories' banks in one list, category c's entries [sub_banks[c],
  // sub_banks[c + 1]): one call for the one-way sums, one for the reverse sums.
  std::vector<std::int32_t> all_ids, sub_banks = {0};
  if (options.device == SearchDevice::cuda) {
    for (int c = 0; c < categories; ++c) {
      all_ids.insert(all_ids.end(), bank_ids[c].begin(), bank_ids[c].end());
      sub_banks.push_back(std::int32_t(all_ids.size()));
    }
    const std::vector<NearestImage> hits = nearest_per_sub_bank_on_gpu(
        ds, test.slabs, all_ids, sub_banks, search, &stats[0], "categorize");
    for (std::size_t cv = 0; cv < nearest.size(); ++cv) nearest[cv] = hits[cv].value;
  } else {
    tbb::parallel_for(0, categories * views, [&](int cv) {
      const int c = cv / views, k = cv % views;
      // An empty bank gives INT_MAX (image_search.hpp), so such a category never wins.
      nearest[cv] = nearest_image(test.slabs[k], banks[c], search, &stats[cv]).value;
    });
  }

  Categorization out;
  out.scores.assign(categories, 0);
  for (int c = 0; c < categories; ++c)
    for (int k = 0; k < views; ++k) out.scores[c] += nearest[std::size_t(c) * views + k];
  for (const SearchStats& s : stats) {
    out.pairs_considered += s.candidates;
    out.pairs_evaluated += s.evaluated;
  }
  if (options.distance == SetDistance::symmetric) {
    std::vector<std::int64_t> reverse(categories, 0), evaluated(categories, 0);
    if (options.device == SearchDevice::cuda) {
      // Each bank image's nearest view; the same sums as reverse_sum().
      SearchStats s;
      const std::vector<NearestImage> hits =
          nearest_views_on_gpu(ds, test.slabs, all_ids, search, &s, "categorize");
      for (int c = 0; c < categories; ++c)
        for (std::int32_t j = sub_banks[c]; j < sub_banks[c + 1]; ++j) reverse[c] += hits[j].value;
      evaluated[0] = s.evaluated;
    } else {
      std::vector<const SlabImage*> test_views;
      for (const SlabImage& view : test.slabs) test_views.push_back(&view);
      tbb::parallel_for(0, categories, [&](int c) {
        reverse[c] = reverse_sum(test_views, banks[c], search, evaluated[c]);
      });
    }
    for (int c = 0; c < categories; ++c) {
      out.scores[c] = std::min(out.scores[c], reverse[c]);  // eq. (3)
      out.pairs_considered += std::int64_t(banks[c].size()) * views;
      out.pairs_evaluated += evaluated[c];
    }
  }
  // eq. (5): the least score; the first category (by name) on ties.
  out.category = int(std::min_element(out.scores.begin(), out.scores.end()) - out.scores.begin());
  out.seconds = seconds_since(t0);
  return out;
}

}  // namespace partgrasp
