#include "partgrasp/kernels/flat_bank.hpp"

#include <algorithm>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>

#include "flat_bish.hpp"

namespace partgrasp {

namespace {

std::string where(std::size_t image, int d) {
  return "flat bank: image " + std::to_string(image) + (d == 0 ? " rows" : " cols");
}

void append_set(const SlabSet& set, std::size_t image, int d, FlatSlabBank& bank) {
  if (set.count() > kMaxSlabs)
    throw std::invalid_argument(where(image, d) + ": " + std::to_string(set.count()) +
                                " slabs, expected 0.." + std::to_string(kMaxSlabs));
  bank.slab_begin.push_back(std::int32_t(bank.first.size()));
  bank.slab_count.push_back(set.count());
  bank.length.push_back(set.length);
  for (int k = 0; k < set.count(); ++k) {
    const Slab& s = set.slabs[k];
    // The per-pair code reads run_count + 1 hole intervals, as hole_class() makes them.
    const int holes = s.run_count == 0 ? 0 : s.run_count + 1;
    if (s.run_count < 0 || s.hole_count != holes)
      throw std::invalid_argument(where(image, d) + " slab " + std::to_string(k) + ": " +
                                  std::to_string(s.run_count) + " runs and " +
                                  std::to_string(s.hole_count) + " hole intervals, expected " +
                                  std::to_string(holes));
    if (bank.runs.size() + std::size_t(s.run_count) + std::size_t(holes) >
        std::numeric_limits<std::uint32_t>::max())
      throw std::invalid_argument(where(image, d) + ": more runs than a 32-bit offset holds");
    bank.first.push_back(s.first);
    bank.last.push_back(s.last);
    bank.run_count.push_back(s.run_count);
    bank.run_begin.push_back(std::uint32_t(bank.runs.size()));
    const std::span<const Run> line = set.line(k);
    bank.runs.insert(bank.runs.end(), line.begin(), line.end());
    bank.hole_begin.push_back(std::uint32_t(bank.runs.size()));
    const std::span<const Run> hole_class = set.holes(k);
    bank.runs.insert(bank.runs.end(), hole_class.begin(), hole_class.end());
  }
}

flat::BankView view_of(const FlatSlabBank& b) {
  return {b.slab_begin.data(), b.slab_count.data(), b.length.data(),
          b.first.data(),      b.last.data(),       b.run_count.data(),
          b.run_begin.data(),  b.hole_begin.data(), b.runs.data()};
}

void check_index(const FlatSlabBank& bank, int i, const char* what) {
  if (i < 0 || i >= bank.images())
    throw std::invalid_argument(std::string("flat_bish: ") + what + " image " + std::to_string(i) +
                                " of " + std::to_string(bank.images()));
}

}  // namespace

std::size_t FlatSlabBank::bytes() const {
  return (slab_begin.size() + slab_count.size() + length.size()) * sizeof(std::int32_t) +
         (first.size() + last.size() + run_count.size()) * sizeof(std::int16_t) +
         (run_begin.size() + hole_begin.size()) * sizeof(std::uint32_t) + runs.size() * sizeof(Run);
}

FlatSlabBank make_flat_bank(std::span<const SlabImage* const> images) {
  FlatSlabBank bank;
  bank.slab_begin.reserve(2 * images.size());
  for (std::size_t i = 0; i < images.size(); ++i) {
    if (images[i] == nullptr)
      throw std::invalid_argument("flat bank: image " + std::to_string(i) + " is null");
    append_set(images[i]->rows, i, 0, bank);
    append_set(images[i]->cols, i, 1, bank);
  }
  return bank;
}

int flat_bish(const FlatSlabBank& tests, int t, const FlatSlabBank& data, int d,
              const BishOptions& options) {
  check_index(tests, t, "test");
  check_index(data, d, "dataset");
  return flat::pair_value<false>(view_of(tests), t, view_of(data), d, options.dp_compat,
                                 options.both_directions);
}

int flat_bish_lower_bound(const FlatSlabBank& tests, int t, const FlatSlabBank& data, int d,
                          const BishOptions& options) {
  check_index(tests, t, "test");
  check_index(data, d, "dataset");
  return flat::pair_value<true>(view_of(tests), t, view_of(data), d, options.dp_compat,
                                options.both_directions);
}

namespace {

// The three passes of cuda_search.cu over `rows` rows of `search`, each pass over a row's columns
// in the order `order_seed` shuffles.
std::vector<NearestImage> run_passes(const flat::Search& search, int rows, bool prune,
                                     std::uint64_t order_seed, SearchStats* stats) {
  std::vector<int> order(static_cast<std::size_t>(search.count));
  std::iota(order.begin(), order.end(), 0);
  if (order_seed != 0) std::shuffle(order.begin(), order.end(), std::mt19937_64(order_seed));

  std::vector<NearestImage> out(static_cast<std::size_t>(rows));
  std::vector<flat::Key> keys(static_cast<std::size_t>(search.count));
  std::vector<flat::Key> leaders(static_cast<std::size_t>(flat::seed_groups(search.count)));
  auto leader_of = [&](int c) -> flat::Key& { return leaders[std::size_t(c / flat::kSeedGroup)]; };
  for (int r = 0; r < rows; ++r) {
    const int columns = search.columns(r);
    if (stats != nullptr) stats->candidates += columns;
    std::int64_t evaluated = 0;
    flat::Key best = flat::kNoKey;
    if (prune) {
      std::fill(leaders.begin(), leaders.end(), flat::kNoKey);
      for (const int c : order)  // 1
        if (c < columns) {
          keys[c] = search.bound_key(r, c);
          leader_of(c) = std::min(leader_of(c), keys[c]);
        }
      for (const int c : order)  // 2
        if (c < columns && keys[c] == leader_of(c)) {
          best = std::min(best, search.true_key(r, c));
          ++evaluated;
        }
    }
    for (const int c : order)  // 3
      if (c < columns && (!prune || flat::needs_evaluation(keys[c], leader_of(c), best))) {
        best = std::min(best, search.true_key(r, c));
        ++evaluated;
      }
    if (best != flat::kNoKey) out[r] = {flat::key_position(best), flat::key_value(best)};
    if (stats != nullptr) stats->evaluated += evaluated;
  }
  return out;
}

flat::Search make_search(const FlatSlabBank& queries, const FlatSlabBank& bank,
                         const std::int32_t* candidates, const std::int32_t* sub_banks, int count,
                         const SearchOptions& options, bool reverse) {
  return {view_of(queries),
          view_of(bank),
          candidates,
          sub_banks,
          count,
          queries.images(),
          0,
          options.bish.dp_compat,
          options.bish.both_directions,
          reverse};
}

}  // namespace

int check_sub_banks(std::span<const std::int32_t> sub_banks, std::size_t candidates,
                    const char* who) {
  if (sub_banks.empty() || sub_banks.front() != 0 || std::size_t(sub_banks.back()) != candidates)
    throw std::invalid_argument(std::string(who) + ": sub-bank offsets must run from 0 to " +
                                std::to_string(candidates) + " (the candidates)");
  int largest = 0;
  for (std::size_t s = 0; s + 1 < sub_banks.size(); ++s) {
    if (sub_banks[s + 1] < sub_banks[s])
      throw std::invalid_argument(std::string(who) + ": sub-bank " + std::to_string(s) +
                                  " ends at " + std::to_string(sub_banks[s + 1]) +
                                  " before it begins at " + std::to_string(sub_banks[s]));
    largest = std::max(largest, sub_banks[s + 1] - sub_banks[s]);
  }
  return largest;
}

std::vector<NearestImage> flat_nearest(const FlatSlabBank& queries, const FlatSlabBank& bank,
                                       const std::vector<std::int32_t>* candidates,
                                       const SearchOptions& options, std::uint64_t order_seed,
                                       SearchStats* stats) {
  const int count = candidates != nullptr ? int(candidates->size()) : bank.images();
  if (candidates != nullptr)
    for (const std::int32_t c : *candidates) check_index(bank, c, "candidate");
  const flat::Search search =
      make_search(queries, bank, candidates != nullptr ? candidates->data() : nullptr, nullptr,
                  count, options, false);
  return run_passes(search, queries.images(), options.prune, order_seed, stats);
}

std::vector<NearestImage> flat_nearest_per_sub_bank(const FlatSlabBank& queries,
                                                    const FlatSlabBank& bank,
                                                    const std::vector<std::int32_t>& candidates,
                                                    const std::vector<std::int32_t>& sub_banks,
                                                    const SearchOptions& options,
                                                    std::uint64_t order_seed, SearchStats* stats) {
  for (const std::int32_t c : candidates) check_index(bank, c, "candidate");
  const int largest = check_sub_banks(sub_banks, candidates.size(), "flat search");
  const flat::Search search =
      make_search(queries, bank, candidates.data(), sub_banks.data(), largest, options, false);
  return run_passes(search, int(sub_banks.size() - 1) * queries.images(), options.prune, order_seed,
                    stats);
}

std::vector<NearestImage> flat_nearest_queries(const FlatSlabBank& queries,
                                               const FlatSlabBank& bank,
                                               const std::vector<std::int32_t>& candidates,
                                               const SearchOptions& options,
                                               std::uint64_t order_seed, SearchStats* stats) {
  for (const std::int32_t c : candidates) check_index(bank, c, "candidate");
  const flat::Search search =
      make_search(queries, bank, candidates.data(), nullptr, queries.images(), options, true);
  return run_passes(search, int(candidates.size()), options.prune, order_seed, stats);
}

}  // namespace partgrasp
