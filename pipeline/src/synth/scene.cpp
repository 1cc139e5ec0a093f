// The scene file (docs/scene-format.md): JSON read through a SAX handler that keeps the path of
// the value being parsed (so an overflowing number or a repeated key can be named), then walked
// with strict checks (every key known, every type as expected), then validate_scene().
#include "partgrasp/pipeline/synth/scene.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "partgrasp/engine/atomic_file.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"
#include "partgrasp/engine/mesh_io.hpp"
#include "partgrasp/pipeline/synth/object_families.hpp"

namespace partgrasp {

namespace {

using nlohmann::json;

constexpr int kMaxScanPoses = 100000;

[[noreturn]] void fail(std::string_view source, const std::string& field, const std::string& what) {
  throw InvalidInput(std::string(source) + ": " + (field.empty() ? "top level" : field) + ": " +
                     what);
}

// A number for a message: 6 significant digits, no trailing zeros.
std::string number_text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string child(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}
std::string element(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

// ---- JSON text -> DOM, keeping the path of what is being parsed ----

// Builds the DOM like nlohmann's own parser, but knows at every event where in the document it
// is, so that a number overflowing a double (nlohmann refuses 1e400 through parse_error) and a
// key given twice (nlohmann would silently keep the last) can be reported with their field.
class PathTrackingBuilder {
 public:
  PathTrackingBuilder(json& root, std::string_view text, std::string_view source)
      : root_(root), text_(text), source_(source) {}

  bool null() { return add(json(nullptr)); }
  bool boolean(bool v) { return add(json(v)); }
  bool number_integer(json::number_integer_t v) { return add(json(v)); }
  bool number_unsigned(json::number_unsigned_t v) { return add(json(v)); }
  bool number_float(json::number_float_t v, const json::string_t&) { return add(json(v)); }
  bool string(json::string_t& v) { return add(json(std::move(v))); }
  bool binary(json::binary_t& v) { return add(json(json::binary_t(std::move(v)))); }

  bool start_object(std::size_t) {
    std::string path = current_path();  // before insert() moves on to the next element
    json* container = insert(json::object());
    stack_.push_back(Frame{container, std::move(path), "", 0, {}});
    return true;
  }
  bool key(json::string_t& k) {
    Frame& f = stack_.back();
    if (!f.keys.insert(k).second) fail(source_, f.path, "key '" + k + "' is given twice");
    f.key = k;
    return true;
  }
  bool end_object() {
    stack_.pop_back();
    return true;
  }
  bool start_array(std::size_t) {
    std::string path = current_path();  // before insert() moves on to the next element
    json* container = insert(json::array());
    stack_.push_back(Frame{container, std::move(path), "", 0, {}});
    return true;
  }
  bool end_array() {
    stack_.pop_back();
    return true;
  }

  bool parse_error(std::size_t position, const std::string& /*last_token*/,
                   const json::exception& ex) {
    // `position` counts the characters read, the offending one included (nlohmann's column
    // convention: the last character of the offending token).
    const std::size_t at = std::min(position > 0 ? position - 1 : 0, text_.size());
    const std::size_t line_start = text_.rfind('\n', at == 0 ? 0 : at - 1);
    const std::int64_t line = 1 + std::count(text_.begin(), text_.begin() + at, '\n');
    const std::size_t column =
        at - (line_start == std::string_view::npos || at == 0 ? 0 : line_start + 1) + 1;
    std::string reason = ex.what();
    const std::size_t colon = reason.find(": ");
    if (colon != std::string::npos && reason.find("parse error") != std::string::npos)
      reason = reason.substr(colon + 2);
    else if (const std::size_t bracket = reason.find("] "); bracket != std::string::npos)
      reason = reason.substr(bracket + 2);
    if (ex.id == 406)  // out_of_range.406: a number too large for a double
      throw InvalidInput(std::string(source_) + " line " + std::to_string(line) + ": " +
                         (current_path().empty() ? "top level" : current_path()) + ": " + reason +
                         ", expected a finite number");
    throw ParseError(std::string(source_), line,
                     "column " + std::to_string(column) + ": " + reason);
  }

 private:
  struct Frame {
    json* container;
    std::string path;  // of the container
    std::string key;   // objects: the key of the value being parsed
    std::size_t next_index;
    std::set<std::string> keys;
  };

  // The path of the value about to be parsed.
  std::string current_path() const {
    if (stack_.empty()) return "";
    const Frame& f = stack_.back();
    return f.container->is_array() ? element(f.path, f.next_index) : child(f.path, f.key);
  }

  // Only the innermost open container ever grows, so the pointers kept for the outer ones stay
  // valid (their own storage is not touched until the inner one is closed).
  json* insert(json&& v) {
    if (stack_.empty()) {
      root_ = std::move(v);
      return &root_;
    }
    Frame& f = stack_.back();
    if (f.container->is_array()) {
      f.container->push_back(std::move(v));
      ++f.next_index;
      return &f.container->back();
    }
    json& slot = (*f.container)[f.key];
    slot = std::move(v);
    return &slot;
  }
  bool add(json&& v) {
    insert(std::move(v));
    return true;
  }

  json& root_;
  std::string_view text_;
  std::string_view source_;
  std::vector<Frame> stack_;
};

// ---- DOM -> Scene, strictly ----

std::string got(const json& j) {
  return std::string(", got ") + j.type_name();
}

class SceneReader {
 public:
  explicit SceneReader(std::string_view source) : source_(source) {}

  [[noreturn]] void fail_at(const std::string& field, const std::string& what) const {
    fail(source_, field, what);
  }

  void expect_object(const json& j, const std::string& path) const {
    if (!j.is_object()) fail_at(path, "expected a JSON object" + got(j));
  }

  // Every key of `j` must be one of `allowed`.
  void check_keys(const json& j, const std::string& path,
                  const std::vector<std::string>& allowed) const {
    for (const auto& [key, value] : j.items()) {
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end())
        fail_at(path, "unknown key '" + key + "' (expected " + join_names(allowed) + ")");
    }
  }

  const json& required(const json& j, const std::string& path, const std::string& key) const {
    const auto it = j.find(key);
    if (it == j.end()) fail_at(path, "missing required key '" + key + "'");
    return *it;
  }

  double number(const json& j, const std::string& path) const {
    if (!j.is_number()) fail_at(path, "expected a finite number" + got(j));
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail_at(path, "expected a finite number");
    return v;
  }

  std::uint64_t unsigned_integer(const json& j, const std::string& path) const {
    if (j.is_number_unsigned()) return j.get<std::uint64_t>();
    if (j.is_number_integer())
      fail_at(path,
              "expected a non-negative integer, got " + std::to_string(j.get<std::int64_t>()));
    fail_at(path,
            "expected a non-negative integer (0 .. 2^64-1)" +
                (j.is_number_float() ? std::string(", got a fractional or out-of-range number")
                                     : got(j)));
  }

  int integer(const json& j, const std::string& path, int lo, int hi) const {
    std::string range = "[";
    range += std::to_string(lo);
    range += ", ";
    range += std::to_string(hi);
    range += "]";
    if (!j.is_number_integer()) fail_at(path, "expected an integer in " + range + got(j));
    if (j.is_number_unsigned() && j.get<std::uint64_t>() > std::uint64_t(hi))
      fail_at(path, j.dump() + " is outside " + range);
    const std::int64_t v = j.get<std::int64_t>();
    if (v < lo || v > hi) fail_at(path, std::to_string(v) + " is outside " + range);
    return int(v);
  }

  std::string string(const json& j, const std::string& path) const {
    if (!j.is_string()) fail_at(path, "expected a string" + got(j));
    std::string s = j.get<std::string>();
    if (s.empty()) fail_at(path, "expected a non-empty string");
    return s;
  }

  template <int N>
  Eigen::Matrix<double, N, 1> vector(const json& j, const std::string& path) const {
    const std::string expected = "expected an array of " + std::to_string(N) + " finite numbers";
    if (!j.is_array()) fail_at(path, expected + got(j));
    if (j.size() != std::size_t(N))
      fail_at(path, expected + ", got " + std::to_string(j.size()) + " elements");
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) {
      const json& e = j[std::size_t(i)];
      if (!e.is_number() || !std::isfinite(e.get<double>()))
        fail_at(path, expected + " (element " + std::to_string(i) + " is " +
                          (e.is_number() ? "not finite" : std::string("a ") + e.type_name()) + ")");
      v[i] = e.get<double>();
    }
    return v;
  }

