// The simulated scan and the sensor model, checked against analytic depth of planes and boxes,
// the noise model's statistics, and determinism.
#include "partgrasp/pipeline/scan/scan_simulator.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>

#include <gtest/gtest.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/threads.hpp"
#include "partgrasp/pipeline/scan/depth_sensor.hpp"
#include "partgrasp/pipeline/scan/scan_path.hpp"
#include "partgrasp/pipeline/synth/scene_composer.hpp"

namespace partgrasp {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// A sensor at p_W looking straight down: x = +x_W, y = -y_W (image down), z = -z_W.
Eigen::Isometry3d looking_down(const Eigen::Vector3d& p_W) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  X.translation() = p_W;
  return X;
}

WorldMesh table_only(const Table& table) {
  WorldMesh w;
  w.mesh = table_mesh(table);
  w.face_object.assign(w.mesh.num_faces(), -1);
  w.face_part.assign(w.mesh.num_faces(), -1);
  return w;
}

// An axis-aligned box [lo, hi] as 12 outward triangles; the two top faces get part 1, the
// others part 0. Appended to `world` as object `object`.
void add_box(WorldMesh& world, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, int object) {
  TriMesh& m = world.mesh;
  const int base = int(m.vertices.size());
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(),
                            i & 4 ? hi.z() : lo.z());
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (int q = 0; q < 6; ++q) {
    const int* v = quads[q];
    for (const auto& tri : {std::array{v[0], v[1], v[2]}, std::array{v[0], v[2], v[3]}}) {
      m.faces.push_back({base + tri[0], base + tri[1], base + tri[2]});
      if (!m.face_labels.empty()) m.face_labels.push_back(-1);
      world.face_object.push_back(object);
      world.face_part.push_back(q == 1 ? 1 : 0);  // quad 1 is the top (z = hi.z)
    }
  }
}

DepthSensor ideal_sensor() {
  DepthSensor s;
  s.ideal = true;
  return s;
}

// A smaller image for the tests that need many frames.
DepthSensor small_sensor() {
  DepthSensor s;
  s.K.width = 160;
  s.K.height = 120;
  s.K.fx = s.K.fy = s.K.fx / 4;
  s.K.cx = 80;
  s.K.cy = 60;
  return s;
}

TEST(DepthSensor, DefaultsAreAstraLike) {
  const Intrinsics K = astra_s_intrinsics();
  EXPECT_EQ(K.width, 640);
  EXPECT_EQ(K.height, 480);
  EXPECT_NEAR(K.fx, 554.2563, 1e-3);
  EXPECT_EQ(K.fx, K.fy);
  EXPECT_EQ(K.cx, 320.f);
  EXPECT_EQ(K.cy, 240.f);
  const DepthSensor s;
  EXPECT_NEAR(s.sigma(0.4), 0.0012, 1e-15);
  EXPECT_NEAR(s.sigma(1.4), 0.0031, 1e-15);
  EXPECT_EQ(s.dropout_probability(std::cos(60 * kDeg)), 0.0);
  EXPECT_NEAR(s.dropout_probability(std::cos(77.5 * kDeg)), 0.5, 1e-9);
  EXPECT_EQ(s.dropout_probability(std::cos(86 * kDeg)), 1.0);
  EXPECT_NO_THROW(validate(s));
}

