// View sets around a cloud: where BiSH-PA's cameras sit (spec §1.3, §1.4).
#pragma once

#include <string_view>
#include <vector>

#include "partgrasp/engine/camera.hpp"
#include "partgrasp/engine/surfel_cloud.hpp"

namespace partgrasp {

// How the centre and the camera distance are chosen (spec §1.3, quirk Q1).
enum class CentreMode {
  paper,  // centroid; rho_proj = 1.2 * rho_max * 2 f / w   (2.4 rho_max with f = w)
  ref,    // bounding-box centre; d = 1.1 * R_box * f / (0.45 * W)  (2.444 R_box with f = W)
};

struct ViewFraming {
  Eigen::Vector3f centre_W;  // the point every camera looks at
  float distance = 0;        // camera centre to centre_W, metres
};

// The centre and distance for a cloud. Throws InvalidInput on an empty cloud.
ViewFraming frame_cloud(const SurfelCloud& cloud, const Intrinsics& K, CentreMode mode);

// The reference's grid (spec §1.4): theta_x in {0}, theta_y in 0..180 step `step_y_deg`,
// theta_z in 0..360-step step `step_z_deg`, theta_z innermost; R = Rz Ry Rx; camera centre
// c + R (0, 0, -d). Steps 45/45 give the 40 views of the paper (26 distinct centres).
std::vector<Camera> reference_grid_views(const Intrinsics& K, const ViewFraming& framing,
                                         int step_y_deg = 45, int step_z_deg = 45);

// K views on a Fibonacci sphere (spec §1.4 "uniform sphere"), world +z up in each image.
std::vector<Camera> sphere_views(const Intrinsics& K, const ViewFraming& framing, int count);

// Parses a view-set name: "grid" (the 40-view reference grid), "grid:SY,SZ" (steps in
// degrees), or "sphere:K". Throws InvalidInput for anything else, naming the accepted forms.
std::vector<Camera> make_views(std::string_view spec, const Intrinsics& K,
                               const ViewFraming& framing);

}  // namespace partgrasp
