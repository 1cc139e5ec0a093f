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

}  // namespace partgrasp
