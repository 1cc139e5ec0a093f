// Small labelled training sets for recognition tests that need no PSB copy: the built-in shapes
// in anisotropically scaled variants (pipeline/recognition/builtin_dataset.hpp).
#pragma once

#include <string>
#include <vector>

#include "partgrasp/pipeline/recognition/builtin_dataset.hpp"

namespace partgrasp::test {

using partgrasp::builtin_variant;

// `variants` variants of each shape, leaving out variant `skip` (-1: none).
inline std::vector<LabelledCloud> builtin_training_set(const std::vector<std::string>& shapes,
                                                       int variants, int skip = -1) {
  std::vector<LabelledCloud> out;
  for (const std::string& s : shapes)
    for (int v = 0; v < variants; ++v)
      if (v != skip) out.push_back(builtin_variant(s, v));
  return out;
}

}  // namespace partgrasp::test
