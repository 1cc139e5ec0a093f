// The "egl" projector against the CPU splatter (architecture.md §4, spec §1.5) and against
// hand-computed images. EGL must work on the CI machines (Mesa's llvmpipe): a backend that throws
// Unavailable fails these tests unless PARTGRASP_ALLOW_NO_EGL=1, which turns them into skips.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "partgrasp/engine/camera.hpp"
#include "partgrasp/engine/egl_info.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/projector.hpp"
#include "partgrasp/engine/view_set.hpp"
#include "partgrasp/kernels/mask_view.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

constexpr float kPi = 3.14159265358979f;

bool allow_no_egl() {
  const char* v = std::getenv("PARTGRASP_ALLOW_NO_EGL");
  return v && std::string(v) == "1";
}

// Fails (or, with PARTGRASP_ALLOW_NO_EGL=1, skips) the test when make_projector("egl") throws
// Unavailable; otherwise sets `var`.
#define PARTGRASP_REQUIRE_EGL(var)                                                \
  std::unique_ptr<Projector> var;                                                 \
  try {                                                                           \
    var = make_projector("egl");                                                  \
  } catch (const Unavailable& e) {                                                \
    if (allow_no_egl())                                                           \
      GTEST_SKIP() << "EGL unavailable (PARTGRASP_ALLOW_NO_EGL=1): " << e.what(); \
    FAIL() << "make_projector(\"egl\") threw Unavailable: " << e.what()           \
           << " (set PARTGRASP_ALLOW_NO_EGL=1 to skip on a machine without EGL)"; \
  }

// ---- clouds ---------------------------------------------------------------------------------

using test::sphere_cloud;  // Fibonacci sphere, outward normals

Eigen::Vector3f random_unit(std::mt19937& rng) {
  std::normal_distribution<float> g(0.f, 1.f);
  Eigen::Vector3f v;
  do v = Eigen::Vector3f(g(rng), g(rng), g(rng));
  while (v.norm() < 1e-3f);
  return v.normalized();
}

// Uniform in a box, random orientations and radii: many overlaps at random angles.
SurfelCloud random_cloud(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> pos(-0.1f, 0.1f), rad(0.004f, 0.012f);
  SurfelCloud c;
  c.reserve(n);
  for (int i = 0; i < n; ++i)
    c.push_back({pos(rng), pos(rng) * 0.6f, pos(rng) * 0.8f}, random_unit(rng), rad(rng));
  return c;
}

// A big sphere ("body", label 0) and a small one ("knob", label 1) touching it; every tenth
// surfel unlabelled (-1).
SurfelCloud labelled_cloud() {
  SurfelCloud body = sphere_cloud(3000, 0.08f, 0.006f);
  const SurfelCloud knob = sphere_cloud(800, 0.03f, 0.004f, {0.09f, 0.02f, 0.03f});
  body.labels.assign(body.size(), 0);
  for (std::size_t i = 0; i < knob.size(); ++i) {
    body.push_back(knob.position(i), knob.normal(i), knob.radii[i]);
    body.labels.back() = 1;
  }
  for (std::size_t i = 0; i < body.size(); i += 10) body.labels[i] = -1;
  body.label_set.add("body");
  body.label_set.add("knob");
  return body;
}

// A square grid of side `side` surfels on a plane tilted 35 degrees about x and 20 about z.
SurfelCloud tilted_plane(int side) {
  const Eigen::Matrix3f R = (Eigen::AngleAxisf(20.f * kPi / 180.f, Eigen::Vector3f::UnitZ()) *
                             Eigen::AngleAxisf(35.f * kPi / 180.f, Eigen::Vector3f::UnitX()))
                                .toRotationMatrix();
  SurfelCloud c;
  const float step = 0.2f / side;
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j) {
      const Eigen::Vector3f q((i - side / 2) * step, (j - side / 2) * step * 0.7f, 0.f);
      c.push_back(R * q + Eigen::Vector3f(0.01f, -0.02f, 0.03f), R.col(2), 0.8f * step);
    }
  return c;
}

