// CPU backend: splatting of surfel discs with a z-buffer (spec §1.5), parallel over views and,
// when there are fewer views than threads, over horizontal bands of each view.
//
// Each task walks the surfels in index order and keeps a pixel only on a strictly smaller
// depth, so equal depths go to the lower surfel index on any thread count.
//
// Speed: the cloud is copied once into SoA planes; each view transforms all surfels and computes
// their footprints in plain loops the compiler vectorises; a footprint is the spec's square
// clipped to a conservative bound of the disc's perspective image, so pixels the disc cannot
// cover are rarely visited; the pixel test runs four pixels at a time (SSE2, the x86-64
// baseline) with a scalar path that performs the same float operations in the same order.
#include <algorithm>
#include <cmath>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/threads.hpp"
#include "projector_backends.hpp"

namespace partgrasp::detail {
namespace {

// The reference's grazing-ray rejection: a pixel whose ray meets the disc at
// |cos| < 0.05 is not covered (spec §1.5 step 3).
constexpr float kMinRayCos = 0.05f;

// The cloud as separate planes, made once per project() call.
struct SoaCloud {
  std::vector<float> x, y, z, nx, ny, nz, r;
  std::vector<std::int16_t> label;
  SoaCloud(const SurfelCloud& c, float radius_scale) {
    const std::size_t n = c.size();
    for (auto* v : {&x, &y, &z, &nx, &ny, &nz, &r}) v->resize(n);
    for (std::size_t j = 0; j < n; ++j) {
      x[j] = c.positions[3 * j], y[j] = c.positions[3 * j + 1], z[j] = c.positions[3 * j + 2];
      nx[j] = c.normals[3 * j], ny[j] = c.normals[3 * j + 1], nz[j] = c.normals[3 * j + 2];
      r[j] = c.radii[j] * radius_scale;
    }
    if (c.has_labels()) label.assign(c.labels.begin(), c.labels.end());
  }
};

// Per-thread scratch for one view: the cloud in the camera frame and each surfel's footprint
// (u_lo > u_hi marks a culled surfel).
struct ViewScratch {
  std::vector<float> x, y, z, nx, ny, nz, u_lo, u_hi, v_lo, v_hi, lx;

