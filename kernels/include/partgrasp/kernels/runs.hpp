// Lines of a binary image as run lists (spec §2.2, architecture.md §5).
//
// A line is one row (Direction::rows) or one column (Direction::cols) of a mask, written as its
// maximal runs of object pixels. Columns are read top-down: the reference mirrors its transposed
// image, but the distance is invariant to reversal, so only the weight map (spec §5, Q14) sees the
// difference, and it is handled there.
#pragma once

#include <cstdint>
#include <span>
#include <type_traits>
#include <vector>

#include "partgrasp/kernels/mask_view.hpp"

namespace partgrasp {

// Inclusive interval [first, last] of positions along a line. Positions may be -1 or `length` in a
// hole class (the pixel just outside the image).
struct Run {
  std::int16_t first = 0;
  std::int16_t last = 0;
  friend bool operator==(const Run&, const Run&) = default;
};
static_assert(sizeof(Run) == 4 && std::has_unique_object_representations_v<Run>);

enum class Direction : std::uint8_t { rows, cols };

// Every line of one direction of a mask. Line i holds runs[offsets[i] .. offsets[i+1]).
struct RunImage {
  Direction direction = Direction::rows;
  int lines = 0;   // H for rows, W for cols
  int length = 0;  // W for rows, H for cols: positions per line
  std::vector<Run> runs;
  std::vector<std::uint32_t> offsets;  // lines + 1 entries

  std::span<const Run> line(int i) const {
    return {runs.data() + offsets[i], runs.data() + offsets[i + 1]};
  }
  bool empty_line(int i) const { return offsets[i] == offsets[i + 1]; }
};

// Decomposes `mask` into run lists along `direction`. With drop_border (compat quirk Q5, the
// reference's extractSets) positions 0 and length-1 never count as object. Reuses `out`'s storage.
void make_run_image(MaskView mask, Direction direction, bool drop_border, RunImage& out);
RunImage make_run_image(MaskView mask, Direction direction, bool drop_border);

// The hole class Hc(X) of spec §2.2: {a_1 - 1} ∪ the gaps between runs ∪ {b_m + 1}. Writes
// runs.size() + 1 intervals to `out` (which must have room) and returns that count; 0 for an
// empty line.
std::size_t hole_class(std::span<const Run> runs, std::span<Run> out);

}  // namespace partgrasp
