// The scene file (read, write, validate), its instantiation as meshes, scan paths, and the
// scene composer, checked against independent geometry.
#include "partgrasp/pipeline/synth/scene.hpp"
#include "partgrasp/pipeline/synth/scene_composer.hpp"

#include <cmath>
#include <functional>
#include <numbers>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "partgrasp/engine/builtin_shapes.hpp"
#include "partgrasp/engine/convex_hull.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/mesh_io.hpp"
#include "partgrasp/pipeline/synth/object_families.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

constexpr double kPi = std::numbers::pi;

Eigen::Isometry3d pose(double x, double y, double z, double yaw_deg, double pitch_deg = 0,
                       double roll_deg = 0) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(x, y, z);
  X.linear() = (Eigen::AngleAxisd(yaw_deg * kPi / 180, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(pitch_deg * kPi / 180, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll_deg * kPi / 180, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return X;
}

Scene sample_scene() {
  Scene s;
  s.seed = 18446744073709551615ull;  // 2^64 - 1 survives the round trip
  s.table.height = 0.75;
  s.table.size = {1.2, 0.7};
  s.table.thickness = 0.04;
  SceneObject cup;
  cup.name = "cup_0";
  cup.family = cup.category = "cup";
  cup.seed = 3;
  cup.parts = synth_parts("cup");
  cup.X_WO = pose(0.1, -0.2, 0.75, 37.5, 10, -20);
  SceneObject box;
  box.name = "box_a";
  box.category = "box";
  box.mesh = "meshes/box.ply";
  box.X_WO = pose(-0.3, 0.1, 0.75, -120);
  SceneObject hammer;
  hammer.name = "hammer_0";
  hammer.family = hammer.category = "hammer";
  hammer.seed = 1234567890123ull;
  hammer.parts = synth_parts("hammer");
  hammer.X_WO = pose(0.3, 0.2, 0.75, 179.9);
  s.objects = {cup, box, hammer};
  ScanPath path;
  path.kind = ScanPath::Kind::poses;
  path.poses = {pose(0.5, 0, 1.2, 180, 30, 0), pose(0, 0.5, 1.1, -90, 40, 5)};
  s.scan_path = path;
  return s;
}

void expect_same_pose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  EXPECT_LE((a.matrix() - b.matrix()).cwiseAbs().maxCoeff(), 1e-12);
}

void expect_same_scene(const Scene& a, const Scene& b) {
  EXPECT_EQ(a.version, b.version);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.table.height, b.table.height);
  EXPECT_EQ(a.table.size, b.table.size);
  EXPECT_EQ(a.table.thickness, b.table.thickness);
  ASSERT_EQ(a.objects.size(), b.objects.size());
  for (std::size_t i = 0; i < a.objects.size(); ++i) {
    SCOPED_TRACE("object " + std::to_string(i));
    const SceneObject &x = a.objects[i], &y = b.objects[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.category, y.category);
    EXPECT_EQ(x.family, y.family);
    EXPECT_EQ(x.seed, y.seed);
    EXPECT_EQ(x.mesh, y.mesh);
    EXPECT_EQ(x.parts, y.parts);
    expect_same_pose(x.X_WO, y.X_WO);
  }
  ASSERT_EQ(a.scan_path.has_value(), b.scan_path.has_value());
  if (!a.scan_path) return;
  EXPECT_EQ(a.scan_path->kind, b.scan_path->kind);
  ASSERT_EQ(a.scan_path->poses.size(), b.scan_path->poses.size());
  for (std::size_t i = 0; i < a.scan_path->poses.size(); ++i)
    expect_same_pose(a.scan_path->poses[i], b.scan_path->poses[i]);
  EXPECT_EQ(a.scan_path->arc.centre, b.scan_path->arc.centre);
  EXPECT_EQ(a.scan_path->arc.radius, b.scan_path->arc.radius);
  EXPECT_EQ(a.scan_path->arc.height, b.scan_path->arc.height);
  EXPECT_EQ(a.scan_path->arc.start_deg, b.scan_path->arc.start_deg);
  EXPECT_EQ(a.scan_path->arc.end_deg, b.scan_path->arc.end_deg);
  EXPECT_EQ(a.scan_path->arc.count, b.scan_path->arc.count);
}

