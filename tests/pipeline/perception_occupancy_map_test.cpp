// OccupancyMap on analytic frames of a box on a table: free, occupied and unknown where the
// geometry says, clear_near against a brute-force distance test, .bt round trips and bad files,
// the workspace crop, and the same map on any thread count.
#include "partgrasp/pipeline/perception/occupancy_map.hpp"

#include <cmath>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/threads.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

constexpr float kRes = 0.02f;
// The table top z = 0.01 and the box faces lie on voxel centres (voxels are [0.02 k, 0.02 k +
// 0.02)), so no return falls on a voxel boundary.
constexpr float kTableZ = 0.01f;
constexpr float kTableHalf = 0.5f;
const Eigen::Vector3f kBoxMin(-0.09f, -0.09f, kTableZ);
const Eigen::Vector3f kBoxMax(0.11f, 0.11f, 0.21f);

// Ray parameter of the first hit with the box (slab test), or +inf.
float hit_box(const Eigen::Vector3f& o, const Eigen::Vector3f& d) {
  float t0 = 0.f, t1 = std::numeric_limits<float>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12f) {
      if (o[a] < kBoxMin[a] || o[a] > kBoxMax[a]) return std::numeric_limits<float>::infinity();
      continue;
    }
    float ta = (kBoxMin[a] - o[a]) / d[a], tb = (kBoxMax[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 <= t1 && t0 > 0.f ? t0 : std::numeric_limits<float>::infinity();
}

// Ray parameter of the hit with the table top (|x|, |y| <= 0.5), or +inf.
float hit_table(const Eigen::Vector3f& o, const Eigen::Vector3f& d) {
  if (std::abs(d.z()) < 1e-12f) return std::numeric_limits<float>::infinity();
  const float t = (kTableZ - o.z()) / d.z();
  if (t <= 0.f) return std::numeric_limits<float>::infinity();
  const Eigen::Vector3f p = o + t * d;
  if (std::abs(p.x()) > kTableHalf || std::abs(p.y()) > kTableHalf)
    return std::numeric_limits<float>::infinity();
  return t;
}

// Depth along the camera z axis: the ray direction has camera z = 1, so t is that depth.
DepthFrame render(const Camera& cam) {
  DepthFrame f;
  f.camera = cam;
  f.depth.assign(f.pixels(), 0.f);
  const Eigen::Vector3f o = cam.centre_W();
  for (int r = 0; r < f.height(); ++r)
    for (int c = 0; c < f.width(); ++c) {
      const Eigen::Vector3f d = cam.X_WC.linear() * cam.pixel_ray_C(r, c);
      const float t = std::min(hit_box(o, d), hit_table(o, d));
      if (std::isfinite(t)) f.depth[std::size_t(r) * f.width() + c] = t;
    }
  return f;
}

Intrinsics intrinsics(int w, int h) {
  Intrinsics K;
  K.width = w;
  K.height = h;
  K.fx = K.fy = 525.f * float(w) / 640.f;
  K.cx = 0.5f * float(w);
  K.cy = 0.5f * float(h);
  return K;
}

// `n` cameras on a circle 0.8 m out and 0.7 m up, all looking at the box.
std::vector<DepthFrame> frames(int n, int w, int h) {
  std::vector<DepthFrame> out;
  for (int i = 0; i < n; ++i) {
    const float a = 2.f * float(M_PI) * float(i) / float(n);
    const Eigen::Vector3f eye(0.8f * std::cos(a), 0.8f * std::sin(a), 0.7f);
    out.push_back(render(look_at(intrinsics(w, h), eye, Eigen::Vector3f(0.01f, 0.01f, 0.1f))));
  }
  return out;
}

float box_distance(const Eigen::Vector3f& p) {
  const Eigen::Vector3f q = (p.cwiseMax(kBoxMin).cwiseMin(kBoxMax) - p);
  return q.norm();
}

class OccupancyMapTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    views = new std::vector<DepthFrame>(frames(8, 160, 120));
    map = new OccupancyMap();
    InsertOptions o;
    o.stride = 1;
    map->insert(*views, o);
  }
  static void TearDownTestSuite() {
    delete map;
    delete views;
  }
  static std::vector<DepthFrame>* views;
  static OccupancyMap* map;
};
std::vector<DepthFrame>* OccupancyMapTest::views = nullptr;
OccupancyMap* OccupancyMapTest::map = nullptr;

