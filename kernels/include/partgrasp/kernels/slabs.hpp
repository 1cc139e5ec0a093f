// Slab decomposition of a mask in one direction (spec §2.3-2.4): the lines are grouped into K'
// slabs, each a range of lines with one representative line whose runs stand for the slab in
// the BiSH cost (spec §2.5, one representative row per slab, quirk Q8).
#pragma once

#include <cstdint>
#include <span>
#include <type_traits>
#include <vector>

#include "partgrasp/kernels/runs.hpp"
#include "partgrasp/kernels/shared_array.hpp"

namespace partgrasp {

// The most slabs a direction may have (targets of spec §2.4 are 5-20; K' <= K always).
inline constexpr int kMaxSlabs = 64;

enum class SlabMethod : std::uint8_t {
  persistence,        // the reference's agglomerative merge, quirks Q7 included (compat, default)
  persistence_clean,  // missing persistences computed, weight sqrt(|Δ| + 1), no overrides
  topology,           // blocks of equal run count, merged or split to K (spec §2.3-2.4)
};

struct SlabOptions {
  SlabMethod method = SlabMethod::persistence;
  // Step 4 of the persistence method: slabs of at most this many lines are merged away
  // (the reference's m_minNumLines = 8). 0 disables the clean-up.
  int small_slab_lines = 8;
  // The reference's over-segmentation rule, unused by default: if target >= k_over (and
  // k_over > 0), only nodes at most max_lines_over tall may be picked for merging.
  int k_over = 0;
  int max_lines_over = 30;
};

struct Slab {
  std::int16_t start = 0, end = 0;   // line range [start, end]
  std::int16_t rep = 0;              // representative line, non-empty
  std::int16_t first = 0, last = 0;  // extremes of the representative line (spec §8.2 LB₁)
  std::int16_t run_count = 0, hole_count = 0;
  std::int16_t reserved = 0;      // zero: spells out what would be padding (the file format)
  std::int32_t pixels = 0;        // object positions on the representative line
  std::uint32_t run_offset = 0;   // into SlabSet::runs
  std::uint32_t hole_offset = 0;  // into SlabSet::runs

  int height() const { return end - start + 1; }
};
// A dataset file stores slabs as they are in memory (part_dataset.hpp), so the layout is fixed.
static_assert(sizeof(Slab) == 28 && std::has_unique_object_representations_v<Slab>);

// The slabs of one direction. The arrays are shared and immutable (shared_array.hpp): a dataset's
// point into its mapped file.
struct SlabSet {
  Direction direction = Direction::rows;
  int lines = 0, length = 0;  // as in the RunImage it came from
  SharedArray<Slab> slabs;    // in line order
  SharedArray<Run> runs;      // representative lines' runs and hole classes

  int count() const { return int(slabs.size()); }
  std::span<const Run> line(int k) const {
    const Slab& s = slabs[k];
    return {runs.data() + s.run_offset, std::size_t(s.run_count)};
  }
  std::span<const Run> holes(int k) const {
    const Slab& s = slabs[k];
    return {runs.data() + s.hole_offset, std::size_t(s.hole_count)};
  }
};

// Both directions of one image, cut for one target count.
struct SlabImage {
  SlabSet rows, cols;
};

// Cuts `lines` into at most `target` slabs (1 <= target <= kMaxSlabs; std::invalid_argument
// otherwise). With the persistence methods an image without a pair of adjacent non-empty lines
// has no slabs (spec §2.3 step 1); the topology method counts a single isolated line as a block.
SlabSet make_slabs(const RunImage& lines, int target, const SlabOptions& options = {});

// make_run_image() in both directions, then make_slabs().
SlabImage make_slab_image(MaskView mask, int target, bool drop_border,
                          const SlabOptions& options = {});

}  // namespace partgrasp
