#include "partgrasp/engine/preview.hpp"

#include <algorithm>
#include <cmath>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/projector.hpp"

namespace partgrasp {

Camera preview_camera(const SurfelCloud& cloud, const PreviewOptions& options) {
  const Aabb box = bounds(cloud);
  const float norm = options.eye_direction_W.norm();
  if (!(norm > 0.f) || !std::isfinite(norm))
    throw InvalidInput("preview_camera: eye direction must be a finite non-zero vector");
  const Intrinsics K = Intrinsics::square(options.size);
  // The bounding sphere subtends at most 0.9 of the half field of view: tan(half) = 0.5 w / f.
  const float radius = std::max(box.half_diagonal(), 1e-4f);
  const float tan_half = 0.9f * 0.5f * float(K.width) / K.fx;
  const float distance = radius * std::sqrt(1.f + 1.f / (tan_half * tan_half));
  const Eigen::Vector3f eye = box.centre() + distance * options.eye_direction_W / norm;
  return look_at(K, eye, box.centre());
}

RgbImage render_preview(const SurfelCloud& cloud, const Camera& camera,
                        const std::string& backend) {
  const auto projector = make_projector(backend);
  const ImageBatch batch = projector->project(cloud, std::span(&camera, 1), ProjectOptions{});
  RgbImage img(batch.width, batch.height, 255);
  const auto index = batch.index_view(0);
  const Eigen::Vector3f eye = camera.centre_W();
  for (int r = 0; r < batch.height; ++r)
    for (int c = 0; c < batch.width; ++c) {
      const std::int32_t j = index[std::size_t(r) * batch.width + c];
      if (j < 0) continue;
      std::uint8_t base[3] = {150, 150, 150};
      const int l = cloud.has_labels() ? cloud.labels[j] : -1;
      if (l >= 0 && l < cloud.label_set.size())
        std::copy_n(cloud.label_set.entries[l].rgb, 3, base);
      else if (l >= 0)
        default_label_color(l, base);
      else if (cloud.has_colors())
        std::copy_n(&cloud.colors[3 * std::size_t(j)], 3, base);
      const Eigen::Vector3f ray = (cloud.position(j) - eye).normalized();
      const float shade = 0.35f + 0.65f * std::abs(cloud.normal(j).dot(ray));
      std::uint8_t* px = img.at(r, c);
      for (int k = 0; k < 3; ++k) px[k] = std::uint8_t(std::lround(shade * float(base[k])));
    }
  return img;
}

RgbImage render_preview(const SurfelCloud& cloud, const PreviewOptions& options) {
  return render_preview(cloud, preview_camera(cloud, options), options.backend);
}

}  // namespace partgrasp
