// Procedural families of labelled everyday objects (the embedded default data).
//
// Each category is a family: a seed draws the member's shape parameters (sizes in metres at
// tabletop scale, proportions, profile curves, handle shape and placement) from the family's
// ranges, so two seeds give visibly different members. A member is a TriMesh in its upright
// pose: metres, z up, its lowest point on z = 0, the centre of its xy bounding box on the z axis.
// It is made of closed, outward-wound components with no degenerate face (check_closed_mesh()
// passes), carries one label per face, every part of the category on at least one face, and the
// category's part names as its label set, in the order synth_parts() gives.
//
//   category  parts (label order)
//   bottle    body, neck, cap
//   cup       body, handle                      (the paper's "cups"; a mug)
//   fourleg   torso, head, legs, tail           (a four-legged toy animal)
//   hammer    head, handle                      (lying on the table)
//   jug       body, handle, neck
//   pan       pan, handle                       (a frying pan lying on the table)
//
// The families' ranges (uniform draws; m unless said otherwise):
//   bottle   height to the cap's top 0.14–0.30, body radius 0.028–0.045 with a waist of 0–12 %,
//            a shoulder of 10–25 % of the height into a neck of radius 0.011–0.017 (8–22 % of the
//            height long, half the members with a bead below the cap); a solid revolved body,
//            the neck its part above the shoulder; the cap a separate solid 0.012–0.022 high,
//            1.5–3 mm wider than the neck, over the neck's top.
//   cup      height 0.07–0.12, rim radius 0.03–0.05, bottom 80–100 % of it, a slight bulge,
//            walls and floor 4.5–6 mm; a handle band (4–6.5 mm thick, up to 1.4× as wide) on
//            +x from 70–84 % down to 20–36 % of the height, reaching 18–32 mm out, shaped as a
//            C, a D or a rounded rectangle; its capped ends sit inside the wall.
//   fourleg  an ellipsoid torso (half axes 0.05–0.085 long, 0.022–0.036 wide, 0.025–0.038 high)
//            on four tapering round legs 0.035–0.08 below it, flat soles on z = 0; in front (+x)
//            a head (ellipsoid with a snout, pitched −20°…10°) on a short neck, labelled head;
//            behind, a tail 0.04–0.09 long, drooping to raised, with a rounded tip.
//   hammer   lying on the table along x: a handle 0.20–0.33 from the head's centre, oval, thinner
//            near the head, with a rounded end resting on the table; a head 0.08–0.13 long along
//            y, a bevelled bar (rounded-rectangle section 22–32 mm) or a cylinder, its back end
//            55–100 % the size of its face.
//   jug      height 0.14–0.20, a belly of radius 0.042–0.06 at 30–42 % of the height, walls
//            4–5.5 mm; above a shoulder, a straight neck (radius ≥ 0.024, 50–65 % of the belly)
//            ending in a flared lip with a spout pulled out on −x (labelled neck, from the
//            shoulder's end up); a handle on +x from the neck down to the belly.
//   pan      rim radius 0.07–0.095, depth 0.03–0.05, the side wall leaning out 8–30°, walls
//            4.5–6 mm, a fillet to the floor on z = 0; a flat rounded-bar handle on +x out of the
//            side wall, rising 5–18°, straight for 1.15–1.5 rim radii, with a rounded end.
//
// Generation is deterministic: the same (category, seed) gives the same bytes on every platform
// (the draws come from SplitMix64, engine/random.hpp).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "partgrasp/engine/convex_piece.hpp"
#include "partgrasp/engine/tri_mesh.hpp"

namespace partgrasp {

// The category names, sorted.
std::vector<std::string> synth_categories();

// The part names of `category` in label order. Throws InvalidInput naming the known categories
// for an unknown one.
std::vector<std::string> synth_parts(std::string_view category);

// Member `seed` of the family of `category` (see above). Throws InvalidInput for an unknown
// category.
TriMesh make_synth_object(std::string_view category, std::uint64_t seed);

// A member and its convex pieces for physics (MuJoCo collides convex shapes only), in the
// mesh's frame, each labelled with its part. They are built from the same centrelines, sections
// and profiles as the mesh, so they follow its surface within about a millimetre and keep its
// hollows open (a mug's inside, its handle's loop):
//   revolved walls (cup, jug, pan)  a prism for the floor, rings of thin boxes along the wall's
//                                   mid-surface (hulls where the jug's spout bends them);
//   revolved solids (bottle)        stacked 2M-gon prisms, each M boxes through the axis;
//   round and oval handles, tubes   capsule chains (side by side for an oval section);
//   rounded-rectangle sections      per straight run two boxes in a cross and a capsule per
//   (pan handle, hammer head)       corner (exact, flat where the section is flat);
//   ellipsoids (fourleg)            ellipsoids.
// The mesh is the same as make_synth_object's.
struct SynthMember {
  TriMesh mesh;
  std::vector<ConvexPiece> pieces;
};
SynthMember make_synth_member(std::string_view category, std::uint64_t seed);

}  // namespace partgrasp
