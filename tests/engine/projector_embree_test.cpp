// The Embree projector against the CPU splatter (architecture.md §4): the same images up to the
// backends' tolerance (mask IoU >= 0.97; index agreement >= 95 % is the spec's bound, 99.5 % is
// asserted here since both backends break depth ties alike), on clouds made here; and the
// depth-tie rule itself on coplanar overlapping discs.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/projector.hpp"
#include "partgrasp/engine/threads.hpp"
#include "partgrasp/engine/view_set.hpp"
#include "partgrasp/kernels/mask_view.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

// n surfels on a sphere (Fibonacci), outward normals, radius 3 R / sqrt(n): 1.5 times the
// radius of a disc of the mean area per point, so neighbouring discs overlap.
SurfelCloud sphere_cloud(int n, float radius, bool upper_half_only = false) {
  SurfelCloud c;
  const float golden = std::numbers::pi_v<float> * (3.f - std::sqrt(5.f));
  const float r = 3.f * radius / std::sqrt(float(n));
  for (int k = 0; k < n; ++k) {
    const float z = 1.f - (2.f * k + 1.f) / float(n);
    if (upper_half_only && z <= 0.f) continue;
    const float s = std::sqrt(1.f - z * z);
    const Eigen::Vector3f dir(s * std::cos(k * golden), s * std::sin(k * golden), z);
    c.push_back(radius * dir, dir, r);
  }
  return c;
}

// Surfels scattered in a box with random normals and radii: many overlaps at all angles.
SurfelCloud random_cloud(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> x(-0.1f, 0.1f), y(-0.05f, 0.05f), z(-0.08f, 0.08f),
      r(0.004f, 0.012f);
  std::normal_distribution<float> g;
  SurfelCloud c;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3f nrm = Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized();
    c.push_back({x(rng), y(rng), z(rng)}, nrm, r(rng));
  }
  return c;
}

// A sphere with three parts (a cap, two halves below it) and a few unlabelled surfels.
SurfelCloud labelled_cloud() {
  SurfelCloud c = sphere_cloud(3000, 0.08f);
  c.label_set.add("cap");
  c.label_set.add("left");
  c.label_set.add("right");
  c.labels.resize(c.size());
  for (std::size_t j = 0; j < c.size(); ++j) {
    const Eigen::Vector3f p = c.position(j);
    c.labels[j] = p.z() > 0.03f ? 0 : p.x() < 0.f ? 1 : 2;
    if (j % 97 == 0) c.labels[j] = -1;
  }
  return c;
}

std::vector<Camera> grid_views(const SurfelCloud& c) {
  const Intrinsics K = Intrinsics::square(256);
  return make_views("grid", K, frame_cloud(c, K, CentreMode::paper));
}

// Per view: IoU >= 0.97, index agreement >= 0.995 on pixels foreground in both, and where the
// indices agree the same label and the same depth (1e-3 relative). Both backends show the
// lowest index among near-tied depths (kDepthTieTolerance), so indices differ only where float
// rounding puts a disc edge or a depth on the other side of a bound: at most 0.5 % of the
// pixels foreground in both may differ in depth by more than 1e-4 relative.
void expect_same_images(const ImageBatch& cpu, const ImageBatch& embree) {
  ASSERT_EQ(cpu.views, embree.views);
  ASSERT_EQ(cpu.width, embree.width);
  ASSERT_EQ(cpu.height, embree.height);
  ASSERT_EQ(cpu.label.size(), embree.label.size());
  const std::size_t pixels = cpu.pixels_per_view();
  for (int v = 0; v < cpu.views; ++v) {
    const double iou = mask_iou(cpu.mask_view(v), embree.mask_view(v));
    const double agree = index_agreement(cpu.mask_view(v), cpu.index_view(v), embree.mask_view(v),
                                         embree.index_view(v));
    EXPECT_GE(iou, 0.97) << "view " << v;
    EXPECT_GE(agree, 0.995) << "view " << v;
    int both = 0, depth_off = 0;
    for (std::size_t i = 0; i < pixels; ++i) {
      const std::size_t px = v * pixels + i;
      // The planes are consistent in each batch: mask 1 exactly where an index is.
      ASSERT_EQ(embree.mask[px] != 0, embree.index[px] >= 0) << "view " << v << " pixel " << i;
      if (embree.index[px] < 0) {
        ASSERT_TRUE(std::isinf(embree.depth[px]));
        if (!embree.label.empty()) {
          ASSERT_EQ(embree.label[px], ImageBatch::kNoLabel);
        }
        continue;
      }
      if (cpu.index[px] < 0) continue;
      ++both;
      if (std::fabs(embree.depth[px] - cpu.depth[px]) > 1e-4f * cpu.depth[px]) ++depth_off;
      if (cpu.index[px] != embree.index[px]) continue;
      if (!cpu.label.empty()) {
        ASSERT_EQ(cpu.label[px], embree.label[px]) << "view " << v;
      }
      ASSERT_NEAR(embree.depth[px], cpu.depth[px], 1e-3f * cpu.depth[px]) << "view " << v;
    }
    EXPECT_LE(depth_off, 0.005 * both) << "view " << v;
  }
}

