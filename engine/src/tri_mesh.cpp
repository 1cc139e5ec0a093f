#include "partgrasp/engine/tri_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include <Eigen/Geometry>

#include "partgrasp/engine/error.hpp"

namespace partgrasp {
namespace {

[[noreturn]] void fail(std::string_view what, const std::string& msg) {
  std::ostringstream s;
  s << what << ": " << msg;
  throw InvalidInput(s.str());
}

std::string fmt3(const Eigen::Vector3f& v) {
  std::ostringstream s;
  s << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return s.str();
}

void check_size(std::string_view what, const char* plane, std::size_t got, std::size_t want,
                const char* per) {
  if (got == 0 || got == want) return;  // optional planes are empty or complete
  std::ostringstream s;
  s << plane << " has " << got << " values, expected " << want << " (" << per << ")";
  fail(what, s.str());
}

void check_label(std::string_view what, const char* element, std::size_t i, std::int32_t label,
                 const LabelSet& label_set) {
  if (label >= -1 && (label_set.empty() || label < label_set.size())) return;
  std::ostringstream s;
  s << element << " " << i << ": label " << label << ", expected -1 or an index";
  if (!label_set.empty())
    s << " below " << label_set.size();
  else
    s << " >= 0";
  fail(what, s.str());
}

// Twice the area times the unit normal, in double so thin faces keep their direction.
Eigen::Vector3d face_cross(const TriMesh& mesh, const std::array<std::int32_t, 3>& f) {
  const Eigen::Vector3d a = mesh.vertices[f[0]].cast<double>();
  const Eigen::Vector3d b = mesh.vertices[f[1]].cast<double>();
  const Eigen::Vector3d c = mesh.vertices[f[2]].cast<double>();
  return (b - a).cross(c - a);
}

}  // namespace

void validate(const TriMesh& mesh, std::string_view what) {
  const std::size_t V = mesh.vertices.size(), F = mesh.faces.size();
  if (V == 0) fail(what, "the mesh has no vertices, expected at least one");
  if (F == 0) fail(what, "the mesh has no faces, expected at least one triangle");
  check_size(what, "face_labels", mesh.face_labels.size(), F, "one per face");
  check_size(what, "vertex_labels", mesh.vertex_labels.size(), V, "one per vertex");
  check_size(what, "vertex_colors", mesh.vertex_colors.size(), 3 * V, "three per vertex");

  for (std::size_t i = 0; i < V; ++i)
    if (!mesh.vertices[i].allFinite())
      fail(what, "vertex " + std::to_string(i) + ": position " + fmt3(mesh.vertices[i]) +
                     ", expected finite coordinates");
  for (std::size_t f = 0; f < F; ++f)
    for (int k = 0; k < 3; ++k) {
      const std::int64_t v = mesh.faces[f][k];
      if (v < 0 || v >= static_cast<std::int64_t>(V)) {
        std::ostringstream s;
        s << "face " << f << ": corner " << k << " is vertex " << v << ", expected an index in [0, "
          << V << ")";
        fail(what, s.str());
      }
    }
  for (std::size_t f = 0; f < mesh.face_labels.size(); ++f)
    check_label(what, "face", f, mesh.face_labels[f], mesh.label_set);
  for (std::size_t i = 0; i < mesh.vertex_labels.size(); ++i)
    check_label(what, "vertex", i, mesh.vertex_labels[i], mesh.label_set);
}

std::vector<Eigen::Vector3f> vertex_normals(const TriMesh& mesh) {
  validate(mesh);
  // spec §1.2: the cross product is 2·area·n̂, so summing it weights each face by its area; a
  // degenerate face has a zero cross product and adds nothing.
  std::vector<Eigen::Vector3d> sum(mesh.vertices.size(), Eigen::Vector3d::Zero());
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d c = face_cross(mesh, f);
    for (int k = 0; k < 3; ++k) sum[f[k]] += c;
  }
  std::vector<Eigen::Vector3f> normals(sum.size());
  for (std::size_t i = 0; i < sum.size(); ++i) {
    const double len = sum[i].norm();
    // No incident area (isolated vertex, only degenerate faces, or cancelling sheets).
    normals[i] = len > 0.0 && std::isfinite(len) ? Eigen::Vector3f((sum[i] / len).cast<float>())
                                                 : Eigen::Vector3f::UnitZ();
  }
  return normals;
}

std::vector<std::int32_t> vertex_labels_from_faces(const TriMesh& mesh) {
  validate(mesh);
  std::vector<std::int32_t> out(mesh.vertices.size(), -1);
  if (mesh.face_labels.empty()) return out;

  // (vertex, label, area) per labelled corner, sorted so each vertex's labels come in
  // ascending order: a strict ">" below then sends ties to the lower label (spec §1.2).
  struct Corner {
    std::int32_t vertex, label;
    double area;
  };
  std::vector<Corner> corners;
  corners.reserve(3 * mesh.faces.size());
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const std::int32_t label = mesh.face_labels[f];
    if (label < 0) continue;
    const double area = 0.5 * face_cross(mesh, mesh.faces[f]).norm();
    for (int k = 0; k < 3; ++k) corners.push_back({mesh.faces[f][k], label, area});
  }
  std::sort(corners.begin(), corners.end(), [](const Corner& a, const Corner& b) {
    return a.vertex != b.vertex ? a.vertex < b.vertex : a.label < b.label;
  });

  std::size_t i = 0;
  while (i < corners.size()) {
    const std::int32_t v = corners[i].vertex;
    double best_area = -1.0;
    while (i < corners.size() && corners[i].vertex == v) {
      const std::int32_t label = corners[i].label;
      double area = 0.0;
      for (; i < corners.size() && corners[i].vertex == v && corners[i].label == label; ++i)
        area += corners[i].area;
      // A vertex whose labelled faces are all degenerate still takes their (lowest) label.
      if (area > best_area) {
        best_area = area;
        out[v] = label;
      }
    }
  }
  return out;
}

}  // namespace partgrasp
