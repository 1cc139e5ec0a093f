// A tabletop scene: what a simulated robot scans. A table plane, objects standing on it (each a
// member of a procedural family, pipeline/synth/object_families.hpp, or a mesh file), and an
// optional scan path of sensor poses. The file format is documented in docs/scene-format.md.
//
// Frames and units: metres; the world frame W has z up and the table top is the plane
// z = table.height, centred on the origin in x and y. X_WO is the world-from-object pose of an
// object (p_W = X_WO * p_O), X_WS the world-from-sensor pose of a scan pose, sensor frame in the
// OpenCV convention (z forward, x right, y down).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "partgrasp/engine/tri_mesh.hpp"

namespace partgrasp {

// The scene file format version this build reads and writes ("partgrasp_scene": 1).
inline constexpr int kSceneFormatVersion = 1;

struct Table {
  double height = 0.0;             // z of the table top in W, m
  Eigen::Vector2d size{0.8, 0.6};  // FULL size along x and y, m (centred on the origin)
  double thickness = 0.02;         // m; only used for the table's mesh (table_mesh())
};

struct SceneObject {
  std::string name;      // unique within the scene
  std::string category;  // what the object is (ground truth); for family objects == family
  // Exactly one of `family` (a category of synth_categories(), with `seed`) and `mesh` is set.
  std::string family;
  std::uint64_t seed = 0;  // family objects only: the member make_synth_object(family, seed)
  // A mesh file (OFF/OBJ/PLY, optionally .gz, read with read_mesh()); a relative path is taken
  // relative to the folder of the scene file (the `scene_dir` of the functions below).
  std::filesystem::path mesh;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  // Part names in label order. Family objects: exactly synth_parts(family) (filled in by the
  // reader when the file leaves it out). Mesh objects: empty (use the mesh's own label set) or
  // the names of the mesh's labels 0, 1, ...
  std::vector<std::string> parts;
};

// Sensors on a circular arc around a vertical axis, all looking at `centre`: pose i sits at
// angle θ_i = start_deg + (end_deg − start_deg) · i / (count − 1) (θ_0 = start_deg when
// count == 1), at p_W = centre + (radius cos θ_i, radius sin θ_i, height). Angles are measured
// in the xy plane from +x towards +y.
struct ScanArc {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // the look-at point, W, m
  double radius = 0.5;                               // horizontal distance to the axis, m, >= 0
  double height = 0.4;  // sensor z minus centre z, m (radius and height not both 0)
  double start_deg = 0.0;
  double end_deg = 360.0;
  int count = 8;  // 1 .. 100000
};

struct ScanPath {
  enum class Kind { poses, arc };
  Kind kind = Kind::poses;
  std::vector<Eigen::Isometry3d> poses;  // kind == poses: X_WS, at least one
  ScanArc arc;                           // kind == arc
};

struct Scene {
  int version = kSceneFormatVersion;
  Table table;
  std::vector<SceneObject> objects;
  std::optional<ScanPath> scan_path;
  std::uint64_t seed = 0;  // the seed the scene was composed with (informative)
};

// The sensor poses X_WS of a scan path. Arc poses look at the centre: the sensor's z axis is
// the unit vector from the sensor to the centre, its x axis is (−sin θ, cos θ, 0) (horizontal,
// "right" for an upright camera), y = z × x points down. Throws InvalidInput for an invalid
// path (see validate_scene).
std::vector<Eigen::Isometry3d> scan_poses(const ScanPath& path);

// Semantic checks of a scene held in memory (the reader runs them too; the writer before
// writing). Throws InvalidInput "<source>: <field>: <what was expected>" for: a version other
// than kSceneFormatVersion; a non-finite or non-positive table size or thickness, a non-finite
// height; an object without a name, or a name used twice; an object with both or neither of
// family and mesh, an unknown family (the message lists the known ones), a category that is
// not the family, a mesh object without category, parts that are not the family's; a pose
// that is not finite or whose rotation is not proper (orthonormal, det +1, within 1e-9); an
// empty pose list; an arc with a non-finite value, negative radius, radius and height both 0,
// or count outside [1, 100000].
void validate_scene(const Scene& scene, std::string_view source = "scene");

// Parses scene JSON text; `source_name` names it in errors (e.g. the file name).
//  - ParseError(source_name, line, "column C: ...") for text that is not JSON (nlohmann's reason).
//  - InvalidInput "<source>: <field>: <what>" for JSON that is not a valid scene: a missing
//    required key, an unknown key (typos are not ignored), a key given twice, a value of the
//    wrong type, a number that overflows a double (1e400), an unsupported "partgrasp_scene"
//    version, a zero quaternion, and everything validate_scene() checks.
Scene parse_scene_json(std::string_view text, std::string_view source_name = "scene");

// Reads and parses a scene file (read_file_bytes: may be gzip-compressed). Errors as
// parse_scene_json with the path as the source; ParseError "cannot open" for a missing file.
Scene read_scene_file(const std::filesystem::path& path);

// The scene as JSON text (2-space indented), the form write_scene_file writes. Poses are
// written as "xyz" and "quaternion_wxyz" (w >= 0); doubles in the shortest form that reads back
// to the same value. Runs validate_scene first.
std::string scene_to_json(const Scene& scene);

// Writes scene_to_json(scene) atomically (a temporary beside `path`, then renamed), so readers
// never see a half-written file. InvalidInput from validation, Error when it cannot be written.
void write_scene_file(const Scene& scene, const std::filesystem::path& path);

// ---- Instantiation: the geometry a sensor sees ----

// The object's mesh in the world frame (vertices mapped by X_WO), with its face labels and its
// label set: the part names (family objects: synth_parts order). A mesh file is resolved against
// `scene_dir` when relative. Throws what make_synth_object / read_mesh throw, and InvalidInput
// when `parts` disagrees with the mesh file's label set or its labels do not fit `parts`.
TriMesh scene_object_mesh(const SceneObject& object, const std::filesystem::path& scene_dir);

// The table top as a closed box: x, y within ±size/2, z in [height − thickness, height],
// outward wound, 12 faces, face label 0 = "table".
TriMesh table_mesh(const Table& table);

// All objects (in scene order), then optionally the table, as one mesh in W.
//  - mesh.face_labels index mesh.label_set, whose entries are "<object name>/<part name>" for
//    every part of every object, in object order then part order, followed by "table" when the
//    table is included. A face without a part label keeps -1. Per-vertex labels and colours are
//    not kept.
//  - face_object[f]: index into scene.objects of the object face f belongs to; -1 = the table.
//  - face_part[f]: the object-local part label of face f (an index into that object's parts,
//    i.e. its mesh's label set); -1 = none or the table.
//  - first_label[o]: where object o's parts start in mesh.label_set, so the combined label of a
//    labelled face is first_label[face_object[f]] + face_part[f].
struct WorldMesh {
  TriMesh mesh;
  std::vector<std::int32_t> face_object;
  std::vector<std::int32_t> face_part;
  std::vector<std::int32_t> first_label;
};
WorldMesh scene_world_mesh(const Scene& scene, const std::filesystem::path& scene_dir,
                           bool with_table = true);

}  // namespace partgrasp
