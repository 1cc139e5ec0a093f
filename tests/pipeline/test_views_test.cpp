#include "partgrasp/pipeline/recognition/test_views.hpp"

#include <vector>

#include <gtest/gtest.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/projector.hpp"
#include "partgrasp/pipeline/synth/synth_dataset.hpp"

namespace partgrasp {
namespace {

TEST(TestViews, PartialViewsAreTheChosenCamerasProjectedWithCulling) {
  const BishPaParams params = bish_pa_params("P1");
  // Half a cup: a partial cloud whose back faces show through where culling matters.
  const SurfelCloud full = synth_cloud("cup", 3, params).cloud;
  std::vector<std::uint8_t> keep_points(full.size());
  for (std::size_t i = 0; i < full.size(); ++i) keep_points[i] = full.position(i).y() > 0.f;
  const SurfelCloud half = select_surfels(full, keep_points);

  const std::vector<int> keep = {0, 7, 21, 39};
  const TestViews partial = make_partial_test_views(half, params, keep);
  const std::vector<Camera> all = make_param_views(half, params);
  ASSERT_EQ(partial.cameras.size(), keep.size());
  ASSERT_EQ(partial.slabs.size(), keep.size());
  ProjectOptions culled;
  culled.back_face_culling = true;
  for (std::size_t v = 0; v < keep.size(); ++v) {
    EXPECT_TRUE(partial.cameras[v].X_WC.isApprox(all[keep[v]].X_WC)) << "view " << v;
    const ImageBatch expected =
        make_projector("cpu")->project(half, std::span(&all[keep[v]], 1), culled);
    EXPECT_EQ(std::vector<std::int32_t>(partial.images.index_view(int(v)).begin(),
                                        partial.images.index_view(int(v)).end()),
              expected.index)
        << "view " << v;
  }
  // Culling matters for this half cup: without it some view shows inner surface.
  int differ = 0;
  for (std::size_t v = 0; v < keep.size(); ++v) {
    const ImageBatch plain =
        make_projector("cpu")->project(half, std::span(&all[keep[v]], 1), ProjectOptions{});
    differ += plain.index != std::vector<std::int32_t>(partial.images.index_view(int(v)).begin(),
                                                       partial.images.index_view(int(v)).end());
  }
  EXPECT_GT(differ, 0);
  EXPECT_TRUE(make_partial_test_views(half, params, {}).cameras.empty());
  const std::vector<int> bad = {40};
  EXPECT_THROW(make_partial_test_views(half, params, bad), InvalidInput);
}

}  // namespace
}  // namespace partgrasp