TEST(SceneFile, WriteThenReadGivesTheSameScene) {
  test::TempDir dir("scene-test");
  const Scene s = sample_scene();
  write_scene_file(s, dir / "scene.json");
  expect_same_scene(s, read_scene_file(dir / "scene.json"));
  // Nothing else is left in the folder (the temporary was renamed).
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) files += e.exists();
  EXPECT_EQ(files, 1);

  Scene arc = s;
  arc.scan_path = ScanPath{};
  arc.scan_path->kind = ScanPath::Kind::arc;
  arc.scan_path->arc = {Eigen::Vector3d(0.01, -0.02, 0.8), 0.45, 0.35, -30.0, 210.0, 13};
  arc.scan_path->poses.clear();
  expect_same_scene(arc, parse_scene_json(scene_to_json(arc), "arc.json"));

  Scene bare;
  bare.scan_path.reset();
  expect_same_scene(bare, parse_scene_json(scene_to_json(bare), "bare.json"));
}

TEST(SceneFile, ReadsAHandWrittenFileWithDefaults) {
  const Scene s = parse_scene_json(R"({
    "partgrasp_scene": 1,
    "objects": [
      {"name": "c", "family": "cup", "seed": 7, "pose": {"xyz": [0.1, 0.2, 0], "rpy_deg": [0, 0, 90]}},
      {"name": "p", "family": "pan", "pose": {"xyz": [0, 0, 0], "rpy_deg": [90, 0, 0]}},
      {"name": "q", "family": "jug", "pose": {"xyz": [1, 2, 3], "quaternion_wxyz": [2, 0, 0, 2]}},
      {"name": "m", "mesh": "/abs/mug.off", "category": "mug", "pose": {"xyz": [0, 0, 0]}}
    ],
    "scan_path": {"arc": {"radius": 0.5, "height": 0.3, "start_deg": 0, "end_deg": 90, "count": 3}}
  })",
                                   "hand.json");
  EXPECT_EQ(s.seed, 0u);
  EXPECT_EQ(s.table.height, 0.0);
  EXPECT_EQ(s.table.size, Eigen::Vector2d(0.8, 0.6));
  ASSERT_EQ(s.objects.size(), 4u);
  EXPECT_EQ(s.objects[0].category, "cup");
  EXPECT_EQ(s.objects[0].seed, 7u);
  EXPECT_EQ(s.objects[0].parts, synth_parts("cup"));  // filled in from the family
  EXPECT_EQ(s.objects[1].seed, 0u);
  // yaw 90°: x -> y. roll 90°: y -> z. Quaternion (2, 0, 0, 2) normalised: 90° about z.
  EXPECT_LE(
      (s.objects[0].X_WO.linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(),
      1e-15);
  EXPECT_LE(
      (s.objects[1].X_WO.linear() * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm(),
      1e-15);
  EXPECT_LE(
      (s.objects[2].X_WO.linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(),
      1e-15);
  EXPECT_EQ(s.objects[2].X_WO.translation(), Eigen::Vector3d(1, 2, 3));
  EXPECT_TRUE(s.objects[3].X_WO.matrix().isIdentity(0));
  EXPECT_EQ(s.objects[3].mesh, std::filesystem::path("/abs/mug.off"));
  EXPECT_TRUE(s.objects[3].parts.empty());
  ASSERT_TRUE(s.scan_path.has_value());
  EXPECT_EQ(s.scan_path->kind, ScanPath::Kind::arc);
  EXPECT_EQ(s.scan_path->arc.centre, Eigen::Vector3d::Zero());
  EXPECT_EQ(scan_poses(*s.scan_path).size(), 3u);
}

// A valid scene text to break one field at a time.
const std::string kGood = R"({
  "partgrasp_scene": 1,
  "seed": 5,
  "table": {"height": 0, "size": [0.8, 0.6]},
  "objects": [
    {"name": "cup_0", "family": "cup", "seed": 3, "pose": {"xyz": [0.1, 0.0, 0.0], "rpy_deg": [0, 0, 30]}},
    {"name": "jug_0", "family": "jug", "seed": 4, "pose": {"xyz": [-0.1, 0.0, 0.0], "quaternion_wxyz": [1, 0, 0, 0]}}
  ]
})";

