// Surfel fusion with known poses: fused maps of analytic scenes (a table plane, spheres, a box)
// rendered here per pixel by exact ray intersection, checked against the true surfaces.
#include "partgrasp/pipeline/perception/surfel_fusion.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <unordered_map>
#include <vector>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/random.hpp"
#include "partgrasp/engine/threads.hpp"

namespace partgrasp {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// ---- An analytic scene and a per-pixel ray caster ------------------------------------------

struct Sphere {
  Eigen::Vector3f centre;
  float radius;
  std::int32_t object;  // parts: 0 above the centre ("north"), 1 below
};
struct Box {
  Eigen::Vector3f lo, hi;
  std::int32_t object;  // one part, 0
};
struct Scene {
  bool table = false;  // the square |x|, |y| <= table_half in z = 0, object -1
  float table_half = 0.3f;
  std::vector<Sphere> spheres;
  std::vector<Box> boxes;
};

struct Hit {
  float t = kInf;
  std::int32_t object = -1, part = -1;
};

void hit_table(const Scene& s, const Eigen::Vector3f& o, const Eigen::Vector3f& d, Hit& hit) {
  if (!s.table || d.z() == 0.f) return;
  const float t = -o.z() / d.z();
  const Eigen::Vector3f p = o + t * d;
  if (t > 0.f && t < hit.t && std::abs(p.x()) <= s.table_half && std::abs(p.y()) <= s.table_half)
    hit = {t, -1, -1};
}

void hit_sphere(const Sphere& s, const Eigen::Vector3f& o, const Eigen::Vector3f& d, Hit& hit) {
  const Eigen::Vector3f oc = o - s.centre;
  const float a = d.squaredNorm(), b = oc.dot(d), c = oc.squaredNorm() - s.radius * s.radius;
  const float disc = b * b - a * c;
  if (disc < 0.f) return;
  const float t = (-b - std::sqrt(disc)) / a;
  if (t <= 0.f || t >= hit.t) return;
  const float z = o.z() + t * d.z();
  hit = {t, s.object, z > s.centre.z() ? 0 : 1};
}

void hit_box(const Box& b, const Eigen::Vector3f& o, const Eigen::Vector3f& d, Hit& hit) {
  float t0 = 0.f, t1 = kInf;
  for (int k = 0; k < 3; ++k) {
    const float inv = 1.f / d[k];
    float ta = (b.lo[k] - o[k]) * inv, tb = (b.hi[k] - o[k]) * inv;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (t0 < t1 && t0 > 0.f && t0 < hit.t) hit = {t0, b.object, 0};
}

// A frame with ground truth. Depth gets Gaussian noise of σ = noise_at_1m · z² (a structured
// light sensor's axial noise), drawn from SplitMix64 by Box–Muller.
DepthFrame render(const Scene& scene, const Camera& camera, float noise_at_1m = 0.f,
                  std::uint64_t seed = 0) {
  DepthFrame frame;
  frame.camera = camera;
  const int W = camera.K.width, H = camera.K.height;
  frame.depth.assign(std::size_t(W) * H, 0.f);
  frame.object.assign(frame.depth.size(), -1);
  frame.part.assign(frame.depth.size(), -1);
  SplitMix64 rng(seed);
  const Eigen::Matrix3f R = camera.X_WC.linear();
  const Eigen::Vector3f o = camera.X_WC.translation();
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) {
      // The camera ray has z = 1, so t along its world image is the sensor depth.
      const Eigen::Vector3f d = R * camera.pixel_ray_C(r, c);
      Hit hit;
      hit_table(scene, o, d, hit);
      for (const Sphere& s : scene.spheres) hit_sphere(s, o, d, hit);
      for (const Box& b : scene.boxes) hit_box(b, o, d, hit);
      if (!(hit.t < kInf)) continue;
      float z = hit.t;
      if (noise_at_1m > 0.f) {
        const double u1 = 1.0 - rng.uniform(), u2 = rng.uniform();
        const double g = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
        z += float(g) * noise_at_1m * z * z;
      }
      const std::size_t i = std::size_t(r) * W + c;
      frame.depth[i] = z;
      frame.object[i] = hit.object;
      frame.part[i] = hit.part;
    }
  return frame;
}

// Distance of p to the boundary of the box.
float box_distance(const Box& b, const Eigen::Vector3f& p) {
  const Eigen::Vector3f out = (b.lo - p).cwiseMax(p - b.hi).cwiseMax(0.f);
  if (out.squaredNorm() > 0.f) return out.norm();
  return (p - b.lo).cwiseMin(b.hi - p).minCoeff();
}

Intrinsics vga() {
  Intrinsics K;
  K.width = 640;
  K.height = 480;
  K.fx = K.fy = 525.f;
  K.cx = 319.5f;
  K.cy = 239.5f;
  return K;
}

// n cameras looking at `target` from `distance`, spread over elevations [lo, hi] (degrees) by a
// golden-angle spiral, so every side is seen.
std::vector<Camera> spiral_cameras(const Intrinsics& K, int n, float distance,
                                   const Eigen::Vector3f& target, float lo_deg, float hi_deg) {
  std::vector<Camera> cams;
  const float golden = std::numbers::pi_v<float> * (3.f - std::sqrt(5.f));
  for (int k = 0; k < n; ++k) {
    const float el =
        (lo_deg + (hi_deg - lo_deg) * (k + 0.5f) / n) * std::numbers::pi_v<float> / 180;
    const float az = golden * k;
    const Eigen::Vector3f dir(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                              std::sin(el));
    // Near the poles z is almost parallel to the view axis: use y as "up" there.
    const Eigen::Vector3f up =
        std::abs(dir.z()) > 0.95f ? Eigen::Vector3f::UnitY() : Eigen::Vector3f::UnitZ();
    cams.push_back(look_at(K, target + distance * dir, target, up));
  }
  return cams;
}

std::vector<DepthFrame> render_all(const Scene& scene, const std::vector<Camera>& cams,
                                   float noise_at_1m = 0.f) {
  std::vector<DepthFrame> frames;
  for (std::size_t k = 0; k < cams.size(); ++k)
    frames.push_back(render(scene, cams[k], noise_at_1m, 1000 + k));
  return frames;
}

float angle_deg(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.f, 1.f)) * 180.f /
         std::numbers::pi_v<float>;
}