class EmbreeVsCpu : public ::testing::Test {
 protected:
  void SetUp() override {
    try {
      embree_ = make_projector("embree");
    } catch (const Unavailable& e) {
      GTEST_SKIP() << "embree backend unavailable here: " << e.what();
    }
    cpu_ = make_projector("cpu");
  }
  void compare(const SurfelCloud& c, const ProjectOptions& options = {}) {
    const std::vector<Camera> views = grid_views(c);
    ASSERT_EQ(views.size(), 40u);
    const ImageBatch a = cpu_->project(c, views, options);
    const ImageBatch b = embree_->project(c, views, options);
    // Not vacuous: the object fills a good part of the views.
    EXPECT_GT(count_foreground(a.mask_view(0)), 256 * 256 / 10);
    expect_same_images(a, b);
  }
  std::unique_ptr<Projector> embree_, cpu_;
};

TEST_F(EmbreeVsCpu, Name) {
  EXPECT_EQ(embree_->name(), "embree");
}

TEST_F(EmbreeVsCpu, Sphere) {
  compare(sphere_cloud(4000, 0.1f));
}

TEST_F(EmbreeVsCpu, RandomCloud) {
  compare(random_cloud(3000, 42));
}

TEST_F(EmbreeVsCpu, LabelledCloud) {
  const SurfelCloud c = labelled_cloud();
  const ImageBatch b = embree_->project(c, grid_views(c));
  // Every label occurs in the images.
  bool seen[3] = {false, false, false};
  for (auto l : b.label)
    if (l >= 0) seen[l] = true;
  EXPECT_TRUE(seen[0] && seen[1] && seen[2]);
  compare(c);
}

TEST_F(EmbreeVsCpu, RadiusScaleAndClipping) {
  const SurfelCloud c = sphere_cloud(4000, 0.1f);
  ProjectOptions o;
  o.radius_scale = 1.7f;
  compare(c, o);
  // Clip at the framing distance: the nearer half of the sphere only.
  const ViewFraming f = frame_cloud(c, Intrinsics::square(256), CentreMode::paper);
  ProjectOptions clip;
  clip.far_clip = f.distance;
  compare(c, clip);
  ProjectOptions near_clip;
  near_clip.near_clip = f.distance;
  compare(c, near_clip);
}

