// Built only with PARTGRASP_WITH_EGL=OFF: the EGL backend's entry points report why it is absent.
#include "partgrasp/engine/egl_info.hpp"
#include "partgrasp/engine/error.hpp"
#include "projector_backends.hpp"

namespace partgrasp {

EglRendererInfo egl_renderer_info() {
  throw Unavailable("egl: partgrasp was built without EGL (PARTGRASP_WITH_EGL=OFF)");
}

namespace detail {
std::unique_ptr<Projector> make_egl_projector() {
  throw Unavailable("egl: partgrasp was built without EGL (PARTGRASP_WITH_EGL=OFF)");
}
}  // namespace detail

}  // namespace partgrasp
