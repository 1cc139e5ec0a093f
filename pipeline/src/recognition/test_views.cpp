#include "partgrasp/pipeline/recognition/test_views.hpp"

#include <chrono>

#include <tbb/parallel_for.h>

#include "partgrasp/engine/projector.hpp"
#include "partgrasp/engine/view_set.hpp"

namespace partgrasp {

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

std::vector<Camera> make_param_views(const SurfelCloud& cloud, const BishPaParams& params) {
  const Intrinsics K = Intrinsics::square(params.image_size);
  return make_views(params.views, K, frame_cloud(cloud, K, params.centre));
}

TestViews make_test_views(const SurfelCloud& cloud, const BishPaParams& params,
                          std::string_view backend, bool dataset_slabs) {
  TestViews out;
  auto t0 = std::chrono::steady_clock::now();
  out.cameras = make_param_views(cloud, params);
  const auto projector = make_projector(backend);
  projector->project_into(cloud, out.cameras, ProjectOptions{}, out.images);
  out.project_s = seconds_since(t0);

  t0 = std::chrono::steady_clock::now();
  const int target = dataset_slabs ? params.dataset_slabs : params.test_slabs;
  out.slabs.resize(out.cameras.size());
  const SlabOptions slab_options = params.slab_options();
  tbb::parallel_for(0, int(out.cameras.size()), [&](int v) {
    out.slabs[v] =
        make_slab_image(out.images.mask_view(v), target, params.drop_border, slab_options);
  });
  out.slabs_s = seconds_since(t0);
  return out;
}

}  // namespace partgrasp
