// Placeholder until the Embree backend lands (being written now).
#include "projector_backends.hpp"
#include "partgrasp/engine/error.hpp"
namespace partgrasp::detail {
std::unique_ptr<Projector> make_embree_projector() { throw Unavailable("embree: not built yet"); }
}  // namespace partgrasp::detail
