// Mass, centre of mass and inertia of a solid bounded by a closed, outward-wound triangle mesh
// (each component closed, as check_closed_mesh() requires), at a uniform density.
#pragma once

#include <Eigen/Core>

#include "partgrasp/engine/tri_mesh.hpp"

namespace partgrasp {

struct MassProperties {
  double mass = 0;                                    // kg
  Eigen::Vector3d com = Eigen::Vector3d::Zero();      // the mesh's frame, m
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // about com, the mesh's axes, kg m²
};

// By the divergence theorem over the tetrahedra each face spans with a reference point (the
// mean vertex). Throws InvalidInput for a mesh without faces, a density ≤ 0, or an enclosed
// volume ≤ 0 (an open or inward-wound mesh).
MassProperties mesh_mass_properties(const TriMesh& mesh, double density);

}  // namespace partgrasp
