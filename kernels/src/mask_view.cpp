#include "partgrasp/kernels/mask_view.hpp"

#include <cassert>

namespace partgrasp {

std::int64_t count_foreground(MaskView m) {
  std::int64_t n = 0;
  for (int r = 0; r < m.height; ++r)
    for (int c = 0; c < m.width; ++c) n += m.at(r, c);
  return n;
}

double mask_iou(MaskView a, MaskView b) {
  assert(a.width == b.width && a.height == b.height);
  std::int64_t inter = 0, uni = 0;
  for (int r = 0; r < a.height; ++r) {
    for (int c = 0; c < a.width; ++c) {
      const bool x = a.at(r, c), y = b.at(r, c);
      inter += x && y;
      uni += x || y;
    }
  }
  return uni == 0 ? 1.0 : double(inter) / double(uni);
}

double index_agreement(MaskView a, std::span<const std::int32_t> index_a, MaskView b,
                       std::span<const std::int32_t> index_b) {
  assert(a.width == b.width && a.height == b.height);
  std::int64_t both = 0, same = 0;
  for (int r = 0; r < a.height; ++r) {
    for (int c = 0; c < a.width; ++c) {
      if (!a.at(r, c) || !b.at(r, c)) continue;
      const std::size_t i = std::size_t(r) * a.width + c;
      ++both;
      same += index_a[i] == index_b[i];
    }
  }
  return both == 0 ? 1.0 : double(same) / double(both);
}

}  // namespace partgrasp
