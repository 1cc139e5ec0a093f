// EGL backend: the splatting of spec §1.5 in an OpenGL 4.5 core-profile context without a
// window (architecture.md §4). It makes the images of the CPU splatter (projector_cpu.cpp):
//
// - Each surfel is one instance of a 4-vertex triangle strip. The vertex shader culls it like
//   surfel_culled() and otherwise places the quad on the pixel edges of the CPU's footprint
//   (the pixels whose centres lie in the square of side 2 r f / z, step 2), so the rasteriser
//   visits exactly the CPU's candidate pixels.
// - The fragment shader repeats the CPU's ray-disc test for the pixel-centre ray (step 3) with
//   the CPU's float operations in the CPU's order, so q_z comes out the same.
// - Step 4 with the CPU's tie rule: a pixel shows, among the surfels within a relative
//   kDepthTieTolerance of its nearest q_z, the lowest index. Two passes per view: pass 0 keeps
//   the nearest q_z with GL_LESS in a 32-bit float depth buffer; pass 1 lets only the surfels
//   within the tolerance of it through, and a constant fragment depth with GL_LESS keeps the
//   first of them drawn, which is the lowest index (instances go in index order and GL keeps
//   primitive order). Pass 1 writes the index (R32I) and q_z itself (R32F). Depths are scaled
//   by 2^-e into [0, 1) for the depth buffer: exact, so no precision is lost to a near/far map.
// - Every view of a call is one layer of two 2D array textures; the cloud is uploaded once per
//   call and the layers are read back once at the end (in chunks when they would need more than
//   kMaxTargetBytes). Mask and label planes are filled from the index plane on the host.
//
// Image row r is framebuffer row r (window y = r), so the read-back rows need no flip. Every GL
// entry point is loaded with eglGetProcAddress: nothing links against libGL symbols.
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/glcorearb.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "partgrasp/engine/egl_info.hpp"
#include "partgrasp/engine/error.hpp"
#include "projector_backends.hpp"

namespace partgrasp {
namespace detail {
namespace {

// Output layers of one chunk of views stay below this (index + depth planes together).
constexpr std::size_t kMaxTargetBytes = std::size_t(256) << 20;
// kDepthTieTolerance (projector_backends.hpp), shared with the other backends: surfels whose depths
// differ by less count as tied and the lower index is shown, so coplanar overlapping discs,
// whose depths differ only by float rounding, show the same surfel on every backend.
constexpr float kDepthNear = 1.f + kDepthTieTolerance;
// The reference's grazing-ray rejection, as in projector_cpu.cpp: a pixel whose ray meets the
// disc at |cos| < 0.05 is not covered (spec §1.5 step 3).
constexpr float kMinRayCos = 0.05f;

// ---------------------------------------------------------------------------------------------
// EGL errors and extension strings

std::string hex(unsigned value) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%04X", value);
  return buf;
}

std::string egl_error_text(EGLint code) {
  static constexpr std::pair<EGLint, const char*> kNames[] = {
      {EGL_SUCCESS, "EGL_SUCCESS"},
      {EGL_NOT_INITIALIZED, "EGL_NOT_INITIALIZED"},
      {EGL_BAD_ACCESS, "EGL_BAD_ACCESS"},
      {EGL_BAD_ALLOC, "EGL_BAD_ALLOC"},
      {EGL_BAD_ATTRIBUTE, "EGL_BAD_ATTRIBUTE"},
      {EGL_BAD_CONFIG, "EGL_BAD_CONFIG"},
      {EGL_BAD_CONTEXT, "EGL_BAD_CONTEXT"},
      {EGL_BAD_CURRENT_SURFACE, "EGL_BAD_CURRENT_SURFACE"},
      {EGL_BAD_DISPLAY, "EGL_BAD_DISPLAY"},
      {EGL_BAD_MATCH, "EGL_BAD_MATCH"},
      {EGL_BAD_NATIVE_PIXMAP, "EGL_BAD_NATIVE_PIXMAP"},
      {EGL_BAD_NATIVE_WINDOW, "EGL_BAD_NATIVE_WINDOW"},
      {EGL_BAD_PARAMETER, "EGL_BAD_PARAMETER"},
      {EGL_BAD_SURFACE, "EGL_BAD_SURFACE"},
      {EGL_CONTEXT_LOST, "EGL_CONTEXT_LOST"},
  };
  for (const auto& [value, name] : kNames)
    if (value == code) return std::string(name) + " (" + hex(unsigned(code)) + ")";
  return hex(unsigned(code));
}

// "egl: <call> failed: EGL_BAD_MATCH (0x3009)", with the calling thread's last EGL error.
[[noreturn]] void throw_egl(const std::string& call) {
  throw Unavailable("egl: " + call + " failed: " + egl_error_text(eglGetError()));
}

// Whether the space-separated extension list holds `name` as a whole token.
bool has_extension(const char* list, std::string_view name) {
  if (!list) return false;
  std::string_view rest(list);
  while (!rest.empty()) {
    const std::size_t space = rest.find(' ');
    if (rest.substr(0, space) == name) return true;
    if (space == std::string_view::npos) break;
    rest.remove_prefix(space + 1);
  }
  return false;
}

template <typename Fn>
Fn egl_proc(const char* name) {
  return reinterpret_cast<Fn>(eglGetProcAddress(name));
}

// ---------------------------------------------------------------------------------------------
// Display reference counts. eglInitialize and eglTerminate do not count (EGL 1.5 §3.2) and an
// implementation hands out one EGLDisplay per platform and native display, so two projectors
// share a display: the last one to let go terminates it. Initialising under the same lock keeps
// a terminate from racing a fresh initialise.

class DisplayUsers {
 public:
  static DisplayUsers& get() {
    static DisplayUsers users;
    return users;
  }
  void initialize(EGLDisplay display, EGLint* major, EGLint* minor, const std::string& what) {
    std::lock_guard lock(mutex_);
    if (!eglInitialize(display, major, minor)) throw_egl("eglInitialize(" + what + ")");
    ++count_[display];
  }
  void release(EGLDisplay display) {
    std::lock_guard lock(mutex_);
    const auto it = count_.find(display);
    if (it == count_.end()) return;
    if (--it->second == 0) {
      count_.erase(it);
      eglTerminate(display);
    }
  }

