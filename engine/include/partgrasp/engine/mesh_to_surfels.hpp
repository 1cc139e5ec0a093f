// Turning a labelled triangle mesh into a surfel cloud (bish-pa-algorithm.md §1.2), and mapping
// labels of a sampled cloud back onto the mesh vertices for evaluation (§10).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "partgrasp/engine/surfel_cloud.hpp"
#include "partgrasp/engine/tri_mesh.hpp"

namespace partgrasp {

// The paper's default (spec §1.2, option `surfels=vertex`): one surfel per vertex, in vertex
// order, at the vertex position, with the area-weighted vertex normal and the fixed `radius`
// (metres). Labels: the mesh's vertex labels when present, else vertex_labels_from_faces() when
// it has face labels, else none. The label set is copied; vertex colours are copied when present.
// Throws InvalidInput for an invalid mesh (validate) or a radius that is not finite and > 0.
SurfelCloud vertex_surfels(const TriMesh& mesh, float radius = 0.01f);

// A cloud drawn uniformly by area, with the face each sample lies on.
struct SurfelSamples {
  SurfelCloud cloud;
  std::vector<std::int32_t> faces;  // faces[i]: the mesh face sample i was drawn from
};

// Option `surfels=area` (spec §1.2): `count` points uniformly distributed over the surface. Each
// sample picks a face with probability proportional to its area, then a uniform point on it
// (barycentric square-root rule). Normal: the face normal (by its winding). Label: the face
// label; a mesh with vertex labels only gives the label of the corner with the largest
// barycentric weight. Colour: the barycentric blend of the vertex colours, when present. Radius
// for all samples: kappa·sqrt(A_total / (π·count)), so neighbouring discs overlap.
//
// The samples depend only on (mesh, count, seed): sample i draws from its own counter-based
// random stream (splitmix64 of seed and i, turned into doubles bit by bit, not through
// std::uniform_real_distribution), so the cloud is the same bytes on any thread count and the
// draws are the same on any standard library. Throws InvalidInput for an invalid mesh,
// count == 0, a kappa that is not finite and > 0, or a mesh of zero total area.
SurfelSamples sample_surfels_with_faces(const TriMesh& mesh, std::size_t count, std::uint64_t seed,
                                        float kappa = 1.5f);
// The same cloud without the face indices.
SurfelCloud sample_surfels(const TriMesh& mesh, std::size_t count, std::uint64_t seed,
                           float kappa = 1.5f);

// Evaluation on the vertices (spec §1.2, §10): each mesh vertex takes the label of its nearest
// sample (Euclidean, exact kd-tree search; equidistant samples go to whichever the tree finds
// first). Returns one label per vertex. Throws InvalidInput when the mesh is invalid or the
// samples are empty or carry no labels.
std::vector<std::int32_t> labels_to_vertices_nearest(const TriMesh& mesh,
                                                     const SurfelCloud& samples);

}  // namespace partgrasp
