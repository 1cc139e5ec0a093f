// MujocoOffscreenRenderer (mujoco_render.hpp): MuJoCo's renderer in a windowless EGL context.
//
// MuJoCo 2.2 draws with legacy fixed-function OpenGL, so the context is a default (compatibility
// profile) desktop OpenGL context, not the core context of the engine's projector. MuJoCo loads
// its GL entry points itself: mjr_makeContext looks for an OpenGL platform library already in the
// process (libEGL here, which this file links) and takes eglGetProcAddress from it, so the EGL
// context must be current before mjr_makeContext and every other mjr_ call. Drawing goes to
// MuJoCo's offscreen framebuffer object (model visual/global offwidth x offheight), so the
// context needs no surface where EGL_KHR_surfaceless_context is offered.
#include "mujoco_render.hpp"

#include "mujoco_errors.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "partgrasp/engine/error.hpp"

#if PARTGRASP_HAVE_EGL
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/glcorearb.h>
#endif

namespace partgrasp {

namespace {

// The image is read from MuJoCo's offscreen framebuffer, which has the model's size.
void check_size(const mjModel* m, int width, int height) {
  if (!m) throw InvalidInput("MujocoOffscreenRenderer: the model is null");
  if (width < 1 || height < 1 || width > m->vis.global.offwidth || height > m->vis.global.offheight)
    throw InvalidInput("MujocoOffscreenRenderer: image size " + std::to_string(width) + "x" +
                       std::to_string(height) + " must be positive and at most the model's " +
                       "offscreen buffer, visual/global offwidth x offheight = " +
                       std::to_string(m->vis.global.offwidth) + "x" +
                       std::to_string(m->vis.global.offheight));
}

}  // namespace

#if PARTGRASP_HAVE_EGL

namespace {

// "EGL_BAD_MATCH (0x3009)"; just the number for codes EGL 1.5 does not name.
std::string egl_error_text(EGLint code) {
#define PARTGRASP_EGL_ERROR(name) std::pair<EGLint, const char*>(name, #name)
  static constexpr std::pair<EGLint, const char*> kNames[] = {
      PARTGRASP_EGL_ERROR(EGL_SUCCESS),           PARTGRASP_EGL_ERROR(EGL_NOT_INITIALIZED),
      PARTGRASP_EGL_ERROR(EGL_BAD_ACCESS),        PARTGRASP_EGL_ERROR(EGL_BAD_ALLOC),
      PARTGRASP_EGL_ERROR(EGL_BAD_ATTRIBUTE),     PARTGRASP_EGL_ERROR(EGL_BAD_CONFIG),
      PARTGRASP_EGL_ERROR(EGL_BAD_CONTEXT),       PARTGRASP_EGL_ERROR(EGL_BAD_CURRENT_SURFACE),
      PARTGRASP_EGL_ERROR(EGL_BAD_DISPLAY),       PARTGRASP_EGL_ERROR(EGL_BAD_MATCH),
      PARTGRASP_EGL_ERROR(EGL_BAD_NATIVE_PIXMAP), PARTGRASP_EGL_ERROR(EGL_BAD_NATIVE_WINDOW),
      PARTGRASP_EGL_ERROR(EGL_BAD_PARAMETER),     PARTGRASP_EGL_ERROR(EGL_BAD_SURFACE),
      PARTGRASP_EGL_ERROR(EGL_CONTEXT_LOST),
  };
#undef PARTGRASP_EGL_ERROR
  char hex[16];
  std::snprintf(hex, sizeof hex, "0x%04X", unsigned(code));
  for (const auto& [value, name] : kNames)
    if (value == code) return std::string(name) + " (" + hex + ")";
  return hex;
}

// "mujoco_render: egl: eglCreateContext failed: EGL_BAD_MATCH (0x3009)", with the thread's last
// EGL error.
[[noreturn]] void throw_egl(const std::string& call) {
  throw Unavailable("mujoco_render: egl: " + call + " failed: " + egl_error_text(eglGetError()));
}

// Whether the space-separated extension list holds `name` as a whole word.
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

struct Candidate {
  EGLenum platform = EGL_PLATFORM_SURFACELESS_MESA;
  EGLDeviceEXT device = EGL_NO_DEVICE_EXT;
  std::string description;  // "surfaceless", "device 0 (NVIDIA)"
};

// The platforms to try, in order, as the engine's EGL projector orders them: listed hardware
// devices, then Mesa's surfaceless platform, then Mesa's software device. `failures` collects
// why a platform is not offered.
std::vector<Candidate> platform_candidates(std::vector<std::string>& failures) {
  const char* env = std::getenv("PARTGRASP_EGL_PLATFORM");
  const std::string_view choice = env && *env ? env : "auto";
  if (choice != "auto" && choice != "device" && choice != "surfaceless")
    throw InvalidInput("PARTGRASP_EGL_PLATFORM=" + std::string(choice) +
                       ": expected device, surfaceless or auto");
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!client) throw_egl("eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS)");