void expect_valid_map(const SurfelMap& map) {
  ASSERT_NO_THROW(validate(map.cloud, "fused map"));
  ASSERT_EQ(map.confidence.size(), map.size());
  ASSERT_EQ(map.observations.size(), map.size());
}

// ---- The table plane -------------------------------------------------------------------------

TEST(SurfelFusion, PlaneIsFlatBoundedAndHoleFree) {
  Scene scene;
  scene.table = true;
  scene.table_half = 0.2f;
  const auto cams = spiral_cameras(vga(), 8, 1.f, Eigen::Vector3f::Zero(), 35.f, 80.f);
  const auto frames = render_all(scene, cams);
  const SurfelMap map = fuse(frames);
  expect_valid_map(map);
  ASSERT_GT(map.size(), 3000u);
  EXPECT_FALSE(map.has_truth() && map.object.size() != map.size());
  for (std::size_t k = 0; k < map.size(); ++k) {
    const Eigen::Vector3f p = map.cloud.position(k);
    ASSERT_LT(std::abs(p.z()), 1e-3f) << "surfel " << k;
    ASSERT_LT(angle_deg(map.cloud.normal(k), Eigen::Vector3f::UnitZ()), 2.f) << "surfel " << k;
    // Nothing outside the seen area: on the table and inside at least one image.
    ASSERT_LE(std::abs(p.x()), scene.table_half + 1e-3f) << "surfel " << k;
    ASSERT_LE(std::abs(p.y()), scene.table_half + 1e-3f) << "surfel " << k;
    bool seen = false;
    for (const Camera& cam : cams) {
      const Eigen::Vector3f uvz = cam.project(p);
      seen = seen || (uvz.z() > 0.f && uvz.x() >= 0.f && uvz.x() <= cam.K.width && uvz.y() >= 0.f &&
                      uvz.y() <= cam.K.height);
    }
    ASSERT_TRUE(seen) << "surfel " << k << " lies where no frame looked";
  }

  // Density: the discs cover the centre of the table without holes, but the map holds no more
  // surfels than the densest frame has samples on the same area (no duplicates piling up).
  // A hash grid of 1 cm cells finds the discs near a point.
  std::unordered_map<std::int64_t, std::vector<std::size_t>> grid;
  auto key = [](float x, float y) {
    return std::int64_t(std::floor(x / 0.01f)) * 100000 + std::int64_t(std::floor(y / 0.01f));
  };
  for (std::size_t k = 0; k < map.size(); ++k)
    grid[key(map.cloud.positions[3 * k], map.cloud.positions[3 * k + 1])].push_back(k);
  int holes = 0;
  for (float x = -0.1f; x <= 0.1f; x += 0.002f)
    for (float y = -0.1f; y <= 0.1f; y += 0.002f) {
      bool covered = false;
      for (int dx = -1; dx <= 1 && !covered; ++dx)
        for (int dy = -1; dy <= 1 && !covered; ++dy) {
          const auto it = grid.find(key(x + dx * 0.01f, y + dy * 0.01f));
          if (it == grid.end()) continue;
          for (std::size_t k : it->second) {
            const float r = map.cloud.radii[k];
            const Eigen::Vector3f p = map.cloud.position(k);
            if ((p.x() - x) * (p.x() - x) + (p.y() - y) * (p.y() - y) <= r * r) covered = true;
          }
        }
      holes += !covered;
    }
  EXPECT_EQ(holes, 0);
  // The central 0.2 m × 0.2 m. Each camera is ~1 m away: at stride 2 a frontal sample covers
  // (2 z / f)² ≈ (3.8 mm)², an oblique one more, so no frame samples it more than ~2800 times.
  std::size_t central = 0;
  for (std::size_t k = 0; k < map.size(); ++k)
    central += std::abs(map.cloud.positions[3 * k]) < 0.1f &&
               std::abs(map.cloud.positions[3 * k + 1]) < 0.1f;
  const double frontal_samples = 0.2 * 0.2 / std::pow(2.0 * 1.0 / 525.0, 2);
  EXPECT_GT(double(central), 0.4 * frontal_samples);
  EXPECT_LT(double(central), 1.2 * frontal_samples);

  // The density follows the stride: k times the stride, 1 / k² the surfels.
  FusionOptions stride1, stride4;
  stride1.pixel_stride = 1;
  stride4.pixel_stride = 4;
  const double n1 = double(fuse(frames, stride1).size()), n4 = double(fuse(frames, stride4).size());
  EXPECT_NEAR(n1 / double(map.size()), 4.0, 0.4);
  EXPECT_NEAR(double(map.size()) / n4, 4.0, 0.4);
}

