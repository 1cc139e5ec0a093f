// Nearest-image search over a bank of dataset images (spec §8.2): the argmin of BiSH(query, ·),
// ties to the lowest bank index, exactly what exhaustive search returns. The lower bound of
// bish_lower_bound() only skips candidates whose value cannot beat the best found.
#pragma once

#include <climits>
#include <cstdint>
#include <span>

#include "partgrasp/kernels/bish.hpp"

namespace partgrasp {

struct NearestImage {
  int index = -1;       // into the bank; -1 for an empty bank
  int value = INT_MAX;  // BiSH(query, bank[index])
};

struct SearchStats {
  std::int64_t candidates = 0;  // bank entries considered
  // Full BiSH values computed (the rest were pruned). With `parallel`, how soon a good best is
  // shared between threads varies, so this count may differ between runs; the result never does.
  std::int64_t evaluated = 0;
};

struct SearchOptions {
  BishOptions bish;
  bool prune = true;     // false: exhaustive (for tests and benchmarks)
  bool parallel = true;  // split the bank over the oneTBB pool; the result does not change
};

// The bank holds pointers so that a subset (one category, one cloud) needs no copy. Null
// entries are not allowed. `stats`, when given, is added to.
NearestImage nearest_image(const SlabImage& query, std::span<const SlabImage* const> bank,
                           const SearchOptions& options = {}, SearchStats* stats = nullptr);

// The reverse search, for the reverse sum of BiSH_s (eq. (3)): the query q of least
// BiSH(*queries[q], image), the query still BiSH's first image, ties to the lowest q; {-1,
// INT_MAX} without queries. options.prune skips a query whose lower bound cannot beat the best
// (the same answer). Runs on the calling thread: options.parallel is ignored, as queries are few.
// CudaImageBank::nearest_queries() is its GPU counterpart.
NearestImage nearest_query(std::span<const SlabImage* const> queries, const SlabImage& image,
                           const SearchOptions& options = {}, SearchStats* stats = nullptr);

}  // namespace partgrasp
