// MaskView: a read-only view of a binary image owned by someone else (architecture.md §5).
//
// Pixel (row r, col c) is data[r * stride + c]; nonzero = object. The caller keeps the
// buffer alive while the view is used.
#pragma once

#include <cstdint>
#include <span>

namespace partgrasp {

struct MaskView {
  int width = 0;
  int height = 0;
  const std::uint8_t* data = nullptr;
  int stride = 0;  // elements between rows, >= width

  bool at(int row, int col) const { return data[std::size_t(row) * stride + col] != 0; }
};

// Number of object pixels.
std::int64_t count_foreground(MaskView m);

// Intersection over union of two masks of one size; 1 when both are empty.
double mask_iou(MaskView a, MaskView b);

// Fraction of pixels, among those that are object in both masks, whose index values agree
// (index planes are W*H, row-major, like the masks). 1 when no pixel is object in both.
double index_agreement(MaskView a, std::span<const std::int32_t> index_a, MaskView b,
                       std::span<const std::int32_t> index_b);

}  // namespace partgrasp