std::vector<Camera> grid_views(const SurfelCloud& cloud, const Intrinsics& K) {
  return make_views("grid", K, frame_cloud(cloud, K, CentreMode::paper));
}

Intrinsics intrinsics_320x240() {
  Intrinsics K;
  K.width = 320;
  K.height = 240;
  K.fx = 300.f;
  K.fy = 310.f;
  K.cx = 161.3f;
  K.cy = 118.7f;
  return K;
}

// ---- comparison -----------------------------------------------------------------------------

// The egl batch is self-consistent: mask <=> index >= 0 <=> finite depth, label = label of J.
void expect_consistent(const ImageBatch& b, const SurfelCloud& cloud) {
  ASSERT_EQ(b.mask.size(), std::size_t(b.views) * b.pixels_per_view());
  ASSERT_EQ(b.index.size(), b.mask.size());
  ASSERT_EQ(b.depth.size(), b.mask.size());
  ASSERT_EQ(b.label.size(), cloud.has_labels() ? b.mask.size() : 0u);
  std::size_t bad = 0;
  for (std::size_t i = 0; i < b.mask.size(); ++i) {
    const std::int32_t j = b.index[i];
    if (j < 0) {
      bad += b.mask[i] != 0 || j != -1 || !std::isinf(b.depth[i]) ||
             (!b.label.empty() && b.label[i] != -1);
    } else {
      bad += b.mask[i] != 1 || std::size_t(j) >= cloud.size() || !std::isfinite(b.depth[i]) ||
             !(b.depth[i] > 0.f) || (!b.label.empty() && b.label[i] != cloud.labels[j]);
    }
  }
  EXPECT_EQ(bad, 0u) << "pixels whose mask, index, depth and label planes disagree";
}

struct Agreement {
  double worst_iou = 1, worst_index = 1, max_depth_rel = 0;
  std::size_t label_mismatches = 0, foreground_cpu = 0, foreground_egl = 0, exact_pixels = 0,
              pixels = 0;
};

Agreement compare(const ImageBatch& cpu, const ImageBatch& egl, const std::string& what) {
  Agreement a;
  EXPECT_EQ(egl.views, cpu.views) << what;
  EXPECT_EQ(egl.width, cpu.width) << what;
  EXPECT_EQ(egl.height, cpu.height) << what;
  if (egl.views != cpu.views || egl.width != cpu.width || egl.height != cpu.height) return a;
  for (int v = 0; v < cpu.views; ++v) {
    const double iou = mask_iou(cpu.mask_view(v), egl.mask_view(v));
    const double agree =
        index_agreement(cpu.mask_view(v), cpu.index_view(v), egl.mask_view(v), egl.index_view(v));
    EXPECT_GE(iou, 0.97) << what << ": view " << v << " mask IoU";
    EXPECT_GE(agree, 0.95) << what << ": view " << v << " index agreement";
    a.worst_iou = std::min(a.worst_iou, iou);
    a.worst_index = std::min(a.worst_index, agree);
    const auto ci = cpu.index_view(v), ei = egl.index_view(v);
    const auto cd = cpu.depth_view(v), ed = egl.depth_view(v);
    const auto cl = cpu.label_view(v), el = egl.label_view(v);
    for (std::size_t i = 0; i < ci.size(); ++i) {
      a.foreground_cpu += ci[i] >= 0;
      a.foreground_egl += ei[i] >= 0;
      a.exact_pixels += ci[i] == ei[i];
      ++a.pixels;
      if (ci[i] < 0 || ci[i] != ei[i]) continue;
      a.max_depth_rel = std::max(a.max_depth_rel, double(std::fabs(cd[i] - ed[i]) / cd[i]));
      if (!cl.empty()) a.label_mismatches += cl[i] != el[i];
    }
  }
  EXPECT_EQ(cpu.label.empty(), egl.label.empty()) << what;
  EXPECT_LE(a.max_depth_rel, 1e-4) << what << ": depth where the indices agree";
  EXPECT_EQ(a.label_mismatches, 0u) << what << ": labels where the indices agree";
  std::cout << "[ egl/cpu ] " << what << ": worst IoU " << a.worst_iou << ", worst index agreement "
            << a.worst_index << ", identical index pixels "
            << double(a.exact_pixels) / double(std::max<std::size_t>(a.pixels, 1))
            << ", foreground cpu " << a.foreground_cpu << " egl " << a.foreground_egl
            << ", max depth rel err " << a.max_depth_rel << "\n";
  return a;
}