  // {"xyz": [x, y, z], "rpy_deg": [r, p, y]} or {"xyz": ..., "quaternion_wxyz": [w, x, y, z]};
  // no orientation = identity.
  Eigen::Isometry3d pose(const json& j, const std::string& path) const {
    expect_object(j, path);
    check_keys(j, path, {"xyz", "rpy_deg", "quaternion_wxyz"});
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = vector<3>(required(j, path, "xyz"), child(path, "xyz"));
    const bool has_rpy = j.contains("rpy_deg"), has_quat = j.contains("quaternion_wxyz");
    if (has_rpy && has_quat) fail_at(path, "give either 'rpy_deg' or 'quaternion_wxyz', not both");
    if (has_rpy) {
      const Eigen::Vector3d rpy =
          vector<3>(j["rpy_deg"], child(path, "rpy_deg")) * (std::numbers::pi / 180.0);
      X.linear() = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                    Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                    Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                       .toRotationMatrix();
    } else if (has_quat) {
      const std::string qpath = child(path, "quaternion_wxyz");
      const Eigen::Vector4d wxyz = vector<4>(j["quaternion_wxyz"], qpath);
      const double norm = wxyz.norm();
      if (!(norm >= 1e-9) || !std::isfinite(norm))
        fail_at(qpath, "the quaternion has norm " + number_text(norm) +
                           ", expected a non-zero quaternion (it is normalised)");
      const Eigen::Quaterniond q(wxyz[0] / norm, wxyz[1] / norm, wxyz[2] / norm, wxyz[3] / norm);
      X.linear() = q.toRotationMatrix();
    }
    return X;
  }