TEST(DepthSensor, ValidateNamesTheField) {
  const auto expect_field = [](DepthSensor s, const std::string& field) {
    try {
      validate(s);
      FAIL() << field;
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  DepthSensor s;
  s.max_range = 0.3;
  expect_field(s, "max_range");
  s = {};
  s.min_range = 0;
  expect_field(s, "min_range");
  s = {};
  s.noise_base = -1;
  expect_field(s, "noise_base");
  s = {};
  s.quantum = std::nan("");
  expect_field(s, "quantum");
  s = {};
  s.dropout_full_deg = 60;
  expect_field(s, "dropout_full_deg");
  s = {};
  s.K.fx = 0;
  expect_field(s, "K.fx");
  s = {};
  s.K.width = 0;
  expect_field(s, "image size");
}

TEST(SimulateScan, IdealTableDepthIsThePlaneAlongEachRay) {
  Table table;
  table.height = 0.1;
  const WorldMesh world = table_only(table);
  // An oblique sensor from the default path: the table top fills part of the image.
  Scene scene;
  scene.table = table;
  const std::vector<Eigen::Isometry3d> poses = {default_scan_path(scene)[3]};
  const auto frames = simulate_scan(world, poses, ideal_sensor());
  ASSERT_EQ(frames.size(), 1u);
  const DepthFrame& f = frames[0];
  ASSERT_EQ(f.depth.size(), f.pixels());
  ASSERT_EQ(f.object.size(), f.pixels());
  const Eigen::Isometry3d X = poses[0];
  int checked = 0;
  for (int r = 0; r < f.height(); ++r)
    for (int c = 0; c < f.width(); ++c) {
      EXPECT_EQ(f.object[std::size_t(r) * f.width() + c], -1);
      const Eigen::Vector3d d_C = f.camera.pixel_ray_C(r, c).cast<double>();  // z = 1
      const Eigen::Vector3d d_W = X.linear() * d_C;
      if (!(d_W.z() < 0)) continue;
      const double t = (table.height - X.translation().z()) / d_W.z();  // = sensor z
      const Eigen::Vector3d p = X.translation() + t * d_W;
      // Well inside the top: the ray meets nothing before it.
      if (std::abs(p.x()) > table.size.x() / 2 - 2e-3 ||
          std::abs(p.y()) > table.size.y() / 2 - 2e-3)
        continue;
      const double expected = (t >= 0.35 && t <= 2.0) ? t : 0.0;
      EXPECT_NEAR(f.at(r, c), expected, 1e-4) << r << " " << c;
      ++checked;
    }
  EXPECT_GT(checked, 100000);
}

TEST(SimulateScan, IdealBoxTopDepthAndGroundTruth) {
  Table table;
  table.size = {2.0, 2.0};
  WorldMesh world = table_only(table);
  add_box(world, {-0.05f, -0.04f, 0.f}, {0.05f, 0.04f, 0.12f}, 0);
  const double h = 0.8;
  const std::vector<Eigen::Isometry3d> poses = {looking_down({0.01, 0.02, h})};
  const auto frames = simulate_scan(world, poses, ideal_sensor());
  const DepthFrame& f = frames[0];
  int on_top = 0, on_table = 0;
  for (int r = 0; r < f.height(); ++r)
    for (int c = 0; c < f.width(); ++c) {
      const std::size_t px = std::size_t(r) * f.width() + c;
      const Eigen::Vector3d d_W = poses[0].linear() * f.camera.pixel_ray_C(r, c).cast<double>();
      const Eigen::Vector3d top = poses[0].translation() + (h - 0.12) * d_W;
      const Eigen::Vector3d ground = poses[0].translation() + h * d_W;
      if (std::abs(top.x()) < 0.05 - 1e-3 && std::abs(top.y()) < 0.04 - 1e-3) {
        EXPECT_NEAR(f.depth[px], h - 0.12, 1e-4);
        EXPECT_EQ(f.object[px], 0);
        EXPECT_EQ(f.part[px], 1);
        ++on_top;
      } else if (std::abs(ground.x()) > 0.05 + 0.02 || std::abs(ground.y()) > 0.04 + 0.02) {
        // Beyond the box's shadow (the box is 0.12 high): the table, no object.
        EXPECT_NEAR(f.depth[px], h, 1e-4);
        EXPECT_EQ(f.object[px], -1);
        EXPECT_EQ(f.part[px], -1);
        ++on_table;
      }
      if (f.object[px] == 0) {
        EXPECT_GE(f.part[px], 0);
      }
    }
  EXPECT_GT(on_top, 5000);
  EXPECT_GT(on_table, 100000);
}

TEST(SimulateScan, RangeLimitsGiveNoReturn) {
  Table table;
  table.size = {10.0, 10.0};
  const WorldMesh world = table_only(table);
  const std::vector<Eigen::Isometry3d> poses = {looking_down({0, 0, 0.3}),
                                                looking_down({0, 0, 2.5})};
  for (bool ideal : {true, false}) {
    DepthSensor s;
    s.ideal = ideal;
    for (const DepthFrame& f : simulate_scan(world, poses, s))
      EXPECT_EQ(std::count(f.depth.begin(), f.depth.end(), 0.f), std::ptrdiff_t(f.pixels()));
  }
}

TEST(SimulateScan, NoiseOfAFlatPlaneAtOneMetreMatchesSigma) {
  Table table;
  table.size = {10.0, 10.0};
  const WorldMesh world = table_only(table);
  const std::vector<Eigen::Isometry3d> poses = {looking_down({0, 0, 1.0})};
  DepthSensor s;  // defaults: noise, dropout, 1 mm steps
  s.seed = 7;
  const DepthFrame f = simulate_scan(world, poses, s)[0];
  double sum = 0, sum2 = 0;
  for (float z : f.depth) {
    ASSERT_GT(z, 0.f);  // incidence <= 36°: no dropout
    // On the 1 mm grid.
    EXPECT_NEAR(z * 1000.0, std::round(z * 1000.0), 1e-3);
    sum += z - 1.0;
    sum2 += (z - 1.0) * (z - 1.0);
  }
  const double n = double(f.depth.size());
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  const double sigma = s.sigma(1.0);  // 1.884 mm
  EXPECT_NEAR(sd, sigma, 0.2 * sigma);
  EXPECT_NEAR(sd, std::sqrt(sigma * sigma + 1e-6 / 12), 0.03 * sigma);  // + quantisation
  EXPECT_LT(std::abs(mean), 1e-4);
  EXPECT_TRUE(std::all_of(f.object.begin(), f.object.end(), [](int o) { return o == -1; }));
}

TEST(SimulateScan, DropoutOnlyAtGrazingIncidence) {
  Table table;
  table.size = {20.0, 20.0};
  const WorldMesh world = table_only(table);
  // Sensors looking along +y, tilted down: low over the table and nearly horizontal (incidence
  // ~55° to 90°: 70° at 0.27 m, 85° at 1.14 m away) and higher and steeper (~37° to 83°).
  const auto sensor_at = [](double height, double tilt_deg) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() =
        Eigen::AngleAxisd(-(90 + tilt_deg) * kDeg, Eigen::Vector3d::UnitX()).toRotationMatrix();
    X.translation() = Eigen::Vector3d(0, 0, height);
    return X;
  };
  const std::vector<Eigen::Isometry3d> poses = {sensor_at(0.1, 12), sensor_at(0.5, 30)};
  ASSERT_LT(
      (poses[0].linear().col(2) - Eigen::Vector3d(0, std::cos(12 * kDeg), -std::sin(12 * kDeg)))
          .norm(),
      1e-9);
  DepthSensor noisy;
  noisy.seed = 3;
  const auto ideal = simulate_scan(world, poses, ideal_sensor());
  const auto noisy_frames = simulate_scan(world, poses, noisy);
  int low = 0, high = 0, mid = 0, mid_dropped = 0;
  double mid_p = 0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const DepthFrame& f = noisy_frames[i];
    for (int r = 0; r < f.height(); ++r)
      for (int c = 0; c < f.width(); ++c) {
        const float z = ideal[i].at(r, c);
        if (!(z > 0.45f && z < 1.8f)) continue;  // away from the range limits
        const Eigen::Vector3d d_W = poses[i].linear() * f.camera.pixel_ray_C(r, c).cast<double>();
        const double angle = std::acos(std::abs(d_W.z()) / d_W.norm()) / kDeg;
        const bool dropped = f.at(r, c) == 0.f;
        if (angle < 69.9) {
          EXPECT_FALSE(dropped) << angle;
          ++low;
        } else if (angle > 85.1) {
          EXPECT_TRUE(dropped) << angle;
          ++high;
        } else if (angle > 70.1 && angle < 84.9) {
          ++mid;
          mid_dropped += dropped;
          mid_p += noisy.dropout_probability(std::cos(angle * kDeg));
        }
      }
  }
  ASSERT_GT(low, 1000);
  ASSERT_GT(high, 1000);
  ASSERT_GT(mid, 10000);
  EXPECT_NEAR(double(mid_dropped) / mid, mid_p / mid, 0.02);
}

