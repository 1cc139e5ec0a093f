// Procedural labelled meshes for `partgrasp render builtin:<name>` and for tests without PSB.
//
// Every shape is in metres, z up, resting on z = 0 and centred on the z axis. Each is made of
// closed components (every edge in exactly two faces, in opposite directions), wound outward
// (positive signed volume), with no degenerate faces, and carries one label per face:
//
//   box     0.08 × 0.06 × 0.04 m, x ∈ [−0.04, 0.04], y ∈ [−0.03, 0.03], z ∈ [0, 0.04], 1 cm cells;
//           labels "+x" "-x" "+y" "-y" "+z" "-z" (0…5), one per side.
//   mug     a hollow cup 0.10 m tall, outer radius 0.04 m, wall 5 mm, floor 6 mm (one closed,
//           revolved surface: bottom, outer wall, rim, inner wall, inner floor), label "body"
//           (0); and a handle on the +x side, a tube of radius 6 mm along a circular arc
//           (radius 0.03 m, centre (0.045, 0, 0.05)) whose capped ends sit inside the wall,
//           label "handle" (1). The two components interpenetrate there, as a handle glued on.
//   sphere  radius 0.05 m, centre (0, 0, 0.05); labels "north" (0, z above the centre) and
//           "south" (1).
//   torus   tube radius 0.015 m around a circle of radius 0.04 m in the plane z = 0.015;
//           labels "front" (0, y > 0) and "back" (1, y < 0).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "partgrasp/engine/tri_mesh.hpp"

namespace partgrasp {

// The names make_builtin_shape() accepts, sorted.
std::vector<std::string> builtin_shape_names();

// The shape called `name` (see above). Throws InvalidInput naming the known shapes for any
// other name.
TriMesh make_builtin_shape(std::string_view name);

}  // namespace partgrasp
