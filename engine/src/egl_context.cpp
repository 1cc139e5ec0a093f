// EglContext (egl_context.hpp): platform choice, display reference counts and context creation,
// shared by the "egl" projector and MuJoCo's renderer.
#include "partgrasp/engine/egl_context.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/glcorearb.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "partgrasp/engine/error.hpp"

namespace partgrasp {
namespace {

// "EGL_BAD_MATCH (0x3009)"; just the number for codes EGL 1.5 does not name.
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
  char hex[16];
  std::snprintf(hex, sizeof hex, "0x%04X", unsigned(code));
  for (const auto& [value, name] : kNames)
    if (value == code) return std::string(name) + " (" + hex + ")";
  return hex;
}

// "<who>: <call> failed: EGL_BAD_MATCH (0x3009)", with the calling thread's last EGL error.
[[noreturn]] void throw_egl(const std::string& who, const std::string& call) {
  throw Unavailable(who + ": " + call + " failed: " + egl_error_text(eglGetError()));
}

// Whether the space-separated extension list holds `name` as a whole token.
bool has_extension(const char* list, std::string_view name) {
  if (!list) return false;
  for (std::string_view rest(list); !rest.empty();) {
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

// Display reference counts. An implementation hands out one EGLDisplay per platform and native
// display, so every context of the process on a platform shares one display: the last one to
// let go terminates it. Initialising under the same lock keeps a terminate from racing a fresh
// initialise.
class DisplayUsers {
 public:
  static DisplayUsers& get() {
    static DisplayUsers users;
    return users;
  }
  void initialize(EGLDisplay display, const std::string& who, const std::string& what) {
    std::lock_guard lock(mutex_);
    EGLint major = 0, minor = 0;
    if (!eglInitialize(display, &major, &minor)) throw_egl(who, "eglInitialize(" + what + ")");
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

// The devices eglQueryDevicesEXT lists, hardware and Mesa's software device apart.
void list_devices(const char* client_extensions, std::vector<PlatformCandidate>& hardware,
                  std::vector<PlatformCandidate>& software, std::vector<std::string>& failures) {
  if (!has_extension(client_extensions, "EGL_EXT_platform_device") ||
      !(has_extension(client_extensions, "EGL_EXT_device_enumeration") ||
        has_extension(client_extensions, "EGL_EXT_device_base"))) {
    failures.push_back("device: EGL_EXT_platform_device / EGL_EXT_device_enumeration not offered");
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
  std::vector<EGLDeviceEXT> devices(std::size_t(std::max<EGLint>(count, 0)));
  if (count > 0 && !query_devices(count, devices.data(), &count)) {
    failures.push_back("device: eglQueryDevicesEXT failed: " + egl_error_text(eglGetError()));
    return;
  }
  devices.resize(std::size_t(std::max<EGLint>(count, 0)));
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

}  // namespace

struct EglContext::State {
  std::string who;
  EGLDisplay display = EGL_NO_DISPLAY;
  bool display_initialized = false;
  EGLContext context = EGL_NO_CONTEXT;
  EGLSurface surface = EGL_NO_SURFACE;  // a 1x1 pbuffer where surfaceless contexts are absent
  EglRendererInfo info;

  ~State() {
    if (surface != EGL_NO_SURFACE) eglDestroySurface(display, surface);
    // A context still current on some thread is only marked for deletion; Current puts the
    // previous context back before the owner goes.
    if (context != EGL_NO_CONTEXT) eglDestroyContext(display, context);
    if (display_initialized) DisplayUsers::get().release(display);
  }
};

EglContext::EglContext(std::unique_ptr<State> state) : state_(std::move(state)) {}
EglContext::~EglContext() = default;

void* EglContext::proc_address(const char* name) const {
  return reinterpret_cast<void*>(eglGetProcAddress(name));
}

const EglRendererInfo& EglContext::info() const {
  return state_->info;
}

EglContext::Current::Current(const EglContext& context) {
  const State& s = *context.state_;
  display_ = s.display;
  previous_api_ = eglQueryAPI();
  previous_display_ = eglGetCurrentDisplay();
  previous_context_ = eglGetCurrentContext();
  previous_draw_ = eglGetCurrentSurface(EGL_DRAW);
  previous_read_ = eglGetCurrentSurface(EGL_READ);
  if (!eglBindAPI(EGL_OPENGL_API)) throw_egl(s.who, "eglBindAPI(EGL_OPENGL_API)");
  if (!eglMakeCurrent(s.display, s.surface, s.surface, s.context)) {
    const EGLint error = eglGetError();
    eglBindAPI(previous_api_);
    throw Unavailable(s.who + ": eglMakeCurrent failed: " + egl_error_text(error));
  }
}

EglContext::Current::~Current() {
  if (previous_context_ != EGL_NO_CONTEXT) {
    eglBindAPI(previous_api_);  // the previous context's API, so eglMakeCurrent finds it
    eglMakeCurrent(previous_display_, previous_draw_, previous_read_, previous_context_);
  } else {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglBindAPI(previous_api_);
  }
}

namespace {

// One display reference and a context of `api` on the candidate's platform.
std::unique_ptr<EglContext::State> open_on(const PlatformCandidate& candidate, EglContext::Api api,
                                           const std::string& who) {
  auto s = std::make_unique<EglContext::State>();
  s->who = who;
  const auto get_platform_display =
      egl_proc<PFNEGLGETPLATFORMDISPLAYEXTPROC>("eglGetPlatformDisplayEXT");
  if (!get_platform_display)
    throw Unavailable(who + ": eglGetProcAddress(\"eglGetPlatformDisplayEXT\") returned null");
  const bool on_device = candidate.platform == EGL_PLATFORM_DEVICE_EXT;
  s->display =
      on_device ? get_platform_display(EGL_PLATFORM_DEVICE_EXT, candidate.device, nullptr)
                : get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (s->display == EGL_NO_DISPLAY) throw_egl(who, "eglGetPlatformDisplayEXT");
  DisplayUsers::get().initialize(s->display, who, candidate.description);
  s->display_initialized = true;

  // eglBindAPI is per thread: bind desktop OpenGL for the creation calls, then leave the
  // caller's API.
  struct RestoreApi {
    EGLenum api;
    ~RestoreApi() { eglBindAPI(api); }
  } restore_api{eglQueryAPI()};
  if (!eglBindAPI(EGL_OPENGL_API)) throw_egl(who, "eglBindAPI(EGL_OPENGL_API)");

  // Without EGL_KHR_no_config_context / EGL_KHR_surfaceless_context fall back to a config and a
  // 1x1 pbuffer; the users render to framebuffer objects either way.
  const char* extensions = eglQueryString(s->display, EGL_EXTENSIONS);
  const bool surfaceless_context = has_extension(extensions, "EGL_KHR_surfaceless_context");
  const bool no_config = has_extension(extensions, "EGL_KHR_no_config_context") ||
                         has_extension(extensions, "EGL_MESA_configless_context");
  EGLConfig config = EGL_NO_CONFIG_KHR;
  if (!no_config || !surfaceless_context) {
    const EGLint config_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE,
                                     surfaceless_context ? 0 : EGL_PBUFFER_BIT, EGL_NONE};
    EGLint found = 0;
    if (!eglChooseConfig(s->display, config_attribs, &config, 1, &found))
      throw_egl(who, "eglChooseConfig");
    if (found < 1) throw Unavailable(who + ": eglChooseConfig found no OpenGL config");
  }
  const bool core = api == EglContext::Api::core_4_5;
  const EGLint core_attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                 4,
                                 EGL_CONTEXT_MINOR_VERSION,
                                 5,
                                 EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                 EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                 EGL_NONE};
  // No version or profile attributes: desktop OpenGL with the compatibility profile.
  const EGLint default_attribs[] = {EGL_NONE};
  s->context =
      eglCreateContext(s->display, config, EGL_NO_CONTEXT, core ? core_attribs : default_attribs);
  if (s->context == EGL_NO_CONTEXT)
    throw_egl(who, core ? "eglCreateContext(OpenGL 4.5 core)"
                        : "eglCreateContext(OpenGL, compatibility profile)");
  if (!surfaceless_context) {
    const EGLint pbuffer_attribs[] = {EGL_WIDTH, 1, EGL_HEIGHT, 1, EGL_NONE};
    s->surface = eglCreatePbufferSurface(s->display, config, pbuffer_attribs);
    if (s->surface == EGL_NO_SURFACE) throw_egl(who, "eglCreatePbufferSurface");
  }
  s->info.platform = on_device ? "device" : "surfaceless";
  s->info.device_index = candidate.device_index;
  const auto egl_string = [&](EGLint name) {
    const char* text = eglQueryString(s->display, name);
    return text ? std::string(text) : std::string();
  };
  s->info.egl_vendor = egl_string(EGL_VENDOR);
  s->info.egl_version = egl_string(EGL_VERSION);
  return s;
}

}  // namespace

std::unique_ptr<EglContext> EglContext::open(Api api, const std::string& who) {
  const PlatformChoice choice = platform_choice_from_env();
  const char* client_extensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!client_extensions) throw_egl(who, "eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS)");

  std::vector<PlatformCandidate> hardware, software;
  std::vector<std::string> failures;
  if (choice != PlatformChoice::surfaceless)
    list_devices(client_extensions, hardware, software, failures);
  PlatformCandidate surfaceless;
  surfaceless.description = "surfaceless";
  const bool have_surfaceless = has_extension(client_extensions, "EGL_MESA_platform_surfaceless");
  if (!have_surfaceless && choice != PlatformChoice::device)
    failures.push_back("surfaceless: EGL_MESA_platform_surfaceless is not offered");

  // Device platform first where a real device is listed (on a machine with an NVIDIA GPU Mesa's
  // surfaceless display would be llvmpipe); Mesa's software device only as a last resort or
  // when asked for.
  std::vector<PlatformCandidate> order;
  if (choice != PlatformChoice::surfaceless) order = hardware;
  if (choice != PlatformChoice::device && have_surfaceless) order.push_back(surfaceless);
  if (choice != PlatformChoice::surfaceless)
    order.insert(order.end(), software.begin(), software.end());

  const bool core = api == Api::core_4_5;
  for (const PlatformCandidate& candidate : order) {
    try {
      std::unique_ptr<EglContext> context(new EglContext(open_on(candidate, api, who)));
      // What the context is, read with it current; a core context must be 4.5 or later.
      const Current current = context->make_current();
      const auto get_string =
          reinterpret_cast<PFNGLGETSTRINGPROC>(eglGetProcAddress("glGetString"));
      const auto get_integer =
          reinterpret_cast<PFNGLGETINTEGERVPROC>(eglGetProcAddress("glGetIntegerv"));
      if (!get_string || !get_integer)
        throw Unavailable(who + ": eglGetProcAddress(\"glGetString\") returned null");
      if (core) {
        GLint major = 0, minor = 0;
        get_integer(GL_MAJOR_VERSION, &major);
        get_integer(GL_MINOR_VERSION, &minor);
        if (major * 10 + minor < 45)
          throw Unavailable(who + ": the context is OpenGL " + std::to_string(major) + "." +
                            std::to_string(minor) + ", expected 4.5 or later");
      }
      const auto gl_string = [&](GLenum name) {
        const GLubyte* text = get_string(name);
        return text ? std::string(reinterpret_cast<const char*>(text)) : std::string();
      };
      EglRendererInfo& info = context->state_->info;
      info.gl_vendor = gl_string(GL_VENDOR);
      info.gl_renderer = gl_string(GL_RENDERER);
      info.gl_version = gl_string(GL_VERSION);
      return context;
    } catch (const Unavailable& e) {
      std::string_view why = e.what();
      if (why.starts_with(who + ": ")) why.remove_prefix(who.size() + 2);
      failures.push_back(candidate.description + ": " + std::string(why));
    }
  }
  std::string message = who + ": no OpenGL " + (core ? "4.5 core" : "(compatibility profile)") +
                        " context could be made";
  if (choice != PlatformChoice::automatic)
    message += std::string(" (PARTGRASP_EGL_PLATFORM=") +
               (choice == PlatformChoice::device ? "device" : "surfaceless") + ")";
  for (std::size_t i = 0; i < failures.size(); ++i) message += (i ? "; " : ": ") + failures[i];
  if (failures.empty()) message += ": no EGL platform to try";
  throw Unavailable(message);
}

}  // namespace partgrasp
