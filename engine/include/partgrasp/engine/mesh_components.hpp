// The closed components of a mesh and which vertices lie inside another one.
//
// Procedural objects are glued, interpenetrating solids (a handle's ends sunk into a cup's wall,
// a bottle's neck inside its cap). Vertices of one solid that lie inside another are surface no
// sensor ever sees: a cloud made from such a mesh for recognition should leave them out, as a
// scan of the real object would.
#pragma once

#include <cstdint>
#include <vector>

#include "partgrasp/engine/tri_mesh.hpp"

namespace partgrasp {

// The connected component of each face (faces sharing a vertex are connected), numbered 0, 1,
// ... in order of each component's first face. `count`, when given, receives the number.
std::vector<std::int32_t> face_components(const TriMesh& mesh, int* count = nullptr);

// inside[v] = 1 when vertex v lies strictly inside a closed, outward-wound component other than
// its own (more than `margin` metres from that component's surface along the test rays). A
// point is inside a component when the first hit of a ray from it on that component's surface
// is from the back (the outward normal faces along the ray); three fixed, skew directions vote,
// so a ray through an edge does not decide alone. Vertices used by no face are 0. Uses Embree
// (RayScene); throws Unavailable without it, InvalidInput for a mesh that fails validate().
std::vector<std::uint8_t> vertices_inside_other_components(const TriMesh& mesh,
                                                           float margin = 1e-5f);

}  // namespace partgrasp