 private:
  std::mutex mutex_;
  std::map<EGLDisplay, int> count_;
};

// ---------------------------------------------------------------------------------------------
// The OpenGL entry points this backend uses, loaded with eglGetProcAddress.

#define PARTGRASP_GL_FUNCTIONS(X)                              \
  X(PFNGLGETSTRINGPROC, GetString)                             \
  X(PFNGLGETINTEGERVPROC, GetIntegerv)                         \
  X(PFNGLGETERRORPROC, GetError)                               \
  X(PFNGLCREATESHADERPROC, CreateShader)                       \
  X(PFNGLSHADERSOURCEPROC, ShaderSource)                       \
  X(PFNGLCOMPILESHADERPROC, CompileShader)                     \
  X(PFNGLGETSHADERIVPROC, GetShaderiv)                         \
  X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog)               \
  X(PFNGLDELETESHADERPROC, DeleteShader)                       \
  X(PFNGLCREATEPROGRAMPROC, CreateProgram)                     \
  X(PFNGLATTACHSHADERPROC, AttachShader)                       \
  X(PFNGLLINKPROGRAMPROC, LinkProgram)                         \
  X(PFNGLGETPROGRAMIVPROC, GetProgramiv)                       \
  X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog)             \
  X(PFNGLDELETEPROGRAMPROC, DeleteProgram)                     \
  X(PFNGLUSEPROGRAMPROC, UseProgram)                           \
  X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation)           \
  X(PFNGLUNIFORM1IPROC, Uniform1i)                             \
  X(PFNGLUNIFORM1FPROC, Uniform1f)                             \
  X(PFNGLUNIFORM2FPROC, Uniform2f)                             \
  X(PFNGLUNIFORM2IPROC, Uniform2i)                             \
  X(PFNGLUNIFORM3FPROC, Uniform3f)                             \
  X(PFNGLUNIFORMMATRIX3FVPROC, UniformMatrix3fv)               \
  X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays)                 \
  X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray)                 \
  X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays)           \
  X(PFNGLGENBUFFERSPROC, GenBuffers)                           \
  X(PFNGLBINDBUFFERPROC, BindBuffer)                           \
  X(PFNGLBUFFERDATAPROC, BufferData)                           \
  X(PFNGLDELETEBUFFERSPROC, DeleteBuffers)                     \
  X(PFNGLVERTEXATTRIBPOINTERPROC, VertexAttribPointer)         \
  X(PFNGLENABLEVERTEXATTRIBARRAYPROC, EnableVertexAttribArray) \
  X(PFNGLVERTEXATTRIBDIVISORPROC, VertexAttribDivisor)         \
  X(PFNGLGENTEXTURESPROC, GenTextures)                         \
  X(PFNGLBINDTEXTUREPROC, BindTexture)                         \
  X(PFNGLTEXSTORAGE3DPROC, TexStorage3D)                       \
  X(PFNGLTEXSTORAGE2DPROC, TexStorage2D)                       \
  X(PFNGLACTIVETEXTUREPROC, ActiveTexture)                     \
  X(PFNGLFRAMEBUFFERTEXTUREPROC, FramebufferTexture)           \
  X(PFNGLTEXPARAMETERIPROC, TexParameteri)                     \
  X(PFNGLDELETETEXTURESPROC, DeleteTextures)                   \
  X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers)                 \
  X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer)                 \
  X(PFNGLFRAMEBUFFERTEXTURELAYERPROC, FramebufferTextureLayer) \
  X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, CheckFramebufferStatus)   \
  X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers)           \
  X(PFNGLDRAWBUFFERSPROC, DrawBuffers)                         \
  X(PFNGLVIEWPORTPROC, Viewport)                               \
  X(PFNGLENABLEPROC, Enable)                                   \
  X(PFNGLDISABLEPROC, Disable)                                 \
  X(PFNGLDEPTHFUNCPROC, DepthFunc)                             \
  X(PFNGLDEPTHMASKPROC, DepthMask)                             \
  X(PFNGLCLEARBUFFERIVPROC, ClearBufferiv)                     \
  X(PFNGLCLEARBUFFERFVPROC, ClearBufferfv)                     \
  X(PFNGLDRAWARRAYSINSTANCEDPROC, DrawArraysInstanced)         \
  X(PFNGLPIXELSTOREIPROC, PixelStorei)                         \
  X(PFNGLGETTEXTURESUBIMAGEPROC, GetTextureSubImage)

struct GlApi {
#define PARTGRASP_GL_MEMBER(type, name) type name = nullptr;
  PARTGRASP_GL_FUNCTIONS(PARTGRASP_GL_MEMBER)
#undef PARTGRASP_GL_MEMBER

