#include "partgrasp/pipeline/plan/viewer_page.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/pipeline/motion/kinematics.hpp"
#include "partgrasp/pipeline/motion/urdf_robot.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

using nlohmann::json;

// RFC 4648 base64, decoded the plain way (written independently of the encoder under test).
std::vector<std::uint8_t> from_base64(const std::string& text) {
  const std::string alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::vector<std::uint8_t> out;
  if (text.size() % 4 != 0) throw std::runtime_error("base64 length not a multiple of 4");
  for (std::size_t i = 0; i < text.size(); i += 4) {
    int values[4];
    int pad = 0;
    for (int k = 0; k < 4; ++k) {
      if (text[i + k] == '=') {
        values[k] = 0;
        ++pad;
      } else {
        const auto pos = alphabet.find(text[i + k]);
        if (pos == std::string::npos) throw std::runtime_error("bad base64 character");
        values[k] = int(pos);
      }
    }
    const std::uint32_t word = (values[0] << 18) | (values[1] << 12) | (values[2] << 6) | values[3];
    out.push_back(std::uint8_t(word >> 16));
    if (pad < 2) out.push_back(std::uint8_t((word >> 8) & 0xFF));
    if (pad < 1) out.push_back(std::uint8_t(word & 0xFF));
  }
  return out;
}

std::uint32_t le32(const std::vector<std::uint8_t>& bytes, std::size_t i) {
  return std::uint32_t(bytes[4 * i]) | (std::uint32_t(bytes[4 * i + 1]) << 8) |
         (std::uint32_t(bytes[4 * i + 2]) << 16) | (std::uint32_t(bytes[4 * i + 3]) << 24);
}

std::vector<float> floats_of(const json& j) {
  const auto bytes = from_base64(j.get<std::string>());
  std::vector<float> out(bytes.size() / 4);
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = std::bit_cast<float>(le32(bytes, i));
  return out;
}