std::string replaced(const std::string& from, const std::string& to) {
  std::string s = kGood;
  const std::size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

template <class E>
std::string message_of(const std::string& text) {
  try {
    parse_scene_json(text, "scene.json");
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
    return "";
  }
  ADD_FAILURE() << "no exception for:\n" << text;
  return "";
}

void expect_invalid(const std::string& text, const std::string& needle) {
  const std::string what = message_of<InvalidInput>(text);
  EXPECT_NE(what.find(needle), std::string::npos)
      << "message: " << what << "\nexpected: " << needle;
  EXPECT_EQ(what.rfind("scene.json", 0), 0u) << what;
}

TEST(SceneFile, TheGoodTextParses) {
  const Scene s = parse_scene_json(kGood, "scene.json");
  EXPECT_EQ(s.objects.size(), 2u);
  EXPECT_EQ(s.seed, 5u);
}

TEST(SceneFile, MalformedJsonIsAParseErrorWithItsLine) {
  const std::string text =
      "{\n  \"partgrasp_scene\": 1,\n  \"objects\": [\n    {\"name\": \"a\" \"family\": \"cup\"}\n "
      " ]\n}";
  try {
    parse_scene_json(text, "scene.json");
    FAIL() << "no exception";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), 4);
    EXPECT_EQ(e.file(), "scene.json");
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("scene.json line 4: column 25: ", 0), 0u) << what;
  }
  EXPECT_NE(message_of<ParseError>("").find("scene.json"), std::string::npos);
  EXPECT_NE(message_of<ParseError>(kGood + " x").find("line 9"), std::string::npos);
  EXPECT_NE(message_of<ParseError>(replaced("[0.8, 0.6]", "[0.8, 0.6")).find("line 4"),
            std::string::npos);
}

TEST(SceneFile, MissingRequiredFields) {
  expect_invalid(replaced("\"partgrasp_scene\": 1,", ""),
                 "top level: missing required key 'partgrasp_scene'");
  expect_invalid("{\"partgrasp_scene\": 1}", "top level: missing required key 'objects'");
  expect_invalid(replaced("\"name\": \"cup_0\", ", ""), "objects[0]: missing required key 'name'");
  expect_invalid(replaced(", \"pose\": {\"xyz\": [0.1, 0.0, 0.0], \"rpy_deg\": [0, 0, 30]}", ""),
                 "objects[0]: missing required key 'pose'");
  expect_invalid(replaced("\"xyz\": [0.1, 0.0, 0.0], ", ""),
                 "objects[0].pose: missing required key 'xyz'");
  expect_invalid(replaced("\"family\": \"cup\", \"seed\": 3, ", ""),
                 "objects[0]: missing required key 'family' or 'mesh'");
  expect_invalid(replaced("\"family\": \"cup\", \"seed\": 3,", "\"mesh\": \"cup.off\","),
                 "objects[0]: missing required key 'category'");
  expect_invalid(
      R"({"partgrasp_scene": 1, "objects": [], "scan_path": {"arc": {"radius": 1, "height": 1, "start_deg": 0, "count": 3}}})",
      "scan_path.arc: missing required key 'end_deg'");
}

TEST(SceneFile, WrongTypes) {
  expect_invalid(replaced("[0.1, 0.0, 0.0]", "\"0.1 0 0\""),
                 "objects[0].pose.xyz: expected an array of 3 finite numbers, got string");
  expect_invalid(replaced("[0.1, 0.0, 0.0]", "[0.1, 0.0]"),
                 "objects[0].pose.xyz: expected an array of 3 finite numbers, got 2 elements");
  expect_invalid(
      replaced("[0.1, 0.0, 0.0]", "[0.1, true, 0.0]"),
      "objects[0].pose.xyz: expected an array of 3 finite numbers (element 1 is a boolean)");
  expect_invalid(replaced("\"name\": \"cup_0\"", "\"name\": null"),
                 "objects[0].name: expected a string, got null");
  expect_invalid(replaced("\"name\": \"cup_0\"", "\"name\": \"\""),
                 "objects[0].name: expected a non-empty string");
  expect_invalid(replaced("\"seed\": 3", "\"seed\": -3"),
                 "objects[0].seed: expected a non-negative integer");
  expect_invalid(replaced("\"seed\": 3", "\"seed\": 3.5"),
                 "objects[0].seed: expected a non-negative integer");
  expect_invalid(replaced("\"seed\": 5", "\"seed\": \"5\""),
                 "seed: expected a non-negative integer");
  expect_invalid(replaced("\"height\": 0", "\"height\": \"0\""),
                 "table.height: expected a finite number, got string");
  expect_invalid("[1, 2]", "top level: expected a JSON object, got array");
  expect_invalid(replaced("\"objects\": [", "\"objects\": 3, \"x\": ["),
                 "top level: unknown key 'x'");
  expect_invalid("{\"partgrasp_scene\": 1, \"objects\": {}}",
                 "objects: expected an array of objects, got object");
}

