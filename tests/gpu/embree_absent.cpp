// The GPU check's projector library has no Embree (the GPU machine has none): make_projector's
// "embree" entry says so, as a build without a backend does.
#include "partgrasp/engine/error.hpp"
#include "projector_backends.hpp"

namespace partgrasp::detail {

std::unique_ptr<Projector> make_embree_projector() {
  throw Unavailable("embree: not part of the GPU check build (tests/gpu/CMakeLists.txt)");
}

}  // namespace partgrasp::detail
