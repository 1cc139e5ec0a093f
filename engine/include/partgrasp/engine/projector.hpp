// Projection of a surfel cloud into a batch of views (architecture.md §4, spec §1.5).
//
// Four backends make the same images: "cpu" (tiled splatting, oneTBB), "embree" (one ray per
// pixel against oriented discs), "egl" (OpenGL core profile without a window) and "cuda" (the
// CPU's splatting on an NVIDIA GPU, splat_passes.hpp). They agree to mask IoU >= 0.97 and index
// agreement >= 95 % (tests/engine/projector_agreement_test.cpp).
//
// Thread contract: project() is const and may be called from several threads at once.
#pragma once

#include <limits>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "partgrasp/engine/camera.hpp"
#include "partgrasp/engine/image_batch.hpp"
#include "partgrasp/engine/surfel_cloud.hpp"

namespace partgrasp {

struct ProjectOptions {
  // Cull surfels facing away from the camera (for partial clouds; spec §1.5 step 1).
  bool back_face_culling = false;
  // Multiplies every radius (1 = the cloud's radii).
  float radius_scale = 1.f;
  // Reference clipping (quirk Q4): cull surfels with camera depth < near or > far, metres.
  // 0 / +inf (the defaults) clip nothing.
  float near_clip = 0.f;
  float far_clip = std::numeric_limits<float>::infinity();
};

class Projector {
 public:
  virtual ~Projector() = default;
  virtual std::string_view name() const = 0;
  // Projects `cloud` into every camera. All cameras must share one image size. The cloud must
  // pass validate(); throws InvalidInput otherwise (checked once per call, not per surfel).
  virtual ImageBatch project(const SurfelCloud& cloud, std::span<const Camera> cameras,
                             const ProjectOptions& options = {}) const = 0;
  // The same into caller-owned storage, so a loop over clouds does not allocate (and
  // page-fault) a fresh batch each time. Backends that can reuse `out`'s buffers override it.
  virtual void project_into(const SurfelCloud& cloud, std::span<const Camera> cameras,
                            const ProjectOptions& options, ImageBatch& out) const {
    out = project(cloud, cameras, options);
  }
};

// "cpu", "embree", "egl" or "cuda". Throws InvalidInput for an unknown name and Unavailable (with the
// reason) when the backend cannot run on this machine.
std::unique_ptr<Projector> make_projector(std::string_view name);

// The names make_projector accepts, whether or not each can run here.
std::vector<std::string> projector_names();

// Shared by all backends: the per-surfel test of spec §1.5 step 1 in camera coordinates
// (clean, normalised form). Returns true if the surfel is culled.
bool surfel_culled(const Eigen::Vector3f& p_C, const Eigen::Vector3f& n_C,
                   const ProjectOptions& options);

// Throws InvalidInput unless all cameras share one positive image size and have finite poses
// and intrinsics with fx, fy > 0; returns the size.
std::pair<int, int> common_image_size(std::span<const Camera> cameras);

}  // namespace partgrasp