// Projects with both backends, checks the egl batch and the agreement, and that the scene is
// not trivially empty (at least `min_foreground` pixels over all views).
Agreement expect_agree(const Projector& egl, const SurfelCloud& cloud, std::span<const Camera> cams,
                       const ProjectOptions& options, const std::string& what,
                       std::size_t min_foreground = 1000) {
  const ImageBatch cpu = make_projector("cpu")->project(cloud, cams, options);
  const ImageBatch out = egl.project(cloud, cams, options);
  expect_consistent(out, cloud);
  const Agreement a = compare(cpu, out, what);
  EXPECT_GE(a.foreground_cpu, min_foreground) << what << ": the scene should be visible";
  return a;
}

// ---- agreement with the CPU splatter --------------------------------------------------------

TEST(EglProjector, ReportsRenderer) {
  PARTGRASP_REQUIRE_EGL(egl);
  EXPECT_EQ(egl->name(), "egl");
  const EglRendererInfo info = egl_renderer_info();
  EXPECT_TRUE(info.platform == "device" || info.platform == "surfaceless") << info.platform;
  EXPECT_EQ(info.platform == "device", info.device_index >= 0);
  EXPECT_FALSE(info.gl_renderer.empty());
  EXPECT_NE(info.gl_version.find("4."), std::string::npos) << info.gl_version;
  std::cout << "[ egl ] platform " << info.platform << " (device " << info.device_index << "), EGL "
            << info.egl_version << " " << info.egl_vendor << ", GL " << info.gl_vendor << " | "
            << info.gl_renderer << " | " << info.gl_version << "\n";
  // The GPU check (scripts/gpu-check.sh) sets this on an NVIDIA machine: there the backend must
  // have chosen the EGL device platform on the GPU, not a software renderer.
  if (const char* v = std::getenv("PARTGRASP_EXPECT_EGL_NVIDIA"); v && std::string(v) == "1") {
    EXPECT_EQ(info.platform, "device");
    EXPECT_NE(info.gl_vendor.find("NVIDIA"), std::string::npos) << info.gl_vendor;
  }
}

TEST(EglProjector, SphereMatchesCpu) {
  PARTGRASP_REQUIRE_EGL(egl);
  const SurfelCloud cloud = sphere_cloud(4000, 0.1f, 0.007f);
  const auto cams = grid_views(cloud, Intrinsics::square(256));
  ASSERT_EQ(cams.size(), 40u);
  expect_agree(*egl, cloud, cams, {}, "sphere 4000");
}

TEST(EglProjector, RandomCloudMatchesCpu) {
  PARTGRASP_REQUIRE_EGL(egl);
  const SurfelCloud cloud = random_cloud(5000, 7);
  const auto cams = grid_views(cloud, Intrinsics::square(256));
  expect_agree(*egl, cloud, cams, {}, "random 5000");
}

TEST(EglProjector, LabelledCloudMatchesCpu) {
  PARTGRASP_REQUIRE_EGL(egl);
  const SurfelCloud cloud = labelled_cloud();
  const auto cams = grid_views(cloud, Intrinsics::square(256));
  const ImageBatch out = egl->project(cloud, cams, {});
  ASSERT_FALSE(out.label.empty());
  // Both labels and the unlabelled surfels show up somewhere.
  bool seen[3] = {false, false, false};
  for (std::int16_t l : out.label)
    if (l >= -1 && l <= 1) seen[l + 1] = true;
  EXPECT_TRUE(seen[0] && seen[1] && seen[2]);
  expect_agree(*egl, cloud, cams, {}, "labelled sphere + knob");
}

