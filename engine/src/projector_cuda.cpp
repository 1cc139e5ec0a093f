// "cuda" backend: the CUDA splatter (cuda_splatter.cu, docs/gpu.md) behind the Projector
// interface. Where the build has no CUDA or the machine no usable GPU, make_projector("cuda")
// throws Unavailable with cuda_device_info()'s reason.
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/kernels/cuda_search.hpp"
#include "projector_backends.hpp"
#include "splat_disc.hpp"

#if defined(PARTGRASP_HAVE_CUDA)
#include "cuda_splatter.hpp"
#endif

namespace partgrasp::detail {
namespace {

#if defined(PARTGRASP_HAVE_CUDA)

class CudaProjector final : public Projector {
 public:
  std::string_view name() const override { return "cuda"; }

  ImageBatch project(const SurfelCloud& cloud, std::span<const Camera> cameras,
                     const ProjectOptions& options) const override {
    ImageBatch out;
    project_into(cloud, cameras, options, out);
    return out;
  }

  void project_into(const SurfelCloud& cloud, std::span<const Camera> cameras,
                    const ProjectOptions& options, ImageBatch& out) const override {
    if (cloud.size() > std::size_t(std::numeric_limits<std::int32_t>::max()))
      throw InvalidInput("cuda: the cloud has " + std::to_string(cloud.size()) +
                         " surfels, expected at most 2^31 - 1");
    // The resolve writes every pixel of the uncleared planes.
    if (!size_batch(cloud, cameras, "cuda", splat::kMaxImageSide, out)) return;
    const std::vector<splat::View> views = splat::make_views(cameras, options);
    const SplatCloud in{cloud.size(), cloud.positions.data(), cloud.normals.data(),
                        cloud.radii.data(), cloud.has_labels() ? cloud.labels.data() : nullptr};
    const SplatTarget target{out.views,
                             out.width,
                             out.height,
                             out.index.data(),
                             out.depth.data(),
                             out.mask.data(),
                             out.label.empty() ? nullptr : out.label.data()};
    std::lock_guard lock(mutex_);
    try {
      splatter_.project(in, views, target);
    } catch (const CudaUnavailable& e) {
      throw Unavailable(e.what());
    }
  }

 private:
  mutable std::mutex mutex_;
  mutable CudaSplatter splatter_;  // its device buffers, reused by the calls mutex_ orders
};

#endif

}  // namespace

std::unique_ptr<Projector> make_cuda_projector() {
  const CudaDeviceInfo info = cuda_device_info();
  if (!info.available) throw Unavailable("cuda: " + info.reason);
#if defined(PARTGRASP_HAVE_CUDA)
  try {
    return std::make_unique<CudaProjector>();
  } catch (const CudaUnavailable& e) {
    throw Unavailable(e.what());
  }
#else
  throw Unavailable("cuda: this build has no CUDA");
#endif
}

}  // namespace partgrasp::detail