Eigen::Matrix4d matrix_of(const json& j) {
  EXPECT_EQ(j.size(), 16u);
  Eigen::Matrix4d m;
  for (int col = 0; col < 4; ++col)
    for (int row = 0; row < 4; ++row) m(row, col) = j.at(4 * col + row).get<double>();
  return m;
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

std::size_t count_of(const std::string& s, const std::string& part) {
  std::size_t n = 0;
  for (auto pos = s.find(part); pos != std::string::npos; pos = s.find(part, pos + 1)) ++n;
  return n;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

Eigen::Isometry3d pose(double angle, const Eigen::Vector3d& axis, const Eigen::Vector3d& p) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  X.translation() = p;
  return X;
}

// A scene with every kind of element, values chosen to be awkward (negative, tiny, not
// representable in few digits).
struct Fixture {
  RobotModel robot = load_builtin_robot("ur5");
  ViewerScene scene;

  Fixture() {
    scene.title = "test plan";
    ViewerPoints map;
    map.name = "surfel map";
    map.p_W = {{0.1f, -0.2f, 0.3f}, {1e-7f, 12345.678f, -0.0f}, {0.333333f, 0.5f, 2.0f / 3.0f}};
    map.rgb = {{255, 0, 17}, {0, 128, 255}, {1, 2, 3}};
    map.point_size_m = 0.003f;
    ViewerPoints target;
    target.name = "target part";
    target.p_W = {{0.4f, 0.1f, 0.05f}, {0.41f, 0.1f, 0.06f}};
    target.rgb = {{10, 20, 30}, {40, 50, 60}};
    target.visible = false;
    scene.clouds = {map, target};

    ViewerMesh table;
    table.name = "table";
    table.vertices_W = {{-0.5f, -0.5f, 0}, {0.5f, -0.5f, 0}, {0.5f, 0.5f, 0}, {-0.5f, 0.5f, 0}};
    table.triangles = {{0, 1, 2}, {0, 2, 3}};
    table.rgb = {180, 160, 140};
    table.opacity = 0.5f;
    scene.meshes = {table};

    ViewerGrasp top;
    top.X_WG = pose(3.0, {1, 0, 0}, {0.45, 0.1, 0.12});
    top.opening = 0.07;
    top.score = 0.9;
    top.chosen = true;
    ViewerGrasp side;
    side.X_WG = pose(1.2, {0.2, 1, 0.3}, {0.5, 0.0, 0.08});
    side.opening = 0.085;
    side.score = -0.25;
    scene.grasps = {top, side};

    scene.robot = &robot;
    const std::vector<std::vector<double>> qs = {{0, -1.57, 1.57, -1.57, -1.57, 0},
                                                 {0.3, -1.2, 1.4, -1.7, -1.57, 0.2},
                                                 {0.6, -0.9, 1.2, -1.9, -1.57, 0.4}};
    for (std::size_t k = 0; k < qs.size(); ++k)
      scene.path.push_back({0.5 * double(k), link_poses(robot, qs[k])});
    scene.legend = {{"body", {230, 25, 75}}, {"handle", {60, 180, 75}}};
    scene.camera_eye_target_up = std::array<Eigen::Vector3d, 3>{
        Eigen::Vector3d(1.5, -1.2, 1.0), Eigen::Vector3d(0.4, 0, 0.1), Eigen::Vector3d::UnitZ()};
  }
};

TEST(ViewerPage, JsonRoundTripOfEveryField) {
  Fixture f;
  const ViewerScene& s = f.scene;
  const json doc = json::parse(viewer_scene_json(s));
  EXPECT_EQ(doc.at("format"), "partgrasp-viewer");
  EXPECT_EQ(doc.at("version"), 1);
  EXPECT_EQ(doc.at("title"), "test plan");

  ASSERT_EQ(doc.at("clouds").size(), 2u);
  for (std::size_t c = 0; c < 2; ++c) {
    const json& jc = doc["clouds"][c];
    const ViewerPoints& cloud = s.clouds[c];
    EXPECT_EQ(jc.at("name"), cloud.name);
    EXPECT_EQ(jc.at("count"), cloud.p_W.size());
    EXPECT_EQ(jc.at("visible"), cloud.visible);
    EXPECT_NEAR(jc.at("point_size_m").get<double>(), cloud.point_size_m, 1e-6);
    const std::vector<float> p = floats_of(jc.at("positions"));
    ASSERT_EQ(p.size(), 3 * cloud.p_W.size());
    for (std::size_t i = 0; i < cloud.p_W.size(); ++i)
      for (int k = 0; k < 3; ++k)  // float32 in the file: the very same bits
        EXPECT_EQ(std::bit_cast<std::uint32_t>(p[3 * i + k]),
                  std::bit_cast<std::uint32_t>(cloud.p_W[i][k]));
    const auto rgb = from_base64(jc.at("colors").get<std::string>());
    ASSERT_EQ(rgb.size(), 3 * cloud.rgb.size());
    for (std::size_t i = 0; i < cloud.rgb.size(); ++i)
      for (int k = 0; k < 3; ++k) EXPECT_EQ(rgb[3 * i + k], cloud.rgb[i][k]);
  }

  ASSERT_EQ(doc.at("meshes").size(), 1u);
  const json& jm = doc["meshes"][0];
  EXPECT_EQ(jm.at("name"), "table");
  EXPECT_EQ(jm.at("rgb"), json::array({180, 160, 140}));
  EXPECT_DOUBLE_EQ(jm.at("opacity").get<double>(), 0.5);
  EXPECT_EQ(jm.at("vertex_count"), 4);
  EXPECT_EQ(jm.at("triangle_count"), 2);
  const std::vector<float> v = floats_of(jm.at("vertices"));
  ASSERT_EQ(v.size(), 12u);
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(v[3 * i + k], s.meshes[0].vertices_W[i][k]);
  const auto tri = from_base64(jm.at("triangles").get<std::string>());
  ASSERT_EQ(tri.size(), 24u);
  for (int t = 0; t < 2; ++t)
    for (int k = 0; k < 3; ++k)
      EXPECT_EQ(le32(tri, 3 * t + k), std::uint32_t(s.meshes[0].triangles[t][k]));

  EXPECT_DOUBLE_EQ(doc.at("gripper").at("max_aperture").get<double>(), s.gripper.max_aperture);
  ASSERT_EQ(doc.at("grasps").size(), 2u);
  for (std::size_t g = 0; g < 2; ++g) {
    const json& jg = doc["grasps"][g];
    const ViewerGrasp& grasp = s.grasps[g];
    EXPECT_LE((matrix_of(jg.at("X_WG")) - grasp.X_WG.matrix()).cwiseAbs().maxCoeff(), 5e-7);
    EXPECT_DOUBLE_EQ(jg.at("opening").get<double>(), grasp.opening);
    EXPECT_DOUBLE_EQ(jg.at("score").get<double>(), grasp.score);
    EXPECT_EQ(jg.at("chosen"), grasp.chosen);
    // The glyph is the gripper's own boxes at this opening: fingers at -x, +x, then the palm.
    const HandBoxes hand = s.gripper.boxes(grasp.opening);
    const GripperBox* expected[3] = {&hand.fingers[0], &hand.fingers[1], &hand.palm};
    ASSERT_EQ(jg.at("hand_boxes").size(), 3u);
    for (int b = 0; b < 3; ++b) {
      const json& box = jg["hand_boxes"][b];
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(box.at(k).get<double>(), expected[b]->min_G[k], 5e-7);
        EXPECT_NEAR(box.at(3 + k).get<double>(), expected[b]->max_G[k], 5e-7);
      }
    }
  }
  // The inner faces of the chosen grasp's fingers are `opening` apart.
  EXPECT_NEAR(doc["grasps"][0]["hand_boxes"][1][0].get<double>() -
                  doc["grasps"][0]["hand_boxes"][0][3].get<double>(),
              0.07, 1e-6);

  const json& jr = doc.at("robot");
  EXPECT_EQ(jr.at("name"), f.robot.name);
  EXPECT_LE((matrix_of(jr.at("X_LT")) - f.robot.X_LT.matrix()).cwiseAbs().maxCoeff(), 5e-7);
  ASSERT_EQ(jr.at("links").size(), f.robot.links.size());
  std::size_t shapes = 0;
  for (std::size_t l = 0; l < f.robot.links.size(); ++l) {
    const json& jl = jr["links"][l];
    const RobotLink& link = f.robot.links[l];
    EXPECT_EQ(jl.at("name"), link.name);
    ASSERT_EQ(jl.at("shapes").size(), link.shapes.size());
    for (std::size_t k = 0; k < link.shapes.size(); ++k) {
      const json& js = jl["shapes"][k];
      const CollisionShape& shape = link.shapes[k];
      const char* kind = shape.kind == CollisionShape::Kind::box        ? "box"
                         : shape.kind == CollisionShape::Kind::cylinder ? "cylinder"
                                                                        : "sphere";
      EXPECT_EQ(js.at("kind"), kind);
      for (int i = 0; i < 3; ++i)
        EXPECT_NEAR(js.at("size").at(i).get<double>(), shape.size[i], 5e-7);
      EXPECT_LE((matrix_of(js.at("X_LS")) - shape.X_LS.matrix()).cwiseAbs().maxCoeff(), 5e-7);
      ++shapes;
    }
  }
  EXPECT_GT(shapes, 5u);  // the ur5 has shapes on most links

  ASSERT_EQ(doc.at("path").size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    const json& jp = doc["path"][k];
    EXPECT_DOUBLE_EQ(jp.at("time_s").get<double>(), s.path[k].time_s);
    ASSERT_EQ(jp.at("X_WL").size(), f.robot.links.size());
    for (std::size_t l = 0; l < f.robot.links.size(); ++l)
      EXPECT_LE((matrix_of(jp["X_WL"][l]) - s.path[k].X_WL[l].matrix()).cwiseAbs().maxCoeff(),
                5e-7);
  }

  ASSERT_EQ(doc.at("legend").size(), 2u);
  EXPECT_EQ(doc["legend"][1].at("name"), "handle");
  EXPECT_EQ(doc["legend"][1].at("rgb"), json::array({60, 180, 75}));

  const json& cam = doc.at("camera");
  EXPECT_EQ(cam.at("eye"), json::array({1.5, -1.2, 1.0}));
  EXPECT_EQ(cam.at("target"), json::array({0.4, 0.0, 0.1}));
  EXPECT_EQ(cam.at("up"), json::array({0.0, 0.0, 1.0}));
  EXPECT_GT(cam.at("fov_deg").get<double>(), 0);
}