TEST_F(OccupancyMapTest, VisibleFacesAreOccupied) {
  for (std::size_t i = 0; i < views->size(); ++i) {
    const DepthFrame& f = (*views)[i];
    const Camera& cam = f.camera;
    int checked = 0;
    for (int r = 0; r < f.height(); r += 7)
      for (int c = 0; c < f.width(); c += 7) {
        const Eigen::Vector3f d = cam.X_WC.linear() * cam.pixel_ray_C(r, c);
        const float tb = hit_box(cam.centre_W(), d);
        if (!std::isfinite(tb) || tb > hit_table(cam.centre_W(), d)) continue;
        const Eigen::Vector3f p = cam.centre_W() + tb * d;
        EXPECT_EQ(map->state(p), VoxelState::occupied)
            << "view " << i << " pixel " << r << "," << c;
        ++checked;
      }
    EXPECT_GT(checked, 20) << "view " << i;
  }
  EXPECT_EQ(map->state({0.01f, 0.01f, 0.21f}), VoxelState::occupied);  // top face centre
}

TEST_F(OccupancyMapTest, SpaceBetweenSensorAndTableIsFree) {
  int checked = 0;
  for (const DepthFrame& f : *views) {
    const Camera& cam = f.camera;
    for (int r = 0; r < f.height(); r += 5)
      for (int c = 0; c < f.width(); c += 5) {
        const Eigen::Vector3f d = cam.X_WC.linear() * cam.pixel_ray_C(r, c);
        const float tt = hit_table(cam.centre_W(), d);
        if (!std::isfinite(tt) || hit_box(cam.centre_W(), d) < tt) continue;
        for (float s : {0.2f, 0.5f, 0.85f}) {
          const Eigen::Vector3f p = cam.centre_W() + s * tt * d;
          // Away from every surface by two voxels, so no hit can share its voxel.
          if (box_distance(p) < 2 * kRes || p.z() < kTableZ + 2 * kRes) continue;
          EXPECT_EQ(map->state(p), VoxelState::free) << p.transpose();
          ++checked;
        }
      }
  }
  EXPECT_GT(checked, 1000);
}

TEST_F(OccupancyMapTest, HiddenSpaceIsUnknown) {
  // Inside the box, far from the faces; under the table; the table under the box.
  for (const Eigen::Vector3f& p :
       {Eigen::Vector3f(0.01f, 0.01f, 0.11f), Eigen::Vector3f(0.03f, -0.01f, 0.09f),
        Eigen::Vector3f(0.3f, 0.3f, -0.05f), Eigen::Vector3f(-0.2f, 0.1f, -0.03f),
        Eigen::Vector3f(0.01f, 0.01f, 0.01f), Eigen::Vector3f(2.f, 2.f, 2.f)})
    EXPECT_EQ(map->state(p), VoxelState::unknown) << p.transpose();
  // Every voxel of the box's core (2 voxels in from every face) is unknown.
  WorldBox core{kBoxMin + Eigen::Vector3f::Constant(0.05f),
                kBoxMax - Eigen::Vector3f::Constant(0.05f)};
  const VoxelCentres unknown = map->voxel_centres(VoxelState::unknown, core);
  EXPECT_EQ(unknown.centres_W.size(), 5u * 5u * 5u);  // centres -0.03 ... 0.05, 0.07 ... 0.15
  EXPECT_TRUE(map->voxel_centres(VoxelState::occupied, core).centres_W.empty());
  EXPECT_TRUE(map->voxel_centres(VoxelState::free, core).centres_W.empty());
  EXPECT_FLOAT_EQ(unknown.voxel_size, kRes);
}

