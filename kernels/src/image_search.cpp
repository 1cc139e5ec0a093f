#include "partgrasp/kernels/image_search.hpp"

#include <algorithm>
#include <atomic>
#include <climits>
#include <stdexcept>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "search_key.hpp"

namespace partgrasp {

namespace {

using search_key::Key;
using search_key::key_value;
using search_key::kNoKey;
using search_key::make_key;
// The bank index of a key.
inline std::size_t key_index(Key key) {
  return std::size_t(search_key::key_position(key));
}

// best = min(best, key), shared between threads.
inline void lower_to(std::atomic<Key>& best, Key key) {
  Key current = best.load(std::memory_order_relaxed);
  while (key < current && !best.compare_exchange_weak(current, key, std::memory_order_relaxed)) {
  }
}

// Runs body(begin, end) over [0, count), split over the oneTBB pool or in one piece.
template <typename Body>
void for_ranges(std::size_t count, bool parallel, const Body& body) {
  if (!parallel || count < 2) {
    body(std::size_t{0}, count);
    return;
  }
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, count),
      [&body](const tbb::blocked_range<std::size_t>& r) { body(r.begin(), r.end()); });
}

// How many of the smallest-bound candidates are evaluated first, so that the shared best is
// near the answer before the pruned scan starts.
constexpr std::size_t kSeedCandidates = 8;

}  // namespace

NearestImage nearest_image(const SlabImage& query, std::span<const SlabImage* const> bank,
                           const SearchOptions& options, SearchStats* stats) {
  const std::size_t count = bank.size();
  if (count > std::size_t(INT_MAX))  // the index is an int
    throw std::invalid_argument("nearest_image: " + std::to_string(count) +
                                " bank entries, at most INT_MAX");
  for (std::size_t i = 0; i < count; ++i)
    if (bank[i] == nullptr)
      throw std::invalid_argument("nearest_image: bank entry " + std::to_string(i) + " is null");
  if (stats != nullptr) stats->candidates += std::int64_t(count);
  if (count == 0) return {};

  const BishOptions& bish_options = options.bish;
  std::atomic<Key> best{kNoKey};
  std::atomic<std::int64_t> evaluated{0};

  if (!options.prune) {
    for_ranges(count, options.parallel, [&](std::size_t begin, std::size_t end) {
      Key local = kNoKey;
      for (std::size_t i = begin; i < end; ++i)
        local = std::min(local, make_key(bish(query, *bank[i], bish_options), int(i)));
      lower_to(best, local);
      evaluated.fetch_add(std::int64_t(end - begin), std::memory_order_relaxed);
    });
  } else {
    // spec §8.2 "Pruned nearest-image search". Every candidate's key (LB, i) is ≤ its true key
    // (BiSH, i), so a candidate whose bound key exceeds the best true key found can neither beat
    // it nor win a tie against it (a tie with a lower index has a smaller key). The answer is the
    // least true key, whatever the order of evaluation: it is the exhaustive argmin.
    std::vector<Key> bounds(count);
    for_ranges(count, options.parallel, [&](std::size_t begin, std::size_t end) {
      for (std::size_t i = begin; i < end; ++i)
        bounds[i] = make_key(bish_lower_bound(query, *bank[i], bish_options), int(i));
    });
    // The few least bounds first: they usually hold the answer, and then the scan below
    // evaluates little more than the candidates whose bound lies below it.
    const std::size_t seeds = std::min(kSeedCandidates, count);
    std::nth_element(bounds.begin(), bounds.begin() + std::ptrdiff_t(seeds - 1), bounds.end());
    Key seeded = kNoKey;
    for (std::size_t k = 0; k < seeds; ++k) {
      const std::size_t i = key_index(bounds[k]);
      seeded = std::min(seeded, make_key(bish(query, *bank[i], bish_options), int(i)));
    }
    best.store(seeded, std::memory_order_relaxed);
    evaluated.store(std::int64_t(seeds), std::memory_order_relaxed);
    for_ranges(count - seeds, options.parallel, [&](std::size_t begin, std::size_t end) {
      std::int64_t local_evaluated = 0;
      for (std::size_t k = seeds + begin; k < seeds + end; ++k) {
        const Key bound = bounds[k];
        if (bound > best.load(std::memory_order_relaxed)) continue;
        const std::size_t i = key_index(bound);
        lower_to(best, make_key(bish(query, *bank[i], bish_options), int(i)));
        ++local_evaluated;
      }
      evaluated.fetch_add(local_evaluated, std::memory_order_relaxed);
    });
  }

  if (stats != nullptr) stats->evaluated += evaluated.load();
  const Key answer = best.load();
  return {int(key_index(answer)), key_value(answer)};
}

NearestImage nearest_query(std::span<const SlabImage* const> queries, const SlabImage& image,
                           const SearchOptions& options, SearchStats* stats) {
  if (queries.size() > std::size_t(INT_MAX))
    throw std::invalid_argument("nearest_query: " + std::to_string(queries.size()) +
                                " queries, at most INT_MAX");
  NearestImage best;
  std::int64_t evaluated = 0;
  for (std::size_t q = 0; q < queries.size(); ++q) {
    if (queries[q] == nullptr)
      throw std::invalid_argument("nearest_query: query " + std::to_string(q) + " is null");
    // Strictly lower values only: a later query that ties keeps the earlier one.
    if (options.prune && bish_lower_bound(*queries[q], image, options.bish) >= best.value) continue;
    ++evaluated;
    const int value = bish(*queries[q], image, options.bish);
    if (value < best.value) best = {int(q), value};
  }
  if (stats != nullptr) {
    stats->candidates += std::int64_t(queries.size());
    stats->evaluated += evaluated;
  }
  return best;
}

}  // namespace partgrasp
