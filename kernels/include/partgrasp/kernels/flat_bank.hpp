// A bank of slab images in one flat structure-of-arrays layout (issue 12): what the CUDA search
// uploads once, and what its per-pair code reads. Each SlabImage keeps its slabs and runs in
// shared arrays of its own; here every image's two directions are ranges of one slab table, and
// every slab's representative line and hole class are ranges of one run table.
//
// flat_bish() and flat_bish_lower_bound() run, on the host, the very code the CUDA kernels run
// per (test image, dataset image) pair (kernels/src/flat_bish.hpp), so the tests check that code
// against bish() on machines without a GPU.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "partgrasp/kernels/bish.hpp"
#include "partgrasp/kernels/image_search.hpp"
#include "partgrasp/kernels/slabs.hpp"

namespace partgrasp {

struct FlatSlabBank {
  // Per image and direction (index 2 * image + d, d = 0 rows, 1 cols): the first slab in the slab
  // table, the slab count and the line length.
  std::vector<std::int32_t> slab_begin;
  std::vector<std::int32_t> slab_count;
  std::vector<std::int32_t> length;
  // Per slab: the representative line's extremes and run count, and where its runs and hole
  // class start in `runs` (the hole class has run_count + 1 intervals).
  std::vector<std::int16_t> first, last, run_count;
  std::vector<std::uint32_t> run_begin, hole_begin;
  std::vector<Run> runs;

  int images() const { return int(slab_begin.size() / 2); }
  std::size_t bytes() const;  // the device memory the arrays take
};

// Flattens `images` in order (entry i is image i). Throws std::invalid_argument on a null entry,
// more than kMaxSlabs slabs in a direction, or more runs than a 32-bit offset holds.
FlatSlabBank make_flat_bank(std::span<const SlabImage* const> images);

// Sub-bank offsets (CudaImageBank::nearest_per_sub_bank): S + 1 ascending offsets from 0 to
// `candidates`. Returns the largest sub-bank's size (the columns of the search's rows); throws
// std::invalid_argument, prefixed with `who`, otherwise.
int check_sub_banks(std::span<const std::int32_t> sub_banks, std::size_t candidates,
                    const char* who);

// BiSH(test image `t` of `tests`, dataset image `d` of `data`), computed by the flat per-pair code
// (the same number as bish() on the original images).
int flat_bish(const FlatSlabBank& tests, int t, const FlatSlabBank& data, int d,
              const BishOptions& options);
// The same for bish_lower_bound().
int flat_bish_lower_bound(const FlatSlabBank& tests, int t, const FlatSlabBank& data, int d,
                          const BishOptions& options);

// The CUDA search's three passes (cuda_search.cu) run on the host with the same per-pair code:
// the bound key of every pair and each group's leader (flat_bish.hpp), the true keys of the
// leaders, then the pairs that flat::needs_evaluation() keeps, each pass taken in the order
// `order_seed` shuffles (0: position order), as GPU threads may take them.
// `candidates` null: the whole bank. For the tests; nearest_image() is the CPU search.
std::vector<NearestImage> flat_nearest(const FlatSlabBank& queries, const FlatSlabBank& bank,
                                       const std::vector<std::int32_t>* candidates,
                                       const SearchOptions& options, std::uint64_t order_seed,
                                       SearchStats* stats = nullptr);
// The same passes for CudaImageBank::nearest_per_sub_bank() and nearest_queries().
std::vector<NearestImage> flat_nearest_per_sub_bank(
    const FlatSlabBank& queries, const FlatSlabBank& bank,
    const std::vector<std::int32_t>& candidates, const std::vector<std::int32_t>& sub_banks,
    const SearchOptions& options, std::uint64_t order_seed, SearchStats* stats = nullptr);
std::vector<NearestImage> flat_nearest_queries(const FlatSlabBank& queries,
                                               const FlatSlabBank& bank,
                                               const std::vector<std::int32_t>& candidates,
                                               const SearchOptions& options,
                                               std::uint64_t order_seed,
                                               SearchStats* stats = nullptr);

}  // namespace partgrasp