TEST(EglProjector, TiltedPlaneMatchesCpu) {
  PARTGRASP_REQUIRE_EGL(egl);
  const SurfelCloud cloud = tilted_plane(60);
  const auto cams = grid_views(cloud, Intrinsics::square(256));
  expect_agree(*egl, cloud, cams, {}, "tilted plane 60x60");
}

TEST(EglProjector, BackFaceCullingMatchesCpu) {
  PARTGRASP_REQUIRE_EGL(egl);
  const SurfelCloud cloud = random_cloud(5000, 11);
  const auto cams = grid_views(cloud, Intrinsics::square(256));
  ProjectOptions culled;
  culled.back_face_culling = true;
  expect_agree(*egl, cloud, cams, culled, "random 5000, back-face culling");
  // Culling must matter for this cloud (random normals), or the comparison proves nothing.
  const ImageBatch with = egl->project(cloud, cams, culled);
  const ImageBatch without = egl->project(cloud, cams, {});
  std::size_t differ = 0;
  for (std::size_t i = 0; i < with.index.size(); ++i) differ += with.index[i] != without.index[i];
  EXPECT_GT(differ, with.index.size() / 50);
}

TEST(EglProjector, BackFaceCullingRemovesAPlaneFacingAway) {
  PARTGRASP_REQUIRE_EGL(egl);
  SurfelCloud plane;
  for (int i = -10; i <= 10; ++i)
    for (int j = -10; j <= 10; ++j) plane.push_back({i * 0.01f, j * 0.01f, 0.f}, {0, 0, 1}, 0.008f);
  const Camera above = look_at(Intrinsics::square(128), {0, 0, 1}, {0, 0, 0}, {0, 1, 0});
  const Camera below = look_at(Intrinsics::square(128), {0, 0, -1}, {0, 0, 0}, {0, 1, 0});
  const Camera cams[2] = {above, below};
  ProjectOptions culled;
  culled.back_face_culling = true;
  const ImageBatch out = egl->project(plane, cams, culled);
  // The 0.2 m square at 1 m with f = 128 px is about 26 x 26 px.
  EXPECT_GT(count_foreground(out.mask_view(0)), 500);  // normals face the camera above
  EXPECT_EQ(count_foreground(out.mask_view(1)), 0);    // and away from the one below
  const ImageBatch both = egl->project(plane, cams, {});
  EXPECT_GT(count_foreground(both.mask_view(1)), 500);
}

TEST(EglProjector, ClipsAndRadiusScaleMatchCpu) {
  PARTGRASP_REQUIRE_EGL(egl);
  const SurfelCloud cloud = sphere_cloud(3000, 0.1f, 0.006f);
  const auto framing = frame_cloud(cloud, Intrinsics::square(256), CentreMode::paper);
  const auto cams = make_views("grid", Intrinsics::square(256), framing);
  ProjectOptions clipped;
  clipped.near_clip = framing.distance - 0.05f;  // cuts the cap nearest each camera off
  clipped.far_clip = framing.distance + 0.02f;
  clipped.radius_scale = 1.5f;
  const Agreement a = expect_agree(*egl, cloud, cams, clipped, "sphere, near/far clip, r x 1.5");
  const ImageBatch unclipped = egl->project(cloud, cams, {});
  std::size_t full = 0;
  for (std::uint8_t m : unclipped.mask) full += m;
  EXPECT_NE(a.foreground_egl, full);  // the clips changed the images
}

TEST(EglProjector, NonSquareImageMatchesCpu) {
  PARTGRASP_REQUIRE_EGL(egl);
  const Intrinsics K = intrinsics_320x240();
  const SurfelCloud cloud = random_cloud(4000, 3);
  const auto cams = grid_views(cloud, K);
  const ImageBatch out = egl->project(cloud, cams, {});
  EXPECT_EQ(out.width, 320);
  EXPECT_EQ(out.height, 240);
  expect_agree(*egl, cloud, cams, {}, "random 4000 at 320x240");
  expect_agree(*egl, tilted_plane(50), grid_views(tilted_plane(50), K), {},
               "tilted plane at 320x240");
}

