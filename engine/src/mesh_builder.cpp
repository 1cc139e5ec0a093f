#include "partgrasp/engine/mesh_builder.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <string>
#include <utility>

#include <Eigen/Geometry>

namespace partgrasp {
namespace {
constexpr double kPi = std::numbers::pi;
}  // namespace

std::int32_t add_vertex(TriMesh& mesh, const Eigen::Vector3d& p) {
  mesh.vertices.push_back(p.cast<float>());
  return static_cast<std::int32_t>(mesh.vertices.size() - 1);
}

void add_face(TriMesh& mesh, std::int32_t a, std::int32_t b, std::int32_t c, std::int32_t label) {
  mesh.faces.push_back({a, b, c});
  mesh.face_labels.push_back(label);
}

double signed_volume6(const TriMesh& mesh, std::size_t first) {
  double sum = 0.0;
  for (std::size_t f = first; f < mesh.faces.size(); ++f) {
    const auto& t = mesh.faces[f];
    const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[t[1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[t[2]].cast<double>();
    sum += a.dot(b.cross(c));
  }
  return sum;
}

void add_ring_strip(TriMesh& mesh, const std::vector<Ring>& rings,
                    std::optional<Eigen::Vector3d> start_cap,
                    std::optional<Eigen::Vector3d> end_cap, bool loop, std::int32_t label) {
  const std::size_t first_face = mesh.faces.size();
  const auto K = static_cast<std::int32_t>(rings.size());
  const auto J = static_cast<std::int32_t>(rings.front().size());
  const auto base = static_cast<std::int32_t>(mesh.vertices.size());
  for (const Ring& ring : rings)
    for (const Eigen::Vector3f& p : ring) mesh.vertices.push_back(p);
  auto at = [&](std::int32_t k, std::int32_t j) { return base + (k % K) * J + (j % J); };

  for (std::int32_t k = 0; k + 1 < K + (loop ? 1 : 0); ++k)
    for (std::int32_t j = 0; j < J; ++j) {
      const std::int32_t a = at(k, j), b = at(k, j + 1), c = at(k + 1, j + 1), d = at(k + 1, j);
      add_face(mesh, a, b, c, label);
      add_face(mesh, a, c, d, label);
    }
  // A cap's triangles run each ring edge opposite to the quad that shares it.
  if (start_cap) {
    const std::int32_t s = add_vertex(mesh, *start_cap);
    for (std::int32_t j = 0; j < J; ++j) add_face(mesh, s, at(0, j + 1), at(0, j), label);
  }
  if (end_cap) {
    const std::int32_t e = add_vertex(mesh, *end_cap);
    for (std::int32_t j = 0; j < J; ++j) add_face(mesh, e, at(K - 1, j), at(K - 1, j + 1), label);
  }
  if (signed_volume6(mesh, first_face) < 0.0)
    for (std::size_t f = first_face; f < mesh.faces.size(); ++f)
      std::swap(mesh.faces[f][1], mesh.faces[f][2]);
}

Ring ring_around_z(double r, double z, int segments) {
  Ring ring(segments);
  for (int j = 0; j < segments; ++j) {
    const double theta = 2.0 * kPi * j / segments;
    ring[j] = Eigen::Vector3d(r * std::cos(theta), r * std::sin(theta), z).cast<float>();
  }
  return ring;
}

void add_revolved(TriMesh& mesh, const std::vector<Eigen::Vector2d>& profile, double z_start,
                  double z_end, int segments, std::int32_t label) {
  std::vector<Ring> rings;
  for (const Eigen::Vector2d& rz : profile)
    rings.push_back(ring_around_z(rz.x(), rz.y(), segments));
  add_ring_strip(mesh, rings, Eigen::Vector3d(0, 0, z_start), Eigen::Vector3d(0, 0, z_end), false,
                 label);
}

void label_by_plane(TriMesh& mesh, const Eigen::Vector3d& point, const Eigen::Vector3d& normal,
                    std::int32_t positive, std::int32_t negative, std::size_t first_face) {
  for (std::size_t f = first_face; f < mesh.faces.size(); ++f) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) c += mesh.vertices[mesh.faces[f][k]].cast<double>();
    mesh.face_labels[f] = (c / 3.0 - point).dot(normal) > 0.0 ? positive : negative;
  }
}

std::vector<Eigen::Vector3d> resample_polyline(const std::vector<Eigen::Vector3d>& points,
                                               double spacing) {
  std::vector<double> arc(points.size(), 0.0);  // arc length at each input point
  for (std::size_t i = 1; i < points.size(); ++i)
    arc[i] = arc[i - 1] + (points[i] - points[i - 1]).norm();
  const double length = arc.back();
  const int steps = std::max(1, static_cast<int>(std::ceil(length / spacing - 1e-9)));
  std::vector<Eigen::Vector3d> out;
  out.reserve(steps + 1);
  out.push_back(points.front());
  std::size_t seg = 1;
  for (int k = 1; k < steps; ++k) {
    const double s = length * k / steps;
    while (seg + 1 < points.size() && arc[seg] < s) ++seg;
    const double span = arc[seg] - arc[seg - 1];
    const double t = span > 0.0 ? (s - arc[seg - 1]) / span : 0.0;
    out.push_back(points[seg - 1] + t * (points[seg] - points[seg - 1]));
  }
  out.push_back(points.back());
  return out;
}

std::vector<CurveFrame> rotation_minimizing_frames(const std::vector<Eigen::Vector3d>& centreline,
                                                   const Eigen::Vector3d& first_normal) {
  const std::size_t n = centreline.size();
  std::vector<CurveFrame> frames(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t lo = k == 0 ? 0 : k - 1, hi = k + 1 == n ? k : k + 1;
    frames[k].tangent = (centreline[hi] - centreline[lo]).normalized();
  }
  const Eigen::Vector3d& t0 = frames[0].tangent;
  frames[0].normal = (first_normal - first_normal.dot(t0) * t0).normalized();
  for (std::size_t k = 0; k + 1 < n; ++k) {
    // Reflect the frame in the plane bisecting the chord, then in the plane that takes the
    // reflected tangent onto the next tangent: the net rotation has (almost) no twist.
    const Eigen::Vector3d v1 = centreline[k + 1] - centreline[k];
    const double c1 = v1.squaredNorm();
    const Eigen::Vector3d r_l = frames[k].normal - (2.0 / c1) * v1.dot(frames[k].normal) * v1;
    const Eigen::Vector3d t_l = frames[k].tangent - (2.0 / c1) * v1.dot(frames[k].tangent) * v1;
    const Eigen::Vector3d v2 = frames[k + 1].tangent - t_l;
    const double c2 = v2.squaredNorm();
    Eigen::Vector3d r = c2 > 1e-30 ? Eigen::Vector3d(r_l - (2.0 / c2) * v2.dot(r_l) * v2) : r_l;
    // Remove the rounding drift so the frame stays orthonormal.
    const Eigen::Vector3d& t = frames[k + 1].tangent;
    frames[k + 1].normal = (r - r.dot(t) * t).normalized();
  }
  for (CurveFrame& f : frames) f.binormal = f.tangent.cross(f.normal);
  return frames;
}

void add_swept(TriMesh& mesh, const std::vector<Eigen::Vector3d>& centreline,
               const std::vector<Eigen::Vector2d>& section, const std::vector<double>& scales,
               const Eigen::Vector3d& first_normal, std::int32_t label) {
  const std::vector<CurveFrame> frames = rotation_minimizing_frames(centreline, first_normal);
  std::vector<Ring> rings(centreline.size(), Ring(section.size()));
  for (std::size_t k = 0; k < centreline.size(); ++k)
    for (std::size_t j = 0; j < section.size(); ++j)
      rings[k][j] = (centreline[k] + scales[k] * (section[j].x() * frames[k].normal +
                                                  section[j].y() * frames[k].binormal))
                        .cast<float>();
  add_ring_strip(mesh, rings, centreline.front(), centreline.back(), false, label);
}

void add_tube(TriMesh& mesh, const std::vector<Eigen::Vector3d>& centreline,
              const std::vector<double>& radii, int segments, std::int32_t label) {
  // Any normal not parallel to the first tangent will do: take the axis least aligned with it.
  const Eigen::Vector3d t0 = centreline[1] - centreline[0];
  Eigen::Index axis = 0;
  t0.cwiseAbs().minCoeff(&axis);
  add_swept(mesh, centreline, ellipse_section(1.0, 1.0, segments), radii,
            Eigen::Vector3d::Unit(axis), label);
}

std::vector<Eigen::Vector2d> ellipse_section(double a, double b, int segments) {
  std::vector<Eigen::Vector2d> loop(segments);
  for (int j = 0; j < segments; ++j) {
    const double theta = 2.0 * kPi * j / segments;
    loop[j] = {a * std::cos(theta), b * std::sin(theta)};
  }
  return loop;
}

std::vector<Eigen::Vector2d> rounded_rectangle(double half_x, double half_y, double corner_radius,
                                               int corner_points) {
  const double r = std::min({corner_radius, half_x, half_y});
  const Eigen::Vector2d centres[4] = {{half_x - r, half_y - r},
                                      {-(half_x - r), half_y - r},
                                      {-(half_x - r), -(half_y - r)},
                                      {half_x - r, -(half_y - r)}};
  std::vector<Eigen::Vector2d> loop;
  for (int c = 0; c < 4; ++c)
    for (int i = 0; i < corner_points; ++i) {
      const double phi = 0.5 * kPi * (c + static_cast<double>(i) / (corner_points - 1));
      const Eigen::Vector2d p = centres[c] + r * Eigen::Vector2d(std::cos(phi), std::sin(phi));
      // Where the sides have no straight part (r equals a half side), neighbouring corners
      // share their end point: keep one copy.
      if (loop.empty() || (p - loop.back()).norm() > 1e-12) loop.push_back(p);
    }
  if ((loop.front() - loop.back()).norm() <= 1e-12) loop.pop_back();
  return loop;
}

void add_ellipsoid(TriMesh& mesh, const Eigen::Vector3d& centre, const Eigen::Matrix3d& R,
                   const Eigen::Vector3d& semi_axes, int bands, int segments, std::int32_t label) {
  std::vector<Ring> rings;
  for (int k = 1; k < bands; ++k) {
    const double phi = kPi * k / bands;
    Ring ring(segments);
    for (int j = 0; j < segments; ++j) {
      const double theta = 2.0 * kPi * j / segments;
      const Eigen::Vector3d local(semi_axes.x() * std::cos(phi),
                                  semi_axes.y() * std::sin(phi) * std::cos(theta),
                                  semi_axes.z() * std::sin(phi) * std::sin(theta));
      ring[j] = (centre + R * local).cast<float>();
    }
    rings.push_back(std::move(ring));
  }
  const Eigen::Vector3d pole = R.col(0) * semi_axes.x();
  add_ring_strip(mesh, rings, centre + pole, centre - pole, false, label);
}

MeshCheck check_closed_mesh(const TriMesh& mesh, double min_area) {
  MeshCheck check;
  auto note = [&](std::string what) {
    if (check.problem.empty()) check.problem = std::move(what);
  };
  std::map<std::pair<std::int32_t, std::int32_t>, int> directed;
  std::vector<char> referenced(mesh.num_vertices(), 0);
  double volume6 = 0.0;  // over the faces whose indices are in range
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const auto& t = mesh.faces[f];
    bool in_range = true;
    for (int k = 0; k < 3; ++k)
      in_range = in_range && t[k] >= 0 && static_cast<std::size_t>(t[k]) < mesh.num_vertices();
    if (!in_range) {
      note("face " + std::to_string(f) + " has a vertex index out of range");
      ++check.degenerate_faces;
      continue;
    }
    const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[t[1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[t[2]].cast<double>();
    const double area = 0.5 * (b - a).cross(c - a).norm();
    volume6 += a.dot(b.cross(c));
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || !(area >= min_area)) {
      ++check.degenerate_faces;
      note("face " + std::to_string(f) + " is degenerate (area " + std::to_string(area) + " m²)");
    }
    for (int k = 0; k < 3; ++k) {
      ++directed[{t[k], t[(k + 1) % 3]}];
      referenced[t[k]] = 1;
    }
  }
  for (const auto& [edge, count] : directed) {
    const auto reverse = directed.find({edge.second, edge.first});
    if (count != 1 || reverse == directed.end() || reverse->second != 1) {
      ++check.unmatched_edges;
      note("edge " + std::to_string(edge.first) + "->" + std::to_string(edge.second) +
           (count != 1 ? " is used by " + std::to_string(count) + " faces in one direction"
                       : " has no face running it the other way"));
    }
  }
  for (std::size_t v = 0; v < referenced.size(); ++v)
    if (!referenced[v]) {
      ++check.unreferenced_vertices;
      note("vertex " + std::to_string(v) + " is used by no face");
    }
  check.volume = volume6 / 6.0;
  if (!(check.volume > 0.0)) note("the signed volume is not positive (wound inward?)");
  return check;
}

}  // namespace partgrasp
