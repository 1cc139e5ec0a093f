// The "cuda" projector (docs/gpu.md): its algorithm run on the host (project_by_passes, the
// same per-surfel and per-pixel code the GPU threads run) against the CPU splatter everywhere,
// and, on a machine with an NVIDIA GPU, the device's images against the host's bit for bit.
// Without a GPU the device tests skip, saying why; scripts/gpu-check.sh runs them on one.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "partgrasp/engine/camera.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/projector.hpp"
#include "partgrasp/engine/splat_passes.hpp"
#include "partgrasp/engine/view_set.hpp"
#include "partgrasp/kernels/cuda_search.hpp"
#include "partgrasp/kernels/mask_view.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

using test::sphere_cloud;

// Focal lengths that are not powers of two, a principal point off the pixel grid and a
// non-square image: 1 / f and its products then round, so a changed operation shows.
Intrinsics odd_intrinsics() {
  Intrinsics K;
  K.width = 288;
  K.height = 240;
  K.fx = 281.3f;
  K.fy = 287.9f;
  K.cx = 143.7f;
  K.cy = 118.2f;
  return K;
}

std::vector<Camera> grid_views(const SurfelCloud& cloud, const Intrinsics& K) {
  return make_views("grid", K, frame_cloud(cloud, K, CentreMode::paper));
}

// The scenes both comparisons use: shapes, overlaps, labels, culling, clips and radius scale.
struct Scene {
  std::string name;
  SurfelCloud cloud;
  ProjectOptions options;
};

std::vector<Scene> scenes() {
  std::vector<Scene> out;
  out.push_back({"sphere 4000", sphere_cloud(4000, 0.1f, 0.007f), {}});
  // Uniform in a cube with random orientations: many overlaps at random angles.
  out.push_back({"random 5000", test::random_cloud(5000, 7, 0.04f, 0.12f), {}});
  out.push_back({"random 4000, 3 labels", test::random_cloud(4000, 5, 0.04f, 0.12f, 3), {}});
  ProjectOptions culled;
  culled.back_face_culling = true;
  out.push_back(
      {"random 5000, back-face culling", test::random_cloud(5000, 11, 0.04f, 0.12f), culled});
  const SurfelCloud sphere = sphere_cloud(3000, 0.1f, 0.006f);
  const auto framing = frame_cloud(sphere, odd_intrinsics(), CentreMode::paper);
  ProjectOptions clipped;
  clipped.near_clip = framing.distance - 0.05f;
  clipped.far_clip = framing.distance + 0.02f;
  clipped.radius_scale = 1.5f;
  out.push_back({"sphere, near/far clip, r x 1.5", sphere, clipped});
  return out;
}

