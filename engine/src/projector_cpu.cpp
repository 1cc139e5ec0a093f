// CPU backend: splatting of surfel discs with a z-buffer (spec §1.5), parallel over views and,
// when there are fewer views than threads, over horizontal bands of each view.
//
// A pixel shows the nearest covering surfel; surfels within a relative 1e-5 of each other in
// depth (kDepthTieTolerance) count as tied and the lower index wins. Ties are not transitive, so
// where three or more surfels lie within the tolerance of each other the drawing order can
// matter; the order is a function of the data alone, so images are identical on any thread
// count.
//
// Speed: the cloud is copied once per call into SoA planes in Morton order and cut into
// clusters of 32 neighbours, each with a bounding sphere. Each view bounds the clusters' spheres
// in the image and draws them nearest first (a counting sort of their nearest depths); a cluster
// whose nearest possible depth lies behind every pixel of its bound (the current depths, row by
// row with an early exit) is skipped before its surfels are transformed, which drops much of an
// object's back side. A drawn cluster's surfels are transformed and their footprints computed
// in plain loops the compiler vectorises (for AVX2 too, picked at load time); a footprint is the
// spec's square clipped to a conservative bound of the disc's perspective image, so pixels the
// disc cannot cover are rarely visited, and a surfel hidden the same way as a cluster is skipped
// too. The pixel test runs 8 pixels at a time with AVX2 where the CPU has it, else 4 with SSE2
// (splat_lanes.hpp: the same float operations, so the same images), with blended stores of depth
// and index and no branch on the outcome; the mask and label images are derived from the index
// image once per view. Skipping is conservative (a skipped surfel could not have won a pixel,
// ties included), so it changes no image.
//
// PARTGRASP_CPU_ISA=sse2 or avx2 pins the pixel kernel (choose_splat_view).
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/threads.hpp"
#include "projector_backends.hpp"
#include "splat_disc.hpp"
#include "splat_lanes.hpp"

namespace partgrasp::detail {
namespace {

// Shared with the CUDA splatter, which restates this file's footprints (splat_disc.hpp).
using splat::bound_slack;
using splat::ceil_to_int;
using splat::floor_to_int;
using splat::kMaxImageSide;

// Surfels are drawn in clusters of up to kClusterSize neighbours (consecutive in Morton order):
// a cluster hidden behind what is drawn already is skipped whole, before its surfels are
// transformed, so most of a closed object's back side costs one bound per cluster.
constexpr int kClusterSize = 32;

// 30-bit Morton code of three 10-bit cell coordinates.
inline std::uint32_t spread_bits_10(std::uint32_t v) {
  v &= 0x3FF;
  v = (v | (v << 16)) & 0x030000FF;
  v = (v | (v << 8)) & 0x0300F00F;
  v = (v | (v << 4)) & 0x030C30C3;
  v = (v | (v << 2)) & 0x09249249;
  return v;
}

// The surfel indices in Morton order of their positions on a 1024^3 grid over the cloud's
// bounding cube; equal codes keep index order (stable radix sort), so the order is a function of
// the data alone.
std::vector<std::uint32_t> morton_order(const SurfelCloud& c) {
  const std::size_t n = c.size();
  float lo[3] = {std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
                 std::numeric_limits<float>::infinity()};
  float hi[3] = {-lo[0], -lo[1], -lo[2]};
  for (std::size_t j = 0; j < n; ++j)
    for (int a = 0; a < 3; ++a)
      lo[a] = std::min(lo[a], c.positions[3 * j + a]),
      hi[a] = std::max(hi[a], c.positions[3 * j + a]);
  const float extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  const float scale = extent > 0.f ? 1023.f / extent : 0.f;
  std::vector<std::uint32_t> code(n), order(n), next(n);
  for (std::size_t j = 0; j < n; ++j) {
    std::uint32_t m = 0;
    for (int a = 0; a < 3; ++a)
      m |= spread_bits_10(std::uint32_t((c.positions[3 * j + a] - lo[a]) * scale)) << a;
    code[j] = m;
    order[j] = std::uint32_t(j);
  }
  std::vector<std::uint32_t> count(1025);
  for (int shift = 0; shift < 30; shift += 10) {  // LSD radix sort, 10 bits a pass
    std::fill(count.begin(), count.end(), 0u);
    for (std::size_t j = 0; j < n; ++j) ++count[1 + ((code[order[j]] >> shift) & 0x3FF)];
    for (int b = 0; b < 1024; ++b) count[b + 1] += count[b];
    for (std::size_t j = 0; j < n; ++j) next[count[(code[order[j]] >> shift) & 0x3FF]++] = order[j];
    order.swap(next);
  }
  return order;
}

// The cloud as separate planes in cluster order, made once per project() call, and each
// cluster's bounding sphere (world frame): every disc of the cluster lies inside it.
struct ClusteredCloud {
  std::vector<float> x, y, z, nx, ny, nz, r;
  std::vector<std::int32_t> id;            // the surfel's index in the caller's cloud
  std::vector<float> cx, cy, cz, c_bound;  // cluster k holds entries [k, k + 1) * kClusterSize
  std::vector<std::int16_t> label_by_id;   // label of surfel j at j + 1; [0] = kNoLabel