TEST(SurfelFusion, RepeatedFrameMapsOneSurfelPerSample) {
  // Looking straight down at the table from 1 m: every one of the 320 × 240 samples is on it.
  Scene scene;
  scene.table = true;
  scene.table_half = 2.f;
  const Camera cam =
      look_at(vga(), Eigen::Vector3f(0, 0, 1), Eigen::Vector3f::Zero(), Eigen::Vector3f::UnitY());
  const DepthFrame frame = render(scene, cam);
  const std::vector<DepthFrame> frames(5, frame);
  const SurfelMap map = fuse(frames);
  expect_valid_map(map);
  EXPECT_EQ(map.size(), 320u * 240u);
  for (std::size_t k = 0; k < map.size(); ++k) {
    ASSERT_EQ(map.observations[k], 5) << "surfel " << k;
    EXPECT_NEAR(map.cloud.positions[3 * k + 2], 0.f, 1e-5f);
    // r = √2 · s · z / f for a frontal sample.
    EXPECT_NEAR(map.cloud.radii[k], std::sqrt(2.f) * 2.f / 525.f, 1e-6f);
    // Surfel k is sample k (row-major), with 5 times ElasticFusion's radial weight
    // exp(−γ² / (2 · 0.6²)), γ = distance from the principal point / half-diagonal.
    const float row = 2.f * (k / 320) + 0.5f, col = 2.f * (k % 320) + 0.5f;
    const float gamma = std::hypot(col - 319.5f, row - 239.5f) / 400.f;
    ASSERT_NEAR(map.confidence[k], 5.f * std::exp(-gamma * gamma / 0.72f), 1e-5f) << k;
    const Eigen::Vector3f p_W = cam.X_WC * cam.pixel_ray_C(int(row), int(col));
    ASSERT_NEAR(map.cloud.positions[3 * k], p_W.x(), 1e-5f) << k;
    ASSERT_NEAR(map.cloud.positions[3 * k + 1], p_W.y(), 1e-5f) << k;
  }
  // Stride 1 and 4 give one surfel per processed pixel too.
  for (int stride : {1, 4}) {
    FusionOptions o;
    o.pixel_stride = stride;
    EXPECT_EQ(fuse(frames, o).size(), std::size_t(640 / stride) * (480 / stride)) << stride;
  }
}

