#include "partgrasp/pipeline/plan/viewer_page.hpp"

#include <bit>
#include <cmath>
#include <sstream>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "partgrasp/engine/atomic_file.hpp"
#include "partgrasp/engine/error.hpp"

namespace partgrasp {

namespace {

using Json = nlohmann::ordered_json;  // keys in the order written: the document reads top-down

constexpr std::string_view kFormat = "partgrasp-viewer";
constexpr int kVersion = 1;
constexpr double kCameraFovDeg = 40.0;
// Poses and box corners are written to the micrometre / microradian: far below what a screen
// shows, and short in the file (nlohmann prints the shortest text that reads back the double).
constexpr double kStepsPerUnit = 1e6;

[[noreturn]] void fail(const std::string& message) {
  throw InvalidInput(message);
}

double rounded(double x) {
  // Dividing the integer count (not multiplying by 1e-6, which is inexact) gives the double
  // nearest to the decimal, so 0.4 is written "0.4", not "0.39999999999999997".
  const double r = std::round(x * kStepsPerUnit) / kStepsPerUnit;
  return r == 0.0 ? 0.0 : r;  // no "-0.0" in the file
}

template <class Vector>
std::string text_of(const Vector& v) {
  std::ostringstream out;
  out << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return out.str();
}

template <class Vector>
void require_finite_point(const Vector& v, const std::string& what) {
  if (!v.allFinite()) fail(what + ": " + text_of(v) + ", expected finite coordinates");
}

// The same for every point of a layer; the element's name is only made for the message (a map
// has 100 k points).
void require_finite_points(const std::vector<Eigen::Vector3f>& points, const std::string& what) {
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite())
      require_finite_point(points[i], what + "[" + std::to_string(i) + "]");
  }
}