  ClusteredCloud(const SurfelCloud& c, float radius_scale) {
    const std::size_t n = c.size();
    const std::vector<std::uint32_t> order = morton_order(c);
    for (auto* v : {&x, &y, &z, &nx, &ny, &nz, &r}) v->resize(n);
    id.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t j = order[i];
      x[i] = c.positions[3 * j], y[i] = c.positions[3 * j + 1], z[i] = c.positions[3 * j + 2];
      nx[i] = c.normals[3 * j], ny[i] = c.normals[3 * j + 1], nz[i] = c.normals[3 * j + 2];
      r[i] = c.radii[j] * radius_scale;
      id[i] = std::int32_t(j);
    }
    const std::size_t clusters = (n + kClusterSize - 1) / kClusterSize;
    for (auto* v : {&cx, &cy, &cz, &c_bound}) v->resize(clusters);
    for (std::size_t k = 0; k < clusters; ++k) {
      const std::size_t begin = k * kClusterSize, end = std::min(n, begin + kClusterSize);
      float lo[3] = {x[begin], y[begin], z[begin]}, hi[3] = {lo[0], lo[1], lo[2]};
      for (std::size_t i = begin; i < end; ++i) {
        lo[0] = std::min(lo[0], x[i]), hi[0] = std::max(hi[0], x[i]);
        lo[1] = std::min(lo[1], y[i]), hi[1] = std::max(hi[1], y[i]);
        lo[2] = std::min(lo[2], z[i]), hi[2] = std::max(hi[2], z[i]);
      }
      const float mx = 0.5f * (lo[0] + hi[0]), my = 0.5f * (lo[1] + hi[1]),
                  mz = 0.5f * (lo[2] + hi[2]);
      float bound = 0.f;
      for (std::size_t i = begin; i < end; ++i) {
        const float dx = x[i] - mx, dy = y[i] - my, dz = z[i] - mz;
        bound = std::max(bound, std::sqrt(dx * dx + dy * dy + dz * dz) + r[i]);
      }
      // A margin far above float rounding of the bound and of the camera transform.
      const float size = std::max({std::fabs(mx), std::fabs(my), std::fabs(mz), bound});
      cx[k] = mx, cy[k] = my, cz[k] = mz, c_bound[k] = bound * (1.f + 1e-4f) + 1e-5f * size;
    }
    if (c.has_labels()) {
      label_by_id.resize(n + 1);
      label_by_id[0] = ImageBatch::kNoLabel;
      for (std::size_t j = 0; j < n; ++j) label_by_id[j + 1] = std::int16_t(c.labels[j]);
    }
  }
  std::size_t clusters() const { return cx.size(); }
  std::size_t cluster_begin(std::size_t k) const { return k * kClusterSize; }
  std::size_t cluster_end(std::size_t k) const {
    return std::min(x.size(), (k + 1) * kClusterSize);
  }
};

// The plain loops over SoA planes below are compiled twice, for AVX2 and for the baseline, and
// the loader picks the one this CPU runs (target_clones). They are element-wise IEEE operations
// without FMA, so either gives the same bits.
#if defined(PARTGRASP_X86_LANES)
#define PARTGRASP_PLANE_LOOP [[gnu::target_clones("avx2", "default")]]
#else
#define PARTGRASP_PLANE_LOOP [[gnu::noinline]]
#endif

// out = R in + t for three SoA planes (a plain loop the compiler vectorises).
PARTGRASP_PLANE_LOOP void rotate_planes(float r00, float r01, float r02, float r10, float r11,
                                        float r12, float r20, float r21, float r22, float t0,
                                        float t1, float t2, const float* __restrict ix,
                                        const float* __restrict iy, const float* __restrict iz,
                                        float* __restrict ox, float* __restrict oy,
                                        float* __restrict oz, std::size_t n) {
  for (std::size_t j = 0; j < n; ++j) {
    ox[j] = r00 * ix[j] + r01 * iy[j] + r02 * iz[j] + t0;
    oy[j] = r10 * ix[j] + r11 * iy[j] + r12 * iz[j] + t1;
    oz[j] = r20 * ix[j] + r21 * iy[j] + r22 * iz[j] + t2;
  }
}

// The pixel range [u0, u1] x [v0, v1] that x/z and y/z span over the camera-frame box
// [px - ex, px + ex] x [py - ey, py + ey] x [z0, z1] with z0 > 0 (each extreme is at a corner;
// meaningless for z0 <= 0, which the callers select away).
struct PixelRange {
  float u0, u1, v0, v1;
};
inline PixelRange project_box(float px, float py, float ex, float ey, float z0, float z1, float fx,
                              float fy, float cx, float cy) {
  const float inv_z0 = 1.f / z0, inv_z1 = 1.f / z1;
  const float ax0 = std::min((px - ex) * inv_z0, (px - ex) * inv_z1);
  const float ax1 = std::max((px + ex) * inv_z0, (px + ex) * inv_z1);
  const float ay0 = std::min((py - ey) * inv_z0, (py - ey) * inv_z1);
  const float ay1 = std::max((py + ey) * inv_z0, (py + ey) * inv_z1);
  return {fx * ax0 + cx, fx * ax1 + cx, fy * ay0 + cy, fy * ay1 + cy};
}

// Culling (step 1) and the footprint bounds (step 2) of every surfel, in one branch-free loop
// the compiler vectorises. A culled surfel gets c_lo > c_hi.
PARTGRASP_PLANE_LOOP void compute_footprints(
    const float* __restrict ix, const float* __restrict iy, const float* __restrict iz,
    const float* __restrict inx, const float* __restrict iny, const float* __restrict inz,
    const float* __restrict ir, std::int32_t* __restrict o_clo, std::int32_t* __restrict o_chi,
    std::int32_t* __restrict o_rlo, std::int32_t* __restrict o_rhi, float* __restrict o_zmin,
    std::size_t n, const Intrinsics& K, float near, float far, bool back_face) {
  const float fx = K.fx, fy = K.fy, cx = K.cx, cy = K.cy;
  const int last_col = K.width - 1, last_row = K.height - 1;
  // Back-face culling keeps cos < -0.01, otherwise |cos| > 0.01: as -sign * cos > 0.01 with
  // the sign folded into one multiply (sign 0 selects |cos|).
  const float cull_sign = back_face ? 1.f : 0.f;
  for (std::size_t j = 0; j < n; ++j) {
    const float px = ix[j], py = iy[j], pz = iz[j], qx = inx[j], qy = iny[j], qz = inz[j];
    const float r = ir[j];
    // Culling, as surfel_culled() (projector.cpp) states it: normalised cos(p, n) (Q4).
    const float pn = px * qx + py * qy + pz * qz;
    const float cos_view =
        pn / std::sqrt((px * px + py * py + pz * pz) * (qx * qx + qy * qy + qz * qz));
    const float facing = cull_sign > 0.f ? -cos_view : std::fabs(cos_view);
    const bool kept = (pz > 0.f) & (pz >= near) & (pz <= far) & (facing > 0.01f);
    // The square of side 2 r f / z around the projected centre (step 2) ...
    const float inv_z = 1.f / pz;
    const float u0 = fx * px * inv_z + cx, v0 = fy * py * inv_z + cy;
    float ul = u0 - r * fx * inv_z, uh = u0 + r * fx * inv_z;
    float vl = v0 - r * fy * inv_z, vh = v0 + r * fy * inv_z;
    // ... clipped to a conservative bound of the disc's image: a disc point differs from the
    // centre by at most r sqrt(1 - n_k^2) along axis k, so x/z lies between the extreme
    // ratios. Pixels outside would fail step 3 anyway; bound_slack absorbs rounding.
    const float ex = r * std::sqrt(std::max(0.f, 1.f - qx * qx));
    const float ey = r * std::sqrt(std::max(0.f, 1.f - qy * qy));
    const float ez = r * std::sqrt(std::max(0.f, 1.f - qz * qz));
    const float z0 = pz - ez, z1 = pz + ez;
    const bool bounded = z0 > 0.f;
    const auto [bu0, bu1, bv0, bv1] = project_box(px, py, ex, ey, z0, z1, fx, fy, cx, cy);
    ul = bounded ? std::max(ul, bu0 - bound_slack(bu0)) : ul;
    uh = bounded ? std::min(uh, bu1 + bound_slack(bu1)) : uh;
    vl = bounded ? std::max(vl, bv0 - bound_slack(bv0)) : vl;
    vh = bounded ? std::min(vh, bv1 + bound_slack(bv1)) : vh;
    // The first and last pixel whose centre (k + 0.5) lies in [lo, hi], clamped to the image;
    // a culled surfel gets c_lo = 1e6 > c_hi. (The selects are on floats: GCC 12 does not
    // vectorise int selects on float comparisons for AVX2.)
    ul = kept ? ul : 1e6f;
    o_clo[j] = std::max(0, ceil_to_int(ul - 0.5f));
    o_chi[j] = std::min(last_col, floor_to_int(uh - 0.5f));
    o_rlo[j] = std::max(0, ceil_to_int(vl - 0.5f));
    o_rhi[j] = std::min(last_row, floor_to_int(vh - 0.5f));
    o_zmin[j] = z0;  // no point of the disc is nearer
  }
}

// The pixel bounds and nearest depth of every cluster's bounding sphere in one camera, in one
// branch-free loop like compute_footprints. The bounds contain the footprint of every surfel of
// the cluster: the sphere's bounding box contains each disc's, and the ratio bounds grow with the
// box. A sphere reaching the camera's plane (z_near <= 0) gets the whole image. A cluster all
// of whose centres lie outside the clip range gets c_lo > c_hi.
PARTGRASP_PLANE_LOOP void compute_cluster_bounds(
    const float* __restrict wx, const float* __restrict wy, const float* __restrict wz,
    const float* __restrict wb, std::int32_t* __restrict o_clo, std::int32_t* __restrict o_chi,
    std::int32_t* __restrict o_rlo, std::int32_t* __restrict o_rhi, float* __restrict o_znear,
    std::size_t n, const Eigen::Matrix3f& R, const Eigen::Vector3f& t, const Intrinsics& K,
    float near, float far) {
  const float fx = K.fx, fy = K.fy, cx = K.cx, cy = K.cy;
  const int last_col = K.width - 1, last_row = K.height - 1;
  const float r00 = R(0, 0), r01 = R(0, 1), r02 = R(0, 2), r10 = R(1, 0), r11 = R(1, 1),
              r12 = R(1, 2), r20 = R(2, 0), r21 = R(2, 1), r22 = R(2, 2);
  const float t0 = t.x(), t1 = t.y(), t2 = t.z();
  for (std::size_t k = 0; k < n; ++k) {
    const float px = r00 * wx[k] + r01 * wy[k] + r02 * wz[k] + t0;
    const float py = r10 * wx[k] + r11 * wy[k] + r12 * wz[k] + t1;
    const float pz = r20 * wx[k] + r21 * wy[k] + r22 * wz[k] + t2;
    const float b = wb[k];
    const bool kept = (pz + b > 0.f) & (pz + b >= near) & (pz - b <= far);
    const float z0 = pz - b, z1 = pz + b;
    const bool bounded = z0 > 0.f;
    const auto [bu0, bu1, bv0, bv1] = project_box(px, py, b, b, z0, z1, fx, fy, cx, cy);
    // Twice the surfels' slack, and a pixel's hundredth: the surfels' bounds are rounded too.
    float ul = bu0 - 2.f * bound_slack(bu0) - 0.01f, uh = bu1 + 2.f * bound_slack(bu1) + 0.01f;
    float vl = bv0 - 2.f * bound_slack(bv0) - 0.01f, vh = bv1 + 2.f * bound_slack(bv1) + 0.01f;
    ul = bounded ? ul : -1e6f, uh = bounded ? uh : 1e6f;  // unbounded: the whole image
    vl = bounded ? vl : -1e6f, vh = bounded ? vh : 1e6f;
    ul = kept ? ul : 1e6f;  // culled: c_lo > c_hi (float selects, as in compute_footprints)
    o_clo[k] = std::max(0, ceil_to_int(ul - 0.5f));
    o_chi[k] = std::min(last_col, floor_to_int(uh - 0.5f));
    o_rlo[k] = std::max(0, ceil_to_int(vl - 0.5f));
    o_rhi[k] = std::min(last_row, floor_to_int(vh - 0.5f));
    o_znear[k] = z0;
  }
}

// Per-thread scratch for one view: each cluster's bounds, the clusters to draw nearest first,
// and the surfels of the cluster being drawn, in the camera frame with their footprints.
struct ViewScratch {
  std::vector<std::int32_t> k_clo, k_chi, k_rlo, k_rhi;  // cluster bounds; k_clo > k_chi: none
  std::vector<float> k_znear;
  std::vector<std::uint32_t> bucket_start, order;  // the clusters to draw, nearest first
  alignas(64) float x[kClusterSize], y[kClusterSize], z[kClusterSize];
  alignas(64) float nx[kClusterSize], ny[kClusterSize], nz[kClusterSize], z_min[kClusterSize];
  alignas(64) std::int32_t c_lo[kClusterSize], c_hi[kClusterSize];
  alignas(64) std::int32_t r_lo[kClusterSize], r_hi[kClusterSize];
  std::vector<float> lx;   // camera-frame ray x per column, 7 spare entries for 8-wide kernels
  Eigen::Isometry3f X_CW;  // the view's camera from world, inverted once per view

