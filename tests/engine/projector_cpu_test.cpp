// The CPU splatter against the definition of spec §1.5, analytic cases, thread counts, and a
// golden image.
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <utility>

#include <gtest/gtest.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/projector.hpp"
#include "partgrasp/engine/threads.hpp"
#include "partgrasp/engine/view_set.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

// Spec §1.5 written per pixel: every surfel is tested against every pixel centre.
ImageBatch brute_force_project(const SurfelCloud& cloud, std::span<const Camera> cams,
                               const ProjectOptions& opt) {
  const int w = cams[0].K.width, h = cams[0].K.height;
  ImageBatch out(int(cams.size()), w, h, cloud.has_labels());
  for (std::size_t v = 0; v < cams.size(); ++v) {
    const Camera& cam = cams[v];
    const Eigen::Isometry3f X_CW = cam.X_CW();
    for (int row = 0; row < h; ++row) {
      for (int col = 0; col < w; ++col) {
        float best = std::numeric_limits<float>::infinity();
        int best_j = -1;
        for (std::size_t j = 0; j < cloud.size(); ++j) {
          const Eigen::Vector3f p = X_CW.linear() * cloud.position(j) + X_CW.translation();
          const Eigen::Vector3f n = X_CW.linear() * cloud.normal(j);
          if (surfel_culled(p, n, opt)) continue;
          const auto hit =
              test::disc_hit_depth(cam, p, n, cloud.radii[j] * opt.radius_scale, row, col);
          if (!hit) continue;
          const float t = *hit;
          // Step 4: nearest depth; depths within a relative 1e-5 keep the lower index.
          if (t < best * (1.f - 1e-5f)) best = t, best_j = int(j);
        }
        if (best_j < 0) continue;
        const std::size_t px = v * out.pixels_per_view() + std::size_t(row) * w + col;
        out.mask[px] = 1;
        out.index[px] = best_j;
        out.depth[px] = best;
        if (cloud.has_labels()) out.label[px] = std::int16_t(cloud.labels[best_j]);
      }
    }
  }
  return out;
}

std::vector<Camera> grid_for(const SurfelCloud& cloud, int size) {
  const Intrinsics K = Intrinsics::square(size);
  return make_views("grid", K, frame_cloud(cloud, K, CentreMode::paper));
}

// Compares a projection with the brute-force one pixel by pixel: where the index images agree,
// mask, label and depth must agree too. Returns the pixels whose index differs and the
// definition's foreground pixels.
struct BruteForceComparison {
  std::size_t differ = 0, foreground = 0;
};
BruteForceComparison compare_with_brute_force(const ImageBatch& got, const ImageBatch& want) {
  BruteForceComparison c;
  for (std::size_t i = 0; i < got.index.size(); ++i) {
    c.foreground += want.mask[i];
    if (got.index[i] != want.index[i]) {
      ++c.differ;
      continue;
    }
    EXPECT_EQ(got.mask[i], want.mask[i]);
    EXPECT_EQ(got.label[i], want.label[i]);
    if (want.mask[i]) {
      EXPECT_NEAR(got.depth[i], want.depth[i], 1e-5f * want.depth[i]);
    }
  }
  return c;
}

TEST(CpuProjector, MatchesBruteForceDefinitionOnRandomClouds) {
  const auto cpu = make_projector("cpu");
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const SurfelCloud cloud = test::random_cloud(150, seed, 0.03f, 0.15f, 3);
    const auto cams = grid_for(cloud, 48);
    for (bool cull : {false, true}) {
      ProjectOptions opt;
      opt.back_face_culling = cull;
      const auto [differ, fg] = compare_with_brute_force(cpu->project(cloud, cams, opt),
                                                         brute_force_project(cloud, cams, opt));
      // Only float rounding exactly on a footprint edge may differ.
      EXPECT_GT(fg, 1000u);
      EXPECT_LE(differ, 2u) << "seed " << seed << " cull " << cull;
    }
  }
}

