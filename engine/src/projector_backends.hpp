// Internal: the factories behind make_projector (projector.cpp). Each throws Unavailable with
// the reason when its backend cannot run here.
#pragma once

#include <memory>

#include "partgrasp/engine/projector.hpp"

namespace partgrasp::detail {

// Depth tie tolerance (relative), shared by every backend. Discs of one surface meet a ray at
// depths that differ only by float rounding, and each backend rounds differently; so a pixel
// shows the lowest-index surfel among those whose hit depth is within this fraction of the
// nearest hit depth (10 um at 1 m): coplanar overlapping surfels look the same on every backend.
inline constexpr float kDepthTieTolerance = 1e-5f;

// What a backend that fills every pixel itself does first: validate(cloud), one image size for
// all cameras of at most `max_side` pixels a side (InvalidInput naming `backend` otherwise).
// Returns false, with `out` reset to empty planes, when there is nothing to draw (no camera or
// an empty cloud); else `out` is sized for the batch, its planes not cleared.
bool size_batch(const SurfelCloud& cloud, std::span<const Camera> cameras, std::string_view backend,
                int max_side, ImageBatch& out);

std::unique_ptr<Projector> make_cpu_projector();
std::unique_ptr<Projector> make_embree_projector();
std::unique_ptr<Projector> make_egl_projector();
std::unique_ptr<Projector> make_cuda_projector();

}  // namespace partgrasp::detail