  std::vector<Candidate> hardware, software;
  if (choice != "surfaceless") {
    const auto query_devices =
        reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    const auto query_string = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
        eglGetProcAddress("eglQueryDeviceStringEXT"));
    EGLint count = 0;
    if (!has_extension(client, "EGL_EXT_platform_device") || !query_devices) {
      failures.push_back("device: EGL_EXT_platform_device / eglQueryDevicesEXT not offered");
    } else if (!query_devices(0, nullptr, &count)) {
      failures.push_back("device: eglQueryDevicesEXT failed: " + egl_error_text(eglGetError()));
    } else {
      std::vector<EGLDeviceEXT> devices(std::size_t(std::max<EGLint>(count, 0)));
      if (count > 0 && !query_devices(count, devices.data(), &count)) count = 0;
      devices.resize(std::size_t(std::max<EGLint>(count, 0)));
      if (devices.empty()) failures.push_back("device: eglQueryDevicesEXT lists no device");
      for (std::size_t i = 0; i < devices.size(); ++i) {
        const char* ext = query_string ? query_string(devices[i], EGL_EXTENSIONS) : nullptr;
        const bool is_software = has_extension(ext, "EGL_MESA_device_software");
        Candidate c{EGL_PLATFORM_DEVICE_EXT, devices[i],
                    "device " + std::to_string(i) +
                        (is_software                                ? " (Mesa software)"
                         : has_extension(ext, "EGL_NV_device_cuda") ? " (NVIDIA)"
                                                                    : "")};
        (is_software ? software : hardware).push_back(c);
      }
    }
  }
  std::vector<Candidate> order;
  if (choice != "surfaceless") order = hardware;
  if (choice != "device") {
    if (has_extension(client, "EGL_MESA_platform_surfaceless"))
      order.push_back({EGL_PLATFORM_SURFACELESS_MESA, EGL_NO_DEVICE_EXT, "surfaceless"});
    else
      failures.push_back("surfaceless: EGL_MESA_platform_surfaceless is not offered");
  }
  if (choice != "surfaceless") order.insert(order.end(), software.begin(), software.end());
  return order;
}

}  // namespace

// One EGL display reference and one compatibility-profile OpenGL context on it.
//
// The display is initialised but never terminated: EGL hands out one EGLDisplay per platform
// and native display, so it is the very display the engine's EGL projector (and any other EGL
// user in the process) renders on, and eglTerminate would end their contexts too. Mesa releases
// it at process exit.
struct MujocoOffscreenRenderer::EglState {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  EGLSurface surface = EGL_NO_SURFACE;  // a 1x1 pbuffer where surfaceless contexts are not offered
  std::string description;
  PFNGLPIXELSTOREIPROC pixel_store = nullptr;

  EglState() {
    std::vector<std::string> failures;
    for (const Candidate& candidate : platform_candidates(failures)) {
      try {
        open(candidate);
        description = candidate.description;
        return;
      } catch (const Unavailable& e) {
        close();
        std::string_view why = e.what();
        if (why.starts_with("mujoco_render: egl: ")) why.remove_prefix(20);
        failures.push_back(candidate.description + ": " + std::string(why));
      }
    }
    std::string message = "mujoco_render: egl: no OpenGL context could be made";
    for (std::size_t i = 0; i < failures.size(); ++i) message += (i ? "; " : ": ") + failures[i];
    if (failures.empty()) message += ": no EGL platform to try";
    throw Unavailable(message);
  }
  ~EglState() { close(); }
  EglState(const EglState&) = delete;
  EglState& operator=(const EglState&) = delete;