  // The clusters whose bounds meet rows [row0, row1), nearest first by z_near in 1024 depth
  // buckets (a counting sort: O(clusters)). The order makes the skipping of hidden clusters and
  // surfels effective; the images depend on it only through chains of ties (above).
  void order_clusters(int row0, int row1) {
    constexpr int kBuckets = 1024;
    const std::size_t n = k_znear.size();
    const auto meets = [&](std::size_t k) {
      return (k_clo[k] <= k_chi[k]) & (k_rlo[k] < row1) & (k_rhi[k] >= row0) &
             (k_rlo[k] <= k_rhi[k]);
    };
    float lo = std::numeric_limits<float>::infinity(), hi = -lo;
    for (std::size_t k = 0; k < n; ++k)
      if (meets(k)) lo = std::min(lo, k_znear[k]), hi = std::max(hi, k_znear[k]);
    order.clear();
    if (!(lo <= hi)) return;
    const float scale = hi > lo ? (kBuckets - 1) / (hi - lo) : 0.f;
    bucket_start.assign(kBuckets + 1, 0);
    for (std::size_t k = 0; k < n; ++k)
      if (meets(k)) ++bucket_start[1 + int((k_znear[k] - lo) * scale)];
    for (int b = 0; b < kBuckets; ++b) bucket_start[b + 1] += bucket_start[b];
    order.resize(bucket_start[kBuckets]);
    for (std::size_t k = 0; k < n; ++k)
      if (meets(k)) order[bucket_start[int((k_znear[k] - lo) * scale)]++] = std::uint32_t(k);
  }