  Table table(const json& j, const std::string& path) const {
    expect_object(j, path);
    check_keys(j, path, {"height", "size", "thickness"});
    Table t;
    if (j.contains("height")) t.height = number(j["height"], child(path, "height"));
    if (j.contains("size")) t.size = vector<2>(j["size"], child(path, "size"));
    if (j.contains("thickness")) t.thickness = number(j["thickness"], child(path, "thickness"));
    return t;
  }

  SceneObject object(const json& j, const std::string& path) const {
    expect_object(j, path);
    check_keys(j, path, {"name", "category", "family", "seed", "mesh", "pose", "parts"});
    SceneObject o;
    o.name = string(required(j, path, "name"), child(path, "name"));
    const bool has_family = j.contains("family"), has_mesh = j.contains("mesh");
    if (has_family && has_mesh) fail_at(path, "give either 'family' or 'mesh', not both");
    if (!has_family && !has_mesh)
      fail_at(path, "missing required key 'family' or 'mesh' (what the object is made of)");
    if (has_family) {
      o.family = string(j["family"], child(path, "family"));
      o.category = o.family;
      if (j.contains("seed")) o.seed = unsigned_integer(j["seed"], child(path, "seed"));
    } else {
      o.mesh = string(j["mesh"], child(path, "mesh"));
      if (j.contains("seed"))
        fail_at(child(path, "seed"), "only a family object has a seed (this one has a mesh)");
      if (!j.contains("category"))
        fail_at(path, "missing required key 'category' (required with 'mesh')");
    }
    if (j.contains("category")) o.category = string(j["category"], child(path, "category"));
    o.X_WO = pose(required(j, path, "pose"), child(path, "pose"));
    if (j.contains("parts")) {
      const std::string ppath = child(path, "parts");
      const json& parts = j["parts"];
      if (!parts.is_array()) fail_at(ppath, "expected an array of part names" + got(parts));
      for (std::size_t i = 0; i < parts.size(); ++i)
        o.parts.push_back(string(parts[i], element(ppath, i)));
    }
    return o;
  }

