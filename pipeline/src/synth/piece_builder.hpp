// Convex pieces for the shapes the families are built from (private to synth/): the same
// centrelines, sections and profiles that make the meshes, turned into boxes, capsules and
// prisms that follow the surface within about a millimetre (the tolerances below).
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Geometry>

#include "partgrasp/engine/convex_piece.hpp"

namespace partgrasp::pieces {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using LabelOfZ = std::function<std::int32_t(double z)>;

// A straight run of a centreline: points first..last (indices) deviate from the chord by at most
// `tol` and the chord is at most `max_length` long; runs share their end points.
std::vector<std::size_t> straight_runs(const std::vector<Vec3>& centreline, double tol,
                                       double max_length, const std::vector<double>& radii = {});

// A round tube (add_tube's centreline and radii): one capsule per straight run, of the run's
// largest radius. A trimmed end is a flat cap in the open (a leg's sole): its capsule stops one
// radius short and a prism fills the cut, so the end is flat as the mesh's cap is.
void add_tube(std::vector<ConvexPiece>& out, const std::vector<Vec3>& centreline,
              const std::vector<double>& radii, std::int32_t label, bool trim_start, bool trim_end);

// A sweep (add_swept's centreline, scales and first normal) of an ellipse with semi-axes `a`
// along the frames' normal and `b` along the binormal: parallel capsule chains across the longer
// axis, at most 0.6 radii apart, whose union covers the ellipse. `trim_*` as for add_tube (a
// handle's end sunk half the wall deep: a rounded end would poke through the wall).
void add_elliptic_sweep(std::vector<ConvexPiece>& out, const std::vector<Vec3>& centreline,
                        double a, double b, const std::vector<double>& scales,
                        const Vec3& first_normal, std::int32_t label, bool trim_start,
                        bool trim_end);

// A sweep of a rounded rectangle (half sides hx along the normal, hy along the binormal, corner
// radius c), per straight run: two boxes in a cross and a capsule along each corner (exact, and
// flat where the section is flat); a round section (c ≈ hx ≈ hy) as 2M-gon prisms. `trim_*` as
// for add_tube.
void add_rounded_rectangle_sweep(std::vector<ConvexPiece>& out, const std::vector<Vec3>& centreline,
                                 double hx, double hy, double c, const std::vector<double>& scales,
                                 const Vec3& first_normal, std::int32_t label, bool trim_start,
                                 bool trim_end);

// A solid of revolution about z whose outline (r, z) starts on the axis: bands of 2M-gon prisms
// (M slabs through the axis) around the outline's largest radius in the band. Bands break at
// `breaks` (label changes) and where the radius changes by more than 1.5 mm.
void add_revolved_solid(std::vector<ConvexPiece>& out, const std::vector<Vec2>& outline,
                        const LabelOfZ& label_of_z, const std::vector<double>& breaks);

// A hollow vessel (hollow_profile's `outer` from the axis and `wall`): the floor's middle (out to
// the profile's first point) as a 2M-gon prism, the rest as rings of thin boxes along the wall's
// mid-surface (the floor's too), one per straight run of the profile and sector. `warp` (identity when empty) moves points after revolving (the jug's
// spout): a box it moves is replaced by the hull of its moved corners.
void add_revolved_shell(std::vector<ConvexPiece>& out, const std::vector<Vec2>& outer, double wall,
                        const LabelOfZ& label_of_z, const std::vector<double>& breaks,
                        const std::function<Vec3(const Vec3&)>& warp = {});

// A profile (≥ 2 points) offset by `distance` to the left of its direction of travel (into a
// vessel's material, for a profile running out along the bottom and up the outside), mitred at
// the vertices so straight pieces keep their distance.
std::vector<Vec2> offset_into_material(const std::vector<Vec2>& path, double distance);

// A 2M-gon prism: M boxes through the axis (X_OA's z) of apothem `apothem` and half length
// `half_length`, M chosen so the corners stand at most ~0.6 mm off the circle.
void add_prism(std::vector<ConvexPiece>& out, const Eigen::Isometry3d& X_OA, double apothem,
               double half_length, std::int32_t label);

}  // namespace partgrasp::pieces