// ---- Closed objects from all sides -------------------------------------------------------------

struct SurfaceError {
  double mean = 0, max = 0;
};

template <class Distance>
SurfaceError surface_error(const SurfelCloud& cloud, Distance distance) {
  SurfaceError e;
  for (std::size_t k = 0; k < cloud.size(); ++k) {
    const double d = distance(cloud.position(k));
    e.mean += d;
    e.max = std::max(e.max, d);
  }
  e.mean /= double(std::max<std::size_t>(cloud.size(), 1));
  return e;
}

TEST(SurfelFusion, SphereFromAllSides) {
  const Sphere sphere{Eigen::Vector3f(0.f, 0.f, 0.f), 0.05f, 0};
  Scene scene;
  scene.spheres.push_back(sphere);
  const auto cams = spiral_cameras(vga(), 30, 0.6f, sphere.centre, -80.f, 80.f);
  const SurfelMap map = fuse(render_all(scene, cams));
  expect_valid_map(map);
  // Area 0.0314 m² at ~(2 · 0.55 / 525)² per sample: about 7000 samples for a full cover, of
  // which every frame's discs (radius √2 sample spacings) cover a few each.
  EXPECT_GT(map.size(), 2000u);
  EXPECT_LT(map.size(), 20000u);
  const auto e = surface_error(map.cloud, [&](const Eigen::Vector3f& p) {
    return std::abs((p - sphere.centre).norm() - sphere.radius);
  });
  EXPECT_LT(e.mean, 0.5e-3);
  EXPECT_LT(e.max, 2e-3);
  double normal_error = 0;
  for (std::size_t k = 0; k < map.size(); ++k)
    normal_error += angle_deg(map.cloud.normal(k), map.cloud.position(k) - sphere.centre);
  EXPECT_LT(normal_error / map.size(), 3.0);
  // Every side is there: points on the sphere in 26 directions each have a surfel within 5 mm.
  for (int x = -1; x <= 1; ++x)
    for (int y = -1; y <= 1; ++y)
      for (int z = -1; z <= 1; ++z) {
        if (x == 0 && y == 0 && z == 0) continue;
        const Eigen::Vector3f q =
            sphere.centre + sphere.radius * Eigen::Vector3f(x, y, z).normalized();
        float nearest = kInf;
        for (std::size_t k = 0; k < map.size(); ++k)
          nearest = std::min(nearest, (map.cloud.position(k) - q).norm());
        EXPECT_LT(nearest, 5e-3f) << x << " " << y << " " << z;
      }
}