  ScanPath scan_path(const json& j, const std::string& path) const {
    expect_object(j, path);
    check_keys(j, path, {"poses", "arc"});
    const bool has_poses = j.contains("poses"), has_arc = j.contains("arc");
    if (has_poses == has_arc) fail_at(path, "give exactly one of 'poses' and 'arc'");
    ScanPath s;
    if (has_poses) {
      s.kind = ScanPath::Kind::poses;
      const std::string ppath = child(path, "poses");
      const json& poses = j["poses"];
      if (!poses.is_array()) fail_at(ppath, "expected an array of poses" + got(poses));
      for (std::size_t i = 0; i < poses.size(); ++i)
        s.poses.push_back(pose(poses[i], element(ppath, i)));
      return s;
    }
    s.kind = ScanPath::Kind::arc;
    const std::string apath = child(path, "arc");
    const json& a = j["arc"];
    expect_object(a, apath);
    check_keys(a, apath, {"centre", "radius", "height", "start_deg", "end_deg", "count"});
    if (a.contains("centre")) s.arc.centre = vector<3>(a["centre"], child(apath, "centre"));
    s.arc.radius = number(required(a, apath, "radius"), child(apath, "radius"));
    s.arc.height = number(required(a, apath, "height"), child(apath, "height"));
    s.arc.start_deg = number(required(a, apath, "start_deg"), child(apath, "start_deg"));
    s.arc.end_deg = number(required(a, apath, "end_deg"), child(apath, "end_deg"));
    s.arc.count = integer(required(a, apath, "count"), child(apath, "count"), 1, kMaxScanPoses);
    return s;
  }

  Scene scene(const json& root) const {
    if (!root.is_object()) fail_at("", "expected a JSON object" + got(root));
    check_keys(root, "", {"partgrasp_scene", "seed", "table", "objects", "scan_path"});
    Scene s;
    const json& version = required(root, "", "partgrasp_scene");
    if (!version.is_number_integer())
      fail_at("partgrasp_scene",
              "expected the format version " + std::to_string(kSceneFormatVersion) + got(version));
    const bool supported = version.is_number_unsigned()
                               ? version.get<std::uint64_t>() == std::uint64_t(kSceneFormatVersion)
                               : version.get<std::int64_t>() == kSceneFormatVersion;
    if (!supported)
      fail_at("partgrasp_scene", "version " + version.dump() +
                                     " is not supported (this build reads version " +
                                     std::to_string(kSceneFormatVersion) + ")");
    s.version = kSceneFormatVersion;
    if (root.contains("seed")) s.seed = unsigned_integer(root["seed"], "seed");
    if (root.contains("table")) s.table = table(root["table"], "table");
    const json& objects = required(root, "", "objects");
    if (!objects.is_array()) fail_at("objects", "expected an array of objects" + got(objects));
    for (std::size_t i = 0; i < objects.size(); ++i)
      s.objects.push_back(object(objects[i], element("objects", i)));
    if (root.contains("scan_path")) s.scan_path = scan_path(root["scan_path"], "scan_path");
    return s;
  }