TEST(SceneFile, NumbersThatAreNotFinite) {
  // JSON has no NaN or infinity literal; a number too large for a double is the way in.
  const std::string what =
      message_of<InvalidInput>(replaced("[0.1, 0.0, 0.0]", "[0.1, 0.0, 1e400]"));
  EXPECT_NE(what.find("scene.json line 6: objects[0].pose.xyz[2]: number overflow parsing '1e400', "
                      "expected a finite number"),
            std::string::npos)
      << what;
  expect_invalid(replaced("\"height\": 0", "\"height\": -1e999"), "table.height: number overflow");
  // A NaN literal is not JSON at all.
  EXPECT_NE(message_of<ParseError>(replaced("[0.8, 0.6]", "[NaN, 0.6]")).find("scene.json line 4"),
            std::string::npos);
}

TEST(SceneFile, UnknownKeysAreRefused) {
  expect_invalid(replaced("\"xyz\"", "\"positon\""),
                 "objects[0].pose: unknown key 'positon' (expected xyz, rpy_deg, quaternion_wxyz)");
  expect_invalid(replaced("\"objects\"", "\"objcts\""), "top level: unknown key 'objcts'");
  expect_invalid(replaced("\"seed\": 3", "\"sed\": 3"), "objects[0]: unknown key 'sed'");
  expect_invalid(replaced("\"size\"", "\"sise\""), "table: unknown key 'sise'");
  expect_invalid(replaced("\"seed\": 3", "\"seed\": 3, \"seed\": 4"),
                 "objects[0]: key 'seed' is given twice");
}

TEST(SceneFile, UnknownFamilyListsTheKnownOnes) {
  const std::string what =
      message_of<InvalidInput>(replaced("\"family\": \"jug\"", "\"family\": \"jugg\""));
  EXPECT_NE(what.find("objects[1].family: unknown family 'jugg' (known: "), std::string::npos)
      << what;
  for (const std::string& c : synth_categories()) EXPECT_NE(what.find(c), std::string::npos) << c;
  expect_invalid(replaced("\"family\": \"cup\",", "\"family\": \"cup\", \"category\": \"mug\","),
                 "objects[0].category: 'mug' is not the family's category 'cup'");
}

TEST(SceneFile, WrongValues) {
  expect_invalid(replaced("\"jug_0\"", "\"cup_0\""),
                 "objects[1].name: 'cup_0' is already the name of objects[0]");
  expect_invalid(replaced("[1, 0, 0, 0]", "[0, 0, 0, 0]"),
                 "objects[1].pose.quaternion_wxyz: the quaternion has norm 0");
  expect_invalid(replaced("\"quaternion_wxyz\"", "\"rpy_deg\": [0, 0, 0], \"quaternion_wxyz\""),
                 "objects[1].pose: give either 'rpy_deg' or 'quaternion_wxyz', not both");
  expect_invalid(replaced("\"partgrasp_scene\": 1", "\"partgrasp_scene\": 2"),
                 "partgrasp_scene: version 2 is not supported (this build reads version 1)");
  expect_invalid(replaced("\"partgrasp_scene\": 1", "\"partgrasp_scene\": \"1\""),
                 "partgrasp_scene: expected the format version 1");
  expect_invalid(replaced("\"seed\": 3,", "\"seed\": 3, \"parts\": [\"body\", \"lid\"],"),
                 "objects[0].parts[1]: 'lid' is not a part of family 'cup'");
  expect_invalid(replaced("\"seed\": 3,", "\"seed\": 3, \"parts\": [\"handle\", \"body\"],"),
                 "objects[0].parts: expected the parts of family 'cup' in label order");
  expect_invalid(replaced("\"seed\": 3,", "\"seed\": 3, \"mesh\": \"a.off\","),
                 "objects[0]: give either 'family' or 'mesh', not both");
  expect_invalid(replaced("[0.8, 0.6]", "[0.8, 0]"), "table.size: expected 2 finite numbers > 0");
  expect_invalid(replaced("\"family\": \"cup\", \"seed\": 3,",
                          "\"mesh\": \"a.off\", \"category\": \"x\", \"seed\": 3,"),
                 "objects[0].seed: only a family object has a seed");
  const std::string arc =
      R"({"partgrasp_scene": 1, "objects": [], "scan_path": {"arc": {"radius": 0, "height": 0, "start_deg": 0, "end_deg": 1, "count": 3}}})";
  expect_invalid(arc, "scan_path.arc: radius and height are both 0");
  std::string zero_count = arc;
  zero_count.replace(zero_count.find("\"height\": 0"), 11, "\"height\": 1");
  zero_count.replace(zero_count.find("\"count\": 3"), 10, "\"count\": 0");
  expect_invalid(zero_count, "scan_path.arc.count: 0 is outside [1, 100000]");
  expect_invalid(R"({"partgrasp_scene": 1, "objects": [], "scan_path": {"poses": []}})",
                 "scan_path.poses: expected at least one pose");
  expect_invalid(R"({"partgrasp_scene": 1, "objects": [], "scan_path": {}})",
                 "scan_path: give exactly one of 'poses' and 'arc'");
}