TEST_F(OccupancyMapTest, CountsAgreeWithVoxelEnumeration) {
  const OccupancyCounts c = map->counts();
  EXPECT_GT(c.occupied, 500u);
  EXPECT_GT(c.free, 10000u);
  EXPECT_LE(c.occupied_leaves, c.occupied);
  // Every mapped voxel lies in this box (cameras within 0.9 m, table within 0.5 m).
  WorldBox all{Eigen::Vector3f(-1.f, -1.f, -0.1f), Eigen::Vector3f(1.f, 1.f, 0.8f)};
  EXPECT_EQ(map->voxel_centres(VoxelState::occupied, all).centres_W.size(), c.occupied);
  EXPECT_EQ(map->voxel_centres(VoxelState::free, all).centres_W.size(), c.free);
  for (const Eigen::Vector3f& p : map->voxel_centres(VoxelState::occupied, all).centres_W) {
    // Occupied only at the surfaces: within a voxel diagonal of the table top or the box.
    const bool near_table = std::abs(p.z() - kTableZ) < kRes;
    ASSERT_TRUE(near_table || box_distance(p) < 0.6f * kRes * std::sqrt(3.f)) << p.transpose();
  }
}

TEST_F(OccupancyMapTest, ClearNearFreesExactlyTheVoxelsNearTheCloud) {
  SurfelCloud cloud;  // a few points on and around the box top
  for (float x = -0.09f; x <= 0.11f; x += 0.013f)
    for (float y = -0.09f; y <= 0.11f; y += 0.017f)
      cloud.push_back({x, y, 0.21f}, Eigen::Vector3f::UnitZ(), 0.005f);
  cloud.push_back({0.013f, 0.004f, 0.137f}, Eigen::Vector3f::UnitZ(), 0.005f);
  OccupancyMap cleared = *map;
  const float dist = 2 * kRes;
  const std::size_t n = cleared.clear_near(cloud);
  WorldBox region{Eigen::Vector3f(-0.3f, -0.3f, -0.1f), Eigen::Vector3f(0.3f, 0.3f, 0.4f)};
  std::size_t near = 0, borderline = 0;
  for (VoxelState s : {VoxelState::free, VoxelState::occupied, VoxelState::unknown}) {
    for (const Eigen::Vector3f& c : map->voxel_centres(s, region).centres_W) {
      float best = std::numeric_limits<float>::infinity();
      for (std::size_t i = 0; i < cloud.size(); ++i)
        best = std::min(best, (cloud.position(i) - c).norm());
      if (best < dist - 1e-5f) {
        ++near;
        EXPECT_EQ(cleared.state(c), VoxelState::free) << c.transpose();
      } else if (best > dist + 1e-5f) {
        EXPECT_EQ(cleared.state(c), s) << c.transpose();
      } else {
        ++borderline;  // at the distance up to rounding: either way is right
      }
    }
  }
  EXPECT_GE(n, near);
  EXPECT_LE(n, near + borderline);
  EXPECT_GT(near, 300u);
  EXPECT_EQ(map->state({0.01f, 0.01f, 0.21f}), VoxelState::occupied);  // the copy is deep
  EXPECT_EQ(cleared.state({0.01f, 0.01f, 0.21f}), VoxelState::free);
  EXPECT_EQ(cleared.state({-0.03f, -0.03f, 0.07f}), VoxelState::unknown);  // far from all
  EXPECT_EQ(cleared.clear_near(SurfelCloud{}), 0u);
}

