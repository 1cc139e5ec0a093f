// The plan viewer page: one self-contained HTML file (three.js bundled and inlined, the scene
// inlined as JSON) that opens offline and shows the surfel map, meshes, the ranked grasps, the
// robot and its path in 3-D. The viewer itself lives in bindings/viewer (JavaScript); this side
// only writes the scene document, whose format ("partgrasp-viewer", version 1) is described in
// bindings/viewer/README.md.
//
// Frames: everything is given in the world frame W (z up), metres.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "partgrasp/pipeline/grasp/gripper.hpp"
#include "partgrasp/pipeline/motion/robot_model.hpp"

namespace partgrasp {

// One point layer, e.g. "surfel map" or "target part".
struct ViewerPoints {
  std::string name;
  std::vector<Eigen::Vector3f> p_W;
  std::vector<std::array<std::uint8_t, 3>> rgb;  // one per point (same size as p_W)
  float point_size_m = 0.004f;                   // drawn size, world units (> 0)
  bool visible = true;                           // initial state of the layer's checkbox
};

// A triangle mesh, e.g. the table.
struct ViewerMesh {
  std::string name;
  std::vector<Eigen::Vector3f> vertices_W;
  std::vector<std::array<int, 3>> triangles;  // 0-based indices into vertices_W
  std::array<std::uint8_t, 3> rgb{200, 200, 200};
  float opacity = 1.0f;  // in [0, 1]
};

struct ViewerGrasp {
  // The gripper frame G (gripper.hpp: z approach, x closing), drawn with the scene's gripper.
  Eigen::Isometry3d X_WG = Eigen::Isometry3d::Identity();
  double opening = 0.085;  // m, distance between the fingers' inner faces, in (0, max_aperture]
  double score = 0;
  bool chosen = false;  // drawn solid and bright; the others faint
};

// One waypoint of the arm path.
struct ViewerPathPoint {
  double time_s = 0;                    // non-decreasing along the path
  std::vector<Eigen::Isometry3d> X_WL;  // world from link, one per RobotModel link
};

struct ViewerLegendEntry {
  std::string name;
  std::array<std::uint8_t, 3> rgb{0, 0, 0};
};

// A picture shown in a panel over the 3-D view (e.g. frames of the physics run), as PNG bytes.
struct ViewerImage {
  std::string caption;
  std::string png;
};

struct ViewerScene {
  std::string title;
  std::vector<ViewerPoints> clouds;
  std::vector<ViewerMesh> meshes;
  ParallelJawGripper gripper;  // the hand drawn for every grasp (its HandBoxes)
  std::vector<ViewerGrasp> grasps;
  // Links' collision shapes, drawn at each waypoint's X_WL · X_LS. May be null (no arm). The
  // model must outlive the calls below; it is not kept.
  const RobotModel* robot = nullptr;
  // Empty: no arm drawn. One waypoint: the arm at that pose, no slider.
  std::vector<ViewerPathPoint> path;
  std::vector<ViewerLegendEntry> legend;  // part name -> colour
  // Drawn by the page itself (HTML, not the 3-D viewer) in the bottom-right corner.
  std::vector<ViewerImage> images;
  // A fixed view {eye, target, up} (tests, docs); without it the viewer fits the bounds.
  std::optional<std::array<Eigen::Vector3d, 3>> camera_eye_target_up;
};

// The scene as the viewer's JSON document (format "partgrasp-viewer", version 1; see
// bindings/viewer/README.md): points, colours and mesh arrays as base64 little-endian binary
// (float32 positions, exact), poses as 16 numbers in column-major order rounded to 1e-6.
// Validates first and throws InvalidInput naming the element and what was expected, e.g.
// "clouds[1].rgb: 10 colours for 12 points": array sizes, finite values, point sizes > 0,
// triangle indices in range, opacities in [0, 1], the gripper (ParallelJawGripper::validate),
// grasp openings, rigid poses, path link counts equal to the robot's links, non-decreasing path
// times, a path without a robot, and a camera whose eye equals its target or whose up is parallel
// to the view direction.
std::string viewer_scene_json(const ViewerScene& scene);

// The whole page: HTML with the bundled viewer and the scene JSON inlined (every '<' in the JSON
// written as \u003c, so no string in it can end the script element). Throws Unavailable when
// partgrasp was built without the viewer (PARTGRASP_WITH_VIEWER=OFF), else like
// viewer_scene_json.
std::string viewer_page_html(const ViewerScene& scene);

// Writes viewer_page_html(scene) to `path` atomically (engine/atomic_file.hpp): the file is
// either the whole page or left as it was. Throws like viewer_page_html, and Error when the file
// cannot be written.
void write_viewer_page(const std::filesystem::path& path, const ViewerScene& scene);

// Whether this build carries the viewer bundle (PARTGRASP_WITH_VIEWER=ON).
bool viewer_available();

// The bundled viewer script (three.js and the viewer, minified; ASCII, never containing
// "</script"), or empty when built without the viewer. Static storage: valid for the program.
std::string_view viewer_bundle_js();

}  // namespace partgrasp
