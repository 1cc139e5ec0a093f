// A labelled training set that ships with the program: the built-in shapes (mug, box, torus,
// sphere; engine/builtin_shapes.hpp), each in a few anisotropically scaled variants. It lets the
// demo and the tests build a part dataset without any download; the real data is the PSB.
#pragma once

#include <string>
#include <vector>

#include "partgrasp/pipeline/recognition/bish_pa_params.hpp"
#include "partgrasp/pipeline/recognition/part_dataset.hpp"

namespace partgrasp {

// Variant v (v >= 0) of built-in shape `shape`: scaled by x 1 + 0.08 (v mod 3),
// y 1 + 0.05 ((v + 1) mod 2), z 1 − 0.06 (v mod 2), as vertex surfels with the parameters' radius
// rule. Variant 0 of the mug is the mug `builtin:mug` loads, scaled in y by 1.05.
LabelledCloud builtin_variant(const std::string& shape, int v, const BishPaParams& params = {});

// Variants first..first+count-1 of each shape.
std::vector<LabelledCloud> builtin_clouds(const std::vector<std::string>& shapes, int first,
                                          int count, const BishPaParams& params = {});

}  // namespace partgrasp
