// The Embree projector against the CPU splatter (architecture.md §4): the same images up to the
// backends' tolerance (mask IoU >= 0.97, index agreement >= 95 %), on clouds made here.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/projector.hpp"
#include "partgrasp/engine/view_set.hpp"
#include "partgrasp/kernels/mask_view.hpp"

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

// Per view: IoU >= 0.97, index agreement >= 0.95 on pixels foreground in both, and where the
// indices agree the same label and the same depth (1e-3 relative).
void expect_same_images(const ImageBatch& cpu, const ImageBatch& embree) {
  ASSERT_EQ(cpu.views, embree.views);
  ASSERT_EQ(cpu.width, embree.width);
  ASSERT_EQ(cpu.height, embree.height);
  ASSERT_EQ(cpu.label.size(), embree.label.size());
  const std::size_t pixels = cpu.pixels_per_view();
  for (int v = 0; v < cpu.views; ++v) {
    const double iou = mask_iou(cpu.mask_view(v), embree.mask_view(v));
    const double agree =
        index_agreement(cpu.mask_view(v), cpu.index_view(v), embree.mask_view(v), embree.index_view(v));
    EXPECT_GE(iou, 0.97) << "view " << v;
    EXPECT_GE(agree, 0.95) << "view " << v;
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
      if (cpu.index[px] != embree.index[px]) continue;
      if (!cpu.label.empty()) {
        ASSERT_EQ(cpu.label[px], embree.label[px]) << "view " << v;
      }
      ASSERT_NEAR(embree.depth[px], cpu.depth[px], 1e-3f * cpu.depth[px]) << "view " << v;
    }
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

TEST_F(EmbreeVsCpu, Name) { EXPECT_EQ(embree_->name(), "embree"); }

TEST_F(EmbreeVsCpu, Sphere) { compare(sphere_cloud(4000, 0.1f)); }

TEST_F(EmbreeVsCpu, RandomCloud) { compare(random_cloud(3000, 42)); }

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
  const std::vector<Camera> below = {look_at(K, {0.f, 0.f, -0.3f}, {0, 0, 0}, Eigen::Vector3f::UnitX()),
                                     look_at(K, {0.05f, 0.02f, -0.4f}, {0, 0, 0.02f}, Eigen::Vector3f::UnitX())};
  const std::vector<Camera> above = {look_at(K, {0.f, 0.f, 0.3f}, {0, 0, 0}, Eigen::Vector3f::UnitX())};
  ProjectOptions culling;
  culling.back_face_culling = true;

  const ImageBatch seen = embree_->project(half, below);
  const ImageBatch culled = embree_->project(half, below, culling);
  for (int v = 0; v < 2; ++v) {
    EXPECT_GT(count_foreground(seen.mask_view(v)), 256 * 256 / 4) << "view " << v;
    EXPECT_EQ(count_foreground(culled.mask_view(v)), 0) << "view " << v;
  }
  expect_same_images(cpu_->project(half, below, culling), culled);
  expect_same_images(cpu_->project(half, below), seen);

  // From above the outside faces the camera: culling changes nothing.
  const ImageBatch top = embree_->project(half, above);
  const ImageBatch top_culled = embree_->project(half, above, culling);
  EXPECT_GT(count_foreground(top.mask_view(0)), 256 * 256 / 4);
  EXPECT_EQ(top.index, top_culled.index);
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
      p.project(c, views);  // warm up
      double best = 1e9;
      for (int rep = 0; rep < 3; ++rep) {
        const auto t0 = std::chrono::steady_clock::now();
        const ImageBatch b = p.project(c, views);
        best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      }
      return best * 1e3;
    };
    const double ms_embree = time(*embree_), ms_cpu = time(*cpu_);
    std::printf("[timing] project %d surfels x 40 views x 256^2: embree %.1f ms, cpu %.1f ms\n", n,
                ms_embree, ms_cpu);
  }
}

}  // namespace
}  // namespace partgrasp
