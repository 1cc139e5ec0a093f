// Internal: one surfel in one view, spec §1.5 steps 1-3, as the CUDA splatter's threads run it
// (cuda_splatter.cu) and as the host runs the same passes (splat_passes.cpp) where there is no
// GPU; its rounding helpers (ceil_to_int, floor_to_int, bound_slack) are the CPU splatter's too. It
// restates the CPU splatter (projector_cpu.cpp, splat_lanes.hpp) for one surfel and one pixel at a
// time, with its float operations in its order and no FMA (the .cu file is built with -fmad=false),
// so a pixel's q_z is the CPU's to the bit:
//
// - step 1: the surfel in the camera frame (rotate_planes), culled as compute_footprints does;
// - step 2: the spec's square of side 2 r f / z, clipped to the same conservative bound of the
//   disc's image (the clip drops only pixels that step 3 rejects);
// - step 3: splat_pixel's ray-disc test for the pixel-centre ray, giving q_z = t.
//
// No std:: calls, exceptions or spans: the same code compiles for the host and the device
// (sqrtf and fabsf are correctly rounded on both; nvcc's default -prec-sqrt=true).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

#if defined(__CUDACC__)
#define PARTGRASP_SPLAT_HD __host__ __device__ __forceinline__
#else
#define PARTGRASP_SPLAT_HD inline
#endif

namespace partgrasp {
struct Camera;
struct ProjectOptions;
}  // namespace partgrasp