  void open(const Candidate& candidate) {
    display = candidate.platform == EGL_PLATFORM_DEVICE_EXT
                  ? eglGetPlatformDisplay(candidate.platform, candidate.device, nullptr)
                  : eglGetPlatformDisplay(candidate.platform, EGL_DEFAULT_DISPLAY, nullptr);
    if (display == EGL_NO_DISPLAY) throw_egl("eglGetPlatformDisplay");
    EGLint major = 0, minor = 0;
    if (!eglInitialize(display, &major, &minor)) throw_egl("eglInitialize");

    // eglBindAPI is per thread: bind desktop OpenGL for eglCreateContext, then leave the
    // caller's API.
    struct RestoreApi {
      EGLenum api;
      ~RestoreApi() { eglBindAPI(api); }
    } restore{eglQueryAPI()};
    if (!eglBindAPI(EGL_OPENGL_API)) throw_egl("eglBindAPI(EGL_OPENGL_API)");

    const char* extensions = eglQueryString(display, EGL_EXTENSIONS);
    const bool surfaceless = has_extension(extensions, "EGL_KHR_surfaceless_context");
    const bool no_config = has_extension(extensions, "EGL_KHR_no_config_context") ||
                           has_extension(extensions, "EGL_MESA_configless_context");
    EGLConfig config = EGL_NO_CONFIG_KHR;
    if (!surfaceless || !no_config) {
      const EGLint attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE,
                                surfaceless ? 0 : EGL_PBUFFER_BIT, EGL_NONE};
      EGLint found = 0;
      if (!eglChooseConfig(display, attribs, &config, 1, &found)) throw_egl("eglChooseConfig");
      if (found < 1) throw Unavailable("mujoco_render: egl: eglChooseConfig found no config");
    }
    // No version or profile attributes: the default context is desktop OpenGL with the
    // compatibility profile, which MuJoCo's fixed-function drawing needs.
    const EGLint context_attribs[] = {EGL_NONE};
    context = eglCreateContext(display, config, EGL_NO_CONTEXT, context_attribs);
    if (context == EGL_NO_CONTEXT) throw_egl("eglCreateContext(OpenGL, compatibility profile)");
    if (!surfaceless) {
      const EGLint pbuffer_attribs[] = {EGL_WIDTH, 1, EGL_HEIGHT, 1, EGL_NONE};
      surface = eglCreatePbufferSurface(display, config, pbuffer_attribs);
      if (surface == EGL_NO_SURFACE) throw_egl("eglCreatePbufferSurface");
    }
    pixel_store = reinterpret_cast<PFNGLPIXELSTOREIPROC>(eglGetProcAddress("glPixelStorei"));
    if (!pixel_store)
      throw Unavailable("mujoco_render: egl: eglGetProcAddress(\"glPixelStorei\") returned null");
  }

  void close() {
    if (surface != EGL_NO_SURFACE) eglDestroySurface(display, surface);
    // A context still current on this thread is only marked for deletion; Current::~Current
    // has released it by the time the renderer goes.
    if (context != EGL_NO_CONTEXT) eglDestroyContext(display, context);
    surface = EGL_NO_SURFACE;
    context = EGL_NO_CONTEXT;
    display = EGL_NO_DISPLAY;
  }

  // Makes the context current on the calling thread for the scope's life, then puts back what
  // was current before (another context of the caller's, or none) and the bound client API.
  class Current {
   public:
    explicit Current(const EglState& state) : state_(state) {
      if (!eglBindAPI(EGL_OPENGL_API)) {
        const EGLint error = eglGetError();
        throw Unavailable("mujoco_render: egl: eglBindAPI(EGL_OPENGL_API) failed: " +
                          egl_error_text(error));
      }
      if (!eglMakeCurrent(state.display, state.surface, state.surface, state.context)) {
        const EGLint error = eglGetError();
        eglBindAPI(api_);
        throw Unavailable("mujoco_render: egl: eglMakeCurrent failed: " + egl_error_text(error));
      }
    }
    ~Current() {
      if (context_ != EGL_NO_CONTEXT) {
        eglBindAPI(api_);  // the previous context's API, so eglMakeCurrent finds it
        eglMakeCurrent(display_, draw_, read_, context_);
      } else {
        eglMakeCurrent(state_.display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        eglBindAPI(api_);
      }
    }
    Current(const Current&) = delete;
    Current& operator=(const Current&) = delete;

   private:
    const EglState& state_;
    EGLenum api_ = eglQueryAPI();
    EGLDisplay display_ = eglGetCurrentDisplay();
    EGLContext context_ = eglGetCurrentContext();
    EGLSurface draw_ = eglGetCurrentSurface(EGL_DRAW), read_ = eglGetCurrentSurface(EGL_READ);
  };
};

