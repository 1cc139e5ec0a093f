// MujocoOffscreenRenderer (pipeline/src/execution/mujoco_render.hpp): MuJoCo's renderer in a
// windowless EGL context. A grey floor and a red box above it, seen from above. EGL must work on
// the CI machines (Mesa's llvmpipe): a renderer that throws Unavailable fails these tests unless
// PARTGRASP_ALLOW_NO_EGL=1, which turns them into skips.
#include "execution/mujoco_render.hpp"

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "partgrasp/engine/camera.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/projector.hpp"
#include "partgrasp/engine/surfel_cloud.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

bool allow_no_egl() {
  const char* v = std::getenv("PARTGRASP_ALLOW_NO_EGL");
  return v && std::string(v) == "1";
}

// A grey plane at z = 0 and a red 0.2 m cube centred at z = 0.3 on a free joint; no cameras,
// no lights but MuJoCo's headlight. The offscreen buffer is 640 x 480.
constexpr const char* kSceneXml = R"xml(
<mujoco model="render_test">
  <visual>
    <global offwidth="640" offheight="480"/>
  </visual>
  <worldbody>
    <geom name="floor" type="plane" size="2 2 0.1" rgba="0.5 0.5 0.5 1"/>
    <body name="box" pos="0 0 0.3">
      <freejoint name="box_joint"/>
      <geom name="box" type="box" size="0.1 0.1 0.1" rgba="1 0 0 1"/>
    </body>
  </worldbody>
</mujoco>
)xml";

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};

// The test scene, loaded from a temporary file, with mj_forward run.
struct Scene {
  std::unique_ptr<mjModel, ModelDeleter> model;
  std::unique_ptr<mjData, DataDeleter> data;

  Scene() {
    const test::TempDir dir("partgrasp-mujoco-render");
    const std::filesystem::path path = dir / "scene.xml";
    test::write_text(path, kSceneXml);
    char error[1000] = "";
    model.reset(mj_loadXML(path.c_str(), nullptr, error, sizeof error));
    if (!model) {
      ADD_FAILURE() << "mj_loadXML: " << error;
      return;
    }
    data.reset(mj_makeData(model.get()));
    mj_forward(model.get(), data.get());
  }

  // Puts the box's centre at (x, y, z) and runs mj_forward.
  void place_box(double x, double y, double z) {
    mjModel* m = model.get();
    const int qpos = m->jnt_qposadr[mj_name2id(m, mjOBJ_JOINT, "box_joint")];
    data->qpos[qpos + 0] = x;  // free joint: x y z, then the quaternion
    data->qpos[qpos + 1] = y;
    data->qpos[qpos + 2] = z;
    mj_forward(m, data.get());
  }
};

// Straight down at the box from 1.5 m: the box fills the centre of the picture, the floor the
// corners.
MujocoCamera camera_above() {
  MujocoCamera camera;
  camera.lookat = {0, 0, 0.3};
  camera.distance = 1.5;
  camera.azimuth_deg = 90;
  camera.elevation_deg = -89;
  return camera;
}

bool red_dominant(const std::uint8_t* p) {
  return p[0] > 100 && p[0] > 2 * p[1] + 20 && p[0] > 2 * p[2] + 20;
}
std::string rgb_text(const std::uint8_t* p) {
  return std::to_string(p[0]) + "," + std::to_string(p[1]) + "," + std::to_string(p[2]);
}

// Fails (or, with PARTGRASP_ALLOW_NO_EGL=1, skips) the test when the renderer throws
// Unavailable; otherwise sets `var`.
#define PARTGRASP_REQUIRE_RENDERER(var, model, w, h)                              \
  std::unique_ptr<MujocoOffscreenRenderer> var;                                   \
  try {                                                                           \
    var = std::make_unique<MujocoOffscreenRenderer>(model, w, h);                 \
  } catch (const Unavailable& e) {                                                \
    if (allow_no_egl())                                                           \
      GTEST_SKIP() << "EGL unavailable (PARTGRASP_ALLOW_NO_EGL=1): " << e.what(); \
    FAIL() << "MujocoOffscreenRenderer threw Unavailable: " << e.what()           \
           << " (set PARTGRASP_ALLOW_NO_EGL=1 to skip on a machine without EGL)"; \
  }

TEST(MujocoRender, BoxFromAboveIsRedOnTheGreyFloor) {
  Scene scene;
  ASSERT_TRUE(scene.model);
  PARTGRASP_REQUIRE_RENDERER(renderer, scene.model.get(), 640, 480);
  EXPECT_EQ(renderer->width(), 640);
  EXPECT_EQ(renderer->height(), 480);

  const auto start = std::chrono::steady_clock::now();
  const RgbImage image = renderer->render(scene.data.get(), camera_above());
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  std::cout << "one 640x480 frame: " << ms << " ms\n";

  ASSERT_EQ(image.width, 640);
  ASSERT_EQ(image.height, 480);
  ASSERT_EQ(image.rgb.size(), std::size_t(640) * 480 * 3);
  const std::uint8_t* centre = image.at(240, 320);
  EXPECT_TRUE(red_dominant(centre)) << "centre pixel " << rgb_text(centre);
  for (const auto& [row, col] : {std::pair{5, 5}, {5, 634}, {474, 5}, {474, 634}}) {
    const std::uint8_t* corner = image.at(row, col);
    EXPECT_FALSE(red_dominant(corner))
        << "corner " << row << "," << col << ": " << rgb_text(corner);
    // The lit grey floor, not the black of an empty view: a grey with near-equal channels.
    EXPECT_GT(int(corner[0]), 20) << rgb_text(corner);
    EXPECT_LT(std::abs(int(corner[0]) - int(corner[1])), 30) << rgb_text(corner);
    EXPECT_LT(std::abs(int(corner[1]) - int(corner[2])), 30) << rgb_text(corner);
  }
}

