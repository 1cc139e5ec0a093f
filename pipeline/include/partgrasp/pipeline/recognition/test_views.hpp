// A test cloud's views for BiSH-PA: projected with the dataset's parameters and cut with K_T
// slabs (spec §1, §2.4). Made once per cloud; categorisation and segmentation both read it.
#pragma once

#include <span>
#include <string_view>
#include <vector>

#include "partgrasp/engine/camera.hpp"
#include "partgrasp/engine/image_batch.hpp"
#include "partgrasp/engine/surfel_cloud.hpp"
#include "partgrasp/kernels/slabs.hpp"
#include "partgrasp/pipeline/recognition/bish_pa_params.hpp"

namespace partgrasp {

class Projector;

struct TestViews {
  std::vector<Camera> cameras;
  ImageBatch images;             // G, J (and Z) per view
  std::vector<SlabImage> slabs;  // one per view, K_T slabs
  double project_s = 0, slabs_s = 0;
};

// Projects `cloud` into the parameters' view set with `backend` ("cpu", "embree", "egl", "cuda"),
// then cuts every view. With `dataset_slabs` the views are cut with K_S instead (a dataset cloud).
TestViews make_test_views(const SurfelCloud& cloud, const BishPaParams& params,
                          std::string_view backend = "cpu", bool dataset_slabs = false);
// The same with a projector the caller keeps: a loop over many clouds then makes one (an EGL
// context, a CUDA stream and its device buffers) instead of one per cloud.
TestViews make_test_views(const SurfelCloud& cloud, const BishPaParams& params,
                          const Projector& projector, bool dataset_slabs = false);

// The views of a partial cloud (a scanned cluster): only the view set's cameras `keep` (indices
// into make_param_views(), increasing; the viewpoint-aware filter's B ⊂ A), projected with
// back-face culling as the reference does for partial clouds. Throws InvalidInput for an index
// out of range.
TestViews make_partial_test_views(const SurfelCloud& cloud, const BishPaParams& params,
                                  std::span<const int> keep, std::string_view backend = "cpu");

// The cameras of the parameters' view set around `cloud` (spec §1.3-1.4).
std::vector<Camera> make_param_views(const SurfelCloud& cloud, const BishPaParams& params);

}  // namespace partgrasp