MujocoOffscreenRenderer::MujocoOffscreenRenderer(const mjModel* m, int width, int height)
    : model_(m), width_(width), height_(height) {
  check_size(m, width, height);
  egl_ = std::make_unique<EglState>();
  mjv_defaultOption(&option_);
  mjv_defaultScene(&scene_);
  mjr_defaultContext(&context_);
  try {
    const EglState::Current current(*egl_);
    throw_on_mujoco_errors();
    // Room for every geom of the model plus MuJoCo's decorations (contacts, frames, ...).
    mjv_makeScene(m, &scene_, m->ngeom + 1000);
    scene_made_ = true;
    mjr_makeContext(m, &context_, mjFONTSCALE_100);
    context_made_ = true;
    mjr_setBuffer(mjFB_OFFSCREEN, &context_);
    if (context_.currentBuffer != mjFB_OFFSCREEN)
      throw Unavailable("mujoco_render: MuJoCo could not select its offscreen framebuffer");
    mjr_getError();  // clears what GL recorded while MuJoCo probed the (absent) window buffer
  } catch (const Error& e) {
    // The destructor does not run for a constructor that throws.
    if (context_made_) {
      const EglState::Current current(*egl_);
      mjr_freeContext(&context_);
    }
    if (scene_made_) mjv_freeScene(&scene_);
    if (dynamic_cast<const Unavailable*>(&e) != nullptr) throw;
    // MuJoCo's own errors (its renderer cannot start on this context) mean no frames here.
    throw Unavailable(std::string("mujoco_render: ") + e.what());
  }
}

MujocoOffscreenRenderer::~MujocoOffscreenRenderer() {
  if (context_made_) {
    // MuJoCo's GL objects belong to this context: free them with it current.
    try {
      const EglState::Current current(*egl_);
      mjr_freeContext(&context_);
    } catch (const Unavailable&) {
      // Destroying the context below frees its GL objects all the same.
    }
  }
  if (scene_made_) mjv_freeScene(&scene_);
}

RgbImage MujocoOffscreenRenderer::render(const mjData* d, const MujocoCamera& camera) {
  if (!d) throw InvalidInput("MujocoOffscreenRenderer::render: the data is null");
  mjvCamera cam;
  mjv_defaultCamera(&cam);
  cam.type = mjCAMERA_FREE;
  for (int k = 0; k < 3; ++k) cam.lookat[k] = camera.lookat[k];
  cam.distance = camera.distance;
  cam.azimuth = camera.azimuth_deg;
  cam.elevation = camera.elevation_deg;

  RgbImage image(width_, height_);
  std::vector<unsigned char> bottom_up(image.rgb.size());
  const mjrRect viewport = {0, 0, width_, height_};
  {
    const EglState::Current current(*egl_);
    throw_on_mujoco_errors();
    // MuJoCo 2.2 takes a mutable mjData: it reads the state and uses d's stack for scratch
    // space, which it gives back before returning.
    mjv_updateScene(model_, const_cast<mjData*>(d), &option_, nullptr, &cam, mjCAT_ALL, &scene_);
    mjr_setBuffer(mjFB_OFFSCREEN, &context_);
    mjr_render(viewport, &scene_, &context_);
    // Rows of 3 * width bytes with no padding, whatever the width.
    egl_->pixel_store(GL_PACK_ALIGNMENT, 1);
    mjr_readPixels(bottom_up.data(), nullptr, viewport, &context_);
    if (const int error = mjr_getError()) {
      char hex[16];
      std::snprintf(hex, sizeof hex, "0x%04X", unsigned(error));
      throw Unavailable(std::string("mujoco_render: GL error ") + hex +
                        " while rendering with MuJoCo");
    }
  }
  // GL's rows go bottom to top; RgbImage's row 0 is the top.
  const std::size_t row_bytes = std::size_t(3) * width_;
  for (int row = 0; row < height_; ++row)
    std::memcpy(image.at(row, 0), bottom_up.data() + std::size_t(height_ - 1 - row) * row_bytes,
                row_bytes);
  return image;
}

#else  // !PARTGRASP_HAVE_EGL

struct MujocoOffscreenRenderer::EglState {};

MujocoOffscreenRenderer::MujocoOffscreenRenderer(const mjModel* m, int width, int height)
    : model_(m), width_(width), height_(height) {
  check_size(m, width, height);
  throw Unavailable("mujoco_render: built without EGL");
}

MujocoOffscreenRenderer::~MujocoOffscreenRenderer() = default;

RgbImage MujocoOffscreenRenderer::render(const mjData*, const MujocoCamera&) {
  throw Unavailable("mujoco_render: built without EGL");
}

#endif  // PARTGRASP_HAVE_EGL

}  // namespace partgrasp