  void prepare(const ClusteredCloud& s, const Camera& cam, const ProjectOptions& opt, int row0,
               int row1) {
    const std::size_t n = s.clusters();
    for (auto* v : {&k_clo, &k_chi, &k_rlo, &k_rhi}) v->resize(n);
    k_znear.resize(n);
    X_CW = cam.X_CW();
    compute_cluster_bounds(s.cx.data(), s.cy.data(), s.cz.data(), s.c_bound.data(), k_clo.data(),
                           k_chi.data(), k_rlo.data(), k_rhi.data(), k_znear.data(), n,
                           X_CW.linear(), X_CW.translation(), cam.K, opt.near_clip, opt.far_clip);
    order_clusters(row0, row1);
    lx.resize(cam.K.width + 7);
    for (int col = 0; col < cam.K.width + 7; ++col) lx[col] = (col + 0.5f - cam.K.cx) / cam.K.fx;
  }

  // Surfels [begin, end) of the cloud into the camera frame (X_CW of prepare), with their
  // footprints.
  void transform_cluster(const ClusteredCloud& s, std::size_t begin, std::size_t end,
                         const Camera& cam, const ProjectOptions& opt) {
    const Eigen::Matrix3f R = X_CW.linear();
    const Eigen::Vector3f t = X_CW.translation();
    const std::size_t n = end - begin;
    const float r00 = R(0, 0), r01 = R(0, 1), r02 = R(0, 2), r10 = R(1, 0), r11 = R(1, 1),
                r12 = R(1, 2), r20 = R(2, 0), r21 = R(2, 1), r22 = R(2, 2);
    rotate_planes(r00, r01, r02, r10, r11, r12, r20, r21, r22, t.x(), t.y(), t.z(),
                  s.x.data() + begin, s.y.data() + begin, s.z.data() + begin, x, y, z, n);
    rotate_planes(r00, r01, r02, r10, r11, r12, r20, r21, r22, 0.f, 0.f, 0.f, s.nx.data() + begin,
                  s.ny.data() + begin, s.nz.data() + begin, nx, ny, nz, n);
    compute_footprints(x, y, z, nx, ny, nz, s.r.data() + begin, c_lo, c_hi, r_lo, r_hi, z_min, n,
                       cam.K, opt.near_clip, opt.far_clip, opt.back_face_culling);
  }
};

// True when every pixel of the footprint already holds a depth below `z`: a surfel none of
// whose points is nearer than z cannot win any of them (ties included, as z carries the
// tolerance). A row decides early.
template <class Lanes>
inline bool footprint_nearer_than(float z, int c_lo, int c_hi, int r_lo, int r_hi,
                                  const float* depth, int w) {
  for (int row = r_lo; row <= r_hi; ++row)
    if (!Lanes::row_nearer_than(z, depth + std::size_t(row) * w, c_lo, c_hi, w)) return false;
  return true;
}

// One task: the images of view v, rows [row0, row1).
struct ViewTask {
  const ClusteredCloud& cloud;
  const Camera& cam;
  const ProjectOptions& options;
  ImageBatch& out;
  int v, row0, row1;
};

// Draws one task with the pixel kernel Lanes (splat_lanes.hpp).
template <class Lanes>
inline void splat_view(const ViewTask& task, ViewScratch& f) {
  const ClusteredCloud& s = task.cloud;
  const Intrinsics& K = task.cam.K;
  const int row0 = task.row0, row1 = task.row1;
  ImageBatch& out = task.out;
  const int w = out.width;
  const std::size_t base = task.v * out.pixels_per_view();
  std::uint8_t* mask = out.mask.data() + base;
  std::int32_t* index = out.index.data() + base;
  float* depth = out.depth.data() + base;
  std::int16_t* label = out.label.empty() ? nullptr : out.label.data() + base;
  const float inv_fy = 1.f / K.fy;
  const std::size_t band_begin = std::size_t(row0) * w, band_end = std::size_t(row1) * w;
  std::fill(depth + band_begin, depth + band_end, std::numeric_limits<float>::infinity());
  std::fill(index + band_begin, index + band_end, ImageBatch::kEmptyIndex);

  f.prepare(s, task.cam, task.options, row0, row1);
  // The drawn pixels' bounding box: the final pass need not look outside it.
  int box_c0 = w, box_c1 = -1, box_r0 = row1, box_r1 = row0 - 1;

  for (const std::uint32_t k : f.order) {
    // Hidden behind what is drawn already (no point of any of its discs can be as near): skip
    // the cluster before transforming its surfels.
    const int k_rlo = std::max(row0, f.k_rlo[k]), k_rhi = std::min(row1 - 1, f.k_rhi[k]);
    if (footprint_nearer_than<Lanes>(f.k_znear[k] * (1.f / kDepthNear), f.k_clo[k], f.k_chi[k],
                                     k_rlo, k_rhi, depth, w))
      continue;
    const std::size_t begin = s.cluster_begin(k), end = s.cluster_end(k);
    f.transform_cluster(s, begin, end, task.cam, task.options);
    for (std::size_t i = 0; i < end - begin; ++i) {
      const int c_lo = f.c_lo[i], c_hi = f.c_hi[i];
      const int r_lo = std::max(row0, f.r_lo[i]), r_hi = std::min(row1 - 1, f.r_hi[i]);
      if ((c_lo > c_hi) | (r_lo > r_hi)) continue;
      // The same test for the surfel alone.
      if (footprint_nearer_than<Lanes>(f.z_min[i] * (1.f / kDepthNear), c_lo, c_hi, r_lo, r_hi,
                                       depth, w))
        continue;
      box_c0 = std::min(box_c0, c_lo), box_c1 = std::max(box_c1, c_hi);
      box_r0 = std::min(box_r0, r_lo), box_r1 = std::max(box_r1, r_hi);

      const float px = f.x[i], py = f.y[i], pz = f.z[i];
      const float nx = f.nx[i], ny = f.ny[i], nz = f.nz[i];
      const float r = s.r[begin + i];
      RowSplat rs;
      rs.nx = nx, rs.px = px, rs.py = py, rs.pz = pz;
      rs.pn = px * nx + py * ny + pz * nz;
      rs.n2 = nx * nx + ny * ny + nz * nz;
      rs.r2 = r * r;
      rs.min_cos2 = kMinRayCos * kMinRayCos;
      rs.id = s.id[begin + i];
      // A footprint of one or two kernel steps gets a row loop of that many steps written out:
      // the step count is then no branch to predict.
      constexpr int kStep = Lanes::kWidth;
      const int width = c_hi - c_lo + 1;
      const int steps = width <= kStep ? 1 : width <= 2 * kStep ? 2 : 0;
      for (int row = r_lo; row <= r_hi; ++row) {
        rs.ly = (row + 0.5f - K.cy) * inv_fy;
        rs.ln_row = rs.ly * ny + nz;
        rs.ly2_1 = rs.ly * rs.ly + 1.f;
        const std::size_t row_base = std::size_t(row) * w;
        float* drow = depth + row_base;
        std::int32_t* irow = index + row_base;
        const float* lx = f.lx.data();
        if (steps == 1) {
          Lanes::splat(rs, lx + c_lo, drow + c_lo, irow + c_lo, width, c_lo + kStep <= w);
        } else if (steps == 2) {
          const int c_mid = c_lo + kStep;
          Lanes::splat(rs, lx + c_lo, drow + c_lo, irow + c_lo, kStep, true);
          Lanes::splat(rs, lx + c_mid, drow + c_mid, irow + c_mid, width - kStep,
                       c_mid + kStep <= w);
        } else {
          for (int col = c_lo; col <= c_hi; col += kStep)
            Lanes::splat(rs, lx + col, drow + col, irow + col, std::min(kStep, c_hi - col + 1),
                         col + kStep <= w);
        }
      }
    }
  }

  // The mask and the label image follow from the index image: writing them once here keeps
  // the pixel test free of per-hit stores.
  std::fill(mask + band_begin, mask + band_end, std::uint8_t(0));
  if (label) std::fill(label + band_begin, label + band_end, ImageBatch::kNoLabel);
  for (int row = box_r0; row <= box_r1; ++row) {
    const std::size_t row_base = std::size_t(row) * w;
    for (int col = box_c0; col <= box_c1; ++col) mask[row_base + col] = index[row_base + col] >= 0;
    if (label)
      for (int col = box_c0; col <= box_c1; ++col)
        label[row_base + col] = s.label_by_id[std::size_t(index[row_base + col] + 1)];
  }
}

// One entry point per kernel. `flatten` inlines the whole view loop into each, so the AVX2 one
// is compiled for AVX2 throughout and the others for the build's baseline.
#if defined(PARTGRASP_X86_LANES)
[[gnu::flatten]] void splat_view_sse2(const ViewTask& task, ViewScratch& f) {
  splat_view<Sse2Lanes>(task, f);
}
[[gnu::target("avx2"), gnu::flatten]] void splat_view_avx2(const ViewTask& task, ViewScratch& f) {
  splat_view<Avx2Lanes>(task, f);
}
#else
[[gnu::flatten]] void splat_view_scalar(const ViewTask& task, ViewScratch& f) {
  splat_view<ScalarLanes>(task, f);
}
#endif

using SplatViewFn = void (*)(const ViewTask&, ViewScratch&);

// The kernel for this CPU: AVX2 where it has it, else SSE2; PARTGRASP_CPU_ISA=sse2 or avx2 pins
// one (to compare them, or to rule one out). Elsewhere than x86 the scalar kernel, and the
// variable is ignored.
SplatViewFn choose_splat_view() {
#if defined(PARTGRASP_X86_LANES)
  const char* want = std::getenv("PARTGRASP_CPU_ISA");
  const std::string_view isa = want ? want : "";
  if (isa.empty()) return cpu_has_avx2() ? splat_view_avx2 : splat_view_sse2;
  if (isa == "sse2") return splat_view_sse2;
  if (isa == "avx2") {
    if (!cpu_has_avx2()) throw Unavailable("PARTGRASP_CPU_ISA=avx2: this CPU has no AVX2");
    return splat_view_avx2;
  }
  throw InvalidInput("PARTGRASP_CPU_ISA=" + std::string(isa) + ": expected sse2 or avx2");
#else
  return splat_view_scalar;
#endif
}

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
    // Each task below fills its own rows of the uncleared planes.
    if (!size_batch(cloud, cameras, "cpu", kMaxImageSide, out)) return;
    const int V = out.views, h = out.height;
    const SplatViewFn splat = choose_splat_view();

    const ClusteredCloud clustered(cloud, options.radius_scale);
    tbb::enumerable_thread_specific<ViewScratch> scratch;
    // Split views into bands only when views alone cannot keep the threads busy.
    const int threads = thread_count();
    const int bands = std::clamp((2 * threads + V - 1) / V, 1, std::max(1, h / 16));
    tbb::parallel_for(tbb::blocked_range<int>(0, V * bands), [&](const tbb::blocked_range<int>& r) {
      ViewScratch& vs = scratch.local();  // reused across views
      for (int task = r.begin(); task != r.end(); ++task) {
        const int v = task / bands, b = task % bands;
        splat({clustered, cameras[v], options, out, v, h * b / bands, h * (b + 1) / bands}, vs);
      }
    });
  }
};

}  // namespace

std::unique_ptr<Projector> make_cpu_projector() {
  return std::make_unique<CpuProjector>();
}

}  // namespace partgrasp::detail