  void load() {
#define PARTGRASP_GL_LOAD(type, name) \
  name = egl_proc<type>("gl" #name);  \
  if (!name) throw Unavailable("egl: eglGetProcAddress(\"gl" #name "\") returned null");
    PARTGRASP_GL_FUNCTIONS(PARTGRASP_GL_LOAD)
#undef PARTGRASP_GL_LOAD
  }

  // Throws Unavailable naming `step` if GL recorded an error since the last check.
  void check(const char* step) const {
    const GLenum error = GetError();
    if (error == GL_NO_ERROR) return;
    while (GetError() != GL_NO_ERROR) {
    }
    const char* name = error == GL_OUT_OF_MEMORY       ? " GL_OUT_OF_MEMORY"
                       : error == GL_INVALID_VALUE     ? " GL_INVALID_VALUE"
                       : error == GL_INVALID_OPERATION ? " GL_INVALID_OPERATION"
                       : error == GL_INVALID_ENUM      ? " GL_INVALID_ENUM"
                       : error == GL_INVALID_FRAMEBUFFER_OPERATION
                           ? " GL_INVALID_FRAMEBUFFER_OPERATION"
                           : "";
    throw Unavailable(std::string("egl: GL error ") + hex(error) + name + " after " + step);
  }
};

#undef PARTGRASP_GL_FUNCTIONS

// ---------------------------------------------------------------------------------------------
// Platform choice and the context

enum class PlatformChoice { automatic, device, surfaceless };

PlatformChoice platform_choice_from_env() {
  const char* value = std::getenv("PARTGRASP_EGL_PLATFORM");
  if (!value || !*value || std::string_view(value) == "auto") return PlatformChoice::automatic;
  if (std::string_view(value) == "device") return PlatformChoice::device;
  if (std::string_view(value) == "surfaceless") return PlatformChoice::surfaceless;
  throw InvalidInput(std::string("PARTGRASP_EGL_PLATFORM=") + value +
                     ": expected device, surfaceless or auto");
}

struct PlatformCandidate {
  EGLenum platform = EGL_PLATFORM_SURFACELESS_MESA;
  EGLDeviceEXT device = EGL_NO_DEVICE_EXT;
  int device_index = -1;
  std::string description;  // for messages: "surfaceless", "device 1 (NVIDIA)"
};

// Makes `context` current on the calling thread for the scope's life, then restores what was
// current before (another context of the caller's, or none) and the bound client API.
class CurrentScope {
 public:
  CurrentScope(EGLDisplay display, EGLSurface surface, EGLContext context) : display_(display) {
    previous_api_ = eglQueryAPI();
    previous_display_ = eglGetCurrentDisplay();
    previous_context_ = eglGetCurrentContext();
    previous_draw_ = eglGetCurrentSurface(EGL_DRAW);
    previous_read_ = eglGetCurrentSurface(EGL_READ);
    if (!eglBindAPI(EGL_OPENGL_API)) throw_egl("eglBindAPI(EGL_OPENGL_API)");
    if (!eglMakeCurrent(display, surface, surface, context)) {
      const EGLint error = eglGetError();
      eglBindAPI(previous_api_);
      throw Unavailable("egl: eglMakeCurrent failed: " + egl_error_text(error));
    }
  }
  ~CurrentScope() {
    if (previous_context_ != EGL_NO_CONTEXT) {
      eglBindAPI(previous_api_);
      eglMakeCurrent(previous_display_, previous_draw_, previous_read_, previous_context_);
    } else {
      eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      eglBindAPI(previous_api_);
    }
  }
  CurrentScope(const CurrentScope&) = delete;
  CurrentScope& operator=(const CurrentScope&) = delete;

 private:
  EGLDisplay display_;
  EGLenum previous_api_ = EGL_OPENGL_ES_API;
  EGLDisplay previous_display_ = EGL_NO_DISPLAY;
  EGLContext previous_context_ = EGL_NO_CONTEXT;
  EGLSurface previous_draw_ = EGL_NO_SURFACE, previous_read_ = EGL_NO_SURFACE;
};

// One EGL display reference and one OpenGL 4.5 core context on it, with its entry points.
class EglContext {
 public:
  // Tries the platforms in the order PARTGRASP_EGL_PLATFORM asks for; throws Unavailable
  // listing why each one failed.
  static std::unique_ptr<EglContext> open() {
    const PlatformChoice choice = platform_choice_from_env();
    const char* client_extensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!client_extensions) throw_egl("eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS)");

    std::vector<PlatformCandidate> hardware, software;
    std::vector<std::string> failures;
    if (choice != PlatformChoice::surfaceless)
      list_devices(client_extensions, hardware, software, failures);
    PlatformCandidate surfaceless;
    surfaceless.description = "surfaceless";
    const bool have_surfaceless = has_extension(client_extensions, "EGL_MESA_platform_surfaceless");
    if (!have_surfaceless && choice != PlatformChoice::device)
      failures.push_back("surfaceless: EGL_MESA_platform_surfaceless is not offered");

    // Device platform first where a real device is listed (on a machine with an NVIDIA GPU
    // Mesa's surfaceless display would be llvmpipe); Mesa's software device only as a last
    // resort or when asked for.
    std::vector<PlatformCandidate> order;
    if (choice != PlatformChoice::surfaceless) order = hardware;
    if (choice != PlatformChoice::device && have_surfaceless) order.push_back(surfaceless);
    if (choice != PlatformChoice::surfaceless)
      order.insert(order.end(), software.begin(), software.end());

    for (const PlatformCandidate& candidate : order) {
      try {
        return std::unique_ptr<EglContext>(new EglContext(candidate));
      } catch (const Unavailable& e) {
        std::string_view why = e.what();
        if (why.starts_with("egl: ")) why.remove_prefix(5);
        failures.push_back(candidate.description + ": " + std::string(why));
      }
    }
    std::string message = "egl: no OpenGL 4.5 core context could be made";
    if (choice != PlatformChoice::automatic)
      message += std::string(" (PARTGRASP_EGL_PLATFORM=") +
                 (choice == PlatformChoice::device ? "device" : "surfaceless") + ")";
    for (std::size_t i = 0; i < failures.size(); ++i) message += (i ? "; " : ": ") + failures[i];
    if (failures.empty()) message += ": no EGL platform to try";
    throw Unavailable(message);
  }

  ~EglContext() { destroy(); }
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  CurrentScope make_current() const { return CurrentScope(display_, surface_, context_); }
  const GlApi& gl() const { return gl_; }
  const EglRendererInfo& info() const { return info_; }

 private:
  static void list_devices(const char* client_extensions, std::vector<PlatformCandidate>& hardware,
                           std::vector<PlatformCandidate>& software,
                           std::vector<std::string>& failures) {
    if (!has_extension(client_extensions, "EGL_EXT_platform_device") ||
        !(has_extension(client_extensions, "EGL_EXT_device_enumeration") ||
          has_extension(client_extensions, "EGL_EXT_device_base"))) {
      failures.push_back(
          "device: EGL_EXT_platform_device / EGL_EXT_device_enumeration not offered");
      return;
    }
    const auto query_devices = egl_proc<PFNEGLQUERYDEVICESEXTPROC>("eglQueryDevicesEXT");
    const auto query_string = egl_proc<PFNEGLQUERYDEVICESTRINGEXTPROC>("eglQueryDeviceStringEXT");
    if (!query_devices) {
      failures.push_back("device: eglGetProcAddress(\"eglQueryDevicesEXT\") returned null");
      return;
    }
    EGLint count = 0;
    if (!query_devices(0, nullptr, &count)) {
      failures.push_back("device: eglQueryDevicesEXT failed: " + egl_error_text(eglGetError()));
      return;
    }
    std::vector<EGLDeviceEXT> devices(std::max<EGLint>(count, 0));
    if (count > 0 && !query_devices(count, devices.data(), &count)) {
      failures.push_back("device: eglQueryDevicesEXT failed: " + egl_error_text(eglGetError()));
      return;
    }
    devices.resize(std::max<EGLint>(count, 0));
    if (devices.empty()) failures.push_back("device: eglQueryDevicesEXT lists no device");
    for (std::size_t i = 0; i < devices.size(); ++i) {
      const char* extensions = query_string ? query_string(devices[i], EGL_EXTENSIONS) : nullptr;
      PlatformCandidate c;
      c.platform = EGL_PLATFORM_DEVICE_EXT;
      c.device = devices[i];
      c.device_index = int(i);
      const bool is_software = has_extension(extensions, "EGL_MESA_device_software");
      c.description = "device " + std::to_string(i) +
                      (is_software                                       ? " (Mesa software)"
                       : has_extension(extensions, "EGL_NV_device_cuda") ? " (NVIDIA)"
                                                                         : "");
      (is_software ? software : hardware).push_back(c);
    }
  }

  explicit EglContext(const PlatformCandidate& candidate) {
    try {
      init(candidate);
    } catch (...) {
      destroy();  // the destructor does not run for a constructor that throws
      throw;
    }
  }

  void destroy() {
    if (surface_ != EGL_NO_SURFACE) eglDestroySurface(display_, surface_);
    if (context_ != EGL_NO_CONTEXT) eglDestroyContext(display_, context_);
    if (display_initialized_) DisplayUsers::get().release(display_);
    surface_ = EGL_NO_SURFACE;
    context_ = EGL_NO_CONTEXT;
    display_initialized_ = false;
  }

  void init(const PlatformCandidate& candidate) {
    const auto get_platform_display =
        egl_proc<PFNEGLGETPLATFORMDISPLAYEXTPROC>("eglGetPlatformDisplayEXT");
    if (!get_platform_display)
      throw Unavailable("egl: eglGetProcAddress(\"eglGetPlatformDisplayEXT\") returned null");
    const bool on_device = candidate.platform == EGL_PLATFORM_DEVICE_EXT;
    display_ = on_device ? get_platform_display(EGL_PLATFORM_DEVICE_EXT, candidate.device, nullptr)
                         : get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY,
                                                nullptr);
    if (display_ == EGL_NO_DISPLAY) throw_egl("eglGetPlatformDisplayEXT");
    EGLint major = 0, minor = 0;
    DisplayUsers::get().initialize(display_, &major, &minor, candidate.description);
    display_initialized_ = true;

    // eglBindAPI is per thread: bind for the creation calls, then leave the caller's API.
    const EGLenum caller_api = eglQueryAPI();
    struct RestoreApi {
      EGLenum api;
      ~RestoreApi() { eglBindAPI(api); }
    } restore_api{caller_api};
    if (!eglBindAPI(EGL_OPENGL_API)) throw_egl("eglBindAPI(EGL_OPENGL_API)");

    // Without EGL_KHR_no_config_context / EGL_KHR_surfaceless_context fall back to a config
    // and a 1x1 pbuffer; all rendering goes to framebuffer objects either way.
    const char* extensions = eglQueryString(display_, EGL_EXTENSIONS);
    const bool surfaceless_context = has_extension(extensions, "EGL_KHR_surfaceless_context");
    const bool no_config = has_extension(extensions, "EGL_KHR_no_config_context") ||
                           has_extension(extensions, "EGL_MESA_configless_context");
    EGLConfig config = EGL_NO_CONFIG_KHR;
    if (!no_config || !surfaceless_context) {
      const EGLint config_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE,
                                       surfaceless_context ? 0 : EGL_PBUFFER_BIT, EGL_NONE};
      EGLint found = 0;
      if (!eglChooseConfig(display_, config_attribs, &config, 1, &found))
        throw_egl("eglChooseConfig");
      if (found < 1) throw Unavailable("egl: eglChooseConfig found no OpenGL config");
    }
    const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                      4,
                                      EGL_CONTEXT_MINOR_VERSION,
                                      5,
                                      EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                      EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                      EGL_NONE};
    context_ = eglCreateContext(display_, config, EGL_NO_CONTEXT, context_attribs);
    if (context_ == EGL_NO_CONTEXT) throw_egl("eglCreateContext(OpenGL 4.5 core)");
    if (!surfaceless_context) {
      const EGLint pbuffer_attribs[] = {EGL_WIDTH, 1, EGL_HEIGHT, 1, EGL_NONE};
      surface_ = eglCreatePbufferSurface(display_, config, pbuffer_attribs);
      if (surface_ == EGL_NO_SURFACE) throw_egl("eglCreatePbufferSurface");
    }

    const CurrentScope current = make_current();
    gl_.load();
    GLint gl_major = 0, gl_minor = 0;
    gl_.GetIntegerv(GL_MAJOR_VERSION, &gl_major);
    gl_.GetIntegerv(GL_MINOR_VERSION, &gl_minor);
    if (gl_major * 10 + gl_minor < 45)
      throw Unavailable("egl: the context is OpenGL " + std::to_string(gl_major) + "." +
                        std::to_string(gl_minor) + ", expected 4.5 or later");
    const auto gl_string = [&](GLenum name) {
      const GLubyte* s = gl_.GetString(name);
      return s ? std::string(reinterpret_cast<const char*>(s)) : std::string();
    };
    const auto egl_string = [&](EGLint name) {
      const char* s = eglQueryString(display_, name);
      return s ? std::string(s) : std::string();
    };
    info_.platform = on_device ? "device" : "surfaceless";
    info_.device_index = candidate.device_index;
    info_.egl_vendor = egl_string(EGL_VENDOR);
    info_.egl_version = egl_string(EGL_VERSION);
    info_.gl_vendor = gl_string(GL_VENDOR);
    info_.gl_renderer = gl_string(GL_RENDERER);
    info_.gl_version = gl_string(GL_VERSION);
  }

  EGLDisplay display_ = EGL_NO_DISPLAY;
  bool display_initialized_ = false;
  EGLContext context_ = EGL_NO_CONTEXT;
  EGLSurface surface_ = EGL_NO_SURFACE;
  GlApi gl_;
  EglRendererInfo info_;
};

