// MujocoOffscreenRenderer (mujoco_render.hpp): MuJoCo's renderer in a windowless EGL context.
//
// MuJoCo 2.2 draws with legacy fixed-function OpenGL, so the context is a default (compatibility
// profile) desktop OpenGL context, not the core context of the engine's projector. MuJoCo loads
// its GL entry points itself: mjr_makeContext looks for an OpenGL platform library already in the
// process (libEGL, which the engine links) and takes eglGetProcAddress from it, so the EGL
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
#include <GL/glcorearb.h>

#include "partgrasp/engine/egl_context.hpp"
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

// The EGL context (engine/egl_context.hpp) and the one GL entry point this file calls itself.
struct MujocoOffscreenRenderer::EglState {
  std::unique_ptr<EglContext> context =
      EglContext::open(EglContext::Api::compatibility, "mujoco_render: egl");
  PFNGLPIXELSTOREIPROC pixel_store =
      reinterpret_cast<PFNGLPIXELSTOREIPROC>(context->proc_address("glPixelStorei"));
};

MujocoOffscreenRenderer::MujocoOffscreenRenderer(const mjModel* m, int width, int height)
    : model_(m), width_(width), height_(height) {
  check_size(m, width, height);
  egl_ = std::make_unique<EglState>();
  if (!egl_->pixel_store)
    throw Unavailable("mujoco_render: egl: eglGetProcAddress(\"glPixelStorei\") returned null");
  mjv_defaultOption(&option_);
  mjv_defaultScene(&scene_);
  mjr_defaultContext(&context_);
  try {
    const EglContext::Current current = egl_->context->make_current();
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
      const EglContext::Current current = egl_->context->make_current();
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
      const EglContext::Current current = egl_->context->make_current();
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
    const EglContext::Current current = egl_->context->make_current();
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