TEST(SurfelFusion, BoxFromAllSides) {
  const Box box{Eigen::Vector3f(-0.04f, -0.03f, 0.f), Eigen::Vector3f(0.04f, 0.03f, 0.04f), 0};
  Scene scene;
  scene.boxes.push_back(box);
  const Eigen::Vector3f centre(0.f, 0.f, 0.02f);
  const auto cams = spiral_cameras(vga(), 30, 0.6f, centre, -80.f, 80.f);
  const SurfelMap map = fuse(render_all(scene, cams));
  expect_valid_map(map);
  EXPECT_GT(map.size(), 2000u);
  const auto e =
      surface_error(map.cloud, [&](const Eigen::Vector3f& p) { return box_distance(box, p); });
  EXPECT_LT(e.mean, 0.5e-3);
  EXPECT_LT(e.max, 3e-3);
  // Away from the edges (> 1 cm from all faces but one) normals are the face normal; the
  // normal window (±3 samples, ~6 mm here) reaches round an edge only in oblique views.
  int checked = 0;
  double mean_angle = 0, max_angle = 0;
  for (std::size_t k = 0; k < map.size(); ++k) {
    const Eigen::Vector3f p = map.cloud.position(k);
    const Eigen::Vector3f to_lo = p - box.lo, to_hi = box.hi - p;
    int face = -1, near_faces = 0;
    for (int a = 0; a < 3; ++a) {
      if (to_lo[a] < 0.01f) ++near_faces, face = 2 * a;
      if (to_hi[a] < 0.01f) ++near_faces, face = 2 * a + 1;
    }
    if (near_faces != 1) continue;
    Eigen::Vector3f expected = Eigen::Vector3f::Zero();
    expected[face / 2] = face % 2 ? 1.f : -1.f;
    const double angle = angle_deg(map.cloud.normal(k), expected);
    mean_angle += angle;
    max_angle = std::max(max_angle, angle);
    ++checked;
  }
  EXPECT_GT(checked, 500);
  EXPECT_LT(mean_angle / checked, 1.0);
  EXPECT_LT(max_angle, 6.0);
}

TEST(SurfelFusion, NoiseAveragesOut) {
  // σ = 2 mm at 1 m: each frame's points scatter about the sphere by ~1.6 mm on average; fused
  // surfels must be closer to it than that.
  const Sphere sphere{Eigen::Vector3f(0.f, 0.f, 0.f), 0.05f, 0};
  Scene scene;
  scene.spheres.push_back(sphere);
  const auto cams = spiral_cameras(vga(), 30, 1.f, sphere.centre, -80.f, 80.f);
  const auto frames = render_all(scene, cams, 2e-3f);
  auto to_sphere = [&](const Eigen::Vector3f& p) {
    return std::abs((p - sphere.centre).norm() - sphere.radius);
  };
  // The per-frame error: the same samples (stride 2) back-projected without fusion.
  double frame_error = 0;
  std::size_t samples = 0;
  for (const DepthFrame& f : frames)
    for (int r = 0; r < f.height(); r += 2)
      for (int c = 0; c < f.width(); c += 2) {
        const float z = f.at(r, c);
        if (z <= 0.f) continue;
        frame_error += to_sphere(f.camera.X_WC * (z * f.camera.pixel_ray_C(r, c)));
        ++samples;
      }
  frame_error /= double(samples);
  ASSERT_GT(frame_error, 0.8e-3);  // the noise is really there

  const SurfelMap map = fuse(frames);
  expect_valid_map(map);
  EXPECT_GT(map.size(), 1000u);
  const auto e = surface_error(map.cloud, to_sphere);
  EXPECT_LT(e.mean, 3e-3);
  EXPECT_LT(e.mean, 0.7 * frame_error) << "frame error " << frame_error;
}

// ---- Stability ---------------------------------------------------------------------------------

