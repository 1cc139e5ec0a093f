// Normals and radii re-estimated from the points, as the reference does (bish-pa-algorithm.md
// §1.2, quirk Q3): PCL normal estimation over k nearest neighbours, and the 5-NN radius
// enlargement of the reference renderer (option `radius=compat`).
#pragma once

#include <cstddef>

#include <Eigen/Core>

#include "partgrasp/engine/surfel_cloud.hpp"

namespace partgrasp {

// Which way an estimated normal (a line through the point, sign-free) is made to point.
enum class NormalOrientation {
  kAwayFromCentroid,  // n·(p − centroid) ≥ 0: outward on closed, roughly star-shaped objects
  kTowardViewpoint,   // n·(viewpoint − p) ≥ 0: toward the sensor of a single scan
};

struct NormalEstimationOptions {
  // Neighbours per point, the point itself included (the reference's normal_k_search_count).
  // Used when radius is 0; must then be at least 3.
  int k = 10;
  // > 0: use every neighbour within this distance (metres) instead of k.
  float radius = 0.f;
  NormalOrientation orientation = NormalOrientation::kAwayFromCentroid;
  Eigen::Vector3f viewpoint = Eigen::Vector3f::Zero();  // for kTowardViewpoint, cloud frame
};

struct NormalEstimationReport {
  // Points whose neighbourhood gave no normal (fewer than 3 neighbours, or a covariance PCL
  // could not solve) and took the fallback instead.
  std::size_t fallback_count = 0;
};

// Replaces every normal of `cloud` with the normal of the plane fitted to its neighbourhood
// (PCL NormalEstimationOMP: least-squares plane from the covariance, on up to thread_count()
// threads; each point is computed alone, so the result does not depend on the thread count),
// oriented as `options` says.
//
// Fallback for a point without a usable neighbourhood, in this order: its previous normal when
// that was a finite vector of unit length (±1e-3); else the direction away from the centroid;
// else (0, 0, 1). The fallback is oriented like the others and counted in the report.
// The normals plane is created when it was missing; radii, labels and colours are untouched.
// Throws InvalidInput for a non-finite position (naming the surfel), k < 3 without a radius, a
// radius that is negative or not finite, or a positions plane that is not 3 per surfel.
NormalEstimationReport estimate_normals(SurfelCloud& cloud,
                                        const NormalEstimationOptions& options = {});

// The reference renderer's radius enlargement (spec §1.2, option `radius=compat`):
//   r_eff(j) = max(r_j, ½·max{‖p_k − p_j‖ : k ∈ kNN₅(j), |n̂_j·(p_k − p_j)/‖p_k − p_j‖| < 0.5})
// with kNN₅ the 5 nearest points, the point itself included (it, and any coincident point,
// drops out as 0/0 does); an empty set leaves r_j. n̂_j is the cloud's normal j, normalised.
// This overload sets r_j = base_radius for every surfel first, as the reference's action server
// forces one radius (0.005 m) on all points. Throws InvalidInput for a base_radius that is not
// finite and > 0, or an invalid cloud (validate(), after the radii are set).
void reference_radii(SurfelCloud& cloud, float base_radius);
// The same rule with r_j = the cloud's own radii.
void reference_radii(SurfelCloud& cloud);

}  // namespace partgrasp
