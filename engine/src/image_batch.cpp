#include "partgrasp/engine/image_batch.hpp"

#include <algorithm>
#include <limits>

namespace partgrasp {

ImageBatch::ImageBatch(int v, int w, int h, bool with_labels) {
  reset(v, w, h, with_labels);
}

void ImageBatch::reset(int v, int w, int h, bool with_labels) {
  views = v, width = w, height = h;
  const std::size_t n = std::size_t(v) * w * h;
  mask.assign(n, 0);
  index.assign(n, kEmptyIndex);
  depth.assign(n, std::numeric_limits<float>::infinity());
  if (with_labels) {
    label.assign(n, kNoLabel);
  } else {
    label.clear();
  }
}

void ImageBatch::resize_uncleared(int v, int w, int h, bool with_labels) {
  views = v, width = w, height = h;
  const std::size_t n = std::size_t(v) * w * h;
  mask.resize(n);
  index.resize(n);
  depth.resize(n);
  label.resize(with_labels ? n : 0);
}

void ImageBatch::clear_rows(int v, int row0, int row1) {
  const std::size_t begin = v * pixels_per_view() + std::size_t(row0) * width;
  const std::size_t end = v * pixels_per_view() + std::size_t(row1) * width;
  std::fill(mask.begin() + begin, mask.begin() + end, std::uint8_t(0));
  std::fill(index.begin() + begin, index.begin() + end, kEmptyIndex);
  std::fill(depth.begin() + begin, depth.begin() + end, std::numeric_limits<float>::infinity());
  if (!label.empty()) std::fill(label.begin() + begin, label.begin() + end, kNoLabel);
}

}  // namespace partgrasp
