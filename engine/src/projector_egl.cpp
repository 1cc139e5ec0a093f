// Placeholder until the EGL backend lands (being written now).
#include "projector_backends.hpp"
#include "partgrasp/engine/error.hpp"
namespace partgrasp::detail {
std::unique_ptr<Projector> make_egl_projector() { throw Unavailable("egl: not built yet"); }
}  // namespace partgrasp::detail