TEST_F(OccupancyMapTest, BtRoundTripKeepsEveryState) {
  test::TempDir dir("occupancy-map");
  const auto path = dir / "map.bt";
  map->write_bt(path);
  const OccupancyMap back = OccupancyMap::read_bt(path);
  EXPECT_FLOAT_EQ(back.resolution(), kRes);
  const OccupancyCounts a = map->counts(), b = back.counts();
  EXPECT_EQ(a.occupied, b.occupied);
  EXPECT_EQ(a.free, b.free);
  WorldBox all{Eigen::Vector3f(-1.f, -1.f, -0.1f), Eigen::Vector3f(1.f, 1.f, 0.8f)};
  for (VoxelState s : {VoxelState::free, VoxelState::occupied})
    EXPECT_EQ(map->voxel_centres(s, all).centres_W, back.voxel_centres(s, all).centres_W);
  // Nothing but the target is left in the folder (the temporary was renamed).
  int files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 1);
  // A second write-read gives the same bytes.
  back.write_bt(dir / "again.bt");
  std::ifstream f1(path, std::ios::binary), f2(dir / "again.bt", std::ios::binary);
  std::stringstream s1, s2;
  s1 << f1.rdbuf();
  s2 << f2.rdbuf();
  EXPECT_EQ(s1.str(), s2.str());
}