// Many clusters: a closed surface, most of whose back side is skipped a cluster at a time, and
// a dense cloud of random discs, where clusters are partly hidden through gaps. The images
// still follow the definition (cluster bounds cut to 0.7 of their size fail this).
TEST(CpuProjector, MatchesBruteForceDefinitionWhereClustersAreSkipped) {
  const auto cpu = make_projector("cpu");
  SurfelCloud sphere = test::sphere_cloud(2000, 0.5f, 0.035f);
  sphere.labels.resize(sphere.size());
  for (std::size_t j = 0; j < sphere.size(); ++j) sphere.labels[j] = int(j % 4);
  const SurfelCloud dense = test::random_cloud(1500, 5, 0.02f, 0.08f, 3);
  for (const SurfelCloud* cloud : {&std::as_const(sphere), &dense}) {
    auto cams = grid_for(*cloud, 64);
    cams.resize(3);  // the brute force is slow under sanitizers
    for (bool cull : {false, true}) {
      ProjectOptions opt;
      opt.back_face_culling = cull;
      const auto [differ, fg] = compare_with_brute_force(cpu->project(*cloud, cams, opt),
                                                         brute_force_project(*cloud, cams, opt));
      EXPECT_GT(fg, 3u * 600u);
      EXPECT_LE(differ, 3u) << "cull " << cull << ", " << cloud->size() << " surfels";
    }
  }
}

// The footprint's clip to the disc's image keeps only a rounding slack that grows with the pixel
// coordinate: on a large image too, no pixel the definition covers lies outside it.
TEST(CpuProjector, MatchesBruteForceDefinitionOnALargeImage) {
  const auto cpu = make_projector("cpu");
  const SurfelCloud cloud = test::random_cloud(60, 4, 0.03f, 0.15f, 3);
  auto cams = grid_for(cloud, 1200);
  cams.resize(1);
  const auto [differ, fg] =
      compare_with_brute_force(cpu->project(cloud, cams), brute_force_project(cloud, cams, {}));
  EXPECT_GT(fg, 50000u);
  EXPECT_LE(differ, 2u);
}

TEST(CpuProjector, FrontoParallelDiscCoversItsAnalyticArea) {
  // A disc of radius 0.1 m at 2 m facing the camera: radius 0.1 * 256 / 2 = 12.8 px.
  SurfelCloud cloud;
  cloud.push_back({0, 0, 0}, {0, 0, -1}, 0.1f);
  const Camera cam =
      look_at(Intrinsics::square(256), {0, 0, -2}, {0, 0, 0}, Eigen::Vector3f::UnitY());
  const ImageBatch img = make_projector("cpu")->project(cloud, std::span(&cam, 1));
  const double area = double(count_foreground(img.mask_view(0)));
  EXPECT_NEAR(area, M_PI * 12.8 * 12.8, 0.03 * M_PI * 12.8 * 12.8);
  // The centre pixel sees the disc at depth 2 (the ray through it is nearly the axis).
  EXPECT_EQ(img.index[128 * 256 + 128], 0);
  EXPECT_NEAR(img.depth[128 * 256 + 128], 2.f, 1e-5f);
  EXPECT_EQ(img.index[0], ImageBatch::kEmptyIndex);
  EXPECT_TRUE(std::isinf(img.depth[0]));
}

TEST(CpuProjector, NearerSurfelWinsAndEqualDepthGoesToLowerIndex) {
  SurfelCloud cloud;
  cloud.push_back({0, 0, 0.5f}, {0, 0, -1}, 0.1f);  // farther
  cloud.push_back({0, 0, 0}, {0, 0, -1}, 0.05f);    // nearer, smaller
  cloud.push_back({0, 0, 0}, {0, 0, -1}, 0.05f);    // same depth as 1: loses the tie
  const Camera cam =
      look_at(Intrinsics::square(64), {0, 0, -2}, {0, 0, 0}, Eigen::Vector3f::UnitY());
  const ImageBatch img = make_projector("cpu")->project(cloud, std::span(&cam, 1));
  EXPECT_EQ(img.index[32 * 64 + 32], 1);
  int seen0 = 0, seen2 = 0;
  for (int v : img.index) seen0 += v == 0, seen2 += v == 2;
  EXPECT_GT(seen0, 0);  // the farther, bigger disc shows around the nearer one
  EXPECT_EQ(seen2, 0);
}