void require_rigid(const Eigen::Isometry3d& X, const std::string& what) {
  if (!X.matrix().allFinite()) fail(what + ": not finite, expected a rigid transform");
  const Eigen::Matrix3d R = X.linear();
  const double orthogonality =
      (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const bool last_row_ok =
      (X.matrix().row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() < 1e-12;
  if (orthogonality > 1e-6 || R.determinant() < 0 || !last_row_ok) {
    std::ostringstream message;
    message << what << ": not a rigid transform (|R^T R - I| = " << orthogonality
            << ", det R = " << R.determinant() << "), expected a rotation and a translation";
    fail(message.str());
  }
}

// The 16 entries in column-major order (what three.js Matrix4.fromArray reads).
Json matrix_json(const Eigen::Isometry3d& X) {
  Json out = Json::array();
  for (int col = 0; col < 4; ++col)
    for (int row = 0; row < 4; ++row) out.push_back(rounded(X.matrix()(row, col)));
  return out;
}

Json vector_json(const Eigen::Vector3d& v) {
  return Json::array({rounded(v.x()), rounded(v.y()), rounded(v.z())});
}

Json rgb_json(const std::array<std::uint8_t, 3>& rgb) {
  return Json::array({int(rgb[0]), int(rgb[1]), int(rgb[2])});
}

// Standard base64 (RFC 4648 §4, with padding): what the browser's atob() reads.
std::string base64(const std::vector<std::uint8_t>& bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= bytes.size(); i += 3) {
    const std::uint32_t word = (std::uint32_t(bytes[i]) << 16) |
                               (std::uint32_t(bytes[i + 1]) << 8) | std::uint32_t(bytes[i + 2]);
    out += kAlphabet[(word >> 18) & 63];
    out += kAlphabet[(word >> 12) & 63];
    out += kAlphabet[(word >> 6) & 63];
    out += kAlphabet[word & 63];
  }
  const std::size_t rest = bytes.size() - i;
  if (rest > 0) {
    std::uint32_t word = std::uint32_t(bytes[i]) << 16;
    if (rest == 2) word |= std::uint32_t(bytes[i + 1]) << 8;
    out += kAlphabet[(word >> 18) & 63];
    out += kAlphabet[(word >> 12) & 63];
    out += rest == 2 ? kAlphabet[(word >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

// Little-endian bytes whatever the host: the document's byte order.
void append_le32(std::vector<std::uint8_t>& out, std::uint32_t word) {
  for (int shift = 0; shift < 32; shift += 8) out.push_back(std::uint8_t((word >> shift) & 0xFF));
}

std::string float32_base64(const std::vector<Eigen::Vector3f>& points) {
  std::vector<std::uint8_t> bytes;
  bytes.reserve(12 * points.size());
  for (const Eigen::Vector3f& p : points)
    for (int k = 0; k < 3; ++k) append_le32(bytes, std::bit_cast<std::uint32_t>(p[k]));
  return base64(bytes);
}

void validate_cloud(const ViewerPoints& cloud, const std::string& what) {
  if (cloud.rgb.size() != cloud.p_W.size()) {
    fail(what + ".rgb: " + std::to_string(cloud.rgb.size()) + " colours for " +
         std::to_string(cloud.p_W.size()) + " points");
  }
  require_finite_points(cloud.p_W, what + ".p_W");
  // >= 1e-6: the size is written to the micrometre, and must stay > 0 there.
  if (!std::isfinite(cloud.point_size_m) || cloud.point_size_m < 1e-6f) {
    std::ostringstream message;
    message << what << ".point_size_m: " << cloud.point_size_m
            << ", expected a finite value >= 1e-6 m";
    fail(message.str());
  }
}

void validate_mesh(const ViewerMesh& mesh, const std::string& what) {
  require_finite_points(mesh.vertices_W, what + ".vertices_W");
  const auto count = static_cast<long long>(mesh.vertices_W.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (const int index : mesh.triangles[t]) {
      if (index < 0 || index >= count) {
        fail(what + ".triangles[" + std::to_string(t) + "]: index " + std::to_string(index) +
             ", expected in [0, " + std::to_string(count) + ") (the mesh's vertices)");
      }
    }
  }
  if (!(mesh.opacity >= 0.0f && mesh.opacity <= 1.0f)) {
    std::ostringstream message;
    message << what << ".opacity: " << mesh.opacity << ", expected in [0, 1]";
    fail(message.str());
  }
}

void validate_grasp(const ViewerGrasp& grasp, const ParallelJawGripper& gripper,
                    const std::string& what) {
  require_rigid(grasp.X_WG, what + ".X_WG");
  if (!std::isfinite(grasp.opening) || grasp.opening <= 0.0 ||
      grasp.opening > gripper.max_aperture) {
    std::ostringstream message;
    message << what << ".opening: " << grasp.opening << " m, expected in (0, "
            << gripper.max_aperture << "] (the gripper's max_aperture)";
    fail(message.str());
  }
  if (!std::isfinite(grasp.score)) {
    std::ostringstream message;
    message << what << ".score: " << grasp.score << ", expected a finite number";
    fail(message.str());
  }
}

void validate_path(const ViewerScene& scene) {
  if (scene.path.empty()) return;
  if (scene.robot == nullptr) {
    fail("path: " + std::to_string(scene.path.size()) +
         " waypoints but no robot (ViewerScene::robot is null)");
  }
  const std::size_t links = scene.robot->links.size();
  for (std::size_t k = 0; k < scene.path.size(); ++k) {
    const ViewerPathPoint& point = scene.path[k];
    const std::string what = "path[" + std::to_string(k) + "]";
    if (!std::isfinite(point.time_s)) fail(what + ".time_s: not finite");
    if (k > 0 && point.time_s < scene.path[k - 1].time_s) {
      std::ostringstream message;
      message << what << ".time_s: " << point.time_s << " s, before path[" << k - 1
              << "].time_s = " << scene.path[k - 1].time_s << " s (times must not decrease)";
      fail(message.str());
    }
    if (point.X_WL.size() != links) {
      fail(what + ".X_WL: " + std::to_string(point.X_WL.size()) + " link poses, the robot " +
           scene.robot->name + " has " + std::to_string(links) + " links");
    }
    for (std::size_t l = 0; l < links; ++l)
      require_rigid(point.X_WL[l], what + ".X_WL[" + std::to_string(l) + "]");
  }
}

void validate_camera(const std::array<Eigen::Vector3d, 3>& eye_target_up) {
  const auto& [eye, target, up] = eye_target_up;
  require_finite_point(eye, "camera.eye");
  require_finite_point(target, "camera.target");
  require_finite_point(up, "camera.up");
  const Eigen::Vector3d view = target - eye;
  if (view.norm() < 1e-9) fail("camera: eye " + text_of(eye) + " equals target, expected apart");
  if (up.norm() < 1e-9 || view.normalized().cross(up.normalized()).norm() < 1e-6) {
    fail("camera.up: " + text_of(up) +
         " is zero or parallel to the view direction, expected across it");
  }
}

void validate_scene(const ViewerScene& scene) {
  for (std::size_t i = 0; i < scene.clouds.size(); ++i)
    validate_cloud(scene.clouds[i], "clouds[" + std::to_string(i) + "]");
  for (std::size_t i = 0; i < scene.meshes.size(); ++i)
    validate_mesh(scene.meshes[i], "meshes[" + std::to_string(i) + "]");
  try {
    scene.gripper.validate();
  } catch (const InvalidInput& e) {
    fail(std::string("gripper: ") + e.what());
  }
  for (std::size_t i = 0; i < scene.grasps.size(); ++i)
    validate_grasp(scene.grasps[i], scene.gripper, "grasps[" + std::to_string(i) + "]");
  if (scene.robot != nullptr) {
    try {
      validate_robot_model(*scene.robot);
    } catch (const InvalidInput& e) {
      fail(std::string("robot: ") + e.what());
    }
  }
  validate_path(scene);
  if (scene.camera_eye_target_up) validate_camera(*scene.camera_eye_target_up);
}

Json box_json(const GripperBox& box) {
  return Json::array({rounded(box.min_G.x()), rounded(box.min_G.y()), rounded(box.min_G.z()),
                      rounded(box.max_G.x()), rounded(box.max_G.y()), rounded(box.max_G.z())});
}

const char* kind_name(CollisionShape::Kind kind) {
  switch (kind) {
    case CollisionShape::Kind::box:
      return "box";
    case CollisionShape::Kind::cylinder:
      return "cylinder";
    case CollisionShape::Kind::sphere:
      return "sphere";
  }
  return "box";
}

Json robot_json(const RobotModel& robot) {
  Json links = Json::array();
  for (const RobotLink& link : robot.links) {
    Json shapes = Json::array();
    for (const CollisionShape& shape : link.shapes) {
      shapes.push_back({{"kind", kind_name(shape.kind)},
                        {"size", vector_json(shape.size)},
                        {"X_LS", matrix_json(shape.X_LS)}});
    }
    links.push_back({{"name", link.name}, {"shapes", std::move(shapes)}});
  }
  return {{"name", robot.name}, {"X_LT", matrix_json(robot.X_LT)}, {"links", std::move(links)}};
}

Json scene_document(const ViewerScene& scene) {
  Json doc;
  doc["format"] = kFormat;
  doc["version"] = kVersion;
  doc["title"] = scene.title;

  Json clouds = Json::array();
  for (const ViewerPoints& cloud : scene.clouds) {
    std::vector<std::uint8_t> colours;
    colours.reserve(3 * cloud.rgb.size());
    for (const auto& c : cloud.rgb) colours.insert(colours.end(), c.begin(), c.end());
    clouds.push_back({{"name", cloud.name},
                      {"count", cloud.p_W.size()},
                      {"point_size_m", rounded(cloud.point_size_m)},
                      {"visible", cloud.visible},
                      {"positions", float32_base64(cloud.p_W)},
                      {"colors", base64(colours)}});
  }
  doc["clouds"] = std::move(clouds);

  Json meshes = Json::array();
  for (const ViewerMesh& mesh : scene.meshes) {
    std::vector<std::uint8_t> indices;
    indices.reserve(12 * mesh.triangles.size());
    for (const auto& triangle : mesh.triangles)
      for (const int index : triangle) append_le32(indices, std::uint32_t(index));
    meshes.push_back({{"name", mesh.name},
                      {"rgb", rgb_json(mesh.rgb)},
                      {"opacity", rounded(mesh.opacity)},
                      {"vertex_count", mesh.vertices_W.size()},
                      {"triangle_count", mesh.triangles.size()},
                      {"vertices", float32_base64(mesh.vertices_W)},
                      {"triangles", base64(indices)}});
  }
  doc["meshes"] = std::move(meshes);

  const ParallelJawGripper& g = scene.gripper;
  doc["gripper"] = {{"finger_width", g.finger_width}, {"max_aperture", g.max_aperture},
                    {"finger_depth", g.finger_depth}, {"finger_height", g.finger_height},
                    {"palm_width", g.palm_width},     {"palm_height", g.palm_height},
                    {"palm_depth", g.palm_depth},     {"clearance", g.clearance}};
  Json grasps = Json::array();
  for (const ViewerGrasp& grasp : scene.grasps) {
    const HandBoxes hand = scene.gripper.boxes(grasp.opening);
    grasps.push_back(
        {{"X_WG", matrix_json(grasp.X_WG)},
         {"opening", grasp.opening},
         {"score", grasp.score},
         {"chosen", grasp.chosen},
         {"hand_boxes", Json::array({box_json(hand.fingers[0]), box_json(hand.fingers[1]),
                                     box_json(hand.palm)})}});
  }
  doc["grasps"] = std::move(grasps);

  doc["robot"] = scene.robot != nullptr ? robot_json(*scene.robot) : Json(nullptr);
  Json path = Json::array();
  for (const ViewerPathPoint& point : scene.path) {
    Json poses = Json::array();
    for (const Eigen::Isometry3d& X_WL : point.X_WL) poses.push_back(matrix_json(X_WL));
    path.push_back({{"time_s", point.time_s}, {"X_WL", std::move(poses)}});
  }
  doc["path"] = std::move(path);

  Json legend = Json::array();
  for (const ViewerLegendEntry& entry : scene.legend)
    legend.push_back({{"name", entry.name}, {"rgb", rgb_json(entry.rgb)}});
  doc["legend"] = std::move(legend);

  if (scene.camera_eye_target_up) {
    const auto& [eye, target, up] = *scene.camera_eye_target_up;
    doc["camera"] = {{"eye", vector_json(eye)},
                     {"target", vector_json(target)},
                     {"up", vector_json(up)},
                     {"fov_deg", kCameraFovDeg}};
  }
  return doc;
}

std::string html_escaped(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// In JSON text '<' can only stand inside a string (UTF-8 never puts the byte 0x3C inside a
// multi-byte character), where \u003c means the same; with no '<' left, neither "</script" nor
// "<!--" can end or re-open the element that holds the document.
std::string script_safe(std::string json) {
  std::string out;
  out.reserve(json.size());
  for (const char c : json) {
    if (c == '<')
      out += "\\u003c";
    else
      out += c;
  }
  return out;
}

}  // namespace

std::string viewer_scene_json(const ViewerScene& scene) {
  validate_scene(scene);
  // Invalid UTF-8 in a name would make dump() throw a type_error; replace it instead, the
  // names are for display only.
  return scene_document(scene).dump(-1, ' ', false, Json::error_handler_t::replace);
}

#ifndef PARTGRASP_HAVE_VIEWER
// Built without the viewer: the generated bundle source (bindings/viewer/embed.cmake) is absent.
std::string_view viewer_bundle_js() {
  return {};
}
#endif

bool viewer_available() {
  return !viewer_bundle_js().empty();
}

std::string viewer_page_html(const ViewerScene& scene) {
  const std::string_view bundle = viewer_bundle_js();
  if (bundle.empty()) {
    throw Unavailable(
        "viewer: built without the viewer (PARTGRASP_WITH_VIEWER=OFF); reconfigure with "
        "-DPARTGRASP_WITH_VIEWER=ON after bash scripts/setup.sh");
  }
  const std::string json = script_safe(viewer_scene_json(scene));
  const std::string title = html_escaped(scene.title.empty() ? "partgrasp plan" : scene.title);
  std::string page;
  page.reserve(json.size() + bundle.size() + 1024);
  page += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  page += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  page += "<title>" + title + "</title>\n</head>\n<body>\n";
  page +=
      "<noscript>This page shows a partgrasp plan in 3-D; it needs JavaScript and "
      "WebGL.</noscript>\n";
  if (!scene.images.empty()) {
    page +=
        "<div id=\"partgrasp-images\" style=\"position:fixed;right:8px;bottom:8px;z-index:10;"
        "max-width:45vw;background:rgba(255,255,255,0.92);padding:6px;font:12px sans-serif\">\n";
    for (const ViewerImage& image : scene.images)
      page += "<figure style=\"margin:0\"><img alt=\"" + html_escaped(image.caption) +
              "\" style=\"max-width:100%\" src=\"data:image/png;base64," +
              base64(std::vector<std::uint8_t>(image.png.begin(), image.png.end())) +
              "\"><figcaption>" + html_escaped(image.caption) + "</figcaption></figure>\n";
    page += "</div>\n";
  }
  page += "<script id=\"partgrasp-scene\" type=\"application/json\">";
  page += json;
  page += "</script>\n<script>\n";
  page += bundle;
  page += "\n</script>\n</body>\n</html>\n";
  return page;
}

void write_viewer_page(const std::filesystem::path& path, const ViewerScene& scene) {
  const std::string page = viewer_page_html(scene);
  write_file_atomically(path, std::span<const char>(page.data(), page.size()));
}

}  // namespace partgrasp
