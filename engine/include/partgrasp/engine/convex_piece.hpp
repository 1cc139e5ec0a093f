// Convex pieces of a labelled solid, for physics engines that collide convex shapes only
// (MuJoCo): boxes, capsules, ellipsoids and convex hulls of points, each belonging to one part.
//
// The generated families emit their parts as such pieces (make_synth_member()): a mug's handle
// as chains of capsules, its wall as a ring of thin boxes, a bottle as stacked prisms. The
// pieces may overlap; they carry no mass (the physics model takes mass and inertia from the
// closed mesh, mesh_mass_properties()).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

namespace partgrasp {

struct ConvexPiece {
  enum class Shape { box, capsule, ellipsoid, hull };
  Shape shape = Shape::box;
  // The piece's frame P in the object's frame O. A capsule's axis is P's z axis.
  Eigen::Isometry3d X_OP = Eigen::Isometry3d::Identity();
  // box: half extents along P's axes; capsule: (radius, radius, half length of its axis
  // segment); ellipsoid: semi-axes along P's axes; hull: unused (zero).
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> points_P;  // hull: the points whose convex hull it is (≥ 4)
  std::int32_t label = -1;                // the part (a label of the object's mesh)
};

// A box of half extents `half_size` (> 0) at pose X_OP.
ConvexPiece box_piece(const Eigen::Isometry3d& X_OP, const Eigen::Vector3d& half_size,
                      std::int32_t label);
// The capsule of `radius` (> 0) around the segment a_O–b_O (a point when they coincide).
ConvexPiece capsule_piece(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O, double radius,
                          std::int32_t label);
// An ellipsoid centred at centre_O with semi-axes along the columns of R_OP.
ConvexPiece ellipsoid_piece(const Eigen::Vector3d& centre_O, const Eigen::Matrix3d& R_OP,
                            const Eigen::Vector3d& semi_axes, std::int32_t label);
// The convex hull of points_O (≥ 4, not all in one plane); P is at their mean, axes as O's.
ConvexPiece hull_piece(const std::vector<Eigen::Vector3d>& points_O, std::int32_t label);

// The piece moved rigidly: X_NO · X_OP (the piece in a new frame N).
ConvexPiece transformed(const ConvexPiece& piece, const Eigen::Isometry3d& X_NO);

// Signed distance from p_O to the piece's surface, negative inside. Exact for boxes and capsules;
// for hulls the largest distance to a face plane (exact inside and in front of a face, a lower
// bound near edges and corners); for ellipsoids the first-order estimate (|q| − 1)·|q| / |∇|q||
// of the scaled radius |q| (exact on the surface and for spheres).
double piece_signed_distance(const ConvexPiece& piece, const Eigen::Vector3d& p_O);

// The piece's axis-aligned bounds in O.
void piece_bounds(const ConvexPiece& piece, Eigen::Vector3d& lo_O, Eigen::Vector3d& hi_O);

// The outward face planes (n, d) with n·p = d on the face of the convex hull of `points`
// (brute force over point triples, for the few points a hull piece has).
std::vector<Eigen::Vector4d> hull_planes(const std::vector<Eigen::Vector3d>& points);

}  // namespace partgrasp