TEST(SceneFile, InvalidScenesAreNotWritten) {
  test::TempDir dir("scene-test");
  Scene s = sample_scene();
  s.objects[0].X_WO.linear().col(0) *= -1;  // a reflection
  EXPECT_THROW(write_scene_file(s, dir / "bad.json"), InvalidInput);
  s = sample_scene();
  s.objects[2].X_WO.translation().x() = std::nan("");
  try {
    write_scene_file(s, dir / "bad.json");
    ADD_FAILURE() << "no exception";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("objects[2].pose: the pose has a non-finite entry"),
              std::string::npos)
        << e.what();
  }
  s = sample_scene();
  s.objects[1].parts = {"a", "a"};
  EXPECT_THROW(write_scene_file(s, dir / "bad.json"), InvalidInput);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
  const std::string missing =
      test::error_of<ParseError>([&] { read_scene_file(dir / "missing.json"); });
  EXPECT_NE(missing.find((dir / "missing.json").string() + ": cannot open the file for reading"),
            std::string::npos)
      << missing;
}

TEST(SceneMeshes, ObjectMeshesAreTheirSourcesMovedToTheWorld) {
  test::TempDir dir("scene-test");
  std::filesystem::create_directories(dir / "meshes");
  const TriMesh box = make_builtin_shape("box");
  write_mesh(box, dir / "meshes" / "box.ply");
  const Scene s = sample_scene();

  const TriMesh cup_O = make_synth_object("cup", 3);
  const TriMesh cup_W = scene_object_mesh(s.objects[0], dir.path());
  ASSERT_EQ(cup_W.vertices.size(), cup_O.vertices.size());
  EXPECT_EQ(cup_W.faces, cup_O.faces);
  EXPECT_EQ(cup_W.face_labels, cup_O.face_labels);
  ASSERT_EQ(cup_W.label_set.size(), 2);
  EXPECT_EQ(cup_W.label_set.entries[1].name, synth_parts("cup")[1]);
  for (std::size_t v = 0; v < cup_O.vertices.size(); v += 17)
    EXPECT_LE(
        (cup_W.vertices[v].cast<double>() - s.objects[0].X_WO * cup_O.vertices[v].cast<double>())
            .norm(),
        1e-6);

  const TriMesh box_W = scene_object_mesh(s.objects[1], dir.path());  // relative to the scene dir
  EXPECT_EQ(box_W.faces, box.faces);
  EXPECT_EQ(box_W.face_labels, box.face_labels);
  EXPECT_EQ(box_W.label_set.size(), 6);
  SceneObject renamed = s.objects[1];
  renamed.parts = {"a", "b", "c", "d", "e", "f"};
  const std::string relabelled =
      test::error_of<InvalidInput>([&] { scene_object_mesh(renamed, dir.path()); });
  EXPECT_NE(relabelled.find("object '" + renamed.name + "' ("), std::string::npos) << relabelled;
  EXPECT_NE(relabelled.find("box.ply): the scene's parts (a, b, c, d, e, f) are not the mesh's "
                            "labels ("),
            std::string::npos)
      << relabelled;
  EXPECT_THROW(scene_object_mesh(s.objects[1], dir / "elsewhere"), ParseError);

  const WorldMesh w = scene_world_mesh(s, dir.path());
  const std::size_t table_faces = 12;
  const std::size_t hammer_faces = make_synth_object("hammer", s.objects[2].seed).faces.size();
  ASSERT_EQ(w.mesh.faces.size(),
            cup_O.faces.size() + box.faces.size() + hammer_faces + table_faces);
  ASSERT_EQ(w.face_object.size(), w.mesh.faces.size());
  ASSERT_EQ(w.face_part.size(), w.mesh.faces.size());
  ASSERT_EQ(w.first_label, (std::vector<std::int32_t>{0, 2, 8}));
  EXPECT_EQ(w.mesh.label_set.size(), 2 + 6 + 2 + 1);
  EXPECT_EQ(w.mesh.label_set.entries[3].name, "box_a/" + box.label_set.entries[1].name);
  EXPECT_EQ(w.mesh.label_set.entries.back().name, "table");
  validate(w.mesh, "world mesh");
  for (std::size_t f = 0; f < w.mesh.faces.size(); ++f) {
    const std::int32_t o = w.face_object[f];
    if (o < 0) {
      EXPECT_GE(f, w.mesh.faces.size() - table_faces);
      EXPECT_EQ(w.mesh.face_labels[f], w.mesh.label_set.size() - 1);
      continue;
    }
    EXPECT_EQ(w.mesh.face_labels[f], w.first_label[std::size_t(o)] + w.face_part[f]);
  }
  EXPECT_EQ(w.face_object.front(), 0);
  EXPECT_EQ(w.face_object[cup_O.faces.size()], 1);
  // The table: top at its height, x and y within its half size.
  for (std::size_t v = w.mesh.vertices.size() - 8; v < w.mesh.vertices.size(); ++v) {
    EXPECT_NEAR(std::abs(w.mesh.vertices[v].x()), 0.6, 1e-7);
    EXPECT_NEAR(std::abs(w.mesh.vertices[v].y()), 0.35, 1e-7);
  }
  const WorldMesh bare = scene_world_mesh(s, dir.path(), false);
  EXPECT_EQ(bare.mesh.faces.size(), w.mesh.faces.size() - table_faces);
}