  void prepare(const SoaCloud& s, const Camera& cam, const ProjectOptions& opt) {
    const std::size_t n = s.x.size();
    for (auto* v : {&x, &y, &z, &nx, &ny, &nz, &u_lo, &u_hi, &v_lo, &v_hi}) v->resize(n);
    const Eigen::Isometry3f X_CW = cam.X_CW();
    const Eigen::Matrix3f R = X_CW.linear();
    const Eigen::Vector3f t = X_CW.translation();
    const float fx = cam.K.fx, fy = cam.K.fy, cx = cam.K.cx, cy = cam.K.cy;
    const float near = opt.near_clip, far = opt.far_clip;
    const bool back_face = opt.back_face_culling;
    // Plain loops over SoA planes without calls or early exits: these vectorise.
    for (std::size_t j = 0; j < n; ++j) {
      x[j] = R(0, 0) * s.x[j] + R(0, 1) * s.y[j] + R(0, 2) * s.z[j] + t.x();
      y[j] = R(1, 0) * s.x[j] + R(1, 1) * s.y[j] + R(1, 2) * s.z[j] + t.y();
      z[j] = R(2, 0) * s.x[j] + R(2, 1) * s.y[j] + R(2, 2) * s.z[j] + t.z();
      nx[j] = R(0, 0) * s.nx[j] + R(0, 1) * s.ny[j] + R(0, 2) * s.nz[j];
      ny[j] = R(1, 0) * s.nx[j] + R(1, 1) * s.ny[j] + R(1, 2) * s.nz[j];
      nz[j] = R(2, 0) * s.nx[j] + R(2, 1) * s.ny[j] + R(2, 2) * s.nz[j];
    }
    for (std::size_t j = 0; j < n; ++j) {
      const float px = x[j], py = y[j], pz = z[j], qx = nx[j], qy = ny[j], qz = nz[j], r = s.r[j];
      // Culling, as surfel_culled() (projector.cpp) states it: normalised cos(p, n) (Q4).
      const float pn = px * qx + py * qy + pz * qz;
      const float cos_view = pn / std::sqrt((px * px + py * py + pz * pz) * (qx * qx + qy * qy + qz * qz));
      const bool culled = !(pz > 0.f) || pz < near || pz > far ||
                          (back_face ? !(-cos_view > 0.01f) : !(std::fabs(cos_view) > 0.01f));
      // The square of side 2 r f / z around the projected centre (step 2) ...
      const float inv_z = 1.f / pz;
      const float u0 = fx * px * inv_z + cx, v0 = fy * py * inv_z + cy;
      float ul = u0 - r * fx * inv_z, uh = u0 + r * fx * inv_z;
      float vl = v0 - r * fy * inv_z, vh = v0 + r * fy * inv_z;
      // ... clipped to a conservative bound of the disc's image: a disc point differs from the
      // centre by at most r sqrt(1 - n_k^2) along axis k, so x/z lies between the extreme
      // ratios. Pixels outside would fail step 3 anyway; the margin of 1 px absorbs rounding.
      const float ex = r * std::sqrt(std::max(0.f, 1.f - qx * qx));
      const float ey = r * std::sqrt(std::max(0.f, 1.f - qy * qy));
      const float ez = r * std::sqrt(std::max(0.f, 1.f - qz * qz));
      const float z0 = pz - ez, z1 = pz + ez;
      const float inv_z0 = 1.f / z0, inv_z1 = 1.f / z1;
      const bool bounded = z0 > 0.f;
      const float ax0 = std::min((px - ex) * inv_z0, (px - ex) * inv_z1);
      const float ax1 = std::max((px + ex) * inv_z0, (px + ex) * inv_z1);
      const float ay0 = std::min((py - ey) * inv_z0, (py - ey) * inv_z1);
      const float ay1 = std::max((py + ey) * inv_z0, (py + ey) * inv_z1);
      ul = bounded ? std::max(ul, fx * ax0 + cx - 1.f) : ul;
      uh = bounded ? std::min(uh, fx * ax1 + cx + 1.f) : uh;
      vl = bounded ? std::max(vl, fy * ay0 + cy - 1.f) : vl;
      vh = bounded ? std::min(vh, fy * ay1 + cy + 1.f) : vh;
      u_lo[j] = culled ? 1.f : ul, u_hi[j] = culled ? -1.f : uh;
      v_lo[j] = vl, v_hi[j] = vh;
    }
    // Camera-frame ray x per column, with 3 spare entries for the 4-wide path.
    lx.resize(cam.K.width + 3);
    for (int col = 0; col < cam.K.width + 3; ++col) lx[col] = (col + 0.5f - cx) / fx;
  }
};

// First and last pixel whose centre lies in [lo, hi] (pixel k has its centre at k + 0.5),
// clamped to [first, last]. Written without floor/ceil calls, which SSE2 lacks.
inline void pixel_span(float lo, float hi, int first, int last, int& a, int& b) {
  constexpr float kBig = 1e6f;  // images are far smaller; anything beyond is off-screen
  lo = std::clamp(lo - 0.5f, -kBig, kBig), hi = std::clamp(hi - 0.5f, -kBig, kBig);
  int lo_i = int(lo);
  lo_i += float(lo_i) < lo;  // ceil
  int hi_i = int(hi);
  hi_i -= float(hi_i) > hi;  // floor
  a = std::max(first, lo_i), b = std::min(last, hi_i);
}

// The per-surfel, per-row constants of the pixel test (spec §1.5 steps 3-4).
struct RowSplat {
  float ly, ln_row, ly2_1, nx, pn, px, py, pz, n2, r2, min_cos2;
};

// One pixel: ray l = (lx, ly, 1) meets the disc plane at q = t l, t = (p.n) / (l.n); the pixel
// is covered if the ray is not grazing (|cos| >= 0.05), t > 0, |q - p| <= r, and q is strictly
// nearer than what the pixel holds (ties keep the lower surfel index, drawn first).
inline bool splat_pixel(const RowSplat& s, float lx, float& depth) {
  const float ln = lx * s.nx + s.ln_row;
  const float t = s.pn / ln;
  const float dx = t * lx - s.px, dy = t * s.ly - s.py, dz = t - s.pz;
  const bool hit = (ln * ln >= s.min_cos2 * ((lx * lx + s.ly2_1) * s.n2)) & (t > 0.f) &
                   (dx * dx + dy * dy + dz * dz <= s.r2) & (t < depth);
  if (hit) depth = t;
  return hit;
}

#if defined(__SSE2__)
// Four neighbouring pixels at once, lanes past `valid` left untouched: the same float
// operations as splat_pixel in the same order, so both paths give identical images.
// Returns the hit lanes as bits.
inline int splat_pixels4(const RowSplat& s, const float* lx_p, float* depth, int valid) {
  const __m128 lx = _mm_loadu_ps(lx_p);
  const __m128 ln = _mm_add_ps(_mm_mul_ps(lx, _mm_set1_ps(s.nx)), _mm_set1_ps(s.ln_row));
  const __m128 t = _mm_div_ps(_mm_set1_ps(s.pn), ln);
  const __m128 dx = _mm_sub_ps(_mm_mul_ps(t, lx), _mm_set1_ps(s.px));
  const __m128 dy = _mm_sub_ps(_mm_mul_ps(t, _mm_set1_ps(s.ly)), _mm_set1_ps(s.py));
  const __m128 dz = _mm_sub_ps(t, _mm_set1_ps(s.pz));
  const __m128 d2 =
      _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz));
  const __m128 graze_rhs = _mm_mul_ps(
      _mm_set1_ps(s.min_cos2),
      _mm_mul_ps(_mm_add_ps(_mm_mul_ps(lx, lx), _mm_set1_ps(s.ly2_1)), _mm_set1_ps(s.n2)));
  alignas(16) float old_a[4] = {depth[0], valid > 1 ? depth[1] : 0.f, valid > 2 ? depth[2] : 0.f,
                                valid > 3 ? depth[3] : 0.f};
  const __m128 old = _mm_load_ps(old_a);
  __m128 hit = _mm_cmpge_ps(_mm_mul_ps(ln, ln), graze_rhs);
  hit = _mm_and_ps(hit, _mm_cmpgt_ps(t, _mm_setzero_ps()));
  hit = _mm_and_ps(hit, _mm_cmple_ps(d2, _mm_set1_ps(s.r2)));
  hit = _mm_and_ps(hit, _mm_cmplt_ps(t, old));
  const int bits = _mm_movemask_ps(hit) & ((1 << valid) - 1);
  if (bits != 0) {
    alignas(16) float t_a[4];
    _mm_store_ps(t_a, t);
    for (int k = 0; k < valid; ++k)
      if (bits & (1 << k)) depth[k] = t_a[k];
  }
  return bits;
}
#endif

