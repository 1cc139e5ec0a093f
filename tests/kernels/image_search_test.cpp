// Nearest-image search (spec §8.2): the pruned and the parallel searches return exactly the
// exhaustive argmin, ties to the lowest bank index.
#include "partgrasp/kernels/image_search.hpp"

#include <gtest/gtest.h>

#include <climits>
#include <random>
#include <stdexcept>
#include <vector>

#include "slab_fixtures.hpp"

namespace partgrasp {
namespace {

SlabImage random_image(std::mt19937_64& rng, int size, int max_row_slabs, int max_col_slabs) {
  return {test::random_slab_set(rng, Direction::rows, 1 + int(rng() % max_row_slabs), size),
          test::random_slab_set(rng, Direction::cols, 1 + int(rng() % max_col_slabs), size)};
}

// The definition: the first index of the least bish() value.
NearestImage plain_argmin(const SlabImage& query, const std::vector<const SlabImage*>& bank,
                          const BishOptions& options) {
  NearestImage best;
  for (std::size_t i = 0; i < bank.size(); ++i) {
    const int value = bish(query, *bank[i], options);
    if (value < best.value) best = {int(i), value};
  }
  return best;
}

// A bank of `size` images drawn from a pool of `distinct` ones, so that exact duplicates (and
// therefore ties) are common; some of the query's own copies and near-copies are included.
struct Bank {
  std::vector<SlabImage> pool;
  std::vector<const SlabImage*> entries;
};

Bank make_bank(std::mt19937_64& rng, int size, int distinct, int image_size) {
  Bank bank;
  for (int k = 0; k < distinct; ++k) bank.pool.push_back(random_image(rng, image_size, 5, 5));
  for (int k = 0; k < size; ++k) bank.entries.push_back(&bank.pool[rng() % bank.pool.size()]);
  return bank;
}

TEST(NearestImage, PrunedParallelAndExhaustiveAgree) {
  std::mt19937_64 rng(424242);
  int queries = 0, tied_answers = 0;
  long evaluated_pruned = 0, candidates = 0;
  for (int round = 0; round < 60; ++round) {
    // Small images and few distinct lines make equal values frequent.
    const int image_size = 4 + int(rng() % 30);
    const Bank bank = make_bank(rng, 100 + int(rng() % 400), 5 + int(rng() % 60), image_size);
    for (int q = 0; q < 5; ++q) {
      // Queries: fresh images, and bank images (whose answer ties with all their copies).
      const SlabImage query = q < 3 ? random_image(rng, image_size, 10, 10)
                                    : *bank.entries[rng() % bank.entries.size()];
      for (const bool compat : {true, false}) {
        const BishOptions bish_options{compat, true};
        const NearestImage expected = plain_argmin(query, bank.entries, bish_options);
        int ties = 0;
        for (const SlabImage* data : bank.entries)
          ties += bish(query, *data, bish_options) == expected.value;
        tied_answers += ties > 1;
        for (const bool prune : {true, false})
          for (const bool parallel : {true, false}) {
            SearchOptions options;
            options.bish = bish_options;
            options.prune = prune;
            options.parallel = parallel;
            SearchStats stats;
            const NearestImage found = nearest_image(query, bank.entries, options, &stats);
            ASSERT_EQ(found.index, expected.index)
                << "round " << round << " query " << q << " prune " << prune << " parallel "
                << parallel << " compat " << compat;
            ASSERT_EQ(found.value, expected.value);
            ASSERT_EQ(stats.candidates, std::int64_t(bank.entries.size()));
            if (prune) {
              ASSERT_LE(stats.evaluated, stats.candidates);
              evaluated_pruned += stats.evaluated;
              candidates += stats.candidates;
            } else {
              ASSERT_EQ(stats.evaluated, stats.candidates);
            }
          }
        ++queries;
      }
    }
  }
  EXPECT_EQ(queries, 600);
  EXPECT_GT(tied_answers, 100);             // the tie rule was exercised
  EXPECT_LT(evaluated_pruned, candidates);  // and pruning skipped work
  std::printf("pruned search evaluated %ld of %ld candidates\n", evaluated_pruned, candidates);
}

TEST(NearestImage, TiesGoToTheLowestIndex) {
  std::mt19937_64 rng(17);
  const SlabImage a = random_image(rng, 32, 5, 5);
  SlabImage b = random_image(rng, 32, 5, 5);
  const SlabImage query = a;
  // The answer (a copy of the query, value 0) at indices 7, 3 and 250 of a bank of b's.
  std::vector<const SlabImage*> bank(300, &b);
  for (const std::size_t k : {250u, 7u, 3u}) bank[k] = &a;
  for (const bool prune : {true, false})
    for (const bool parallel : {true, false}) {
      SearchOptions options;
      options.prune = prune;
      options.parallel = parallel;
      const NearestImage found = nearest_image(query, bank, options);
      EXPECT_EQ(found.index, 3);
      EXPECT_EQ(found.value, 0);
    }
  // Every entry equal: index 0.
  const std::vector<const SlabImage*> same(500, &b);
  EXPECT_EQ(nearest_image(query, same).index, 0);
}

TEST(NearestImage, EmptyBankAndNullEntries) {
  std::mt19937_64 rng(1);
  const SlabImage query = random_image(rng, 16, 3, 3);
  SearchStats stats;
  const NearestImage none = nearest_image(query, {}, {}, &stats);
  EXPECT_EQ(none.index, -1);
  EXPECT_EQ(none.value, INT_MAX);
  EXPECT_EQ(stats.candidates, 0);
  const std::vector<const SlabImage*> bank{&query, nullptr};
  EXPECT_THROW(nearest_image(query, bank), std::invalid_argument);
}

TEST(NearestImage, StatsAccumulate) {
  std::mt19937_64 rng(2);
  const Bank bank = make_bank(rng, 50, 50, 20);
  const SlabImage query = random_image(rng, 20, 10, 10);
  SearchStats stats;
  SearchOptions exhaustive;
  exhaustive.prune = false;
  nearest_image(query, bank.entries, exhaustive, &stats);
  nearest_image(query, bank.entries, exhaustive, &stats);
  EXPECT_EQ(stats.candidates, 100);
  EXPECT_EQ(stats.evaluated, 100);
}

// The reverse search: each image's nearest query, pruned or not, is the definition's (the query
// first, ties to the lowest query: the queries repeat, so ties are common).
TEST(NearestQuery, PrunedAndExhaustiveGiveTheDefinition) {
  std::mt19937_64 rng(17);
  const Bank queries = make_bank(rng, 60, 25, 20);
  const Bank images = make_bank(rng, 40, 40, 20);
  for (const SearchOptions& options : test::search_option_sets()) {
    SearchStats stats;
    for (const SlabImage* image : images.entries) {
      const NearestImage got = nearest_query(queries.entries, *image, options, &stats);
      const NearestImage want =
          test::nearest_query_by_definition(queries.entries, *image, options.bish);
      ASSERT_EQ(got.index, want.index)
          << "compat " << options.bish.dp_compat << " prune " << options.prune;
      ASSERT_EQ(got.value, want.value);
    }
    EXPECT_EQ(stats.candidates, 60 * 40);
    if (options.prune)
      EXPECT_LT(stats.evaluated, stats.candidates);
    else
      EXPECT_EQ(stats.evaluated, stats.candidates);
  }
  const NearestImage none = nearest_query({}, *images.entries[0]);
  EXPECT_EQ(none.index, -1);
  EXPECT_EQ(none.value, INT_MAX);
  const std::vector<const SlabImage*> with_null{images.entries[0], nullptr};
  EXPECT_THROW(nearest_query(with_null, *images.entries[1]), std::invalid_argument);
}

}  // namespace
}  // namespace partgrasp