TEST(SceneMeshes, TableMeshIsAClosedOutwardBox) {
  Table t;
  t.height = 0.7;
  const TriMesh m = table_mesh(t);
  ASSERT_EQ(m.faces.size(), 12u);
  double volume6 = 0;
  for (const auto& f : m.faces)
    volume6 += m.vertices[f[0]].cast<double>().dot(
        m.vertices[f[1]].cast<double>().cross(m.vertices[f[2]].cast<double>()));
  EXPECT_NEAR(volume6 / 6, 0.8 * 0.6 * 0.02, 1e-7);  // positive: wound outward
  float top = -1;
  for (const auto& p : m.vertices) top = std::max(top, p.z());
  EXPECT_NEAR(top, 0.7, 1e-7);
}

TEST(ScanPath, ArcPosesLookAtTheCentreAndAreProperRotations) {
  ScanPath path;
  path.kind = ScanPath::Kind::arc;
  path.arc = {Eigen::Vector3d(0.05, -0.1, 0.02), 0.5, 0.3, 10.0, 280.0, 10};
  const auto poses = scan_poses(path);
  ASSERT_EQ(poses.size(), 10u);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Eigen::Matrix3d R = poses[i].linear();
    const Eigen::Vector3d p = poses[i].translation();
    EXPECT_LE((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    EXPECT_LE((R.col(2) - (path.arc.centre - p).normalized()).norm(), 1e-12);
    EXPECT_NEAR(R.col(0).z(), 0.0, 1e-15);  // x is horizontal
    EXPECT_LT(R.col(1).z(), 0.0);           // y points down for a sensor above the centre
    const Eigen::Vector3d d = p - path.arc.centre;
    EXPECT_NEAR(d.head<2>().norm(), 0.5, 1e-12);
    EXPECT_NEAR(d.z(), 0.3, 1e-12);
    const double theta = (10.0 + 270.0 * double(i) / 9) * kPi / 180;
    EXPECT_NEAR(d.x(), 0.5 * std::cos(theta), 1e-12);
    EXPECT_NEAR(d.y(), 0.5 * std::sin(theta), 1e-12);
  }
  // Straight above the centre, looking down.
  path.arc.radius = 0;
  path.arc.count = 1;
  const auto top = scan_poses(path);
  ASSERT_EQ(top.size(), 1u);
  EXPECT_LE((top[0].linear().col(2) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-15);
  EXPECT_NEAR(top[0].linear().determinant(), 1.0, 1e-12);
  path.arc.height = 0;
  EXPECT_THROW(scan_poses(path), InvalidInput);

  ScanPath list;
  list.poses = sample_scene().scan_path->poses;
  const auto same = scan_poses(list);
  ASSERT_EQ(same.size(), 2u);
  expect_same_pose(same[1], list.poses[1]);
}

// ---- The composer, checked by independent geometry ----

using Polygon = std::vector<Eigen::Vector2d>;

double orient(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
}

// Gift wrapping (Jarvis march), a different algorithm from the composer's monotone chain.
Polygon jarvis_hull(const std::vector<Eigen::Vector2d>& pts) {
  std::size_t start = 0;
  for (std::size_t i = 1; i < pts.size(); ++i)
    if (pts[i].x() < pts[start].x() ||
        (pts[i].x() == pts[start].x() && pts[i].y() < pts[start].y()))
      start = i;
  Polygon hull;
  std::size_t p = start;
  do {
    hull.push_back(pts[p]);
    std::size_t q = (p + 1) % pts.size();
    for (std::size_t r = 0; r < pts.size(); ++r) {
      const double o = orient(pts[p], pts[q], pts[r]);
      // r is clockwise of p->q, or collinear and farther: take it.
      if (o < 0 || (o == 0 && (pts[r] - pts[p]).squaredNorm() > (pts[q] - pts[p]).squaredNorm()))
        q = r;
    }
    p = q;
  } while (p != start && hull.size() <= pts.size());
  return hull;
}

double point_segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                              const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

bool inside_convex(const Eigen::Vector2d& p, const Polygon& ccw) {
  for (std::size_t i = 0; i < ccw.size(); ++i)
    if (orient(ccw[i], ccw[(i + 1) % ccw.size()], p) < 0) return false;
  return true;
}

bool segments_cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                    const Eigen::Vector2d& d) {
  return orient(a, b, c) * orient(a, b, d) < 0 && orient(c, d, a) * orient(c, d, b) < 0;
}

// The distance between two convex polygons, or a negative number when they overlap.
double polygon_gap(const Polygon& a, const Polygon& b) {
  for (const auto& p : a)
    if (inside_convex(p, b)) return -1;
  for (const auto& p : b)
    if (inside_convex(p, a)) return -1;
  double gap = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < b.size(); ++j) {
      const auto &a0 = a[i], &a1 = a[(i + 1) % a.size()], &b0 = b[j], &b1 = b[(j + 1) % b.size()];
      if (segments_cross(a0, a1, b0, b1)) return -1;
      gap = std::min({gap, point_segment_distance(a0, b0, b1), point_segment_distance(b0, a0, a1)});
    }
  return gap;
}

