#include "partgrasp/pipeline/recognition/test_views.hpp"

#include <chrono>

#include <tbb/parallel_for.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/normals.hpp"
#include "partgrasp/engine/projector.hpp"
#include "partgrasp/engine/stopwatch.hpp"
#include "partgrasp/engine/view_set.hpp"

namespace partgrasp {

std::vector<Camera> make_param_views(const SurfelCloud& cloud, const BishPaParams& params) {
  const Intrinsics K = Intrinsics::square(params.image_size);
  return make_views(params.views, K, frame_cloud(cloud, K, params.centre));
}

namespace {

// Projects into `out.cameras` with the parameters' rules and cuts every view.
void project_and_cut(const SurfelCloud& cloud, const BishPaParams& params,
                     const Projector& projector, int target_slabs, bool culling, TestViews& out) {
  auto t0 = std::chrono::steady_clock::now();
  ProjectOptions po;
  po.back_face_culling = culling;
  if (params.clip_compat) {  // Q4: the reference's vertex-shader clipping
    po.near_clip = 0.1f;
    po.far_clip = 5.f;
  }
  if (params.surfels_compat) {
    // Q3: the reference renders re-estimated normals and 5-NN-enlarged radii (spec §1.2).
    SurfelCloud surfels = cloud;
    estimate_normals(surfels, NormalEstimationOptions{});
    reference_radii(surfels, params.compat_base_radius);
    projector.project_into(surfels, out.cameras, po, out.images);
  } else {
    projector.project_into(cloud, out.cameras, po, out.images);
  }
  out.project_s = seconds_since(t0);

  t0 = std::chrono::steady_clock::now();
  out.slabs.resize(out.cameras.size());
  const SlabOptions slab_options = params.slab_options();
  tbb::parallel_for(0, int(out.cameras.size()), [&](int v) {
    out.slabs[v] =
        make_slab_image(out.images.mask_view(v), target_slabs, params.drop_border, slab_options);
  });
  out.slabs_s = seconds_since(t0);
}

}  // namespace

TestViews make_test_views(const SurfelCloud& cloud, const BishPaParams& params,
                          std::string_view backend, bool dataset_slabs) {
  return make_test_views(cloud, params, *make_projector(backend), dataset_slabs);
}

TestViews make_test_views(const SurfelCloud& cloud, const BishPaParams& params,
                          const Projector& projector, bool dataset_slabs) {
  TestViews out;
  out.cameras = make_param_views(cloud, params);
  project_and_cut(cloud, params, projector,
                  dataset_slabs ? params.dataset_slabs : params.test_slabs, false, out);
  return out;
}

TestViews make_partial_test_views(const SurfelCloud& cloud, const BishPaParams& params,
                                  std::span<const int> keep, std::string_view backend) {
  const std::vector<Camera> all = make_param_views(cloud, params);
  TestViews out;
  for (int k : keep) {
    if (k < 0 || k >= int(all.size()))
      throw InvalidInput("make_partial_test_views: view " + std::to_string(k) + " outside 0.." +
                         std::to_string(all.size() - 1));
    out.cameras.push_back(all[k]);
  }
  if (out.cameras.empty()) return out;
  project_and_cut(cloud, params, *make_projector(backend), params.test_slabs, true, out);
  return out;
}

}  // namespace partgrasp