TEST(ViewerPage, EmptySceneIsAValidDocument) {
  const json doc = json::parse(viewer_scene_json(ViewerScene{}));
  EXPECT_EQ(doc.at("format"), "partgrasp-viewer");
  for (const char* key : {"clouds", "meshes", "grasps", "path", "legend"}) {
    EXPECT_TRUE(doc.at(key).is_array()) << key;
    EXPECT_TRUE(doc.at(key).empty()) << key;
  }
  EXPECT_TRUE(doc.at("robot").is_null());
  EXPECT_FALSE(doc.contains("camera"));  // the viewer fits the view itself
}

TEST(ViewerPage, ValidationNamesTheElement) {
  const auto message = [](const std::function<void(ViewerScene&)>& breakIt) {
    Fixture f;
    breakIt(f.scene);
    return test::error_of<InvalidInput>([&] { viewer_scene_json(f.scene); });
  };
  const float nan = std::numeric_limits<float>::quiet_NaN();

  EXPECT_EQ(message([](ViewerScene& s) {
              s.clouds[1].p_W.resize(12, Eigen::Vector3f::Zero());
              s.clouds[1].rgb.resize(10);
            }),
            "clouds[1].rgb: 10 colours for 12 points");
  EXPECT_TRUE(contains(message([&](ViewerScene& s) { s.clouds[0].p_W[2].y() = nan; }),
                       "clouds[0].p_W[2]: (0.333333, nan, "));
  EXPECT_TRUE(contains(message([](ViewerScene& s) { s.clouds[1].point_size_m = 0; }),
                       "clouds[1].point_size_m: 0"));
  EXPECT_TRUE(contains(message([](ViewerScene& s) { s.clouds[0].point_size_m = 1e-7f; }),
                       "clouds[0].point_size_m: 1e-07, expected a finite value >= 1e-6 m"));
  EXPECT_TRUE(contains(message([&](ViewerScene& s) { s.meshes[0].vertices_W[3].z() = nan; }),
                       "meshes[0].vertices_W[3]"));
  EXPECT_TRUE(contains(message([](ViewerScene& s) { s.meshes[0].triangles[1][2] = 4; }),
                       "meshes[0].triangles[1]: index 4, expected in [0, 4)"));
  EXPECT_TRUE(contains(message([](ViewerScene& s) { s.meshes[0].triangles[0][0] = -1; }),
                       "meshes[0].triangles[0]: index -1"));
  EXPECT_TRUE(contains(message([](ViewerScene& s) { s.meshes[0].opacity = 1.5f; }),
                       "meshes[0].opacity: 1.5"));
  EXPECT_TRUE(contains(message([](ViewerScene& s) { s.gripper.finger_depth = -1; }),
                       "gripper: ParallelJawGripper.finger_depth"));
  EXPECT_TRUE(contains(message([](ViewerScene& s) { s.grasps[1].opening = 0.1; }),
                       "grasps[1].opening: 0.1 m, expected in (0, 0.085]"));
  EXPECT_TRUE(
      contains(message([](ViewerScene& s) { s.grasps[1].opening = 0; }), "grasps[1].opening"));
  EXPECT_TRUE(contains(message([](ViewerScene& s) { s.grasps[0].score = std::nan(""); }),
                       "grasps[0].score"));
  EXPECT_TRUE(contains(message([](ViewerScene& s) { s.grasps[0].X_WG.linear() *= 2.0; }),
                       "grasps[0].X_WG: not a rigid transform"));
  EXPECT_TRUE(contains(message([](ViewerScene& s) {
                         s.grasps[1].X_WG.linear() = Eigen::Vector3d(1, 1, -1).asDiagonal();
                       }),
                       "grasps[1].X_WG: not a rigid transform"));  // a reflection
  EXPECT_TRUE(contains(message([](ViewerScene& s) { s.grasps[1].X_WG.translation().x() = NAN; }),
                       "grasps[1].X_WG: not finite"));
  EXPECT_EQ(message([](ViewerScene& s) { s.robot = nullptr; }),
            "path: 3 waypoints but no robot (ViewerScene::robot is null)");
  EXPECT_EQ(message([](ViewerScene& s) { s.path[2].X_WL.pop_back(); }),
            "path[2].X_WL: 6 link poses, the robot ur5 has 7 links");
  EXPECT_TRUE(contains(message([](ViewerScene& s) { s.path[1].time_s = 2.0; }),
                       "path[2].time_s: 1 s, before path[1].time_s = 2 s"));
  EXPECT_TRUE(
      contains(message([](ViewerScene& s) { s.path[1].X_WL[3].translation().z() = INFINITY; }),
               "path[1].X_WL[3]: not finite"));
  EXPECT_TRUE(contains(
      message([](ViewerScene& s) { (*s.camera_eye_target_up)[1] = (*s.camera_eye_target_up)[0]; }),
      "camera: eye (1.5, -1.2, 1) equals target"));
  EXPECT_TRUE(contains(message([](ViewerScene& s) {
                         auto& c = *s.camera_eye_target_up;
                         c[2] = 3.0 * (c[1] - c[0]);
                       }),
                       "camera.up"));
  EXPECT_TRUE(contains(message([](ViewerScene& s) { (*s.camera_eye_target_up)[0].x() = NAN; }),
                       "camera.eye"));
}