TEST(CpuProjector, CullingRemovesBackFacesAndEdgeOnDiscs) {
  SurfelCloud cloud;
  cloud.push_back({0, 0, 0}, {0, 0, 1}, 0.1f);  // faces away from a camera at z = -2
  const Camera cam =
      look_at(Intrinsics::square(64), {0, 0, -2}, {0, 0, 0}, Eigen::Vector3f::UnitY());
  const auto cpu = make_projector("cpu");
  EXPECT_GT(count_foreground(cpu->project(cloud, std::span(&cam, 1)).mask_view(0)), 0);
  ProjectOptions cull;
  cull.back_face_culling = true;
  EXPECT_EQ(count_foreground(cpu->project(cloud, std::span(&cam, 1), cull).mask_view(0)), 0);
  SurfelCloud edge_on;
  edge_on.push_back({0, 0, 0}, {1, 0, 0}, 0.1f);
  EXPECT_EQ(count_foreground(cpu->project(edge_on, std::span(&cam, 1)).mask_view(0)), 0);
  ProjectOptions clip;
  clip.near_clip = 2.5f;  // the reference's absolute near clip (Q4)
  EXPECT_EQ(count_foreground(cpu->project(cloud, std::span(&cam, 1), clip).mask_view(0)), 0);
}

TEST(CpuProjector, ResultIsIdenticalOnAnyThreadCount) {
  const SurfelCloud cloud = test::sphere_cloud(5000, 0.5f, 0.02f);
  const auto cams = grid_for(cloud, 128);
  const auto cpu = make_projector("cpu");
  set_thread_count(1);
  const ImageBatch one = cpu->project(cloud, cams);
  const ImageBatch one_view = cpu->project(cloud, std::span(cams).first(1));
  set_thread_count(0);
  const ImageBatch all = cpu->project(cloud, cams);
  set_thread_count(8);  // more threads than cores: bands within the single view
  const ImageBatch many_view = cpu->project(cloud, std::span(cams).first(1));
  set_thread_count(0);
  EXPECT_EQ(one.index, all.index);
  EXPECT_EQ(one.depth, all.depth);
  EXPECT_EQ(one_view.index, many_view.index);
  EXPECT_EQ(one_view.depth, many_view.depth);
}

// The SSE2 (4 pixels) and AVX2 (8 pixels) kernels do the same float operations per pixel: the
// images are identical, bit for bit, at image edges and with culling too.
TEST(CpuProjector, Sse2AndAvx2KernelsGiveIdenticalImages) {
#if defined(__x86_64__) || defined(__i386__)
  if (!__builtin_cpu_supports("avx2")) GTEST_SKIP() << "this CPU has no AVX2";
  const auto cpu = make_projector("cpu");
  const SurfelCloud sphere = test::sphere_cloud(20000, 0.5f, 0.012f);
  const SurfelCloud random = test::random_cloud(3000, 9, 0.02f, 0.2f, 3);
  for (const SurfelCloud* cloud : {&sphere, &random}) {
    const auto cams = grid_for(*cloud, 203);  // odd width: partial lanes at the right edge
    for (bool cull : {false, true}) {
      ProjectOptions opt;
      opt.back_face_culling = cull;
      ImageBatch sse2, avx2;
      {
        test::ScopedEnv isa("PARTGRASP_CPU_ISA", "sse2");
        sse2 = cpu->project(*cloud, cams, opt);
      }
      {
        test::ScopedEnv isa("PARTGRASP_CPU_ISA", "avx2");
        avx2 = cpu->project(*cloud, cams, opt);
      }
      EXPECT_GT(count_foreground(sse2.mask_view(0)), 5000);
      EXPECT_EQ(sse2.index, avx2.index) << cloud->size() << " surfels, cull " << cull;
      EXPECT_EQ(sse2.depth, avx2.depth) << cloud->size() << " surfels, cull " << cull;
    }
  }
#else
  GTEST_SKIP() << "not an x86 CPU: one (scalar) kernel only";
#endif
}

TEST(CpuProjector, UnknownInstructionSetIsRefused) {
  test::ScopedEnv isa("PARTGRASP_CPU_ISA", "neon9");
  try {
    make_projector("cpu")->project(test::sphere_cloud(10, 1.f, 0.1f),
                                   grid_for(test::sphere_cloud(10, 1.f, 0.1f), 16));
#if defined(__x86_64__) || defined(__i386__)
    FAIL() << "accepted PARTGRASP_CPU_ISA=neon9";
#endif
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("PARTGRASP_CPU_ISA=neon9: expected sse2 or avx2"),
              std::string::npos)
        << e.what();
  }
}