std::uint32_t bits(float x) {
  std::uint32_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

// ---- the passes on the host against the CPU splatter ----------------------------------------

// The passes and the CPU splatter test the same pixels with the same float operations, so they
// cover the same pixels and, where they show the same surfel, give the same depth to the bit.
// They may show different surfels only where three or more lie within the tie tolerance of each
// other (splat_passes.hpp); such a surfel then lies within twice the tolerance of the CPU's.
TEST(SplatPasses, MatchTheCpuSplatter) {
  const auto cpu = make_projector("cpu");
  for (const Scene& scene : scenes()) {
    SCOPED_TRACE(scene.name);
    const auto cams = grid_views(scene.cloud, odd_intrinsics());
    const ImageBatch a = cpu->project(scene.cloud, cams, scene.options);
    const ImageBatch b = project_by_passes(scene.cloud, cams, scene.options);
    ASSERT_EQ(a.index.size(), b.index.size());
    ASSERT_EQ(a.label.size(), b.label.size());
    std::size_t foreground = 0, mask_differs = 0, index_differs = 0, depth_differs = 0,
                label_differs = 0, outside_chain = 0;
    for (std::size_t i = 0; i < a.index.size(); ++i) {
      foreground += a.mask[i];
      mask_differs += a.mask[i] != b.mask[i];
      if (a.index[i] != b.index[i]) {
        ++index_differs;
        outside_chain += !(std::fabs(a.depth[i] - b.depth[i]) <= 2.5e-5f * a.depth[i]);
        continue;
      }
      depth_differs += bits(a.depth[i]) != bits(b.depth[i]);
      if (!a.label.empty()) label_differs += a.label[i] != b.label[i];
    }
    EXPECT_GT(foreground, 20000u) << "the scene should be visible";
    EXPECT_EQ(mask_differs, 0u);
    EXPECT_EQ(depth_differs, 0u) << "pixels showing the same surfel with another depth";
    EXPECT_EQ(label_differs, 0u);
    EXPECT_EQ(outside_chain, 0u) << "a different surfel outside the tie tolerance";
    EXPECT_LE(double(index_differs), 1e-3 * double(foreground));
    std::cout << "[ passes/cpu ] " << scene.name << ": " << foreground << " foreground pixels, "
              << index_differs << " show another surfel (tie chains)\n";
  }
}

// The tie rule itself: of two coplanar discs covering the same pixels, the lower index shows,
// whichever comes first in the cloud.
TEST(SplatPasses, CoplanarDiscsShowTheLowerIndexInEitherOrder) {
  const Camera cam = look_at(Intrinsics::square(64), {0, 0, 1}, {0, 0, 0}, {0, 1, 0});
  for (int order = 0; order < 2; ++order) {
    SurfelCloud c;
    // Discs of 9.6 px radius at 1 m (f = 64 px), centres 3.2 px apart: they overlap mostly.
    const Eigen::Vector3f a(-0.025f, 0.f, 0.f), b(0.025f, 0.f, 0.f);
    c.push_back(order == 0 ? a : b, {0, 0, 1}, 0.15f);
    c.push_back(order == 0 ? b : a, {0, 0, 1}, 0.15f);
    const ImageBatch out = project_by_passes(c, std::span(&cam, 1));
    std::size_t shown[2] = {0, 0};
    for (std::int32_t j : out.index)
      if (j >= 0) ++shown[j];
    EXPECT_GT(shown[0], 100u) << "order " << order;
    // Surfel 1 shows only where surfel 0 does not reach.
    const ImageBatch alone = project_by_passes(
        [&] {
          SurfelCloud first;
          first.push_back(c.position(0), c.normal(0), c.radii[0]);
          return first;
        }(),
        std::span(&cam, 1));
    for (std::size_t p = 0; p < out.index.size(); ++p) {
      if (alone.index[p] == 0) {
        ASSERT_EQ(out.index[p], 0) << "order " << order << ", pixel " << p;
      }
    }
    EXPECT_GT(shown[1], 0u) << "order " << order;
  }
}

TEST(SplatPasses, RejectBadInputLikeEveryBackend) {
  SurfelCloud c = sphere_cloud(100, 0.1f, 0.01f);
  const auto cams = grid_views(c, Intrinsics::square(32));
  c.radii[7] = std::nanf("");
  EXPECT_THROW(project_by_passes(c, cams), InvalidInput);
  std::vector<Camera> mixed = grid_views(sphere_cloud(100, 0.1f, 0.01f), Intrinsics::square(32));
  mixed[3].K.width = 31;
  EXPECT_THROW(project_by_passes(sphere_cloud(100, 0.1f, 0.01f), mixed), InvalidInput);
}

// ---- the device ---------------------------------------------------------------------------

#define SKIP_WITHOUT_GPU()                                          \
  do {                                                              \
    const CudaDeviceInfo info = cuda_device_info();                 \
    if (!info.available) GTEST_SKIP() << "no GPU: " << info.reason; \
  } while (0)

TEST(CudaProjector, IsUnavailableWithAReasonWithoutAGpu) {
  const CudaDeviceInfo info = cuda_device_info();
  if (info.available) GTEST_SKIP() << "a GPU is usable here: " << info.name;
  try {
    make_projector("cuda");
    FAIL() << "make_projector(\"cuda\") returned a projector without a GPU";
  } catch (const Unavailable& e) {
    EXPECT_NE(std::string(e.what()).find(info.reason), std::string::npos) << e.what();
  }
}

void expect_identical(const ImageBatch& device, const ImageBatch& host, const std::string& what) {
  ASSERT_EQ(device.views, host.views) << what;
  ASSERT_EQ(device.index.size(), host.index.size()) << what;
  ASSERT_EQ(device.label.size(), host.label.size()) << what;
  std::size_t differ = 0, first = host.index.size();
  for (std::size_t i = 0; i < host.index.size(); ++i) {
    const bool same = device.index[i] == host.index[i] && device.mask[i] == host.mask[i] &&
                      bits(device.depth[i]) == bits(host.depth[i]) &&
                      (host.label.empty() || device.label[i] == host.label[i]);
    if (!same && differ++ == 0) first = i;
  }
  EXPECT_EQ(differ, 0u) << what << ": pixels that differ from the host passes; the first is "
                        << first;
}

TEST(CudaProjector, EqualsItsPassesOnTheHostBitForBit) {
  SKIP_WITHOUT_GPU();
  const auto cuda = make_projector("cuda");
  EXPECT_EQ(cuda->name(), "cuda");
  for (const Scene& scene : scenes()) {
    const auto cams = grid_views(scene.cloud, odd_intrinsics());
    expect_identical(cuda->project(scene.cloud, cams, scene.options),
                     project_by_passes(scene.cloud, cams, scene.options), scene.name);
  }
  // The benchmark's shape: 40 views at 256² of 50 000 surfels, into a reused batch.
  const SurfelCloud big = sphere_cloud(50000, 0.5f, 3.f * 0.5f / std::sqrt(50000.f));
  const auto cams = grid_views(big, Intrinsics::square(256));
  ImageBatch reused;
  cuda->project_into(big, cams, {}, reused);
  cuda->project_into(big, cams, {}, reused);
  expect_identical(reused, project_by_passes(big, cams), "sphere 50000, reused batch");
}

TEST(CudaProjector, SplitsLargeBatchesIntoChunksOfViews) {
  SKIP_WITHOUT_GPU();
  // 40 views at 1024² need 960 MB of device planes: two chunks of the 512 MB bound.
  const SurfelCloud cloud = sphere_cloud(20000, 0.1f, 0.004f);
  const auto cams = grid_views(cloud, Intrinsics::square(1024));
  expect_identical(make_projector("cuda")->project(cloud, cams), project_by_passes(cloud, cams),
                   "sphere 20000 at 1024^2");
}

TEST(CudaProjector, MatchesTheCpuSplatterLikeEveryBackend) {
  SKIP_WITHOUT_GPU();
  const auto cuda = make_projector("cuda");
  const auto cpu = make_projector("cpu");
  for (const Scene& scene : scenes()) {
    const auto cams = grid_views(scene.cloud, odd_intrinsics());
    const ImageBatch a = cpu->project(scene.cloud, cams, scene.options);
    const ImageBatch b = cuda->project(scene.cloud, cams, scene.options);
    for (int v = 0; v < a.views; ++v) {
      EXPECT_GE(mask_iou(a.mask_view(v), b.mask_view(v)), 0.97) << scene.name << ", view " << v;
      EXPECT_GE(index_agreement(a.mask_view(v), a.index_view(v), b.mask_view(v), b.index_view(v)),
                0.95)
          << scene.name << ", view " << v;
    }
  }
}

}  // namespace
}  // namespace partgrasp