// ---- hand-computed images -------------------------------------------------------------------

TEST(EglProjector, RowZeroIsTheTopOfTheImage) {
  PARTGRASP_REQUIRE_EGL(egl);
  // One small disc up and to the left of the image centre, facing the camera.
  const Camera cam = look_at(Intrinsics::square(128), {0, 0, 2}, {0, 0, 0}, {0, 1, 0});
  SurfelCloud one;
  const Eigen::Vector3f p_W(-0.4f, 0.5f, 0.f);
  one.push_back(p_W, {0, 0, 1}, 0.02f);
  const ImageBatch out = egl->project(one, std::span(&cam, 1), {});
  const Eigen::Vector3f uvz = cam.project(p_W);
  ASSERT_LT(uvz.y(), 64.f);  // world +y is up: the disc is in the top half (small rows)
  ASSERT_LT(uvz.x(), 64.f);
  const int row = int(uvz.y()), col = int(uvz.x());
  EXPECT_EQ(out.index[std::size_t(row) * 128 + col], 0);
  // Its pixels are the square around (u, v) of half side r f / z = 0.02 * 128 / 2 = 1.28 px.
  std::size_t covered = 0;
  for (int r = 0; r < 128; ++r)
    for (int c = 0; c < 128; ++c) {
      if (!out.mask[std::size_t(r) * 128 + c]) continue;
      ++covered;
      EXPECT_LE(std::fabs(r + 0.5f - uvz.y()), 1.3f) << r << "," << c;
      EXPECT_LE(std::fabs(c + 0.5f - uvz.x()), 1.3f) << r << "," << c;
    }
  EXPECT_GE(covered, 4u);
}

TEST(EglProjector, DepthIsExactCameraZ) {
  PARTGRASP_REQUIRE_EGL(egl);
  // A fronto-parallel plane at z = 1.5: t = (p.n) / (l.n) = 1.5 for every ray, exactly.
  const Camera cam = look_at(Intrinsics::square(256), {0, 0, 1.5f}, {0, 0, 0}, {0, 1, 0});
  SurfelCloud plane;
  for (int i = -5; i <= 5; ++i)
    for (int j = -5; j <= 5; ++j) plane.push_back({i * 0.02f, j * 0.02f, 0.f}, {0, 0, 1}, 0.015f);
  const ImageBatch out = egl->project(plane, std::span(&cam, 1), {});
  std::size_t hits = 0;
  for (std::size_t i = 0; i < out.depth.size(); ++i) {
    if (!out.mask[i]) continue;
    ++hits;
    EXPECT_EQ(out.depth[i], 1.5f) << "pixel " << i;
  }
  EXPECT_GT(hits, 500u);
}

TEST(EglProjector, EqualDepthsGoToTheLowerIndex) {
  PARTGRASP_REQUIRE_EGL(egl);
  const Camera cam = look_at(Intrinsics::square(64), {0, 0, 1}, {0, 0, 0}, {0, 1, 0});
  SurfelCloud c;
  c.push_back({0, 0, -0.5f}, {0, 0, 1}, 0.1f);  // 0: behind the others
  c.push_back({0, 0, 0}, {0, 0, 1}, 0.05f);     // 1 and 2: the same disc
  c.push_back({0, 0, 0}, {0, 0, 1}, 0.05f);
  c.push_back({0.01f, 0, 0.2f}, {0, 0, 1}, 0.01f);  // 3: in front, small
  const ImageBatch out = egl->project(c, std::span(&cam, 1), {});
  const ImageBatch cpu = make_projector("cpu")->project(c, std::span(&cam, 1), {});
  std::size_t counts[4] = {0, 0, 0, 0};
  for (std::int32_t j : out.index)
    if (j >= 0) ++counts[j];
  EXPECT_GT(counts[0], 0u);
  EXPECT_GT(counts[1], 0u);
  EXPECT_EQ(counts[2], 0u);  // always tied with 1, never wins
  EXPECT_GT(counts[3], 0u);
  EXPECT_EQ(out.index, cpu.index);
}

