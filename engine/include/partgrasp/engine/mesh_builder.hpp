// Building blocks for procedural labelled meshes (the built-in shapes, pipeline/synth's object
// families) and a checker for the properties they promise: closed, outward-wound components with
// no degenerate faces.
//
// A component is closed when every edge is used by exactly two faces, once in each direction;
// it is wound outward when its signed volume is positive.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "partgrasp/engine/tri_mesh.hpp"

namespace partgrasp {

// One closed loop of points; rings of a strip have equal sizes and run in the same sense.
using Ring = std::vector<Eigen::Vector3f>;

std::int32_t add_vertex(TriMesh& mesh, const Eigen::Vector3d& p);
void add_face(TriMesh& mesh, std::int32_t a, std::int32_t b, std::int32_t c, std::int32_t label);

// Six times the signed volume enclosed by faces [first_face, end): Σ a·(b × c), which for a closed
// surface does not depend on the origin.
double signed_volume6(const TriMesh& mesh, std::size_t first_face = 0);

// One closed component made of rings of equal size: ring k and k+1 are joined by quads (two
// triangles each), every ring wraps around. The ends are either closed by fans to a cap vertex
// or, with `loop`, the last ring is joined back to the first (a torus). The winding is
// consistent by construction; the component is flipped at the end if it came out inward.
void add_ring_strip(TriMesh& mesh, const std::vector<Ring>& rings,
                    std::optional<Eigen::Vector3d> start_cap,
                    std::optional<Eigen::Vector3d> end_cap, bool loop, std::int32_t label);

// A circle of `segments` points of radius r around the z axis at height z.
Ring ring_around_z(double r, double z, int segments);

// A surface of revolution about the z axis from a profile of (r, z) points with r > 0, closed by
// poles on the axis at heights z_start and z_end.
void add_revolved(TriMesh& mesh, const std::vector<Eigen::Vector2d>& profile, double z_start,
                  double z_end, int segments, std::int32_t label);

// Relabels each face from `first_face` on by which side of a plane its centroid lies: `positive`
// when (centroid − point)·normal > 0, else `negative`.
void label_by_plane(TriMesh& mesh, const Eigen::Vector3d& point, const Eigen::Vector3d& normal,
                    std::int32_t positive, std::int32_t negative, std::size_t first_face = 0);

// Points at equal arc-length steps of at most `spacing` along a polyline of at least two points;
// the first and last points are kept, corners in between may be cut (pass a dense polyline for a
// smooth curve). Repeated consecutive points are harmless.
std::vector<Eigen::Vector3d> resample_polyline(const std::vector<Eigen::Vector3d>& points,
                                               double spacing);

// A frame at each point of a polyline: the unit tangent and two unit normals with
// (normal, binormal, tangent) right-handed. The normals rotate as little as possible from point
// to point (the double-reflection rotation-minimising frames of Wang, Jüttler, Zheng and Liu,
// ACM TOG 2008), so a tube swept with them does not twist. The first normal is `first_normal`
// made orthogonal to the first tangent (it must not be parallel to it). Tangents are central
// differences inside and one-sided at the ends, so an end's tangent is its last segment's.
struct CurveFrame {
  Eigen::Vector3d tangent, normal, binormal;
};
std::vector<CurveFrame> rotation_minimizing_frames(const std::vector<Eigen::Vector3d>& centreline,
                                                   const Eigen::Vector3d& first_normal);

// One closed component swept along a centreline (≥ 2 points, no two consecutive equal): ring k
// is the cross-section `section` (a loop of (x, y) points, star-shaped around the origin) scaled
// by scales[k] (> 0) and placed in the plane normal to the tangent at point k, x along the
// frame's normal and y along its binormal (rotation_minimizing_frames with `first_normal`).
// Both ends are closed by flat fans to the first and last centreline points. The centreline
// should bend with a radius larger than the section, or the tube folds on the inside of the bend.
void add_swept(TriMesh& mesh, const std::vector<Eigen::Vector3d>& centreline,
               const std::vector<Eigen::Vector2d>& section, const std::vector<double>& scales,
               const Eigen::Vector3d& first_normal, std::int32_t label);

// A round tube of `segments` sides along a centreline with radii[k] (> 0) at point k; see
// add_swept (the first normal is chosen automatically).
void add_tube(TriMesh& mesh, const std::vector<Eigen::Vector3d>& centreline,
              const std::vector<double>& radii, int segments, std::int32_t label);

// `segments` points of an ellipse with semi-axes (a, b), counter-clockwise from (a, 0).
std::vector<Eigen::Vector2d> ellipse_section(double a, double b, int segments);

// A rectangle with half sides (half_x, half_y) and quarter-circle corners of radius
// corner_radius (clamped to the smaller half side), `corner_points` ≥ 2 points per corner,
// counter-clockwise. With corner_radius = half_x = half_y it is a circle.
std::vector<Eigen::Vector2d> rounded_rectangle(double half_x, double half_y, double corner_radius,
                                               int corner_points);

// A closed ellipsoid: centre + R · (a cos φ, b sin φ cos θ, c sin φ sin θ) with semi-axes
// (a, b, c) along the columns of the rotation R; `bands` ≥ 2 steps of φ from pole (+a) to pole
// (−a), `segments` ≥ 3 steps of θ.
void add_ellipsoid(TriMesh& mesh, const Eigen::Vector3d& centre, const Eigen::Matrix3d& R,
                   const Eigen::Vector3d& semi_axes, int bands, int segments, std::int32_t label);

// What check_closed_mesh() found. `problem` describes the first defect ("" when ok()).
struct MeshCheck {
  std::size_t degenerate_faces = 0;       // area below min_area, or a repeated vertex index
  std::size_t unmatched_edges = 0;        // directed edges not used exactly once, or unpaired
  std::size_t unreferenced_vertices = 0;  // vertices no face uses
  double volume = 0.0;                    // signed volume of the whole mesh, m³
  std::string problem;
  bool ok() const { return problem.empty(); }
};

// Checks that the mesh is closed and consistently wound (every directed edge once, its reverse
// once), has no face of area below `min_area` (m²), no unreferenced vertex, and a positive
// volume.
MeshCheck check_closed_mesh(const TriMesh& mesh, double min_area = 1e-10);

}  // namespace partgrasp