TEST_F(EmbreeVsCpu, BackFaceCulling) {
  // The upper half of a sphere, outward normals. From below every surfel faces away.
  const SurfelCloud half = sphere_cloud(4000, 0.1f, /*upper_half_only=*/true);
  const Intrinsics K = Intrinsics::square(256);
  const std::vector<Camera> below = {
      look_at(K, {0.f, 0.f, -0.3f}, {0, 0, 0}, Eigen::Vector3f::UnitX()),
      look_at(K, {0.05f, 0.02f, -0.4f}, {0, 0, 0.02f}, Eigen::Vector3f::UnitX())};
  const std::vector<Camera> above = {
      look_at(K, {0.f, 0.f, 0.3f}, {0, 0, 0}, Eigen::Vector3f::UnitX())};
  ProjectOptions culling;
  culling.back_face_culling = true;

  const ImageBatch seen = embree_->project(half, below);
  const ImageBatch culled = embree_->project(half, below, culling);
  for (int v = 0; v < 2; ++v) {
    EXPECT_GT(count_foreground(seen.mask_view(v)), 256 * 256 / 8) << "view " << v;
    EXPECT_EQ(count_foreground(culled.mask_view(v)), 0) << "view " << v;
  }
  expect_same_images(cpu_->project(half, below, culling), culled);
  expect_same_images(cpu_->project(half, below), seen);

  // From above the outside faces the camera: culling removes only surfels beyond the
  // silhouette, hidden anyway up to the discs' overhang at the rim.
  const ImageBatch top = embree_->project(half, above);
  const ImageBatch top_culled = embree_->project(half, above, culling);
  EXPECT_GT(count_foreground(top.mask_view(0)), 256 * 256 / 4);
  EXPECT_GE(mask_iou(top.mask_view(0), top_culled.mask_view(0)), 0.99);
  expect_same_images(cpu_->project(half, above, culling), top_culled);
}

TEST_F(EmbreeVsCpu, EdgeCases) {
  const SurfelCloud c = sphere_cloud(500, 0.1f);
  // No cameras, an empty cloud.
  EXPECT_EQ(embree_->project(c, {}).views, 0);
  const std::vector<Camera> views = grid_views(c);
  const ImageBatch empty = embree_->project(SurfelCloud{}, views);
  EXPECT_EQ(empty.views, 40);
  for (auto m : empty.mask) ASSERT_EQ(m, 0);
  // An image size that is no multiple of the tile or packet size.
  std::vector<Camera> odd = views;
  for (auto& cam : odd) cam.K.width = 101, cam.K.height = 67;
  expect_same_images(cpu_->project(c, odd), embree_->project(c, odd));
  // Invalid input.
  SurfelCloud bad = c;
  bad.normals[0] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(embree_->project(bad, views), InvalidInput);
  std::vector<Camera> mixed = views;
  mixed[3].K.width = 128;
  EXPECT_THROW(embree_->project(c, mixed), InvalidInput);
}

TEST_F(EmbreeVsCpu, SameImagesOnAnyThreadCount) {
  const SurfelCloud c = random_cloud(3000, 9);
  const std::vector<Camera> views = grid_views(c);
  const ImageBatch many = embree_->project(c, views);
  set_thread_count(1);
  const ImageBatch one = embree_->project(c, views);
  set_thread_count(0);
  EXPECT_EQ(many.index, one.index);
  EXPECT_EQ(many.depth, one.depth);
}

// project() is const and may run from many threads at once, also from inside TBB tasks (the
// pipeline projects objects in parallel): each call builds its own scene on the shared device.
TEST_F(EmbreeVsCpu, ConcurrentCallsInsideTbbTasks) {
  std::vector<SurfelCloud> clouds;
  for (unsigned seed = 0; seed < 4; ++seed) clouds.push_back(random_cloud(1500, 100 + seed));
  const Intrinsics K = Intrinsics::square(64);
  std::vector<std::vector<Camera>> views;
  std::vector<ImageBatch> serial;
  for (const auto& c : clouds) {
    views.push_back(make_views("grid", K, frame_cloud(c, K, CentreMode::paper)));
    serial.push_back(embree_->project(c, views.back()));
  }
  std::vector<ImageBatch> parallel(clouds.size());
  tbb::parallel_for(std::size_t(0), clouds.size(),
                    [&](std::size_t i) { parallel[i] = embree_->project(clouds[i], views[i]); });
  for (std::size_t i = 0; i < clouds.size(); ++i) {
    EXPECT_GT(std::count(serial[i].mask.begin(), serial[i].mask.end(), 1), 1000);
    EXPECT_EQ(parallel[i].index, serial[i].index) << "cloud " << i;
  }
}