 private:
  std::string_view source_;
};

// ---- Validation ----

bool finite(const Eigen::Isometry3d& X) {
  return X.matrix().allFinite();
}

void validate_pose(const Eigen::Isometry3d& X, std::string_view source, const std::string& path) {
  if (!finite(X)) fail(source, path, "the pose has a non-finite entry");
  const Eigen::Matrix3d R = X.linear();
  const double orthogonality =
      (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orthogonality > 1e-9 || R.determinant() < 0)
    fail(source, path, "the rotation is not proper (orthonormal with determinant +1)");
}

void validate_arc(const ScanArc& a, std::string_view source, const std::string& path) {
  if (!a.centre.allFinite()) fail(source, child(path, "centre"), "expected 3 finite numbers");
  if (!std::isfinite(a.radius) || a.radius < 0)
    fail(source, child(path, "radius"), number_text(a.radius) + ", expected a finite number >= 0");
  if (!std::isfinite(a.height)) fail(source, child(path, "height"), "expected a finite number");
  if (a.radius == 0 && a.height == 0)
    fail(source, path, "radius and height are both 0: the sensors would sit at the centre");
  if (!std::isfinite(a.start_deg))
    fail(source, child(path, "start_deg"), "expected a finite number");
  if (!std::isfinite(a.end_deg)) fail(source, child(path, "end_deg"), "expected a finite number");
  if (a.count < 1 || a.count > kMaxScanPoses)
    fail(source, child(path, "count"),
         std::to_string(a.count) + " is outside [1, " + std::to_string(kMaxScanPoses) + "]");
}

void validate_scan_path(const ScanPath& s, std::string_view source, const std::string& path) {
  if (s.kind == ScanPath::Kind::arc) return validate_arc(s.arc, source, child(path, "arc"));
  const std::string ppath = child(path, "poses");
  if (s.poses.empty()) fail(source, ppath, "expected at least one pose");
  if (s.poses.size() > std::size_t(kMaxScanPoses))
    fail(source, ppath, "more than " + std::to_string(kMaxScanPoses) + " poses");
  for (std::size_t i = 0; i < s.poses.size(); ++i)
    validate_pose(s.poses[i], source, element(ppath, i));
}

// ---- JSON writing ----

using ordered = nlohmann::ordered_json;

ordered pose_json(const Eigen::Isometry3d& X) {
  Eigen::Quaterniond q(X.linear());
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d p = X.translation();
  // "+ 0.0" turns a -0.0 from the sign flip into 0.0.
  return ordered{{"xyz", {p.x() + 0.0, p.y() + 0.0, p.z() + 0.0}},
                 {"quaternion_wxyz", {q.w() + 0.0, q.x() + 0.0, q.y() + 0.0, q.z() + 0.0}}};
}

// nlohmann's dump(2), except that an array of scalars stays on one line ("xyz": [0.1, 0, 0]),
// which keeps written scenes readable. Scalars are dumped by nlohmann (shortest round-trip form).
void dump_compact(const ordered& j, int indent, std::string& out) {
  const std::string pad(std::size_t(indent + 2), ' ');
  if (j.is_object() && !j.empty()) {
    out += "{\n";
    bool first = true;
    for (const auto& [key, value] : j.items()) {
      out += (first ? "" : ",\n") + pad + ordered(key).dump() + ": ";
      dump_compact(value, indent + 2, out);
      first = false;
    }
    out += "\n" + std::string(std::size_t(indent), ' ') + "}";
  } else if (j.is_array() && !j.empty() &&
             std::none_of(j.begin(), j.end(), [](const ordered& e) { return e.is_structured(); })) {
    out += "[";
    for (std::size_t i = 0; i < j.size(); ++i) out += (i ? ", " : "") + j[i].dump();
    out += "]";
  } else if (j.is_array() && !j.empty()) {
    out += "[\n";
    for (std::size_t i = 0; i < j.size(); ++i) {
      out += (i ? ",\n" : "") + pad;
      dump_compact(j[i], indent + 2, out);
    }
    out += "\n" + std::string(std::size_t(indent), ' ') + "]";
  } else {
    out += j.dump();
  }
}

void append_transformed(TriMesh& out, const TriMesh& in, const Eigen::Isometry3d& X_WO) {
  const std::int32_t base = std::int32_t(out.vertices.size());
  for (const Eigen::Vector3f& p_O : in.vertices)
    out.vertices.push_back((X_WO * p_O.cast<double>()).cast<float>());
  for (const auto& f : in.faces) out.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
}

}  // namespace

