// Built only with PARTGRASP_WITH_EGL=OFF: the EGL backend's entry points report why it is absent.
#include "partgrasp/engine/egl_context.hpp"
#include "partgrasp/engine/egl_info.hpp"
#include "partgrasp/engine/error.hpp"
#include "projector_backends.hpp"

namespace partgrasp {

EglRendererInfo egl_renderer_info() {
  throw Unavailable("egl: partgrasp was built without EGL (PARTGRASP_WITH_EGL=OFF)");
}

struct EglContext::State {};
EglContext::EglContext(std::unique_ptr<State> state) : state_(std::move(state)) {}
EglContext::~EglContext() = default;
std::unique_ptr<EglContext> EglContext::open(Api, const std::string& who) {
  throw Unavailable(who + ": partgrasp was built without EGL (PARTGRASP_WITH_EGL=OFF)");
}
EglContext::Current::Current(const EglContext&) {}
EglContext::Current::~Current() = default;
void* EglContext::proc_address(const char*) const {
  return nullptr;
}
const EglRendererInfo& EglContext::info() const {
  static const EglRendererInfo none;
  return none;
}

namespace detail {
std::unique_ptr<Projector> make_egl_projector() {
  throw Unavailable("egl: partgrasp was built without EGL (PARTGRASP_WITH_EGL=OFF)");
}
}  // namespace detail

}  // namespace partgrasp