// The JSON between <script id="partgrasp-scene" ...> and its </script>.
std::string embedded_json(const std::string& page) {
  const std::string open = "<script id=\"partgrasp-scene\" type=\"application/json\">";
  const auto begin = page.find(open);
  EXPECT_NE(begin, std::string::npos);
  const auto end = page.find("</script>", begin);
  EXPECT_NE(end, std::string::npos);
  return page.substr(begin + open.size(), end - begin - open.size());
}

TEST(ViewerPage, NamesCannotEndTheScriptElement) {
  if (!viewer_available()) {
    EXPECT_TRUE(contains(test::error_of<Unavailable>([] { viewer_page_html(ViewerScene{}); }),
                         "PARTGRASP_WITH_VIEWER=OFF"));
    GTEST_SKIP() << "built without the viewer: only the Unavailable error is checked";
  }
  Fixture f;
  const std::string hostile = "mug</script><script>alert(1)</script><!--<script>";
  f.scene.title = "plan <b>&</b> \"x\"";
  f.scene.clouds[0].name = hostile;
  f.scene.legend[0].name = "</SCRIPT >body";
  const std::string page = viewer_page_html(f.scene);

  const std::string doc_text = embedded_json(page);
  EXPECT_EQ(doc_text.find('<'), std::string::npos);
  // The element ends where it should: the JSON parses whole and gives the names back.
  const json doc = json::parse(doc_text);
  EXPECT_EQ(doc["clouds"][0]["name"], hostile);
  EXPECT_EQ(doc["legend"][0]["name"], "</SCRIPT >body");
  EXPECT_EQ(doc["title"], f.scene.title);
  EXPECT_TRUE(contains(page, "<title>plan &lt;b&gt;&amp;&lt;/b&gt; &quot;x&quot;</title>"));
  // Two script elements, closed once each.
  EXPECT_EQ(count_of(lower(page), "</script"), 2u);
  EXPECT_EQ(count_of(lower(page), "<script"), 2u);
}