// ---- Public functions ----

std::vector<Eigen::Isometry3d> scan_poses(const ScanPath& path) {
  validate_scan_path(path, "scan path", "scan_path");
  if (path.kind == ScanPath::Kind::poses) return path.poses;
  const ScanArc& a = path.arc;
  std::vector<Eigen::Isometry3d> poses;
  poses.reserve(std::size_t(a.count));
  for (int i = 0; i < a.count; ++i) {
    const double t = a.count == 1 ? 0.0 : double(i) / double(a.count - 1);
    const double theta = (a.start_deg + (a.end_deg - a.start_deg) * t) * (std::numbers::pi / 180.0);
    const Eigen::Vector3d p_W = a.centre + Eigen::Vector3d(a.radius * std::cos(theta),
                                                           a.radius * std::sin(theta), a.height);
    // z forward to the centre; x horizontal, perpendicular to the vertical plane through the
    // sensor and the axis (so also to z); y = z × x is then "down" for an upright camera. This
    // x needs no cross product with "up", so it stays defined for a sensor right above the centre.
    const Eigen::Vector3d z_W = (a.centre - p_W).normalized();
    const Eigen::Vector3d x_W(-std::sin(theta), std::cos(theta), 0.0);
    const Eigen::Vector3d y_W = z_W.cross(x_W);
    Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
    X_WS.linear().col(0) = x_W;
    X_WS.linear().col(1) = y_W;
    X_WS.linear().col(2) = z_W;
    X_WS.translation() = p_W;
    poses.push_back(X_WS);
  }
  return poses;
}

void validate_scene(const Scene& scene, std::string_view source) {
  if (scene.version != kSceneFormatVersion)
    fail(source, "partgrasp_scene",
         "version " + std::to_string(scene.version) +
             " is not supported (this build reads version " + std::to_string(kSceneFormatVersion) +
             ")");
  const Table& t = scene.table;
  if (!std::isfinite(t.height)) fail(source, "table.height", "expected a finite number");
  if (!t.size.allFinite() || !(t.size.minCoeff() > 0))
    fail(source, "table.size", "expected 2 finite numbers > 0 (full size along x and y, m)");
  if (!std::isfinite(t.thickness) || !(t.thickness > 0))
    fail(source, "table.thickness", "expected a finite number > 0");

  const std::vector<std::string> families = synth_categories();
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const SceneObject& o = scene.objects[i];
    const std::string path = element("objects", i);
    if (o.name.empty()) fail(source, child(path, "name"), "expected a non-empty name");
    for (std::size_t k = 0; k < i; ++k)
      if (scene.objects[k].name == o.name)
        fail(source, child(path, "name"),
             "'" + o.name + "' is already the name of " + element("objects", k) +
                 " (names must be unique)");
    if (!o.family.empty() && !o.mesh.empty())
      fail(source, path, "give either 'family' or 'mesh', not both");
    if (o.family.empty() && o.mesh.empty())
      fail(source, path, "missing 'family' or 'mesh' (what the object is made of)");
    if (!o.family.empty()) {
      if (std::find(families.begin(), families.end(), o.family) == families.end())
        fail(source, child(path, "family"),
             "unknown family '" + o.family + "' (known: " + join_names(families) + ")");
      if (o.category != o.family)
        fail(source, child(path, "category"),
             "'" + o.category + "' is not the family's category '" + o.family + "'");
      const std::vector<std::string> expected = synth_parts(o.family);
      if (o.parts != expected) {
        for (std::size_t p = 0; p < o.parts.size(); ++p)
          if (std::find(expected.begin(), expected.end(), o.parts[p]) == expected.end())
            fail(source, element(child(path, "parts"), p),
                 "'" + o.parts[p] + "' is not a part of family '" + o.family +
                     "' (its parts: " + join_names(expected) + ")");
        fail(source, child(path, "parts"),
             "expected the parts of family '" + o.family + "' in label order: " +
                 join_names(expected) + " (got " + join_names(o.parts) + ")");
      }
    } else {
      if (o.category.empty())
        fail(source, child(path, "category"), "a mesh object needs a category");
      if (o.seed != 0)
        fail(source, child(path, "seed"), "only a family object has a seed (this one has a mesh)");
      std::set<std::string> seen;
      for (std::size_t p = 0; p < o.parts.size(); ++p) {
        if (o.parts[p].empty())
          fail(source, element(child(path, "parts"), p), "expected a non-empty part name");
        if (!seen.insert(o.parts[p]).second)
          fail(source, element(child(path, "parts"), p),
               "part '" + o.parts[p] + "' is listed twice");
      }
    }
    validate_pose(o.X_WO, source, child(path, "pose"));
  }
  if (scene.scan_path) validate_scan_path(*scene.scan_path, source, "scan_path");
}