// ---------------------------------------------------------------------------------------------
// Shaders. The arithmetic is written out in the CPU splatter's order and marked `precise`, so
// the compiler neither fuses nor reorders it and each value is rounded where the CPU rounds it
// (bit for bit on llvmpipe). GPUs whose division is off by an ulp change q_z by far less than
// the tie tolerance, so they still show the same surfels.

constexpr const char* kVertexShader = R"glsl(#version 450 core
layout(location = 0) in vec3 a_position_W;
layout(location = 1) in vec3 a_normal_W;
layout(location = 2) in float a_radius;

uniform mat3 u_R_CW;
uniform vec3 u_t_CW;
uniform vec2 u_f;             // fx, fy
uniform vec2 u_c;             // cx, cy
uniform ivec2 u_size;         // width, height
uniform float u_radius_scale;
uniform vec2 u_clip;          // near, far (finite)
uniform int u_back_face_culling;

flat out vec3 v_p_C;
flat out vec3 v_n_C;
flat out float v_pn;
flat out float v_n2;
flat out float v_r2;
flat out int v_index;

// R a (+ t), each row summed left to right. GLSL matrices are indexed [column][row].
vec3 rotate(mat3 R, vec3 a) {
  precise float x = R[0][0] * a.x + R[1][0] * a.y + R[2][0] * a.z;
  precise float y = R[0][1] * a.x + R[1][1] * a.y + R[2][1] * a.z;
  precise float z = R[0][2] * a.x + R[1][2] * a.y + R[2][2] * a.z;
  return vec3(x, y, z);
}
vec3 transform(mat3 R, vec3 t, vec3 a) {
  precise float x = R[0][0] * a.x + R[1][0] * a.y + R[2][0] * a.z + t.x;
  precise float y = R[0][1] * a.x + R[1][1] * a.y + R[2][1] * a.z + t.y;
  precise float z = R[0][2] * a.x + R[1][2] * a.y + R[2][2] * a.z + t.z;
  return vec3(x, y, z);
}

