// Centring and scale normalisation of clouds and meshes, with the transform kept so that it can
// be undone (results in the object's own units, evaluation against the original mesh).
#pragma once

#include <Eigen/Core>

#include "partgrasp/engine/surfel_cloud.hpp"
#include "partgrasp/engine/tri_mesh.hpp"

namespace partgrasp {

// A uniform scaling followed by a translation: p ↦ scale·p + translation. scale > 0, so normals
// keep their direction; lengths (radii) are multiplied by scale.
struct Similarity {
  Eigen::Vector3f translation = Eigen::Vector3f::Zero();
  float scale = 1.f;

  Eigen::Vector3f apply(const Eigen::Vector3f& p) const { return scale * p + translation; }
};

// The transform that undoes `s`: p ↦ (p − translation) / scale. Throws InvalidInput unless
// s.scale is finite and > 0 and the translation finite.
Similarity invert(const Similarity& s);
// `second` after `first`: compose(first, second).apply(p) == second.apply(first.apply(p)).
Similarity compose(const Similarity& first, const Similarity& second);

// Applies `s` in place: positions (vertices) mapped, radii scaled, normals unchanged.
// Throws InvalidInput as invert() does for a bad transform.
void apply(const Similarity& s, SurfelCloud& cloud);
void apply(const Similarity& s, TriMesh& mesh);

enum class NormalizeCentre {
  kCentroid,   // mean of the points (spec §1.3 mode `paper`)
  kBoxCentre,  // centre of the axis-aligned bounding box (spec §1.3 mode `ref`)
};
enum class NormalizeSize {
  kMaxDistance,   // largest distance of a point from the chosen centre (bounding sphere radius)
  kHalfDiagonal,  // half the diagonal of the axis-aligned bounding box
};
struct NormalizeOptions {
  NormalizeCentre centre = NormalizeCentre::kCentroid;
  NormalizeSize size = NormalizeSize::kMaxDistance;
  float target = 1.f;  // the size after normalisation, > 0 (1: unit bounding sphere)
};

// The similarity that moves the chosen centre to the origin and makes the chosen size equal to
// options.target. Computed in double. Throws InvalidInput for an empty cloud or mesh, a
// non-finite position, a target that is not finite and > 0, or a size of 0 (all points equal).
// A mesh uses all its vertices.
Similarity normalization_transform(const SurfelCloud& cloud, const NormalizeOptions& options = {});
Similarity normalization_transform(const TriMesh& mesh, const NormalizeOptions& options = {});

// normalization_transform() then apply(); returns the transform applied (invert() it to undo).
Similarity normalize(SurfelCloud& cloud, const NormalizeOptions& options = {});
Similarity normalize(TriMesh& mesh, const NormalizeOptions& options = {});

}  // namespace partgrasp