// A 40 x 40 grid of discs in one tilted plane, spacing 5 mm, radius 2.5 times the spacing (about
// 20 discs over each point of the plane), in a random index order. Every disc covering a pixel
// meets its ray at the same depth up to float rounding, so the depth-tie rule decides them all.
SurfelCloud coplanar_grid(unsigned seed) {
  constexpr int kSide = 40;
  constexpr float kSpacing = 0.005f;
  const Eigen::Matrix3f R_WP = (Eigen::AngleAxisf(0.35f, Eigen::Vector3f::UnitZ()) *
                                Eigen::AngleAxisf(0.6f, Eigen::Vector3f::UnitX()))
                                   .toRotationMatrix();
  const Eigen::Vector3f n_W = R_WP.col(2);
  std::vector<Eigen::Vector3f> centres;
  for (int i = 0; i < kSide; ++i)
    for (int k = 0; k < kSide; ++k)
      centres.push_back(R_WP * Eigen::Vector3f((i - (kSide - 1) / 2.f) * kSpacing,
                                               (k - (kSide - 1) / 2.f) * kSpacing, 0.f));
  std::mt19937 rng(seed);
  std::shuffle(centres.begin(), centres.end(), rng);
  SurfelCloud c;
  for (const auto& p : centres) c.push_back(p, n_W, 2.5f * kSpacing);
  return c;
}

// Per pixel, the lowest index among the surfels whose disc covers the pixel centre (spec §1.5
// steps 1-3 as test::disc_hit_depth writes them), -1 where none does; and
// how many discs cover it. Visits each surfel's step-2 square only.
struct Coverage {
  std::vector<std::int32_t> lowest;
  std::vector<int> count;
};
Coverage brute_force_coverage(const SurfelCloud& cloud, const Camera& cam,
                              const ProjectOptions& opt) {
  const int w = cam.K.width, h = cam.K.height;
  Coverage out{std::vector<std::int32_t>(std::size_t(w) * h, -1),
               std::vector<int>(std::size_t(w) * h, 0)};
  const Eigen::Isometry3f X_CW = cam.X_CW();
  for (std::size_t j = 0; j < cloud.size(); ++j) {
    const Eigen::Vector3f p = X_CW.linear() * cloud.position(j) + X_CW.translation();
    const Eigen::Vector3f n = X_CW.linear() * cloud.normal(j);
    if (surfel_culled(p, n, opt)) continue;
    const float r = cloud.radii[j] * opt.radius_scale;
    const float u0 = cam.K.fx * p.x() / p.z() + cam.K.cx;
    const float v0 = cam.K.fy * p.y() / p.z() + cam.K.cy;
    const float hx = r * cam.K.fx / p.z(), hy = r * cam.K.fy / p.z();
    const int c0 = std::max(0, int(std::floor(u0 - hx))), c1 = std::min(w - 1, int(u0 + hx));
    const int r0 = std::max(0, int(std::floor(v0 - hy))), r1 = std::min(h - 1, int(v0 + hy));
    for (int row = r0; row <= r1; ++row) {
      for (int col = c0; col <= c1; ++col) {
        if (!test::disc_hit_depth(cam, p, n, r, row, col)) continue;
        const std::size_t px = std::size_t(row) * w + col;
        ++out.count[px];
        if (out.lowest[px] < 0 || out.lowest[px] > std::int32_t(j))
          out.lowest[px] = std::int32_t(j);
      }
    }
  }
  return out;
}

