// A windowless OpenGL context over EGL, for the engine's "egl" projector (OpenGL 4.5 core
// profile) and for MuJoCo's renderer (the default desktop context: compatibility profile, which
// its fixed-function drawing needs).
//
// The platform is chosen as egl_info.hpp says: the EGL device platform (EGL_EXT_platform_device)
// when a hardware device is listed, Mesa's surfaceless platform otherwise, Mesa's software device
// last; PARTGRASP_EGL_PLATFORM = device | surfaceless | auto overrides. Contexts that share a
// display count their references, and the last to go terminates it (eglInitialize and
// eglTerminate do not count, EGL 1.5 §3.2). No EGL type appears here: the handles are EGL's
// pointer types, kept in the .cpp.
#pragma once

#include <memory>
#include <string>

#include "partgrasp/engine/egl_info.hpp"

namespace partgrasp {

class EglContext {
 public:
  enum class Api {
    core_4_5,       // OpenGL 4.5 or later, core profile
    compatibility,  // the implementation's default desktop OpenGL context
  };

  // Opens a context of `api`, trying the platforms in order. `who` starts every message
  // ("egl", "mujoco_render: egl"). Throws Unavailable naming, for each platform tried, the call
  // that failed and its EGL error (or "built without EGL"); InvalidInput for a
  // PARTGRASP_EGL_PLATFORM other than device, surfaceless or auto.
  static std::unique_ptr<EglContext> open(Api api, const std::string& who);
  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  // Makes the context current on the calling thread (bound to desktop OpenGL) for the object's
  // life, then puts back what was current before (another context of the caller's, or none)
  // and the bound client API. Throws Unavailable when eglMakeCurrent fails.
  class Current {
   public:
    ~Current();
    Current(const Current&) = delete;
    Current& operator=(const Current&) = delete;

   private:
    friend class EglContext;
    explicit Current(const EglContext& context);
    void* display_ = nullptr;  // this context's display
    unsigned previous_api_ = 0;
    void* previous_display_ = nullptr;
    void* previous_context_ = nullptr;
    void* previous_draw_ = nullptr;
    void* previous_read_ = nullptr;
  };
  Current make_current() const { return Current(*this); }

  // eglGetProcAddress(name): an OpenGL entry point of this context's implementation (null when
  // there is none).
  void* proc_address(const char* name) const;
  // The platform, device and renderer strings (GL's are read while the context was current).
  const EglRendererInfo& info() const;

  struct State;  // the display, context and surface (egl_context.cpp)

 private:
  explicit EglContext(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace partgrasp