TEST(SimulateScan, DeterministicAcrossThreadsAndSeeded) {
  ComposeOptions options;
  options.object_count = 2;
  options.seed = 11;
  const Scene scene = compose_scene(options);
  const WorldMesh world = scene_world_mesh(scene, ".");
  const auto all = default_scan_path(scene);
  const std::vector<Eigen::Isometry3d> poses(all.begin(), all.begin() + 6);
  DepthSensor s = small_sensor();
  s.seed = 5;
  set_thread_count(1);
  const auto one = simulate_scan(world, poses, s);
  set_thread_count(2);
  const auto two = simulate_scan(world, poses, s);
  set_thread_count(0);
  ASSERT_EQ(one.size(), two.size());
  for (std::size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].depth, two[i].depth);
    EXPECT_EQ(one[i].object, two[i].object);
    EXPECT_EQ(one[i].part, two[i].part);
    EXPECT_TRUE(one[i].camera.X_WC.isApprox(poses[i].cast<float>()));
  }
  // A prefix of the path gives the prefix of the frames.
  const std::vector<Eigen::Isometry3d> prefix(poses.begin(), poses.begin() + 2);
  const auto head = simulate_scan(world, prefix, s);
  EXPECT_EQ(head[1].depth, one[1].depth);
  // Another seed, other noise.
  s.seed = 6;
  const auto other = simulate_scan(world, poses, s);
  EXPECT_NE(other[0].depth, one[0].depth);
}

