// Pictures of a cloud for people (contact sheets in the docs, `synth objects --sheets`, scene
// previews): one view from above and to the side, part colours shaded by the surface normal so
// the shape reads, on white.
#pragma once

#include <string>

#include <Eigen/Core>

#include "partgrasp/engine/camera.hpp"
#include "partgrasp/engine/image_io.hpp"
#include "partgrasp/engine/surfel_cloud.hpp"

namespace partgrasp {

struct PreviewOptions {
  int size = 256;  // pixels, square
  // From the cloud's centre towards the eye, world frame; z up is shown upward.
  Eigen::Vector3f eye_direction_W{1.f, -1.3f, 0.9f};
  std::string backend = "cpu";
};

// A camera looking at the bounding-box centre from `eye_direction_W`, far enough that the whole
// cloud (its bounding sphere) fits in the image with a small margin. Throws InvalidInput for an
// empty cloud or a zero direction.
Camera preview_camera(const SurfelCloud& cloud, const PreviewOptions& options = {});

// The cloud seen by `camera`: each pixel the colour of its surfel's label (grey when unlabelled,
// or its own colour when the cloud has colours and no labels) times a Lambert factor
// 0.35 + 0.65 |n · ray| for a light at the eye. White where empty.
RgbImage render_preview(const SurfelCloud& cloud, const Camera& camera,
                        const std::string& backend = "cpu");
RgbImage render_preview(const SurfelCloud& cloud, const PreviewOptions& options = {});

}  // namespace partgrasp