void main() {
  v_index = gl_InstanceID;
  // Culled surfels put all four corners outside the clip volume: nothing is rasterised.
  gl_Position = vec4(2.0, 2.0, 2.0, 1.0);

  vec3 p = transform(u_R_CW, u_t_CW, a_position_W);
  vec3 n = rotate(u_R_CW, a_normal_W);
  // surfel_culled(), spec §1.5 step 1 in the clean normalised form (Q4), and the Q4 clips.
  if (!(p.z > 0.0)) return;
  if (p.z < u_clip.x || p.z > u_clip.y) return;
  if (any(isnan(n)) || any(isinf(n))) return;
  precise float cos_view = dot(n, p) / (length(n) * length(p));
  if (u_back_face_culling != 0) {
    if (-cos_view <= 0.01) return;
  } else if (abs(cos_view) <= 0.01) {
    return;
  }

  // Step 2: the pixels whose centres lie in the square of side 2 r f / z, as the CPU counts.
  precise float r = a_radius * u_radius_scale;
  precise float inv_z = 1.0 / p.z;
  precise float u0 = u_f.x * p.x * inv_z + u_c.x;
  precise float w0 = u_f.y * p.y * inv_z + u_c.y;
  precise float hx = r * u_f.x * inv_z;
  precise float hy = r * u_f.y * inv_z;
  precise float c_lo = max(0.0, ceil(u0 - hx - 0.5));
  precise float c_hi = min(float(u_size.x - 1), floor(u0 + hx - 0.5));
  precise float r_lo = max(0.0, ceil(w0 - hy - 0.5));
  precise float r_hi = min(float(u_size.y - 1), floor(w0 + hy - 0.5));
  if (!(c_lo <= c_hi) || !(r_lo <= r_hi)) return;

  // Triangle-strip corners on pixel edges: the centres c + 0.5 of exactly the pixels
  // c_lo..c_hi (and rows r_lo..r_hi) lie inside. Window y is the image row (no flip).
  float x = (gl_VertexID & 1) != 0 ? c_hi + 1.0 : c_lo;
  float y = (gl_VertexID & 2) != 0 ? r_hi + 1.0 : r_lo;
  gl_Position = vec4(2.0 * x / float(u_size.x) - 1.0, 2.0 * y / float(u_size.y) - 1.0, 0.0, 1.0);
  precise float pn = p.x * n.x + p.y * n.y + p.z * n.z;
  precise float n2 = n.x * n.x + n.y * n.y + n.z * n.z;
  precise float r2 = r * r;
  v_p_C = p;
  v_n_C = n;
  v_pn = pn;
  v_n2 = n2;
  v_r2 = r2;
}
)glsl";

constexpr const char* kFragmentShader = R"glsl(#version 450 core
flat in vec3 v_p_C;
flat in vec3 v_n_C;
flat in float v_pn;
flat in float v_n2;
flat in float v_r2;
flat in int v_index;

uniform vec2 u_c;
uniform vec2 u_inv_f;
uniform float u_min_cos2;     // 0.05^2, rounded on the host as the CPU rounds it
uniform float u_depth_scale;  // 2^-e with every q_z of this view below 2^e
uniform int u_pass;           // 0: the nearest depth; 1: the lowest index near it
uniform float u_depth_near;   // 1 + the tie tolerance
uniform sampler2D u_nearest;  // pass 0's depth buffer, read in pass 1

layout(location = 0) out int o_index;
layout(location = 1) out float o_depth;

void main() {
  // Step 3: the pixel-centre ray l = (lx, ly, 1); gl_FragCoord.xy is (col + 0.5, row + 0.5).
  precise float lx = (gl_FragCoord.x - u_c.x) * u_inv_f.x;
  precise float ly = (gl_FragCoord.y - u_c.y) * u_inv_f.y;
  vec3 n = v_n_C;
  vec3 p = v_p_C;
  precise float ln_row = ly * n.y + n.z;
  precise float ln = lx * n.x + ln_row;
  // Grazing rays, |cos(l, n)| < 0.05, miss: squared, (l.n)^2 < 0.05^2 |l|^2 |n|^2.
  precise float graze = u_min_cos2 * ((lx * lx + (ly * ly + 1.0)) * v_n2);
  if (!(ln * ln >= graze)) discard;
  precise float t = v_pn / ln;
  if (!(t > 0.0)) discard;
  precise float dx = t * lx - p.x;
  precise float dy = t * ly - p.y;
  precise float dz = t - p.z;
  precise float d2 = dx * dx + dy * dy + dz * dz;
  if (!(d2 <= v_r2)) discard;

  // Step 4. q_z = t, scaled exactly by a power of two into [0, 1).
  precise float d = t * u_depth_scale;
  o_index = v_index;
  o_depth = t;
  if (u_pass == 0) {
    gl_FragDepth = min(d, 0.99999994);  // GL_LESS keeps the nearest q_z
    return;
  }
  // Pass 1: only surfels within the tolerance of the nearest take part, and a constant depth
  // with GL_LESS lets the first of them drawn, the lowest index, keep the pixel.
  precise float near_bound = texelFetch(u_nearest, ivec2(gl_FragCoord.xy), 0).r * u_depth_near;
  if (!(d <= near_bound)) discard;
  gl_FragDepth = 0.0;
}
)glsl";

