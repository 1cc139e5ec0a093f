// Which EGL platform and OpenGL renderer the "egl" projector runs on (architecture.md §4).
//
// The backend opens a windowless OpenGL 4.5 core-profile context. It picks the EGL device
// platform (EGL_EXT_platform_device) when a hardware device is listed — an NVIDIA GPU, say — and
// Mesa's surfaceless platform (llvmpipe on machines without a GPU) otherwise. The environment
// variable PARTGRASP_EGL_PLATFORM = device | surfaceless | auto (the default) overrides the
// choice: "device" tries every listed device (Mesa's software device too) and never falls back
// to surfaceless; "surfaceless" uses only Mesa's surfaceless platform.
#pragma once

#include <string>

namespace partgrasp {

struct EglRendererInfo {
  std::string platform;                 // "device" or "surfaceless"
  int device_index = -1;                // index in eglQueryDevicesEXT's list; -1 for surfaceless
  std::string egl_vendor, egl_version;  // eglQueryString(EGL_VENDOR / EGL_VERSION)
  std::string gl_vendor, gl_renderer, gl_version;  // glGetString of the context
};

// Opens (and closes again) a context the way make_projector("egl") does and describes it.
// Throws Unavailable with the reason (the failing call and its EGL error for each platform
// tried) when no context can be made, and InvalidInput when PARTGRASP_EGL_PLATFORM holds
// something other than device, surfaceless or auto.
EglRendererInfo egl_renderer_info();

}  // namespace partgrasp
