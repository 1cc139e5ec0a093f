#include "partgrasp/engine/mass_properties.hpp"

#include <string>

#include "partgrasp/engine/error.hpp"

namespace partgrasp {

MassProperties mesh_mass_properties(const TriMesh& mesh, double density) {
  if (mesh.faces.empty()) throw InvalidInput("mass properties: the mesh has no faces");
  if (!(density > 0)) throw InvalidInput("mass properties: density must be > 0");
  Eigen::Vector3d ref = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3f& v : mesh.vertices) ref += v.cast<double>();
  ref /= double(mesh.vertices.size());
  // Per tetrahedron (ref, a, b, c), with a, b, c relative to ref: volume V = a·(b × c) / 6,
  // first moment V (a + b + c) / 4, second moment ∫ x xᵀ = V/20 (a aᵀ + b bᵀ + c cᵀ + s sᵀ)
  // with s = a + b + c.
  double volume = 0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d a = mesh.vertices[std::size_t(f[0])].cast<double>() - ref;
    const Eigen::Vector3d b = mesh.vertices[std::size_t(f[1])].cast<double>() - ref;
    const Eigen::Vector3d c = mesh.vertices[std::size_t(f[2])].cast<double>() - ref;
    const double v = a.dot(b.cross(c)) / 6.0;
    const Eigen::Vector3d s = a + b + c;
    volume += v;
    first += v * s / 4.0;
    second +=
        v / 20.0 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
  }
  if (!(volume > 0))
    throw InvalidInput("mass properties: the mesh encloses volume " + std::to_string(volume) +
                       " m³ (expected > 0: closed and wound outward)");
  MassProperties out;
  const Eigen::Vector3d com_rel = first / volume;
  // Second moment about the centre of mass, then I = tr(C) 1 − C.
  const Eigen::Matrix3d C = density * (second - volume * com_rel * com_rel.transpose());
  out.mass = density * volume;
  out.com = ref + com_rel;
  out.inertia = C.trace() * Eigen::Matrix3d::Identity() - C;
  return out;
}

}  // namespace partgrasp