GLuint compile_shader(const GlApi& gl, GLenum type, const char* source) {
  const GLuint shader = gl.CreateShader(type);
  if (!shader) throw Unavailable("egl: glCreateShader failed");
  gl.ShaderSource(shader, 1, &source, nullptr);
  gl.CompileShader(shader);
  GLint ok = GL_FALSE;
  gl.GetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    gl.GetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
    std::string log(std::max(length, 1), '\0');
    gl.GetShaderInfoLog(shader, GLsizei(log.size()), nullptr, log.data());
    gl.DeleteShader(shader);
    throw Unavailable(std::string("egl: the ") +
                      (type == GL_VERTEX_SHADER ? "vertex" : "fragment") +
                      " shader does not compile: " + log.c_str());
  }
  return shader;
}

GLuint link_program(const GlApi& gl) {
  const GLuint vs = compile_shader(gl, GL_VERTEX_SHADER, kVertexShader);
  GLuint fs = 0;
  try {
    fs = compile_shader(gl, GL_FRAGMENT_SHADER, kFragmentShader);
  } catch (...) {
    gl.DeleteShader(vs);
    throw;
  }
  const GLuint program = gl.CreateProgram();
  gl.AttachShader(program, vs);
  gl.AttachShader(program, fs);
  gl.LinkProgram(program);
  gl.DeleteShader(vs);  // flagged; freed with the program
  gl.DeleteShader(fs);
  GLint ok = GL_FALSE;
  gl.GetProgramiv(program, GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    gl.GetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
    std::string log(std::max(length, 1), '\0');
    gl.GetProgramInfoLog(program, GLsizei(log.size()), nullptr, log.data());
    gl.DeleteProgram(program);
    throw Unavailable(std::string("egl: the shader program does not link: ") + log.c_str());
  }
  return program;
}

// A float uniform value the shaders can compare against: +-inf become +-FLT_MAX (shader
// compilers may assume finite values) and NaN, which clips nothing on the CPU, becomes the
// bound that clips nothing.
float finite_clip(float value, float if_nan) {
  if (std::isnan(value)) return if_nan;
  return std::clamp(value, -std::numeric_limits<float>::max(), std::numeric_limits<float>::max());
}

// ---------------------------------------------------------------------------------------------
// The projector

class EglProjector final : public Projector {
 public:
  EglProjector() : context_(EglContext::open()) {
    const CurrentScope current = context_->make_current();
    const GlApi& gl = context_->gl();
    program_ = link_program(gl);
    for (int u = 0; u < int(Uniform::count); ++u)
      uniform_[u] = gl.GetUniformLocation(program_, kUniformNames[u]);
    gl.UseProgram(program_);
    gl.Uniform1i(loc(Uniform::nearest), 0);  // texture unit 0
    gl.UseProgram(0);
    gl.GenVertexArrays(1, &vertex_array_);
    gl.GenBuffers(3, buffers_);
    gl.GenFramebuffers(2, framebuffers_);
    gl.GetIntegerv(GL_MAX_ARRAY_TEXTURE_LAYERS, &max_layers_);
    GLint texture_size = 0, fb_width = 0, fb_height = 0, viewport[2] = {0, 0};
    gl.GetIntegerv(GL_MAX_TEXTURE_SIZE, &texture_size);
    gl.GetIntegerv(GL_MAX_FRAMEBUFFER_WIDTH, &fb_width);
    gl.GetIntegerv(GL_MAX_FRAMEBUFFER_HEIGHT, &fb_height);
    gl.GetIntegerv(GL_MAX_VIEWPORT_DIMS, viewport);
    max_width_ = std::min({texture_size, fb_width, viewport[0]});
    max_height_ = std::min({texture_size, fb_height, viewport[1]});

    // Per-instance attributes straight from the cloud's planes (3, 3 and 1 floats a surfel).
    gl.BindVertexArray(vertex_array_);
    const GLint components[3] = {3, 3, 1};
    for (GLuint a = 0; a < 3; ++a) {
      gl.BindBuffer(GL_ARRAY_BUFFER, buffers_[a]);
      gl.VertexAttribPointer(a, components[a], GL_FLOAT, GL_FALSE, 0, nullptr);
      gl.EnableVertexAttribArray(a);
      gl.VertexAttribDivisor(a, 1);
    }
    gl.BindBuffer(GL_ARRAY_BUFFER, 0);
    gl.BindVertexArray(0);
    gl.check("creating the shader program, vertex array and framebuffers");
  }

  ~EglProjector() override {
    try {
      std::lock_guard lock(mutex_);
      const CurrentScope current = context_->make_current();
      const GlApi& gl = context_->gl();
      release_targets();
      gl.DeleteFramebuffers(2, framebuffers_);
      gl.DeleteBuffers(3, buffers_);
      gl.DeleteVertexArrays(1, &vertex_array_);
      gl.DeleteProgram(program_);
    } catch (...) {
      // Destroying the context below frees the GL objects anyway.
    }
  }

  std::string_view name() const override { return "egl"; }

