// The CUDA splatter's algorithm (backend "cuda", docs/gpu.md) run on the host: the same
// per-surfel and per-pixel code (engine/src/splat_disc.hpp) in the same two passes, so that what
// every GPU thread computes is tested where there is no GPU, and so that on a GPU machine the
// device's images can be required to equal these bit for bit.
//
// Step 4 of spec §1.5 in two passes, whatever the drawing order: pass 0 finds each pixel's
// nearest q_z; pass 1 shows, among the surfels within the tie tolerance of it, the lowest index.
// The CPU splatter (projector_cpu.cpp) applies the same tolerance to the surfel shown so far,
// in its own drawing order; the two differ only where three or more surfels chain within the
// tolerance, and q_z is the same float wherever they show the same surfel.
#pragma once

#include <span>

#include "partgrasp/engine/camera.hpp"
#include "partgrasp/engine/image_batch.hpp"
#include "partgrasp/engine/projector.hpp"
#include "partgrasp/engine/surfel_cloud.hpp"

namespace partgrasp {

// Projects like make_projector("cuda")->project(), on the host, in parallel over views. Throws
// InvalidInput as every backend does (validate(), common_image_size()).
ImageBatch project_by_passes(const SurfelCloud& cloud, std::span<const Camera> cameras,
                             const ProjectOptions& options = {});

}  // namespace partgrasp
