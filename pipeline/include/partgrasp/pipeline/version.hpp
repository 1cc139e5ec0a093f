// The version every JSON result carries as "partgrasp_version" (architecture.md §8).
#pragma once

#include <string_view>

namespace partgrasp {

std::string_view version();

}  // namespace partgrasp
