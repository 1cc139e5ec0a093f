// CPU backend: splatting of surfel discs with a z-buffer (spec §1.5), parallel over views and,
// when there are fewer views than threads, over horizontal bands of each view.
//
// Each task walks the surfels in index order and keeps a pixel only on a strictly smaller
// depth, so equal depths go to the lower surfel index on any thread count.
#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/threads.hpp"
#include "projector_backends.hpp"

namespace partgrasp::detail {
namespace {

// The reference's grazing-ray rejection: a pixel whose ray meets the disc at
// |cos| < 0.05 is not covered (spec §1.5 step 3).
constexpr float kMinRayCos = 0.05f;

class CpuProjector final : public Projector {
 public:
  std::string_view name() const override { return "cpu"; }

  ImageBatch project(const SurfelCloud& cloud, std::span<const Camera> cameras,
                     const ProjectOptions& options) const override {
    validate(cloud);
    const auto [w, h] = common_image_size(cameras);
    const int V = static_cast<int>(cameras.size());
    ImageBatch out(V, w, h, cloud.has_labels());
    if (V == 0) return out;

    // Split views into bands only when views alone cannot keep the threads busy.
    const int threads = thread_count();
    const int bands = std::clamp((2 * threads + V - 1) / V, 1, std::max(1, h / 16));
    tbb::parallel_for(tbb::blocked_range<int>(0, V * bands), [&](const tbb::blocked_range<int>& r) {
      for (int task = r.begin(); task != r.end(); ++task) {
        const int v = task / bands, b = task % bands;
        const int row0 = h * b / bands, row1 = h * (b + 1) / bands;
        splat_view(cloud, cameras[v], options, out, v, row0, row1);
      }
    });
    return out;
  }

 private:
  static void splat_view(const SurfelCloud& cloud, const Camera& cam,
                         const ProjectOptions& options, ImageBatch& out, int v, int row0,
                         int row1) {
    const int w = out.width;
    const std::size_t base = v * out.pixels_per_view();
    std::uint8_t* mask = out.mask.data() + base;
    std::int32_t* index = out.index.data() + base;
    float* depth = out.depth.data() + base;
    std::int16_t* label = out.label.empty() ? nullptr : out.label.data() + base;

    const Eigen::Isometry3f X_CW = cam.X_CW();
    const Eigen::Matrix3f R_CW = X_CW.linear();
    const Eigen::Vector3f t_CW = X_CW.translation();
    const float fx = cam.K.fx, fy = cam.K.fy, cx = cam.K.cx, cy = cam.K.cy;
    const float inv_fx = 1.f / fx, inv_fy = 1.f / fy;

    const std::size_t n = cloud.size();
    for (std::size_t j = 0; j < n; ++j) {
      const Eigen::Vector3f p = R_CW * cloud.position(j) + t_CW;
      const Eigen::Vector3f nrm = R_CW * cloud.normal(j);
      if (surfel_culled(p, nrm, options)) continue;
      const float r = cloud.radii[j] * options.radius_scale;

      // Footprint: the square of side 2 r f / z around the projected centre (step 2).
      const float inv_z = 1.f / p.z();
      const float u0 = fx * p.x() * inv_z + cx, v0 = fy * p.y() * inv_z + cy;
      const float hx = r * fx * inv_z, hy = r * fy * inv_z;
      const int c_lo = std::max(0, int(std::ceil(u0 - hx - 0.5f)));
      const int c_hi = std::min(w - 1, int(std::floor(u0 + hx - 0.5f)));
      const int r_lo = std::max(row0, int(std::ceil(v0 - hy - 0.5f)));
      const int r_hi = std::min(row1 - 1, int(std::floor(v0 + hy - 0.5f)));
      if (c_lo > c_hi || r_lo > r_hi) continue;

      const float pn = p.dot(nrm);
      const float n_len = nrm.norm();
      const float r2 = r * r;
      const std::int16_t lab =
          label && cloud.has_labels() ? static_cast<std::int16_t>(cloud.labels[j]) : -1;
      for (int row = r_lo; row <= r_hi; ++row) {
        const float ly = (row + 0.5f - cy) * inv_fy;
        for (int col = c_lo; col <= c_hi; ++col) {
          const float lx = (col + 0.5f - cx) * inv_fx;
          // Ray l = (lx, ly, 1) meets the disc plane at q = t l, t = (p.n) / (l.n) (step 3).
          const float ln = lx * nrm.x() + ly * nrm.y() + nrm.z();
          const float l_len = std::sqrt(lx * lx + ly * ly + 1.f);
          if (std::fabs(ln) < kMinRayCos * l_len * n_len) continue;
          const float t = pn / ln;
          if (!(t > 0.f)) continue;
          const float dx = t * lx - p.x(), dy = t * ly - p.y(), dz = t - p.z();
          if (dx * dx + dy * dy + dz * dz > r2) continue;
          const std::size_t px = std::size_t(row) * w + col;
          if (!(t < depth[px])) continue;  // step 4: z-buffer on q_z, ties to the lower index
          depth[px] = t;
          index[px] = static_cast<std::int32_t>(j);
          mask[px] = 1;
          if (label) label[px] = lab;
        }
      }
    }
  }
};

}  // namespace

std::unique_ptr<Projector> make_cpu_projector() { return std::make_unique<CpuProjector>(); }

}  // namespace partgrasp::detail