TEST(EglProjector, NearTiesGoToTheLowerIndexLikeTheCpu) {
  PARTGRASP_REQUIRE_EGL(egl);
  // Depth 1 m. Disc 1 is 3 um nearer than disc 0 (relative 3e-6, inside the 1e-5 tie
  // tolerance): tied, so 0 shows. Disc 2 is 50 um nearer (5e-5): it shows where it covers.
  const Camera cam = look_at(Intrinsics::square(256), {0, 0, 1}, {0, 0, 0}, {0, 1, 0});
  SurfelCloud c;
  c.push_back({0, 0, 0}, {0, 0, 1}, 0.1f);
  c.push_back({0, 0, 3e-6f}, {0, 0, 1}, 0.1f);
  c.push_back({0.03f, 0, 5e-5f}, {0, 0, 1}, 0.02f);
  const ImageBatch out = egl->project(c, std::span(&cam, 1), {});
  std::size_t counts[3] = {0, 0, 0};
  for (std::int32_t j : out.index)
    if (j >= 0) ++counts[j];
  EXPECT_GT(counts[0], 1000u);  // radius 25.6 px
  EXPECT_EQ(counts[1], 0u);
  EXPECT_GT(counts[2], 40u);  // a disc of radius 5 px
  EXPECT_EQ(out.index, make_projector("cpu")->project(c, std::span(&cam, 1), {}).index);
}

TEST(EglProjector, EmptyInputsAndBadInputs) {
  PARTGRASP_REQUIRE_EGL(egl);
  const SurfelCloud cloud = sphere_cloud(100, 0.1f, 0.02f);
  const ImageBatch none = egl->project(cloud, {}, {});
  EXPECT_EQ(none.views, 0);
  const auto cams = grid_views(cloud, Intrinsics::square(32));
  const ImageBatch empty = egl->project(SurfelCloud{}, cams, {});
  EXPECT_EQ(empty.views, 40);
  EXPECT_EQ(std::count(empty.mask.begin(), empty.mask.end(), 0), std::ptrdiff_t(empty.mask.size()));
  // Cameras of different sizes, and a broken cloud: InvalidInput, as for every backend.
  std::vector<Camera> mixed = {cams[0], cams[1]};
  mixed[1].K.width = 48;
  EXPECT_THROW(egl->project(cloud, mixed, {}), InvalidInput);
  SurfelCloud broken = cloud;
  broken.radii[5] = -1.f;
  EXPECT_THROW(egl->project(broken, cams, {}), InvalidInput);
  // Still works afterwards.
  expect_agree(*egl, cloud, cams, {}, "after errors", 100);
}

// ---- contexts, threads, platforms -----------------------------------------------------------

TEST(EglProjector, ConcurrentCallsGiveTheSerialResult) {
  PARTGRASP_REQUIRE_EGL(egl);
  const SurfelCloud cloud = random_cloud(3000, 5);
  const auto cams = grid_views(cloud, Intrinsics::square(128));
  const ImageBatch serial = egl->project(cloud, cams, {});
  std::vector<ImageBatch> results(4);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] { results[t] = egl->project(cloud, cams, {}); });
  for (auto& t : threads) t.join();
  for (const ImageBatch& r : results) {
    EXPECT_EQ(r.index, serial.index);
    EXPECT_EQ(r.depth, serial.depth);
  }
}