Scene parse_scene_json(std::string_view text, std::string_view source_name) {
  json root;
  PathTrackingBuilder builder(root, text, source_name);
  json::sax_parse(text, &builder);
  Scene scene = SceneReader(source_name).scene(root);
  // Fill the family parts only for known families: validate_scene names an unknown one.
  const std::vector<std::string> families = synth_categories();
  for (SceneObject& o : scene.objects)
    if (!o.family.empty() && o.parts.empty() &&
        std::find(families.begin(), families.end(), o.family) != families.end())
      o.parts = synth_parts(o.family);
  validate_scene(scene, source_name);
  return scene;
}

Scene read_scene_file(const std::filesystem::path& path) {
  return parse_scene_json(read_file_bytes(path), path.string());
}

std::string scene_to_json(const Scene& scene) {
  validate_scene(scene);
  ordered root;
  root["partgrasp_scene"] = scene.version;
  root["seed"] = scene.seed;
  root["table"] = ordered{{"height", scene.table.height},
                          {"size", {scene.table.size.x(), scene.table.size.y()}},
                          {"thickness", scene.table.thickness}};
  root["objects"] = ordered::array();
  for (const SceneObject& o : scene.objects) {
    ordered j;
    j["name"] = o.name;
    j["category"] = o.category;
    if (!o.family.empty()) {
      j["family"] = o.family;
      j["seed"] = o.seed;
    } else {
      j["mesh"] = o.mesh.generic_string();
    }
    j["pose"] = pose_json(o.X_WO);
    if (!o.parts.empty()) j["parts"] = o.parts;
    root["objects"].push_back(std::move(j));
  }
  if (scene.scan_path) {
    const ScanPath& s = *scene.scan_path;
    if (s.kind == ScanPath::Kind::poses) {
      ordered poses = ordered::array();
      for (const Eigen::Isometry3d& X : s.poses) poses.push_back(pose_json(X));
      root["scan_path"] = ordered{{"poses", std::move(poses)}};
    } else {
      const ScanArc& a = s.arc;
      root["scan_path"] =
          ordered{{"arc", ordered{{"centre", {a.centre.x(), a.centre.y(), a.centre.z()}},
                                  {"radius", a.radius},
                                  {"height", a.height},
                                  {"start_deg", a.start_deg},
                                  {"end_deg", a.end_deg},
                                  {"count", a.count}}}};
    }
  }
  std::string text;
  dump_compact(root, 0, text);
  return text + "\n";
}

void write_scene_file(const Scene& scene, const std::filesystem::path& path) {
  const std::string text = scene_to_json(scene);
  write_file_atomically(path, std::span<const char>(text.data(), text.size()));
}