TEST(SurfelFusion, SurfelsSeenOnceAreRemoved) {
  // A ball that is there in one frame only (someone's hand, a flying pixel blob) leaves nothing;
  // the table, seen in every frame, stays.
  Scene table;
  table.table = true;
  Scene with_ball = table;
  with_ball.spheres.push_back({Eigen::Vector3f(0.f, 0.f, 0.1f), 0.04f, 0});
  const auto cams = spiral_cameras(vga(), 6, 1.f, Eigen::Vector3f::Zero(), 40.f, 80.f);
  std::vector<DepthFrame> frames;
  for (std::size_t k = 0; k < cams.size(); ++k)
    frames.push_back(render(k == 2 ? with_ball : table, cams[k]));
  const SurfelMap map = fuse(frames);
  expect_valid_map(map);
  EXPECT_GT(map.size(), 10000u);
  for (std::size_t k = 0; k < map.size(); ++k) {
    ASSERT_LT(std::abs(map.cloud.positions[3 * k + 2]), 1e-3f) << "surfel " << k;
    ASSERT_GE(map.observations[k], 2);
    ASSERT_GE(map.confidence[k], 1.f);
  }
  // Kept with the rule off: the ball is then in the map.
  FusionOptions keep_all;
  keep_all.c_stable = 0.f;
  keep_all.min_observations = 0;
  const SurfelMap all = fuse(frames, keep_all);
  std::size_t ball = 0;
  for (std::size_t k = 0; k < all.size(); ++k) ball += all.cloud.positions[3 * k + 2] > 0.05f;
  EXPECT_GT(ball, 200u);
  // One frame alone is entirely unstable.
  EXPECT_EQ(fuse(std::span(frames).first(1)).size(), 0u);
  EXPECT_GT(fuse(std::span(frames).first(1), keep_all).size(), 10000u);
}

// ---- Ground truth ------------------------------------------------------------------------------

Scene two_spheres_on_table() {
  Scene s;
  s.table = true;
  s.spheres.push_back({Eigen::Vector3f(-0.08f, 0.f, 0.05f), 0.05f, 0});
  s.spheres.push_back({Eigen::Vector3f(0.08f, 0.02f, 0.04f), 0.04f, 1});
  return s;
}

TEST(SurfelFusion, GroundTruthIdsPropagate) {
  const Scene scene = two_spheres_on_table();
  const auto cams = spiral_cameras(vga(), 24, 0.8f, Eigen::Vector3f(0, 0, 0.04f), 25.f, 85.f);
  const SurfelMap map = fuse(render_all(scene, cams));
  expect_valid_map(map);
  ASSERT_TRUE(map.has_truth());
  ASSERT_EQ(map.object.size(), map.size());
  ASSERT_EQ(map.part.size(), map.size());
  std::size_t right_object = 0, right_part = 0, on_spheres[2] = {0, 0};
  for (std::size_t k = 0; k < map.size(); ++k) {
    const Eigen::Vector3f p = map.cloud.position(k);
    // The true surface: the nearest of table and spheres.
    std::int32_t object = -1, part = -1;
    float best = std::abs(p.z());
    for (const Sphere& s : scene.spheres) {
      const float d = std::abs((p - s.centre).norm() - s.radius);
      if (d < best) {
        best = d;
        object = s.object;
        part = p.z() > s.centre.z() ? 0 : 1;
      }
    }
    right_object += map.object[k] == object;
    right_part += map.object[k] == object && map.part[k] == part;
    if (object >= 0) ++on_spheres[object];
  }
  EXPECT_GT(on_spheres[0], 1000u);
  EXPECT_GT(on_spheres[1], 1000u);
  EXPECT_GT(double(right_object), 0.99 * map.size());
  EXPECT_GT(double(right_part), 0.99 * map.size());

  // Without ground truth the id planes stay empty; the geometry is the same.
  auto frames = render_all(scene, cams);
  for (DepthFrame& f : frames) f.object.clear(), f.part.clear();
  const SurfelMap plain = fuse(frames);
  EXPECT_FALSE(plain.has_truth());
  EXPECT_TRUE(plain.part.empty());
  EXPECT_EQ(plain.cloud.positions, map.cloud.positions);
}

// ---- Determinism and bad input -----------------------------------------------------------------

