// Offscreen RGB images of a MuJoCo simulation, headless: a windowless EGL OpenGL context (no
// window, no X server) with MuJoCo's own renderer (mjvScene + mjrContext) drawing into its
// offscreen framebuffer. Private to the pipeline; the EGL headers stay in the .cpp.
#pragma once

#include <memory>

#include <mujoco/mujoco.h>
#include <Eigen/Core>

#include "partgrasp/engine/image_io.hpp"

namespace partgrasp {

// A free camera looking at a point (MuJoCo's mjCAMERA_FREE).
struct MujocoCamera {
  Eigen::Vector3d lookat{0, 0, 0};  // W, m
  double distance = 1.0;            // m, from lookat
  double azimuth_deg = 90;          // MuJoCo's convention: about W's z axis, from +x
  double elevation_deg = -30;       // negative looks down
};

// One EGL context and MuJoCo's scene and GL resources for one model. Not thread-safe: one
// thread at a time may call render() (a GL context is current on one thread at a time). The
// model must outlive the renderer.
class MujocoOffscreenRenderer {
 public:
  // Opens a windowless EGL OpenGL (compatibility profile: MuJoCo 2.2 draws with the fixed-function
  // pipeline) context, on the EGL device platform when a hardware device is listed and on Mesa's
  // surfaceless platform otherwise; PARTGRASP_EGL_PLATFORM = device | surfaceless | auto
  // overrides the choice as for the engine's EGL projector (engine/egl_info.hpp). Then makes
  // MuJoCo's mjvScene and mjrContext for `m` with an offscreen buffer of width x height.
  // Throws InvalidInput when width or height is not positive or exceeds the model's
  // visual/global offwidth / offheight (MuJoCo's offscreen framebuffer has that size), or when
  // PARTGRASP_EGL_PLATFORM holds something else; Unavailable naming the failing EGL call and its
  // error code for each platform tried when no context can be made, or MuJoCo's message when its
  // renderer cannot start on the context (mujoco_errors.hpp turns MuJoCo's errors into Error;
  // the constructor reports them as Unavailable).
  MujocoOffscreenRenderer(const mjModel* m, int width, int height);
  // Frees MuJoCo's scene and GL resources and the EGL context.
  ~MujocoOffscreenRenderer();
  MujocoOffscreenRenderer(const MujocoOffscreenRenderer&) = delete;
  MujocoOffscreenRenderer& operator=(const MujocoOffscreenRenderer&) = delete;

  int width() const { return width_; }
  int height() const { return height_; }

  // Renders the state `d` of the model (mjv_updateScene + mjr_render + mjr_readPixels) as seen
  // from `camera`: row 0 is the top of the picture. Makes this renderer's context current for
  // the call and restores whatever context was current before. `d` must belong to the model
  // given to the constructor; run mj_forward (or mj_step) first so its poses are current.
  // Throws Unavailable when EGL or GL fails, Error("MuJoCo: ...") when MuJoCo reports one.
  RgbImage render(const mjData* d, const MujocoCamera& camera);

 private:
  struct EglState;  // the EGL context (engine/egl_context.hpp) and glPixelStorei

  const mjModel* model_;
  int width_, height_;
  std::unique_ptr<EglState> egl_;
  mjvScene scene_;
  mjvOption option_;
  mjrContext context_;
  bool scene_made_ = false, context_made_ = false;
};

}  // namespace partgrasp