// The box 0.75 m off to +x (out of the 45-degree field of view at 1.5 m) leaves the floor alone
// in the centre; put back, the centre is red again.
TEST(MujocoRender, FollowsTheStateOfTheData) {
  Scene scene;
  ASSERT_TRUE(scene.model);
  PARTGRASP_REQUIRE_RENDERER(renderer, scene.model.get(), 640, 480);
  mjData* d = scene.data.get();

  scene.place_box(1.5, 0, 0.3);
  const RgbImage away = renderer->render(d, camera_above());
  EXPECT_FALSE(red_dominant(away.at(240, 320))) << rgb_text(away.at(240, 320));
  int red = 0;
  for (int row = 0; row < away.height; ++row)
    for (int col = 0; col < away.width; ++col) red += red_dominant(away.at(row, col));
  EXPECT_EQ(red, 0);

  scene.place_box(0, 0, 0.3);
  const RgbImage back = renderer->render(d, camera_above());
  EXPECT_TRUE(red_dominant(back.at(240, 320))) << rgb_text(back.at(240, 320));
}

// Row 0 is the top of the picture: with the box moved to +y and the camera's azimuth 90 (it
// looks along +y when level; from above, +y is up in the picture), the red lies in the top half.
TEST(MujocoRender, RowZeroIsTheTop) {
  Scene scene;
  ASSERT_TRUE(scene.model);
  PARTGRASP_REQUIRE_RENDERER(renderer, scene.model.get(), 320, 240);
  scene.place_box(0, 0.3, 0.3);
  const RgbImage image = renderer->render(scene.data.get(), camera_above());
  ASSERT_EQ(image.width, 320);
  ASSERT_EQ(image.height, 240);
  int top = 0, bottom = 0;
  for (int row = 0; row < image.height; ++row)
    for (int col = 0; col < image.width; ++col)
      (row < image.height / 2 ? top : bottom) += red_dominant(image.at(row, col));
  EXPECT_GT(top, 1000);
  EXPECT_EQ(bottom, 0);
}

// A width whose rows are not a multiple of 4 bytes comes back unpadded, and two renderers of one
// model live side by side.
TEST(MujocoRender, OddWidthAndTwoRenderers) {
  Scene scene;
  ASSERT_TRUE(scene.model);
  PARTGRASP_REQUIRE_RENDERER(first, scene.model.get(), 639, 479);
  PARTGRASP_REQUIRE_RENDERER(second, scene.model.get(), 101, 75);
  const RgbImage a = first->render(scene.data.get(), camera_above());
  const RgbImage b = second->render(scene.data.get(), camera_above());
  const RgbImage a2 = first->render(scene.data.get(), camera_above());
  ASSERT_EQ(a.width, 639);
  ASSERT_EQ(a.height, 479);
  ASSERT_EQ(b.width, 101);
  ASSERT_EQ(b.height, 75);
  EXPECT_TRUE(red_dominant(a.at(239, 319))) << rgb_text(a.at(239, 319));
  EXPECT_TRUE(red_dominant(b.at(37, 50))) << rgb_text(b.at(37, 50));
  EXPECT_FALSE(red_dominant(b.at(2, 2))) << rgb_text(b.at(2, 2));
  EXPECT_EQ(a.rgb, a2.rgb);  // the same state renders the same picture
}

// MuJoCo's renderer and the engine's EGL projector share the EGL display (one per platform in
// a process): letting go of one, in either order, leaves the other drawing.
TEST(MujocoRender, SharesTheDisplayWithTheEglProjector) {
  Scene scene;
  ASSERT_TRUE(scene.model);
  SurfelCloud cloud;
  cloud.push_back({0, 0, 0}, {0, 0, 1}, 0.5f);  // a disc filling the middle of the view
  const Camera camera = look_at(Intrinsics::square(32), {0, 0, 1}, {0, 0, 0}, {0, 1, 0});
  for (int order = 0; order < 2; ++order) {
    std::unique_ptr<Projector> projector;
    try {
      projector = make_projector("egl");
    } catch (const Unavailable& e) {
      if (allow_no_egl()) GTEST_SKIP() << "EGL unavailable: " << e.what();
      FAIL() << e.what();
    }
    PARTGRASP_REQUIRE_RENDERER(renderer, scene.model.get(), 160, 120);
    if (order == 0) {
      projector.reset();
      EXPECT_TRUE(red_dominant(renderer->render(scene.data.get(), camera_above()).at(60, 80)));
    } else {
      renderer.reset();
      const ImageBatch images = projector->project(cloud, std::span(&camera, 1), {});
      EXPECT_EQ(images.mask[std::size_t(16) * 32 + 16], 1);
    }
  }
}

TEST(MujocoRender, SizeAboveTheOffscreenBufferIsInvalidInput) {
  Scene scene;
  ASSERT_TRUE(scene.model);
  const std::string why = test::error_of<InvalidInput>(
      [&] { MujocoOffscreenRenderer renderer(scene.model.get(), 641, 480); });
  EXPECT_NE(why.find("641x480"), std::string::npos) << why;
  EXPECT_NE(why.find("offwidth"), std::string::npos) << why;
  EXPECT_NE(why.find("640x480"), std::string::npos) << why;
  test::error_of<InvalidInput>(
      [&] { MujocoOffscreenRenderer renderer(scene.model.get(), 640, 481); });
  test::error_of<InvalidInput>([&] { MujocoOffscreenRenderer renderer(scene.model.get(), 0, 10); });
}

}  // namespace
}  // namespace partgrasp