TEST(SurfelFusion, SameResultOnAnyThreadCount) {
  const auto cams = spiral_cameras(vga(), 10, 0.8f, Eigen::Vector3f(0, 0, 0.04f), 25.f, 85.f);
  const auto frames = render_all(two_spheres_on_table(), cams, 2e-3f);
  set_thread_count(1);
  const SurfelMap one = fuse(frames);
  set_thread_count(3);
  const SurfelMap three = fuse(frames);
  set_thread_count(0);
  const SurfelMap all = fuse(frames);
  for (const SurfelMap* m : {&three, &all}) {
    EXPECT_EQ(m->cloud.positions, one.cloud.positions);
    EXPECT_EQ(m->cloud.normals, one.cloud.normals);
    EXPECT_EQ(m->cloud.radii, one.cloud.radii);
    EXPECT_EQ(m->confidence, one.confidence);
    EXPECT_EQ(m->observations, one.observations);
    EXPECT_EQ(m->object, one.object);
    EXPECT_EQ(m->part, one.part);
  }
}

template <class F>
void expect_invalid(F&& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no exception, expected InvalidInput with \"" << needle << "\"";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(SurfelFusion, BadInput) {
  EXPECT_EQ(fuse({}).size(), 0u);

  Scene scene;
  scene.table = true;
  const auto cams = spiral_cameras(vga(), 3, 1.f, Eigen::Vector3f::Zero(), 50.f, 80.f);
  auto frames = render_all(scene, cams);
  {
    auto bad = frames;
    bad[2].depth.pop_back();
    expect_invalid([&] { fuse(bad); }, "frame 2: depth has 307199 values");
  }
  {
    auto bad = frames;
    bad[1].part.resize(10);
    expect_invalid([&] { fuse(bad); }, "frame 1: part ids");
  }
  {
    auto bad = frames;
    bad[0].camera.K.fx = 0.f;
    expect_invalid([&] { fuse(bad); }, "frame 0: focal length");
  }
  {
    auto bad = frames;
    bad[1].camera.X_WC.matrix()(0, 3) = std::numeric_limits<float>::quiet_NaN();
    expect_invalid([&] { fuse(bad); }, "frame 1: pose");
  }
  {
    FusionOptions o;
    o.pixel_stride = 0;
    expect_invalid([&] { fuse(frames, o); }, "pixel_stride");
    o = {};
    o.max_normal_angle_deg = 90.f;
    expect_invalid([&] { fuse(frames, o); }, "max_normal_angle_deg");
  }
  // NaN and inf depth read as no return: the same map as zeros there.
  {
    auto zeros = frames, nans = frames;
    for (std::size_t f = 0; f < frames.size(); ++f)
      for (std::size_t i = 0; i < frames[f].depth.size(); i += 3) {
        zeros[f].depth[i] = 0.f;
        nans[f].depth[i] = i % 2 ? std::numeric_limits<float>::quiet_NaN() : kInf;
      }
    const SurfelMap a = fuse(zeros), b = fuse(nans);
    EXPECT_GT(a.size(), 1000u);
    EXPECT_EQ(a.cloud.positions, b.cloud.positions);
    EXPECT_EQ(a.confidence, b.confidence);
  }
  // Frames of different sizes are fine.
  {
    Intrinsics small = vga();
    small.width = 320;
    small.height = 240;
    small.fx = small.fy = 262.5f;
    small.cx = 159.5f;
    small.cy = 119.5f;
    auto mixed = frames;
    for (const Camera& c : spiral_cameras(small, 3, 1.f, Eigen::Vector3f::Zero(), 45.f, 75.f))
      mixed.push_back(render(scene, c));
    const SurfelMap m = fuse(mixed);
    EXPECT_GT(m.size(), 1000u);
    for (std::size_t k = 0; k < m.size(); ++k)
      ASSERT_LT(std::abs(m.cloud.positions[3 * k + 2]), 1e-3f);
  }
}

}  // namespace
}  // namespace partgrasp
