// The projection backends against each other, and the cuda backend's passes run on the host
// against all of them (architecture.md §4): on built-in shapes and, when ../shared/data/psb is
// present, on PSB models, every pair must agree per view to mask IoU >= 0.97 and index
// agreement >= 95 % on pixels that are foreground in both.
#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "partgrasp/engine/builtin_shapes.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/load_input.hpp"
#include "partgrasp/engine/mesh_to_surfels.hpp"
#include "partgrasp/engine/projector.hpp"
#include "partgrasp/engine/psb.hpp"
#include "partgrasp/engine/splat_passes.hpp"
#include "partgrasp/engine/view_set.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

constexpr double kMinIoU = 0.97;
constexpr double kMinIndexAgreement = 0.95;

// Every backend that runs here. EGL must work on the CI machines (Mesa); a machine without it
// may set PARTGRASP_ALLOW_NO_EGL=1 to compare the others only. "cuda" needs an NVIDIA GPU, which
// CI machines lack: it takes part where one is (scripts/gpu-check.sh runs this test there).
std::vector<std::unique_ptr<Projector>> all_backends() {
  std::vector<std::unique_ptr<Projector>> out;
  for (const auto& name : projector_names()) {
    try {
      out.push_back(make_projector(name));
    } catch (const Unavailable& e) {
      const char* allow = std::getenv("PARTGRASP_ALLOW_NO_EGL");
      if (name == "egl" && allow && std::string(allow) == "1") continue;
      if (name == "cuda") {
        std::cout << "[ agreement ] cuda left out: " << e.what() << "\n";
        continue;
      }
      ADD_FAILURE() << name << " backend unavailable: " << e.what();
    }
  }
  return out;
}

struct Agreement {
  double min_iou = 1, min_index = 1;
  int worst_iou_view = -1, worst_index_view = -1;
};

Agreement compare(const ImageBatch& a, const ImageBatch& b) {
  Agreement g;
  for (int v = 0; v < a.views; ++v) {
    const double iou = mask_iou(a.mask_view(v), b.mask_view(v));
    const double idx =
        index_agreement(a.mask_view(v), a.index_view(v), b.mask_view(v), b.index_view(v));
    if (iou < g.min_iou) g.min_iou = iou, g.worst_iou_view = v;
    if (idx < g.min_index) g.min_index = idx, g.worst_index_view = v;
  }
  return g;
}

void expect_backends_agree(const SurfelCloud& cloud, const std::string& what,
                           const ProjectOptions& options = {}) {
  const auto backends = all_backends();
  ASSERT_GE(backends.size(), 2u);
  const Intrinsics K = Intrinsics::square(256);
  const auto views = make_views("grid", K, frame_cloud(cloud, K, CentreMode::paper));
  std::vector<ImageBatch> images;
  std::vector<std::string> names;
  for (const auto& b : backends) {
    images.push_back(b->project(cloud, views, options));
    names.emplace_back(b->name());
  }
  // The cuda backend's algorithm on the host, so that it is compared here without a GPU too.
  images.push_back(project_by_passes(cloud, views, options));
  names.emplace_back("cuda passes on the host");
  for (std::size_t i = 0; i < images.size(); ++i) {
    for (std::size_t k = i + 1; k < images.size(); ++k) {
      const Agreement g = compare(images[i], images[k]);
      const std::string pair = what + ": " + names[i] + " vs " + names[k];
      EXPECT_GE(g.min_iou, kMinIoU) << pair << ", view " << g.worst_iou_view;
      EXPECT_GE(g.min_index, kMinIndexAgreement) << pair << ", view " << g.worst_index_view;
      ::testing::Test::RecordProperty(pair + " min IoU", std::to_string(g.min_iou));
      ::testing::Test::RecordProperty(pair + " min index agreement", std::to_string(g.min_index));
      std::printf("%-40s min IoU %.4f (view %d), min index agreement %.4f (view %d)\n",
                  pair.c_str(), g.min_iou, g.worst_iou_view, g.min_index, g.worst_index_view);
    }
  }
  // Sanity: the images are not empty (agreement of two blank images proves nothing).
  EXPECT_GT(count_foreground(images[0].mask_view(0)), 200) << what;
}

TEST(ProjectorAgreement, BuiltinShapesAsVertexSurfels) {
  for (const auto& name : builtin_shape_names()) {
    const LoadedInput in = load_surfels("builtin:" + name);
    expect_backends_agree(in.cloud, "builtin:" + name);
  }
}

TEST(ProjectorAgreement, BuiltinMugAsAreaSamplesWithBackFaceCulling) {
  LoadOptions o;
  o.surfels = "area";
  o.samples = 30000;
  const LoadedInput in = load_surfels("builtin:mug", o);
  ProjectOptions cull;
  cull.back_face_culling = true;
  expect_backends_agree(in.cloud, "builtin:mug area", cull);
}

TEST(ProjectorAgreement, PsbModelsAsVertexSurfels) {
  PARTGRASP_REQUIRE_PSB(dir);
  const PsbIndex index = read_psb_index(dir);
  // One model from each of several categories, as the paper projects them: one surfel per
  // vertex with r = 1 cm (paper.md §IV).
  for (const auto& [category, id] : std::vector<std::pair<std::string, int>>{
           {"Cup", 21}, {"Chair", 101}, {"Airplane", 61}, {"FourLeg", 381}, {"Hand", 181}}) {
    const TriMesh mesh = load_psb_model(index, dir, category, id);
    expect_backends_agree(vertex_surfels(mesh, 0.01f), category + "/" + std::to_string(id));
  }
}

}  // namespace
}  // namespace partgrasp
