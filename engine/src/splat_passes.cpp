// The CUDA splatter's two passes on the host (splat_passes.hpp), and the per-view constants both
// use (splat::make_views).
#include "partgrasp/engine/splat_passes.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <tbb/parallel_for.h>

#include "partgrasp/engine/error.hpp"
#include "projector_backends.hpp"
#include "splat_disc.hpp"
#include "splat_lanes.hpp"

namespace partgrasp {
namespace detail::splat {

static_assert(kTieTolerance == kDepthTieTolerance, "splat_disc.hpp restates the tie tolerance");
static_assert(kMinRayCos == detail::kMinRayCos, "splat_disc.hpp restates the grazing bound");
static_assert(kDepthNear == detail::kDepthNear);

std::vector<View> make_views(std::span<const Camera> cameras, const ProjectOptions& options) {
  std::vector<View> views(cameras.size());
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    const Camera& cam = cameras[i];
    const Eigen::Isometry3f X_CW = cam.X_CW();  // as ViewScratch::prepare inverts it
    const Eigen::Matrix3f R = X_CW.linear();
    View& v = views[i];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) v.R[3 * r + c] = R(r, c);
    for (int a = 0; a < 3; ++a) v.t[a] = X_CW.translation()[a];
    v.fx = cam.K.fx, v.fy = cam.K.fy, v.cx = cam.K.cx, v.cy = cam.K.cy;
    v.inv_fy = 1.f / cam.K.fy;
    v.width = cam.K.width, v.height = cam.K.height;
    v.near_clip = options.near_clip, v.far_clip = options.far_clip;
    v.radius_scale = options.radius_scale;
    v.back_face_culling = options.back_face_culling ? 1 : 0;
  }
  return views;
}

}  // namespace detail::splat

namespace {

std::uint32_t float_bits(float x) {
  std::uint32_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}
float bits_float(std::uint32_t b) {
  float x;
  std::memcpy(&x, &b, sizeof x);
  return x;
}

// Calls hit(p, t) for every pixel p of view `v` whose ray meets surfel j's disc at depth t.
template <class Hit>
void for_each_hit(const detail::splat::View& v, const SurfelCloud& cloud, std::size_t j, Hit hit) {
  namespace s = detail::splat;
  const s::Disc d = s::make_disc(v, &cloud.positions[3 * j], &cloud.normals[3 * j], cloud.radii[j]);
  if (d.c_lo > d.c_hi) return;  // culled, or off the image
  for (int row = d.r_lo; row <= d.r_hi; ++row) {
    const float ly = s::ray_y(v, row);
    for (int col = d.c_lo; col <= d.c_hi; ++col) {
      float t;
      if (s::hit_disc(d, s::ray_x(v, col), ly, &t)) hit(std::size_t(row) * v.width + col, t);
    }
  }
}

}  // namespace

ImageBatch project_by_passes(const SurfelCloud& cloud, std::span<const Camera> cameras,
                             const ProjectOptions& options) {
  namespace s = detail::splat;
  validate(cloud);
  if (cloud.size() > std::size_t(std::numeric_limits<std::int32_t>::max()))
    throw InvalidInput("project_by_passes: the cloud has " + std::to_string(cloud.size()) +
                       " surfels, expected at most 2^31 - 1");
  const auto [w, h] = common_image_size(cameras);
  const int V = static_cast<int>(cameras.size());
  ImageBatch out(V, w, h, cloud.has_labels());
  if (V == 0 || cloud.empty()) return out;
  const std::vector<s::View> views = s::make_views(cameras, options);
  const std::size_t ppv = out.pixels_per_view();
  const std::int32_t* labels = cloud.has_labels() ? cloud.labels.data() : nullptr;
  tbb::parallel_for(0, V, [&](int v) {
    std::vector<std::uint32_t> nearest(ppv, s::kNoDepthBits);  // pass 0: least q_z bits
    std::vector<std::uint64_t> key(ppv, s::kNoKey);            // pass 1: least (index, q_z)
    for (std::size_t j = 0; j < cloud.size(); ++j)
      for_each_hit(views[v], cloud, j, [&](std::size_t p, float t) {
        nearest[p] = std::min(nearest[p], float_bits(t));
      });
    for (std::size_t j = 0; j < cloud.size(); ++j)
      for_each_hit(views[v], cloud, j, [&](std::size_t p, float t) {
        if (s::near_enough(t, bits_float(nearest[p])))
          key[p] = std::min(key[p], s::pixel_key(std::int32_t(j), float_bits(t)));
      });
    const std::size_t base = std::size_t(v) * ppv;
    for (std::size_t p = 0; p < ppv; ++p)
      s::resolve_pixel(key[p], labels, &out.index[base + p], &out.depth[base + p],
                       &out.mask[base + p], labels ? &out.label[base + p] : nullptr);
  });
  return out;
}

}  // namespace partgrasp