void expect_parse_error(const std::filesystem::path& path, const std::string& fragment) {
  try {
    OccupancyMap::read_bt(path);
    ADD_FAILURE() << "no ParseError for " << path;
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), path.string());
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST_F(OccupancyMapTest, BadBtFilesAreParseErrors) {
  test::TempDir dir("occupancy-map-bad");
  expect_parse_error(dir / "missing.bt", "cannot open");
  test::write_text(dir / "text.bt", "hello\nworld\n");
  expect_parse_error(dir / "text.bt", "not an OctoMap .bt file");
  const std::string head = "# Octomap OcTree binary file\n";
  test::write_text(dir / "id.bt", head + "id ColorOcTree\nsize 1\nres 0.02\ndata\n\x01\x00");
  expect_parse_error(dir / "id.bt", "expected 'OcTree'");
  test::write_text(dir / "res.bt", head + "id OcTree\nsize 1\nres -1\ndata\n");
  expect_parse_error(dir / "res.bt", "res");
  test::write_text(dir / "nodata.bt", head + "id OcTree\nsize 1\nres 0.02\n");
  expect_parse_error(dir / "nodata.bt", "data");

  // A real file cut short, and one whose header lies about the node count.
  map->write_bt(dir / "good.bt");
  std::ifstream in(dir / "good.bt", std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string good = ss.str();
  test::write_text(dir / "cut.bt", good.substr(0, good.size() / 2));
  expect_parse_error(dir / "cut.bt", "truncated");
  std::string lying = good;
  const auto at = lying.find("size ");
  lying.insert(at + 5, "1");
  test::write_text(dir / "size.bt", lying);
  expect_parse_error(dir / "size.bt", "nodes");
  // An all-"has children" stream would nest deeper than OctoMap's 16 levels.
  test::write_text(dir / "deep.bt",
                   head + "id OcTree\nsize 99\nres 0.02\ndata\n" + std::string(64, '\xff'));
  expect_parse_error(dir / "deep.bt", "depth");
}

TEST_F(OccupancyMapTest, WorkspaceCropIsRespected) {
  OccupancyMapOptions o;
  o.workspace_W =
      WorldBox{Eigen::Vector3f(-0.2f, -0.2f, -0.05f), Eigen::Vector3f(0.25f, 0.2f, 0.5f)};
  OccupancyMap cropped(o);
  InsertOptions io;
  io.stride = 1;
  cropped.insert(*views, io);
  WorldBox all{Eigen::Vector3f(-1.f, -1.f, -0.2f), Eigen::Vector3f(1.f, 1.f, 0.8f)};
  std::size_t inside = 0, differ = 0;
  for (VoxelState s : {VoxelState::free, VoxelState::occupied}) {
    for (const Eigen::Vector3f& c : cropped.voxel_centres(s, all).centres_W) {
      ASSERT_TRUE((c.array() >= o.workspace_W->min_W.array()).all() &&
                  (c.array() <= o.workspace_W->max_W.array()).all())
          << c.transpose();
    }
    // Inside the box, the crop changes nothing: rays from outside are clipped, not dropped.
    for (const Eigen::Vector3f& c : map->voxel_centres(s, *o.workspace_W).centres_W) {
      ++inside;
      differ += cropped.state(c) != s;
    }
  }
  EXPECT_GT(inside, 1000u);
  EXPECT_LE(differ, inside / 1000) << differ << " of " << inside;
  EXPECT_EQ(map->state({0.4f, 0.f, 0.3f}), VoxelState::free);
  EXPECT_EQ(cropped.state({0.4f, 0.f, 0.3f}), VoxelState::unknown);
  EXPECT_EQ(cropped.state({0.01f, 0.01f, 0.21f}), VoxelState::occupied);
}

TEST_F(OccupancyMapTest, NoReturnPixels) {
  // A frame looking past the table edge: pixels with no return change nothing by default and
  // clear space up to max_range when asked to.
  DepthFrame f = render(look_at(intrinsics(80, 60), Eigen::Vector3f(0.f, -0.4f, 0.3f),
                                Eigen::Vector3f(0.f, 1.f, 0.3f)));
  InsertOptions io;
  io.stride = 1;
  io.max_range = 1.0f;
  const Eigen::Vector3f ahead(0.f, 0.2f, 0.3f);  // on the principal ray, nothing there
  OccupancyMap plain;
  plain.insert(f, io);
  EXPECT_EQ(plain.state(ahead), VoxelState::unknown);
  io.no_return_is_free = true;
  OccupancyMap cleared;
  cleared.insert(f, io);
  EXPECT_EQ(cleared.state(ahead), VoxelState::free);
  EXPECT_EQ(cleared.state({0.f, 0.7f, 0.3f}), VoxelState::unknown);  // beyond max_range
}

TEST(OccupancyMap, SameMapOnAnyThreadCount) {
  const std::vector<DepthFrame> v = frames(6, 96, 72);
  std::string bytes[2];
  test::TempDir dir("occupancy-threads");
  const int counts[2] = {1, 3};
  for (int k = 0; k < 2; ++k) {
    set_thread_count(counts[k]);
    OccupancyMap m;
    InsertOptions io;
    io.stride = 1;
    m.insert(v, io);
    const auto path = dir / ("m" + std::to_string(k) + ".bt");
    m.write_bt(path);
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    bytes[k] = ss.str();
  }
  set_thread_count(0);
  EXPECT_EQ(bytes[0], bytes[1]);
  // Frame by frame gives the same map as the batch call.
  OccupancyMap one_by_one, batch;
  for (const DepthFrame& f : v) one_by_one.insert(f);
  batch.insert(v);
  const OccupancyCounts a = one_by_one.counts(), b = batch.counts();
  EXPECT_EQ(a.occupied, b.occupied);
  EXPECT_EQ(a.free, b.free);
}

TEST(OccupancyMap, InvalidInput) {
  EXPECT_THROW(OccupancyMap(OccupancyMapOptions{0.f, std::nullopt}), InvalidInput);
  EXPECT_THROW(OccupancyMap(OccupancyMapOptions{
                   0.02f, WorldBox{Eigen::Vector3f(1, 0, 0), Eigen::Vector3f(0, 1, 1)}}),
               InvalidInput);
  OccupancyMap m;
  DepthFrame f;
  f.camera.K = intrinsics(8, 6);
  f.depth.assign(10, 1.f);
  try {
    m.insert(f);
    ADD_FAILURE();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("expected W*H = 48"), std::string::npos) << e.what();
  }
  f.depth.assign(48, 1.f);
  InsertOptions io;
  io.stride = 0;
  EXPECT_THROW(m.insert(f, io), InvalidInput);
  SurfelCloud bad;
  bad.push_back({std::nanf(""), 0.f, 0.f}, Eigen::Vector3f::UnitZ(), 0.01f);
  EXPECT_THROW(m.clear_near(bad), InvalidInput);
  EXPECT_THROW(m.voxel_centres(VoxelState::free, WorldBox{Eigen::Vector3f::Constant(-100.f),
                                                          Eigen::Vector3f::Constant(100.f)}),
               InvalidInput);
}

}  // namespace
}  // namespace partgrasp