class CpuProjector final : public Projector {
 public:
  std::string_view name() const override { return "cpu"; }

  ImageBatch project(const SurfelCloud& cloud, std::span<const Camera> cameras,
                     const ProjectOptions& options) const override {
    ImageBatch out;
    project_into(cloud, cameras, options, out);
    return out;
  }

  void project_into(const SurfelCloud& cloud, std::span<const Camera> cameras,
                    const ProjectOptions& options, ImageBatch& out) const override {
    validate(cloud);
    const auto [w, h] = common_image_size(cameras);
    const int V = static_cast<int>(cameras.size());
    out.reset(V, w, h, cloud.has_labels());
    if (V == 0 || cloud.empty()) return;

    const SoaCloud soa(cloud, options.radius_scale);
    tbb::enumerable_thread_specific<ViewScratch> scratch;
    // Split views into bands only when views alone cannot keep the threads busy.
    const int threads = thread_count();
    const int bands = std::clamp((2 * threads + V - 1) / V, 1, std::max(1, h / 16));
    tbb::parallel_for(tbb::blocked_range<int>(0, V * bands), [&](const tbb::blocked_range<int>& r) {
      ViewScratch& vs = scratch.local();
      for (int task = r.begin(); task != r.end(); ++task) {
        const int v = task / bands, b = task % bands;
        vs.prepare(soa, cameras[v], options);
        splat_view(soa, vs, cameras[v].K, out, v, h * b / bands, h * (b + 1) / bands);
      }
    });
  }