TEST(ComposeScene, ObjectsStandOnTheTableApartAndInside) {
  ComposeOptions options;
  options.table.height = 0.3;
  for (std::uint64_t seed : {1u, 2u, 3u, 11u}) {
    for (int k = 1; k <= 6; ++k) {
      SCOPED_TRACE("seed " + std::to_string(seed) + " K " + std::to_string(k));
      options.seed = seed;
      options.object_count = k;
      const Scene s = compose_scene(options);
      ASSERT_EQ(s.objects.size(), std::size_t(k));
      validate_scene(s);
      std::vector<Polygon> footprints;
      std::set<std::string> names;
      for (const SceneObject& o : s.objects) {
        EXPECT_TRUE(names.insert(o.name).second);
        EXPECT_EQ(o.category, o.family);
        EXPECT_EQ(o.parts, synth_parts(o.family));
        // Upright: the rotation is about z only.
        EXPECT_LE((o.X_WO.linear() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ()).norm(),
                  1e-12);
        const TriMesh m = scene_object_mesh(o, {});
        double min_z = 1e9;
        std::vector<Eigen::Vector2d> xy;
        for (const auto& p : m.vertices) {
          min_z = std::min(min_z, double(p.z()));
          xy.emplace_back(p.x(), p.y());
          EXPECT_LE(std::abs(p.x()), 0.4 - options.edge_margin + 1e-6);
          EXPECT_LE(std::abs(p.y()), 0.3 - options.edge_margin + 1e-6);
        }
        EXPECT_NEAR(min_z, 0.3, 1e-6);
        footprints.push_back(jarvis_hull(xy));
      }
      for (std::size_t i = 0; i < footprints.size(); ++i)
        for (std::size_t j = 0; j < i; ++j)
          EXPECT_GE(polygon_gap(footprints[i], footprints[j]), options.clearance - 1e-6)
              << s.objects[i].name << " and " << s.objects[j].name;
      // Different categories while there are enough.
      std::set<std::string> families;
      for (const SceneObject& o : s.objects) families.insert(o.family);
      EXPECT_EQ(families.size(), std::min<std::size_t>(std::size_t(k), synth_categories().size()));
    }
  }
}