TEST(CpuProjector, ReusedOutputBatchGivesTheSameImagesAsAFreshOne) {
  const auto cpu = make_projector("cpu");
  const SurfelCloud a = test::random_cloud(300, 11, 0.05f, 0.2f, 2);
  const SurfelCloud b = test::sphere_cloud(2000, 0.7f, 0.04f);  // no labels, other extent
  const auto cams = grid_for(a, 64);
  ImageBatch reused;
  cpu->project_into(a, cams, {}, reused);
  cpu->project_into(b, std::span(cams).first(3), {}, reused);  // fewer views: row bands
  const ImageBatch fresh = cpu->project(b, std::span(cams).first(3));
  EXPECT_EQ(reused.views, 3);
  EXPECT_TRUE(reused.label.empty());
  EXPECT_EQ(reused.mask, fresh.mask);
  EXPECT_EQ(reused.index, fresh.index);
  EXPECT_EQ(reused.depth, fresh.depth);
  cpu->project_into(SurfelCloud{}, cams, {}, reused);  // empty cloud: empty images
  EXPECT_EQ(count_foreground(reused.mask_view(0)), 0);
}

TEST(CpuProjector, RejectsInvalidCloudsAndMixedImageSizes) {
  const auto cpu = make_projector("cpu");
  SurfelCloud bad = test::sphere_cloud(10, 1.f, 0.1f);
  bad.radii[7] = -0.5f;
  auto cams = grid_for(test::sphere_cloud(10, 1.f, 0.1f), 32);
  try {
    cpu->project(bad, cams);
    FAIL() << "accepted a negative radius";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("surfel 7"), std::string::npos) << e.what();
  }
  cams[3].K = Intrinsics::square(64);
  EXPECT_THROW(cpu->project(test::sphere_cloud(10, 1.f, 0.1f), cams), InvalidInput);
  cams[3].K = cams[0].K;
  cams[5].X_WC.translation().x() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(cpu->project(test::sphere_cloud(10, 1.f, 0.1f), cams), InvalidInput);
  EXPECT_THROW(make_projector("vulkan"), InvalidInput);
}

// Footprint bounds pass through clamped floats: a wider image is refused with a message, not
// drawn wrongly.
TEST(CpuProjector, RefusesImagesWiderThanItsFootprintsReach) {
  const auto cpu = make_projector("cpu");
  auto cams = grid_for(test::sphere_cloud(10, 1.f, 0.1f), 32);
  cams.resize(1);
  cams[0].K.width = 70000, cams[0].K.height = 2;
  try {
    cpu->project(test::sphere_cloud(10, 1.f, 0.1f), cams);
    FAIL() << "accepted a 70000 px wide image";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("70000x2, the cpu backend takes at most 65536 pixels"),
              std::string::npos)
        << e.what();
  }
}

// A golden index image of a small fixed cloud: any change to the splatting rule shows here.
// Regenerate (after checking the change is intended) with PARTGRASP_UPDATE_GOLDEN=1.
TEST(CpuProjector, GoldenImageOfSmallFixedCloud) {
  const SurfelCloud cloud = test::random_cloud(40, 7, 0.1f, 0.3f);
  Intrinsics K;
  K.width = 40, K.height = 30, K.fx = K.fy = 36.f, K.cx = 20.f, K.cy = 15.f;
  const Camera cam = look_at(K, {0.3f, -3.f, 0.8f}, {0, 0, 0});
  const ImageBatch img = make_projector("cpu")->project(cloud, std::span(&cam, 1));
  std::ostringstream text;
  for (int r = 0; r < K.height; ++r) {
    for (int c = 0; c < K.width; ++c) text << (c ? " " : "") << img.index[r * K.width + c];
    text << "\n";
  }
  const auto path = test::test_data_dir() / "golden" / "cpu_splat_40x30.txt";
  if (const char* u = std::getenv("PARTGRASP_UPDATE_GOLDEN"); u && std::string(u) == "1") {
    test::write_text(path, text.str());
    GTEST_SKIP() << "golden image rewritten: " << path;
  }
  std::ifstream in(path);
  ASSERT_TRUE(in) << "missing " << path;
  std::stringstream want;
  want << in.rdbuf();
  EXPECT_EQ(text.str(), want.str());
}

}  // namespace
}  // namespace partgrasp