TEST(ViewerPage, PageInlinesTheBundle) {
  if (!viewer_available()) {
    EXPECT_TRUE(viewer_bundle_js().empty());
    EXPECT_TRUE(
        contains(test::error_of<Unavailable>([] { viewer_page_html(ViewerScene{}); }), "viewer"));
    test::TempDir dir("viewer-page");
    EXPECT_THROW(write_viewer_page(dir / "plan.html", ViewerScene{}), Unavailable);
    EXPECT_FALSE(std::filesystem::exists(dir / "plan.html"));
    GTEST_SKIP() << "built without the viewer (PARTGRASP_WITH_VIEWER=OFF)";
  }
  const std::string bundle(viewer_bundle_js());
  EXPECT_GT(bundle.size(), 100000u);  // three.js is in it
  EXPECT_TRUE(contains(bundle, "partgraspViewer"));
  EXPECT_TRUE(contains(bundle, "partgrasp-scene"));
  EXPECT_FALSE(contains(lower(bundle), "</script"));
  EXPECT_TRUE(
      std::all_of(bundle.begin(), bundle.end(), [](char c) { return (unsigned char)c < 128; }));

  Fixture f;
  const std::string page = viewer_page_html(f.scene);
  EXPECT_EQ(page.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_EQ(count_of(page, bundle), 1u);
  // The scene document comes before the script that reads it, and is the same document.
  EXPECT_LT(page.find("id=\"partgrasp-scene\""), page.find(bundle));
  EXPECT_EQ(json::parse(embedded_json(page)), json::parse(viewer_scene_json(f.scene)));
  // No network: nothing in the page refers to another file or host.
  EXPECT_FALSE(contains(page, "<script src"));
  EXPECT_FALSE(contains(page, "<link"));
}

TEST(ViewerPage, ImagesAreInlinedWithEscapedCaptions) {
  if (!viewer_available()) GTEST_SKIP() << "built without the viewer (PARTGRASP_WITH_VIEWER=OFF)";
  Fixture f;
  EXPECT_FALSE(contains(viewer_page_html(f.scene), "partgrasp-images"));
  // Bytes that base64 to a known text: "\x89PNG" -> "iVBORw==".
  f.scene.images.push_back({"MuJoCo: success <lifted> & held", std::string("\x89PNG", 4)});
  const std::string page = viewer_page_html(f.scene);
  EXPECT_EQ(count_of(page, "id=\"partgrasp-images\""), 1u);
  EXPECT_TRUE(contains(page, "src=\"data:image/png;base64,iVBORw==\""));
  EXPECT_TRUE(contains(page, "<figcaption>MuJoCo: success &lt;lifted&gt; &amp; held</figcaption>"));
  // The panel is plain HTML before the scene document; the document is unchanged.
  EXPECT_LT(page.find("partgrasp-images"), page.find("id=\"partgrasp-scene\""));
  EXPECT_EQ(json::parse(embedded_json(page)), json::parse(viewer_scene_json(f.scene)));
}

TEST(ViewerPage, WritesAtomically) {
  if (!viewer_available()) GTEST_SKIP() << "built without the viewer (PARTGRASP_WITH_VIEWER=OFF)";
  test::TempDir dir("viewer-page");
  Fixture f;
  const auto path = dir / "plan.html";
  write_viewer_page(path, f.scene);
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), viewer_page_html(f.scene));

  // A scene that fails validation leaves the page as it was, and no temporary behind.
  f.scene.grasps[0].opening = 1.0;
  EXPECT_THROW(write_viewer_page(path, f.scene), InvalidInput);
  std::ifstream again(path, std::ios::binary);
  std::stringstream after;
  after << again.rdbuf();
  EXPECT_EQ(after.str(), text.str());
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()),
                          std::filesystem::directory_iterator()),
            1);
}

}  // namespace
}  // namespace partgrasp
