// ImageBatch: the images a projection makes, V views of W x H, one contiguous plane per
// attribute (architecture.md §3, spec §1.5). Pixel (view v, row r, col c) is element
// v*W*H + r*W + c of every plane.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "partgrasp/kernels/mask_view.hpp"

namespace partgrasp {

struct ImageBatch {
  static constexpr std::int32_t kEmptyIndex = -1;
  static constexpr std::int16_t kNoLabel = -1;

  int views = 0, width = 0, height = 0;
  std::vector<std::uint8_t> mask;   // G: 1 where a surfel covers the pixel
  std::vector<std::int32_t> index;  // J: the visible surfel, -1 where empty
  std::vector<float> depth;         // Z: camera-space depth of the visible hit, +inf where empty
  std::vector<std::int16_t> label;  // L: label of J, -1 where empty or unlabelled (empty if the
                                    //    cloud has no labels)

  ImageBatch() = default;
  ImageBatch(int views, int width, int height, bool with_labels);
  // Sets the size and clears every plane (mask 0, index -1, depth +inf, label -1), keeping the
  // allocated storage when it is large enough.
  void reset(int views, int width, int height, bool with_labels);
  // Sets the size without clearing: the planes hold stale values until the caller writes every
  // pixel. For backends that fill each view in the task that draws it, in parallel and while
  // the view's memory is hot in the cache.
  void resize_uncleared(int views, int width, int height, bool with_labels);

  std::size_t pixels_per_view() const { return std::size_t(width) * height; }
  MaskView mask_view(int v) const {
    return {width, height, mask.data() + v * pixels_per_view(), width};
  }
  std::span<const std::int32_t> index_view(int v) const {
    return {index.data() + v * pixels_per_view(), pixels_per_view()};
  }
  std::span<const float> depth_view(int v) const {
    return {depth.data() + v * pixels_per_view(), pixels_per_view()};
  }
  std::span<const std::int16_t> label_view(int v) const {
    return label.empty() ? std::span<const std::int16_t>{}
                         : std::span<const std::int16_t>{label.data() + v * pixels_per_view(),
                                                         pixels_per_view()};
  }
};

}  // namespace partgrasp