TEST(EglProjector, ProjectorsShareTheDisplaySafely) {
  PARTGRASP_REQUIRE_EGL(first);
  const SurfelCloud cloud = sphere_cloud(2000, 0.1f, 0.009f);
  const auto cams = grid_views(cloud, Intrinsics::square(96));
  auto second = make_projector("egl");
  const ImageBatch before = second->project(cloud, cams, {});
  EXPECT_EQ(first->project(cloud, cams, {}).index, before.index);
  first.reset();  // must not terminate the display under `second`
  const ImageBatch after = second->project(cloud, cams, {});
  EXPECT_EQ(after.index, before.index);
  EXPECT_EQ(after.depth, before.depth);
  EXPECT_NO_THROW(egl_renderer_info());
  EXPECT_EQ(second->project(cloud, cams, {}).index, before.index);
}

TEST(EglProjector, PlatformCanBeForced) {
  PARTGRASP_REQUIRE_EGL(egl);
  const SurfelCloud cloud = sphere_cloud(2000, 0.1f, 0.009f);
  const auto cams = grid_views(cloud, Intrinsics::square(128));
  // Mesa's surfaceless platform exists wherever Mesa is; a GPU machine with only NVIDIA's EGL
  // has none, and then forcing it must say so with Unavailable.
  const bool mesa = egl_renderer_info().gl_vendor.find("NVIDIA") == std::string::npos;
  {
    test::ScopedEnv env("PARTGRASP_EGL_PLATFORM", "surfaceless");
    if (mesa) {
      const EglRendererInfo info = egl_renderer_info();
      EXPECT_EQ(info.platform, "surfaceless");
      EXPECT_EQ(info.device_index, -1);
      expect_agree(*make_projector("egl"), cloud, cams, {}, "surfaceless platform");
    } else {
      try {
        const EglRendererInfo info = egl_renderer_info();
        EXPECT_EQ(info.platform, "surfaceless");
        std::cout << "[ egl ] forced surfaceless platform: " << info.gl_renderer << "\n";
      } catch (const Unavailable& e) {
        std::cout << "[ egl ] no surfaceless platform beside NVIDIA's EGL: " << e.what() << "\n";
      }
    }
  }
  {
    // Mesa lists its software device, so the device platform works without a GPU as well.
    test::ScopedEnv env("PARTGRASP_EGL_PLATFORM", "device");
    const EglRendererInfo info = egl_renderer_info();
    EXPECT_EQ(info.platform, "device");
    EXPECT_GE(info.device_index, 0);
    std::cout << "[ egl ] forced device platform: device " << info.device_index << ", "
              << info.gl_renderer << "\n";
    expect_agree(*make_projector("egl"), cloud, cams, {}, "device platform");
  }
  {
    test::ScopedEnv env("PARTGRASP_EGL_PLATFORM", "vulkan");
    EXPECT_THROW(make_projector("egl"), InvalidInput);
  }
}

// Prints (never asserts) the time of one project() call, 40 views at 256^2.
TEST(EglProjector, PrintsProjectTime) {
  PARTGRASP_REQUIRE_EGL(egl);
  const auto cpu = make_projector("cpu");
  const std::string renderer = egl_renderer_info().gl_renderer;
  for (int n : {10000, 50000}) {
    const SurfelCloud cloud = sphere_cloud(n, 0.1f, 0.25f / std::sqrt(float(n)));
    const auto cams = grid_views(cloud, Intrinsics::square(256));
    // A tiny cloud first: it allocates the render targets and warms the shaders.
    egl->project(sphere_cloud(100, 0.1f, 0.02f), cams, {});
    const auto time_ms = [&](const Projector& p) {
      const auto t0 = std::chrono::steady_clock::now();
      const ImageBatch b = p.project(cloud, cams, {});
      const auto t1 = std::chrono::steady_clock::now();
      EXPECT_EQ(b.views, 40);
      return std::chrono::duration<double, std::milli>(t1 - t0).count();
    };
    const double egl_ms = time_ms(*egl), cpu_ms = time_ms(*cpu);
    std::cout << "[ egl time ] project " << n / 1000 << "k surfels x 40 views 256^2: egl " << egl_ms
              << " ms, cpu " << cpu_ms << " ms (one call each; renderer " << renderer << ")\n";
  }
}

}  // namespace
}  // namespace partgrasp
