#include "partgrasp/pipeline/version.hpp"

namespace partgrasp {

std::string_view version() {
  return PARTGRASP_VERSION;
}

}  // namespace partgrasp