 private:
  static void splat_view(const SoaCloud& s, const ViewScratch& f, const Intrinsics& K,
                         ImageBatch& out, int v, int row0, int row1) {
    const int w = out.width;
    const std::size_t base = v * out.pixels_per_view();
    std::uint8_t* mask = out.mask.data() + base;
    std::int32_t* index = out.index.data() + base;
    float* depth = out.depth.data() + base;
    std::int16_t* label = out.label.empty() ? nullptr : out.label.data() + base;
    const float inv_fy = 1.f / K.fy;

    const std::size_t n = s.x.size();
    for (std::size_t j = 0; j < n; ++j) {
      if (!(f.u_lo[j] <= f.u_hi[j])) continue;  // culled
      int c_lo, c_hi, r_lo, r_hi;
      pixel_span(f.u_lo[j], f.u_hi[j], 0, w - 1, c_lo, c_hi);
      pixel_span(f.v_lo[j], f.v_hi[j], row0, row1 - 1, r_lo, r_hi);
      if (c_lo > c_hi || r_lo > r_hi) continue;

      const float px = f.x[j], py = f.y[j], pz = f.z[j];
      const float nx = f.nx[j], ny = f.ny[j], nz = f.nz[j];
      const float r = s.r[j];
      RowSplat rs;
      rs.nx = nx, rs.px = px, rs.py = py, rs.pz = pz;
      rs.pn = px * nx + py * ny + pz * nz;
      rs.n2 = nx * nx + ny * ny + nz * nz;
      rs.r2 = r * r;
      rs.min_cos2 = kMinRayCos * kMinRayCos;
      const std::int32_t id = static_cast<std::int32_t>(j);
      const std::int16_t lab = s.label.empty() ? std::int16_t(-1) : s.label[j];
      for (int row = r_lo; row <= r_hi; ++row) {
        rs.ly = (row + 0.5f - K.cy) * inv_fy;
        rs.ln_row = rs.ly * ny + nz;
        rs.ly2_1 = rs.ly * rs.ly + 1.f;
        const std::size_t row_base = std::size_t(row) * w;
        float* drow = depth + row_base;
        auto mark = [&](int col) {
          index[row_base + col] = id;
          mask[row_base + col] = 1;
          if (label) label[row_base + col] = lab;
        };
#if defined(__SSE2__)
        for (int col = c_lo; col <= c_hi; col += 4) {
          const int valid = std::min(4, c_hi - col + 1);
          const int bits = splat_pixels4(rs, f.lx.data() + col, drow + col, valid);
          for (int k = 0; bits >> k; ++k)
            if (bits & (1 << k)) mark(col + k);
        }
#else
        for (int col = c_lo; col <= c_hi; ++col)
          if (splat_pixel(rs, f.lx[col], drow[col])) mark(col);
#endif
      }
    }
  }
};

}  // namespace

std::unique_ptr<Projector> make_cpu_projector() { return std::make_unique<CpuProjector>(); }

}  // namespace partgrasp::detail