  ImageBatch project(const SurfelCloud& cloud, std::span<const Camera> cameras,
                     const ProjectOptions& options) const override {
    validate(cloud);
    const auto [w, h] = common_image_size(cameras);
    const int V = static_cast<int>(cameras.size());
    ImageBatch out(V, w, h, cloud.has_labels());
    if (V == 0 || cloud.empty()) return out;
    if (cloud.size() > std::size_t(std::numeric_limits<GLint>::max()))
      throw InvalidInput("egl: the cloud has " + std::to_string(cloud.size()) +
                         " surfels, expected at most 2^31 - 1");

    // Per view: every hit lies within r of a centre, so q_z <= (centre of the bounding sphere
    // in the camera frame).z + its radius; below 2^e with e from frexp of that bound.
    const Aabb box = bounds(cloud);
    const float max_radius = *std::max_element(cloud.radii.begin(), cloud.radii.end());
    const float sphere_radius = box.half_diagonal() + max_radius * std::fabs(options.radius_scale);
    std::vector<int> depth_exponent(V);
    for (int v = 0; v < V; ++v) {
      float far = (cameras[v].X_CW() * box.centre()).z() + sphere_radius;
      if (!(far > 1e-30f)) far = 1e-30f;  // all behind the camera (or NaN): nothing is drawn
      far = std::min(far, std::numeric_limits<float>::max());
      int e = 0;
      std::frexp(far, &e);
      depth_exponent[v] = e + 1;  // a factor of 2 to spare for rounding
    }

    {
      std::lock_guard lock(mutex_);
      const CurrentScope current = context_->make_current();
      render(cloud, cameras, options, depth_exponent, out);
    }

    // Host side: mask and label from the index plane; +inf depth where empty.
    const std::size_t ppv = out.pixels_per_view();
    tbb::parallel_for(0, V, [&](int v) {
      const std::size_t base = std::size_t(v) * ppv;
      for (std::size_t i = base; i < base + ppv; ++i) {
        const std::int32_t j = out.index[i];
        if (j < 0) {
          out.index[i] = ImageBatch::kEmptyIndex;
          out.depth[i] = std::numeric_limits<float>::infinity();
          continue;
        }
        out.mask[i] = 1;
        if (!out.label.empty()) out.label[i] = static_cast<std::int16_t>(cloud.labels[j]);
      }
    });
    return out;
  }

 private:
  enum class Uniform {
    R_CW,
    t_CW,
    f,
    c,
    size,
    radius_scale,
    clip,
    back_face_culling,
    inv_f,
    min_cos2,
    depth_scale,
    pass,
    depth_near,
    nearest,
    count
  };
  static constexpr const char* kUniformNames[] = {
      "u_R_CW",       "u_t_CW",         "u_f",           "u_c",
      "u_size",       "u_radius_scale", "u_clip",        "u_back_face_culling",
      "u_inv_f",      "u_min_cos2",     "u_depth_scale", "u_pass",
      "u_depth_near", "u_nearest"};
  GLint loc(Uniform u) const { return uniform_[int(u)]; }

  // The outputs, index (R32I) and q_z (R32F) array textures of w x h x layers, and one view's
  // scratch depth buffers (nearest depth, first-candidate test), reused across calls.
  void ensure_targets(int w, int h, int layers) const {
    if (target_width_ == w && target_height_ == h && target_layers_ >= layers) return;
    release_targets();
    const GlApi& gl = context_->gl();
    gl.GenTextures(4, targets_);
    const GLenum formats[4] = {GL_R32I, GL_R32F, GL_DEPTH_COMPONENT32F, GL_DEPTH_COMPONENT32F};
    for (int k = 0; k < 4; ++k) {
      const GLenum target = k < 2 ? GL_TEXTURE_2D_ARRAY : GL_TEXTURE_2D;
      gl.BindTexture(target, targets_[k]);
      if (k < 2) {
        gl.TexStorage3D(target, 1, formats[k], w, h, layers);
      } else {
        gl.TexStorage2D(target, 1, formats[k], w, h);
      }
      gl.TexParameteri(target, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
      gl.TexParameteri(target, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
      gl.BindTexture(target, 0);
    }
    target_width_ = w;
    target_height_ = h;
    target_layers_ = layers;

    // Pass 0 renders depth only; pass 1 the two outputs (layers attached per view).
    gl.BindFramebuffer(GL_FRAMEBUFFER, framebuffers_[0]);
    gl.FramebufferTexture(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, targets_[kNearest], 0);
    const GLenum none = GL_NONE;
    gl.DrawBuffers(1, &none);
    check_framebuffer("depth-only");
    gl.BindFramebuffer(GL_FRAMEBUFFER, framebuffers_[1]);
    gl.FramebufferTexture(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, targets_[kFirst], 0);
    gl.FramebufferTextureLayer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, targets_[kIndex], 0, 0);
    gl.FramebufferTextureLayer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, targets_[kDepth], 0, 0);
    const GLenum outputs[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    gl.DrawBuffers(2, outputs);
    check_framebuffer("R32I + R32F + DEPTH_COMPONENT32F");
    gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
    gl.check("allocating the render targets");
  }

  void check_framebuffer(const char* what) const {
    const GLenum status = context_->gl().CheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE)
      throw Unavailable(std::string("egl: the ") + what +
                        " framebuffer is incomplete: " + hex(status));
  }

  void release_targets() const {
    if (target_layers_ == 0) return;
    context_->gl().DeleteTextures(4, targets_);
    std::fill(std::begin(targets_), std::end(targets_), 0u);
    target_width_ = target_height_ = target_layers_ = 0;
  }