// The depth-tie rule (projector_backends.hpp, kDepthTieTolerance): where coplanar discs overlap,
// a pixel shows the lowest index among those covering it, on Embree as on the CPU backend.
TEST_F(EmbreeVsCpu, CoplanarOverlapShowsTheLowestIndex) {
  const Intrinsics K = Intrinsics::square(256);
  for (unsigned seed : {1u, 2u}) {
    const SurfelCloud c = coplanar_grid(seed);
    const Eigen::Vector3f n_W = c.normal(0);
    // From the front, obliquely from both sides, and from behind (no culling there).
    const std::vector<Camera> views = {
        look_at(K, 0.3f * n_W, {0, 0, 0}, Eigen::Vector3f::UnitZ()),
        look_at(K, 0.3f * n_W + Eigen::Vector3f(0.12f, 0.05f, 0.f), {0.01f, 0, 0},
                Eigen::Vector3f::UnitZ()),
        look_at(K, 0.25f * n_W + Eigen::Vector3f(-0.1f, 0.f, 0.08f), {0, 0.01f, 0},
                Eigen::Vector3f::UnitZ()),
        look_at(K, -0.35f * n_W, {0, 0, 0}, Eigen::Vector3f::UnitZ())};
    for (bool cull : {false, true}) {
      ProjectOptions opt;
      opt.back_face_culling = cull;
      const ImageBatch embree = embree_->project(c, views, opt);
      const ImageBatch cpu = cpu_->project(c, views, opt);
      for (int v = 0; v < int(views.size()); ++v) {
        const Coverage want = brute_force_coverage(c, views[v], opt);
        const std::size_t pixels = embree.pixels_per_view();
        std::size_t covered = 0, overlaps = 0, embree_right = 0, both = 0, same_as_cpu = 0;
        for (std::size_t i = 0; i < pixels; ++i) {
          const std::size_t px = v * pixels + i;
          if (embree.index[px] >= 0 && cpu.index[px] >= 0) {
            ++both;
            same_as_cpu += embree.index[px] == cpu.index[px];
          }
          if (want.lowest[i] < 0) continue;
          ++covered;
          overlaps += want.count[i];
          if (embree.index[px] != want.lowest[i]) continue;
          ++embree_right;
          EXPECT_NEAR(embree.depth[px], cpu.depth[px], 1e-4f * cpu.depth[px]);
        }
        const std::string where = "seed " + std::to_string(seed) + " cull " + std::to_string(cull) +
                                  " view " + std::to_string(v);
        if (cull && v == 3) {  // from behind every disc faces away
          EXPECT_EQ(covered, 0u) << where;
          EXPECT_EQ(count_foreground(embree.mask_view(v)), 0) << where;
          continue;
        }
        // Not vacuous: the plane fills much of the view and ~20 discs cover each pixel, so a
        // pick by rounding would rarely be the lowest index.
        EXPECT_GT(covered, pixels / 5) << where;
        EXPECT_GT(double(overlaps) / double(covered), 10.0) << where;
        EXPECT_GE(double(embree_right), 0.999 * double(covered)) << where;
        EXPECT_GE(double(same_as_cpu), 0.999 * double(both)) << where;
      }
    }
  }
}

TEST(ProjectorFactory, UnknownNameIsInvalidInput) {
  EXPECT_THROW(make_projector("embre"), InvalidInput);
  EXPECT_THROW(make_projector(""), InvalidInput);
}

// Not a benchmark (bench/ has those): one log line with the target-use timings.
TEST_F(EmbreeVsCpu, PrintTimings) {
  for (int n : {10000, 50000}) {
    const SurfelCloud c = sphere_cloud(n, 0.1f);
    const std::vector<Camera> views = grid_views(c);
    auto time = [&](const Projector& p) {
      p.project(c, views);  // warm up: first-touch allocations, TBB and Embree threads
      const auto t0 = std::chrono::steady_clock::now();
      const ImageBatch b = p.project(c, views);
      return 1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    };
    const double ms_embree = time(*embree_), ms_cpu = time(*cpu_);
    std::printf("[timing] project %d surfels x 40 views x 256^2: embree %.1f ms, cpu %.1f ms\n", n,
                ms_embree, ms_cpu);
  }
}

}  // namespace
}  // namespace partgrasp