TEST(SimulateScan, FullDefaultScanSeesEveryObjectFromAllAround) {
  ComposeOptions options;
  options.object_count = 2;
  options.seed = 4;
  const Scene scene = compose_scene(options);
  const auto frames = simulate_scene_scan(scene, ".", small_sensor());
  ASSERT_EQ(frames.size(), default_scan_path(scene).size());
  for (std::size_t o = 0; o < scene.objects.size(); ++o) {
    const Eigen::Vector3d c = scene.objects[o].X_WO.translation();
    std::vector<double> azimuths;
    std::set<int> parts;
    for (const DepthFrame& f : frames) {
      std::ptrdiff_t n = 0;
      for (std::size_t p = 0; p < f.pixels(); ++p)
        if (f.object[p] == int(o)) ++n, parts.insert(f.part[p]);
      if (n < 20) continue;
      const Eigen::Vector3f d = f.camera.centre_W() - c.cast<float>();
      azimuths.push_back(std::atan2(d.y(), d.x()) / kDeg);
    }
    ASSERT_GE(azimuths.size(), 2u) << o;
    std::sort(azimuths.begin(), azimuths.end());
    double gap = 360 - (azimuths.back() - azimuths.front());
    for (std::size_t i = 1; i < azimuths.size(); ++i)
      gap = std::max(gap, azimuths[i] - azimuths[i - 1]);
    EXPECT_LT(gap, 150.0) << scene.objects[o].name;
    EXPECT_EQ(parts.size(), scene.objects[o].parts.size()) << scene.objects[o].name;
  }
  // 50 % of the scan is its first half.
  const auto half = simulate_scene_scan(scene, ".", small_sensor(), 0.5);
  ASSERT_EQ(half.size(), (frames.size() + 1) / 2);
  EXPECT_EQ(half.back().depth, frames[half.size() - 1].depth);
}

TEST(SimulateScan, BadInputIsRefused) {
  WorldMesh world = table_only(Table{});
  const std::vector<Eigen::Isometry3d> ok = {looking_down({0, 0, 1})};
  world.face_part.pop_back();
  EXPECT_THROW(simulate_scan(world, ok, ideal_sensor()), InvalidInput);
  world = table_only(Table{});
  world.face_object.push_back(0);
  try {
    simulate_scan(world, ok, ideal_sensor());
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("face_object"), std::string::npos) << e.what();
  }
  world = table_only(Table{});
  std::vector<Eigen::Isometry3d> bad = {ok[0], ok[0]};
  bad[1].linear() *= 2;
  try {
    simulate_scan(world, bad, ideal_sensor());
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("pose 1"), std::string::npos) << e.what();
  }
  DepthSensor s;
  s.min_range = -1;
  EXPECT_THROW(simulate_scan(world, ok, s), InvalidInput);
}

}  // namespace
}  // namespace partgrasp
