// The order of the nearest-image searches as one integer: (value, position) packed so that the
// smaller value, then the lower position, is the smaller key (spec §8.2: ties go to the first
// candidate). The CPU search (image_search.cpp) and the passes of the GPU search (flat_bish.hpp,
// cuda_search.cu) share it, so their tie rule is one rule. Values are >= 0.
#pragma once

#include "host_device.hpp"

namespace partgrasp::search_key {

using Key = unsigned long long;  // what CUDA's 64-bit atomicMin takes
inline constexpr Key kNoKey = ~Key{0};

PARTGRASP_HD Key make_key(int value, int position) {
  return (Key(unsigned(value)) << 32) | Key(unsigned(position));
}
PARTGRASP_HD int key_value(Key key) {
  return int(key >> 32);
}
PARTGRASP_HD int key_position(Key key) {
  return int(key & 0xffffffffull);
}

}  // namespace partgrasp::search_key