TriMesh scene_object_mesh(const SceneObject& object, const std::filesystem::path& scene_dir) {
  TriMesh mesh;
  if (!object.family.empty()) {
    mesh = make_synth_object(object.family, object.seed);
  } else {
    const std::filesystem::path file =
        object.mesh.is_absolute() ? object.mesh : scene_dir / object.mesh;
    mesh = read_mesh(file);
    const std::string what = "object '" + object.name + "' (" + file.string() + ")";
    if (!object.parts.empty()) {
      if (!mesh.label_set.empty()) {
        std::vector<std::string> names;
        for (const auto& e : mesh.label_set.entries) names.push_back(e.name);
        if (names != object.parts)
          throw InvalidInput(what + ": the scene's parts (" + join_names(object.parts) +
                             ") are not the mesh's labels (" + join_names(names) + ")");
      } else {
        for (const std::string& p : object.parts) mesh.label_set.add(p);
        validate(mesh, what);  // labels must now fit the parts
      }
    }
  }
  TriMesh out;
  append_transformed(out, mesh, object.X_WO);
  out.face_labels = std::move(mesh.face_labels);
  out.vertex_labels = std::move(mesh.vertex_labels);
  out.vertex_colors = std::move(mesh.vertex_colors);
  out.label_set = std::move(mesh.label_set);
  return out;
}

TriMesh table_mesh(const Table& table) {
  TriMesh m;
  const double hx = table.size.x() / 2, hy = table.size.y() / 2;
  const double z0 = table.height - table.thickness, z1 = table.height;
  // Corner k has bit 0 -> x, bit 1 -> y, bit 2 -> z.
  for (int k = 0; k < 8; ++k)
    m.vertices.emplace_back(float(k & 1 ? hx : -hx), float(k & 2 ? hy : -hy),
                            float(k & 4 ? z1 : z0));
  // Two triangles per side, counter-clockwise seen from outside.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.faces.push_back({q[0], q[1], q[2]});
    m.faces.push_back({q[0], q[2], q[3]});
  }
  m.face_labels.assign(m.faces.size(), 0);
  m.label_set.add("table");
  return m;
}

WorldMesh scene_world_mesh(const Scene& scene, const std::filesystem::path& scene_dir,
                           bool with_table) {
  validate_scene(scene);
  WorldMesh w;
  for (std::size_t o = 0; o < scene.objects.size(); ++o) {
    const SceneObject& object = scene.objects[o];
    TriMesh m = scene_object_mesh(object, scene_dir);
    // Part count: the label set, or (an unnamed mesh) the largest label + 1.
    int parts = m.label_set.size();
    for (std::int32_t l : m.face_labels) parts = std::max(parts, l + 1);
    w.first_label.push_back(w.mesh.label_set.size());
    for (int p = 0; p < parts; ++p)
      w.mesh.label_set.add(object.name + "/" +
                           (p < m.label_set.size() ? m.label_set.entries[std::size_t(p)].name
                                                   : "label" + std::to_string(p)));
    const std::int32_t base = std::int32_t(w.mesh.vertices.size());
    w.mesh.vertices.insert(w.mesh.vertices.end(), m.vertices.begin(), m.vertices.end());
    for (std::size_t f = 0; f < m.faces.size(); ++f) {
      const auto& face = m.faces[f];
      w.mesh.faces.push_back({face[0] + base, face[1] + base, face[2] + base});
      const std::int32_t part = m.face_labels.empty() ? -1 : m.face_labels[f];
      w.face_object.push_back(std::int32_t(o));
      w.face_part.push_back(part);
      w.mesh.face_labels.push_back(part < 0 ? -1 : w.first_label.back() + part);
    }
  }
  if (with_table) {
    const TriMesh t = table_mesh(scene.table);
    const std::int32_t label = w.mesh.label_set.add("table");
    append_transformed(w.mesh, t, Eigen::Isometry3d::Identity());
    w.face_object.insert(w.face_object.end(), t.faces.size(), -1);
    w.face_part.insert(w.face_part.end(), t.faces.size(), -1);
    w.mesh.face_labels.insert(w.mesh.face_labels.end(), t.faces.size(), label);
  }
  return w;
}

}  // namespace partgrasp