namespace partgrasp::detail::splat {

// kDepthTieTolerance (projector_backends.hpp) and kMinRayCos (splat_lanes.hpp), restated here
// because those headers are not for the device; projector_cuda_off.cpp and splat_passes.cpp
// check at compile time that they agree.
inline constexpr float kTieTolerance = 1e-5f;
inline constexpr float kDepthNear = 1.f + kTieTolerance;
inline constexpr float kMinRayCos = 0.05f;

// One view's constants: X_CW as a row-major rotation and a translation, the intrinsics, the
// options. Plain data, copied to the device as is.
struct View {
  float R[9];
  float t[3];
  float fx, fy, cx, cy, inv_fy;
  int width, height;
  float near_clip, far_clip, radius_scale;
  int back_face_culling;
};

// One surfel in one view after steps 1-2: the camera-frame disc and the pixel rectangle
// [c_lo, c_hi] x [r_lo, r_hi] to test (empty, c_lo > c_hi or r_lo > r_hi, when culled).
struct Disc {
  float px, py, pz, nx, ny, nz;
  float pn, n2, r2;
  int c_lo, c_hi, r_lo, r_hi;
};

// std::min and std::max as <algorithm> states them (the first argument on ties and NaN), which
// fminf/fmaxf do not.
PARTGRASP_SPLAT_HD float min_f(float a, float b) {
  return b < a ? b : a;
}
PARTGRASP_SPLAT_HD float max_f(float a, float b) {
  return a < b ? b : a;
}
PARTGRASP_SPLAT_HD int min_i(int a, int b) {
  return b < a ? b : a;
}
PARTGRASP_SPLAT_HD int max_i(int a, int b) {
  return a < b ? b : a;
}

// ceil and floor to int for values clamped to +-1e6 (images are far smaller; beyond is
// off-screen), written without floor/ceil calls so that the CPU splatter's footprint loop
// vectorises on SSE2. The clamp is std::clamp's.
PARTGRASP_SPLAT_HD int ceil_to_int(float x) {
  x = x < -1e6f ? -1e6f : (1e6f < x ? 1e6f : x);
  const int i = int(x);
  return i + (float(i) < x);
}
PARTGRASP_SPLAT_HD int floor_to_int(float x) {
  x = x < -1e6f ? -1e6f : (1e6f < x ? 1e6f : x);
  const int i = int(x);
  return i - (float(i) > x);
}

// Footprint bounds pass through floats clamped to +-1e6 px (ceil_to_int): a side up to this
// keeps them exact and far inside the clamp.
inline constexpr int kMaxImageSide = 65536;

// The footprint's clip to the disc's image keeps slack for float rounding: the bound is exact in
// real arithmetic, and its rounding error is a few ulps of the pixel coordinate u (1e-4 px at
// u = 256). 0.02 px plus 4e-6 |u| is ample and still trims a row or column off many footprints.
PARTGRASP_SPLAT_HD float bound_slack(float u) {
  return 0.02f + 4e-6f * fabsf(u);
}

// Steps 1-2 for the surfel at p_W with normal n_W and radius r_W (before radius_scale). The
// NaN-safe forms of the CPU's selects: a NaN position or normal fails `kept` and is culled.
PARTGRASP_SPLAT_HD Disc make_disc(const View& v, const float* p_W, const float* n_W, float r_W) {
  Disc d;
  const float* R = v.R;
  // rotate_planes: R p + t, and R n + 0 (the CPU adds a zero translation to normals too).
  d.px = R[0] * p_W[0] + R[1] * p_W[1] + R[2] * p_W[2] + v.t[0];
  d.py = R[3] * p_W[0] + R[4] * p_W[1] + R[5] * p_W[2] + v.t[1];
  d.pz = R[6] * p_W[0] + R[7] * p_W[1] + R[8] * p_W[2] + v.t[2];
  d.nx = R[0] * n_W[0] + R[1] * n_W[1] + R[2] * n_W[2] + 0.f;
  d.ny = R[3] * n_W[0] + R[4] * n_W[1] + R[5] * n_W[2] + 0.f;
  d.nz = R[6] * n_W[0] + R[7] * n_W[1] + R[8] * n_W[2] + 0.f;
  const float r = r_W * v.radius_scale;
  const float px = d.px, py = d.py, pz = d.pz, qx = d.nx, qy = d.ny, qz = d.nz;

  // compute_footprints: culling (step 1) in the normalised form of surfel_culled() ...
  const float pn = px * qx + py * qy + pz * qz;
  const float cos_view = pn / sqrtf((px * px + py * py + pz * pz) * (qx * qx + qy * qy + qz * qz));
  const float facing = v.back_face_culling ? -cos_view : fabsf(cos_view);
  const bool kept = (pz > 0.f) & (pz >= v.near_clip) & (pz <= v.far_clip) & (facing > 0.01f);
  // ... the square of side 2 r f / z (step 2) ...
  const float fx = v.fx, fy = v.fy, cx = v.cx, cy = v.cy;
  const float inv_z = 1.f / pz;
  const float u0 = fx * px * inv_z + cx, v0 = fy * py * inv_z + cy;
  float ul = u0 - r * fx * inv_z, uh = u0 + r * fx * inv_z;
  float vl = v0 - r * fy * inv_z, vh = v0 + r * fy * inv_z;
  // ... clipped to the bound of the disc's image (project_box).
  const float ex = r * sqrtf(max_f(0.f, 1.f - qx * qx));
  const float ey = r * sqrtf(max_f(0.f, 1.f - qy * qy));
  const float ez = r * sqrtf(max_f(0.f, 1.f - qz * qz));
  const float z0 = pz - ez, z1 = pz + ez;
  if (z0 > 0.f) {
    const float inv_z0 = 1.f / z0, inv_z1 = 1.f / z1;
    const float ax0 = min_f((px - ex) * inv_z0, (px - ex) * inv_z1);
    const float ax1 = max_f((px + ex) * inv_z0, (px + ex) * inv_z1);
    const float ay0 = min_f((py - ey) * inv_z0, (py - ey) * inv_z1);
    const float ay1 = max_f((py + ey) * inv_z0, (py + ey) * inv_z1);
    const float bu0 = fx * ax0 + cx, bu1 = fx * ax1 + cx, bv0 = fy * ay0 + cy, bv1 = fy * ay1 + cy;
    ul = max_f(ul, bu0 - bound_slack(bu0));
    uh = min_f(uh, bu1 + bound_slack(bu1));
    vl = max_f(vl, bv0 - bound_slack(bv0));
    vh = min_f(vh, bv1 + bound_slack(bv1));
  }
  ul = kept ? ul : 1e6f;
  d.c_lo = max_i(0, ceil_to_int(ul - 0.5f));
  d.c_hi = min_i(v.width - 1, floor_to_int(uh - 0.5f));
  d.r_lo = max_i(0, ceil_to_int(vl - 0.5f));
  d.r_hi = min_i(v.height - 1, floor_to_int(vh - 0.5f));
  // splat_view's per-surfel constants of the pixel test (pn as above).
  d.pn = pn;
  d.n2 = qx * qx + qy * qy + qz * qz;
  d.r2 = r * r;
  return d;
}

// The camera-frame ray of a pixel column and row, as splat_view computes them: x by a division
// by fx, y by a product with 1 / fy.
PARTGRASP_SPLAT_HD float ray_x(const View& v, int col) {
  return (float(col) + 0.5f - v.cx) / v.fx;
}
PARTGRASP_SPLAT_HD float ray_y(const View& v, int row) {
  return (float(row) + 0.5f - v.cy) * v.inv_fy;
}

// Step 3, splat_pixel's test: whether the pixel-centre ray (lx, ly, 1) meets the disc at a
// non-grazing angle in front of the camera; if so *t is its depth q_z.
PARTGRASP_SPLAT_HD bool hit_disc(const Disc& d, float lx, float ly, float* t_out) {
  const float ln_row = ly * d.ny + d.nz;
  const float ly2_1 = ly * ly + 1.f;
  const float ln = lx * d.nx + ln_row;
  const float t = d.pn / ln;
  const float dx = t * lx - d.px, dy = t * ly - d.py, dz = t - d.pz;
  constexpr float min_cos2 = kMinRayCos * kMinRayCos;
  const bool covered = (ln * ln >= min_cos2 * ((lx * lx + ly2_1) * d.n2)) & (t > 0.f) &
                       (dx * dx + dy * dy + dz * dz <= d.r2);
  *t_out = t;
  return covered;
}

// Step 4 as two passes, whatever the order surfels are drawn in: pass 0 keeps each pixel's
// nearest q_z; pass 1 lets through the surfels within the tie tolerance of it (the CPU's
// `t <= depth * kDepthNear`) and keeps the least key (index, q_z): the lowest index and its own
// depth. q_z > 0 is finite where a disc is hit, so its bits order as the floats do.
PARTGRASP_SPLAT_HD bool near_enough(float t, float nearest) {
  return t <= nearest * kDepthNear;
}
PARTGRASP_SPLAT_HD std::uint64_t pixel_key(std::int32_t index, std::uint32_t depth_bits) {
  return (std::uint64_t(std::uint32_t(index)) << 32) | depth_bits;
}
inline constexpr std::uint64_t kNoKey = ~std::uint64_t(0);
inline constexpr std::uint32_t kNoDepthBits = 0x7f800000u;  // +inf

// A pixel's planes from its least key, as the CPU splatter leaves them: index -1, depth +inf,
// mask 0 and label -1 where no disc was kept; else the surfel, its q_z, 1 and its label
// (`labels` null: the cloud has none, and `label` is not written).
PARTGRASP_SPLAT_HD void resolve_pixel(std::uint64_t key, const std::int32_t* labels,
                                      std::int32_t* index, float* depth, std::uint8_t* mask,
                                      std::int16_t* label) {
  const bool shown = key != kNoKey;
  const std::int32_t j = shown ? std::int32_t(key >> 32) : -1;
  const std::uint32_t bits = shown ? std::uint32_t(key) : kNoDepthBits;
  float q_z;
  memcpy(&q_z, &bits, sizeof q_z);
  *index = j;
  *depth = q_z;
  *mask = shown ? 1 : 0;
  if (labels) *label = shown ? std::int16_t(labels[j]) : std::int16_t(-1);
}

// The splat::View of each camera (host only; splat_passes.cpp): X_CW as the CPU splatter
// inverts it, 1 / fy as it rounds it.
std::vector<View> make_views(std::span<const Camera> cameras, const ProjectOptions& options);

}  // namespace partgrasp::detail::splat