TEST(ComposeScene, TheGapCheckCanFail) {
  // The independent check itself: overlapping, touching and distant squares.
  const Polygon a = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  EXPECT_LT(polygon_gap(a, {{0.5, 0.5}, {2, 0.5}, {2, 2}, {0.5, 2}}), 0);
  EXPECT_LT(polygon_gap(a, {{0.2, 0.2}, {0.8, 0.2}, {0.8, 0.8}, {0.2, 0.8}}), 0);
  EXPECT_NEAR(polygon_gap(a, {{1.5, 0}, {2, 0}, {2, 1}, {1.5, 1}}), 0.5, 1e-15);
  EXPECT_NEAR(polygon_gap(a, {{2, 2}, {3, 2}, {3, 3}, {2, 3}}), std::sqrt(2.0), 1e-15);
  const Polygon h = jarvis_hull({{0, 0}, {2, 0}, {1, 1}, {2, 2}, {0, 2}, {1, 0}});
  EXPECT_EQ(h.size(), 4u);
  EXPECT_EQ(convex_hull_2d({{0, 0}, {2, 0}, {1, 1}, {2, 2}, {0, 2}, {1, 0}}).size(), 4u);
}

TEST(ComposeScene, DeterministicPerSeed) {
  ComposeOptions options;
  options.object_count = 4;
  options.seed = 42;
  const std::string a = scene_to_json(compose_scene(options));
  EXPECT_EQ(a, scene_to_json(compose_scene(options)));
  options.seed = 43;
  EXPECT_NE(a, scene_to_json(compose_scene(options)));
  // The first K objects do not depend on how many follow.
  options.object_count = 3;
  const Scene three = compose_scene(options);
  options.object_count = 4;
  const Scene four = compose_scene(options);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(three.objects[std::size_t(i)].name, four.objects[std::size_t(i)].name);
    EXPECT_EQ(three.objects[std::size_t(i)].seed, four.objects[std::size_t(i)].seed);
    EXPECT_EQ(three.objects[std::size_t(i)].X_WO.matrix(),
              four.objects[std::size_t(i)].X_WO.matrix());
  }
}

TEST(ComposeScene, CategoryListAndErrors) {
  ComposeOptions options;
  options.categories = {"cup"};
  options.object_count = 3;
  options.table.size = {1.0, 1.0};
  const Scene s = compose_scene(options);
  ASSERT_EQ(s.objects.size(), 3u);
  EXPECT_EQ(s.objects[2].name, "cup_2");
  EXPECT_NE(s.objects[0].seed, s.objects[1].seed);

  options.object_count = 0;
  EXPECT_TRUE(compose_scene(options).objects.empty());

  options.object_count = 30;
  options.table.size = {0.3, 0.3};
  try {
    compose_scene(options);
    ADD_FAILURE() << "an over-full table was accepted";
  } catch (const NoSolution& e) {
    EXPECT_NE(std::string(e.what()).find(" of 30 objects"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("compose_scene: placed "), std::string::npos) << e.what();
  }
  options.object_count = 1;
  options.table.size = {0.01, 0.01};  // nothing fits
  EXPECT_THROW(compose_scene(options), NoSolution);
  options.table.size = {0.8, 0.6};
  options.categories = {"cupp"};
  EXPECT_THROW(compose_scene(options), InvalidInput);
  options.categories = {"cup", "cup"};
  EXPECT_THROW(compose_scene(options), InvalidInput);
  options.categories = {};
  options.object_count = -1;
  EXPECT_THROW(compose_scene(options), InvalidInput);
  options.object_count = 1;
  options.clearance = std::nan("");
  EXPECT_THROW(compose_scene(options), InvalidInput);
}

}  // namespace
}  // namespace partgrasp