  // Draws every view into its layers and reads index and depth back into `out`. Runs with the
  // context current and the mutex held.
  void render(const SurfelCloud& cloud, std::span<const Camera> cameras,
              const ProjectOptions& options, const std::vector<int>& depth_exponent,
              ImageBatch& out) const {
    const GlApi& gl = context_->gl();
    const int w = out.width, h = out.height, V = out.views;
    if (w > max_width_ || h > max_height_)
      throw Unavailable("egl: image size " + std::to_string(w) + "x" + std::to_string(h) +
                        " exceeds this renderer's limit of " + std::to_string(max_width_) + "x" +
                        std::to_string(max_height_));
    const std::size_t ppv = out.pixels_per_view();
    const int chunk = int(std::clamp<std::size_t>(
        kMaxTargetBytes / (ppv * 8), 1, std::min<std::size_t>(V, std::max(max_layers_, 1))));

    // The cloud, once per call.
    const std::size_t n = cloud.size();
    const void* planes[3] = {cloud.positions.data(), cloud.normals.data(), cloud.radii.data()};
    const std::size_t bytes[3] = {n * 12, n * 12, n * 4};
    for (int a = 0; a < 3; ++a) {
      gl.BindBuffer(GL_ARRAY_BUFFER, buffers_[a]);
      gl.BufferData(GL_ARRAY_BUFFER, GLsizeiptr(bytes[a]), planes[a], GL_STREAM_DRAW);
    }
    gl.BindBuffer(GL_ARRAY_BUFFER, 0);
    gl.check("uploading the cloud");

    gl.UseProgram(program_);
    gl.Uniform2i(loc(Uniform::size), w, h);
    gl.Uniform1f(loc(Uniform::radius_scale), options.radius_scale);
    gl.Uniform2f(loc(Uniform::clip),
                 finite_clip(options.near_clip, -std::numeric_limits<float>::max()),
                 finite_clip(options.far_clip, std::numeric_limits<float>::max()));
    gl.Uniform1i(loc(Uniform::back_face_culling), options.back_face_culling ? 1 : 0);
    const float min_ray_cos = kMinRayCos;
    gl.Uniform1f(loc(Uniform::min_cos2), min_ray_cos * min_ray_cos);
    gl.Uniform1f(loc(Uniform::depth_near), kDepthNear);

    gl.BindVertexArray(vertex_array_);
    gl.Viewport(0, 0, w, h);
    gl.Disable(GL_BLEND);
    gl.Disable(GL_CULL_FACE);
    gl.Disable(GL_SCISSOR_TEST);
    gl.Enable(GL_DEPTH_TEST);
    gl.DepthFunc(GL_LESS);
    gl.DepthMask(GL_TRUE);
    gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
    gl.ActiveTexture(GL_TEXTURE0);

    const GLint empty_index[4] = {ImageBatch::kEmptyIndex, 0, 0, 0};
    const GLfloat zero[4] = {0.f, 0.f, 0.f, 0.f};  // empty pixels' depth is set on the host
    const GLfloat far_depth = 1.f;
    const GLsizei instances = GLsizei(cloud.size());
    for (int first = 0; first < V; first += chunk) {
      const int layers = std::min(chunk, V - first);
      ensure_targets(w, h, layers);
      for (int layer = 0; layer < layers; ++layer) {
        // Cameras share an image size, not necessarily focal lengths and principal point.
        const Camera& cam = cameras[first + layer];
        gl.Uniform2f(loc(Uniform::f), cam.K.fx, cam.K.fy);
        gl.Uniform2f(loc(Uniform::c), cam.K.cx, cam.K.cy);
        gl.Uniform2f(loc(Uniform::inv_f), 1.f / cam.K.fx, 1.f / cam.K.fy);
        const Eigen::Isometry3f X_CW = cam.X_CW();
        const Eigen::Matrix3f R_CW = X_CW.linear();  // column-major, as GL expects
        const Eigen::Vector3f t_CW = X_CW.translation();
        gl.UniformMatrix3fv(loc(Uniform::R_CW), 1, GL_FALSE, R_CW.data());
        gl.Uniform3f(loc(Uniform::t_CW), t_CW.x(), t_CW.y(), t_CW.z());
        gl.Uniform1f(loc(Uniform::depth_scale), std::ldexp(1.f, -depth_exponent[first + layer]));

        // Pass 0: the nearest q_z of each pixel (step 4's z-buffer).
        gl.BindTexture(GL_TEXTURE_2D, 0);  // not sampled while it is the depth attachment
        gl.BindFramebuffer(GL_FRAMEBUFFER, framebuffers_[0]);
        gl.ClearBufferfv(GL_DEPTH, 0, &far_depth);
        gl.Uniform1i(loc(Uniform::pass), 0);
        gl.DrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, instances);

        // Pass 1: among the surfels within the tolerance of that depth, the lowest index.
        // Instances go in index order and GL keeps primitive order, so the first candidate
        // drawn is the lowest index.
        gl.BindFramebuffer(GL_FRAMEBUFFER, framebuffers_[1]);
        gl.FramebufferTextureLayer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, targets_[kIndex], 0,
                                   layer);
        gl.FramebufferTextureLayer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, targets_[kDepth], 0,
                                   layer);
        gl.ClearBufferiv(GL_COLOR, 0, empty_index);
        gl.ClearBufferfv(GL_COLOR, 1, zero);
        gl.ClearBufferfv(GL_DEPTH, 0, &far_depth);
        gl.BindTexture(GL_TEXTURE_2D, targets_[kNearest]);
        gl.Uniform1i(loc(Uniform::pass), 1);
        gl.DrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, instances);
      }
      gl.check("drawing the views");

      // One read-back per plane for the whole chunk, straight into the batch.
      const std::size_t offset = std::size_t(first) * ppv, count = std::size_t(layers) * ppv;
      gl.GetTextureSubImage(targets_[kIndex], 0, 0, 0, 0, w, h, layers, GL_RED_INTEGER, GL_INT,
                            GLsizei(count * 4), out.index.data() + offset);
      gl.GetTextureSubImage(targets_[kDepth], 0, 0, 0, 0, w, h, layers, GL_RED, GL_FLOAT,
                            GLsizei(count * 4), out.depth.data() + offset);
      gl.check("reading the views back");
    }
    gl.BindTexture(GL_TEXTURE_2D, 0);
    gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
    gl.BindVertexArray(0);
    gl.UseProgram(0);
  }

  static constexpr int kIndex = 0, kDepth = 1, kNearest = 2, kFirst = 3;  // targets_

  std::unique_ptr<EglContext> context_;
  // A GL context is current on one thread at a time: project() calls take turns.
  mutable std::mutex mutex_;
  GLuint program_ = 0, vertex_array_ = 0;
  GLuint framebuffers_[2] = {0, 0};  // pass 0 (depth only), pass 1 (outputs)
  GLuint buffers_[3] = {0, 0, 0};    // positions, normals, radii
  GLint uniform_[int(Uniform::count)] = {};
  GLint max_layers_ = 0, max_width_ = 0, max_height_ = 0;
  mutable GLuint targets_[4] = {0, 0, 0, 0};  // index, depth (arrays); nearest, first (2D)
  mutable int target_width_ = 0, target_height_ = 0, target_layers_ = 0;
};

}  // namespace

std::unique_ptr<Projector> make_egl_projector() {
  return std::make_unique<EglProjector>();
}

}  // namespace detail

EglRendererInfo egl_renderer_info() {
  return detail::EglContext::open()->info();
}

}  // namespace partgrasp
