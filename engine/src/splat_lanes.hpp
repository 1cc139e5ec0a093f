// Internal: the CPU splatter's pixel kernels (spec §1.5 steps 3-4), one per instruction set.
//
// splat_pixel states the pixel test for one pixel. ScalarLanes, Sse2Lanes and Avx2Lanes run it
// on 1, 4 or 8 neighbouring pixels of a row with the same float operations in the same order
// (no FMA: its single rounding would differ), so every kernel gives identical images. A lane
// kernel also answers whether a run of pixels all hold a depth below a value (the test that lets
// the splatter skip hidden clusters and surfels).
//
// Avx2Lanes' functions carry the "avx2" target attribute: they are compiled for AVX2 whatever
// the build's flags and must only run where the CPU has it (cpu_has_avx2). projector_cpu.cpp
// instantiates its view loop once per kernel inside an entry point of the same target.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define PARTGRASP_X86_LANES 1
#endif

#include "projector_backends.hpp"

namespace partgrasp::detail {

// kDepthTieTolerance (projector_backends.hpp) as the two factors the pixel test uses.
inline constexpr float kDepthKeep = 1.f - kDepthTieTolerance;
inline constexpr float kDepthNear = 1.f + kDepthTieTolerance;

// The reference's grazing-ray rejection: a pixel whose ray meets the disc at
// |cos| < 0.05 is not covered (spec §1.5 step 3).
inline constexpr float kMinRayCos = 0.05f;

// The per-surfel, per-row constants of the pixel test.
struct RowSplat {
  float ly, ln_row, ly2_1, nx, pn, px, py, pz, n2, r2, min_cos2;
  std::int32_t id;
};

// One pixel: ray l = (lx, ly, 1) meets the disc plane at q = t l, t = (p.n) / (l.n); the pixel
// is covered if the ray is not grazing (|cos| >= 0.05), t > 0 and |q - p| <= r. The surfel
// then becomes the visible one if it is nearer by more than kDepthTieTolerance, or within that
// tolerance of the visible one and of lower index: so the outcome does not depend on the order
// in which surfels are drawn.
inline void splat_pixel(const RowSplat& s, float lx, float& depth, std::int32_t& visible) {
  const float ln = lx * s.nx + s.ln_row;
  const float t = s.pn / ln;
  const float dx = t * lx - s.px, dy = t * s.ly - s.py, dz = t - s.pz;
  const bool covered = (ln * ln >= s.min_cos2 * ((lx * lx + s.ly2_1) * s.n2)) & (t > 0.f) &
                       (dx * dx + dy * dy + dz * dz <= s.r2);
  const bool wins = (t < depth * kDepthKeep) | ((t <= depth * kDepthNear) & (s.id < visible));
  if (covered & wins) depth = t, visible = s.id;
}

// The interface every kernel has:
//   kWidth: pixels per step;
//   splat(s, lx, depth, visible, valid, in_row): splat_pixel on pixels [0, valid) of the
//     arrays (valid <= kWidth); in_row says kWidth pixels may be read and written back, false
//     at the image's right edge;
//   row_nearer_than(z, d, c_lo, c_hi, w): every d[c_lo..c_hi] < z, for a row of width w.
struct ScalarLanes {
  static constexpr int kWidth = 1;
  static void splat(const RowSplat& s, const float* lx, float* depth, std::int32_t* visible,
                    int /*valid*/, bool /*in_row*/) {
    splat_pixel(s, lx[0], depth[0], visible[0]);
  }
  static bool row_nearer_than(float z, const float* d, int c_lo, int c_hi, int /*w*/) {
    for (int col = c_lo; col <= c_hi; ++col)
      if (!(d[col] < z)) return false;
    return true;
  }
};

#if defined(PARTGRASP_X86_LANES)

// Four pixels with SSE2, the x86-64 baseline. A hit lane takes the surfel's depth and index; the
// stores are blends, so there is no branch on the outcome. Lanes past `valid` are read and
// written back unchanged when they lie within the row; at the image's right edge the lanes are
// loaded and stored one by one.
struct Sse2Lanes {
  static constexpr int kWidth = 4;

  static void splat(const RowSplat& s, const float* lx_p, float* depth, std::int32_t* visible,
                    int valid, bool in_row) {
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
    alignas(16) float old_a[4] = {};
    alignas(16) std::int32_t vis_a[4] = {};
    __m128 old;
    __m128i vis;
    if (in_row) {
      old = _mm_loadu_ps(depth);
      vis = _mm_loadu_si128(reinterpret_cast<const __m128i*>(visible));
    } else {
      for (int k = 0; k < valid; ++k) old_a[k] = depth[k], vis_a[k] = visible[k];
      old = _mm_load_ps(old_a);
      vis = _mm_load_si128(reinterpret_cast<const __m128i*>(vis_a));
    }
    const __m128i id = _mm_set1_epi32(s.id);
    __m128 hit = _mm_cmpge_ps(_mm_mul_ps(ln, ln), graze_rhs);
    hit = _mm_and_ps(hit, _mm_cmpgt_ps(t, _mm_setzero_ps()));
    hit = _mm_and_ps(hit, _mm_cmple_ps(d2, _mm_set1_ps(s.r2)));
    const __m128 nearer = _mm_cmplt_ps(t, _mm_mul_ps(old, _mm_set1_ps(kDepthKeep)));
    const __m128 tie = _mm_and_ps(_mm_cmple_ps(t, _mm_mul_ps(old, _mm_set1_ps(kDepthNear))),
                                  _mm_castsi128_ps(_mm_cmplt_epi32(id, vis)));
    hit = _mm_and_ps(hit, _mm_or_ps(nearer, tie));
    const __m128i lane = _mm_set_epi32(3, 2, 1, 0);  // only the first `valid` lanes may change
    hit = _mm_and_ps(hit, _mm_castsi128_ps(_mm_cmplt_epi32(lane, _mm_set1_epi32(valid))));
    const __m128 new_depth = _mm_or_ps(_mm_and_ps(hit, t), _mm_andnot_ps(hit, old));
    const __m128i hit_i = _mm_castps_si128(hit);
    const __m128i new_vis = _mm_or_si128(_mm_and_si128(hit_i, id), _mm_andnot_si128(hit_i, vis));
    if (in_row) {
      _mm_storeu_ps(depth, new_depth);
      _mm_storeu_si128(reinterpret_cast<__m128i*>(visible), new_vis);
    } else {
      _mm_store_ps(old_a, new_depth);
      _mm_store_si128(reinterpret_cast<__m128i*>(vis_a), new_vis);
      for (int k = 0; k < valid; ++k) depth[k] = old_a[k], visible[k] = vis_a[k];
    }
  }

  static bool row_nearer_than(float z, const float* d, int c_lo, int c_hi, int w) {
    const __m128 zz = _mm_set1_ps(z);
    int col = c_lo;
    for (; col <= c_hi && col + 4 <= w; col += 4) {
      const int valid_bits = (1 << std::min(4, c_hi - col + 1)) - 1;
      if ((_mm_movemask_ps(_mm_cmplt_ps(_mm_loadu_ps(d + col), zz)) & valid_bits) != valid_bits)
        return false;
    }
    for (; col <= c_hi; ++col)
      if (!(d[col] < z)) return false;
    return true;
  }
};

// Eight pixels with AVX2: Sse2Lanes' operations on 256-bit registers.
struct Avx2Lanes {
  static constexpr int kWidth = 8;

  [[gnu::target("avx2")]] static void splat(const RowSplat& s, const float* lx_p, float* depth,
                                            std::int32_t* visible, int valid, bool in_row) {
    const __m256 lx = _mm256_loadu_ps(lx_p);
    const __m256 ln =
        _mm256_add_ps(_mm256_mul_ps(lx, _mm256_set1_ps(s.nx)), _mm256_set1_ps(s.ln_row));
    const __m256 t = _mm256_div_ps(_mm256_set1_ps(s.pn), ln);
    const __m256 dx = _mm256_sub_ps(_mm256_mul_ps(t, lx), _mm256_set1_ps(s.px));
    const __m256 dy = _mm256_sub_ps(_mm256_mul_ps(t, _mm256_set1_ps(s.ly)), _mm256_set1_ps(s.py));
    const __m256 dz = _mm256_sub_ps(t, _mm256_set1_ps(s.pz));
    const __m256 d2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)),
                                    _mm256_mul_ps(dz, dz));
    const __m256 graze_rhs =
        _mm256_mul_ps(_mm256_set1_ps(s.min_cos2),
                      _mm256_mul_ps(_mm256_add_ps(_mm256_mul_ps(lx, lx), _mm256_set1_ps(s.ly2_1)),
                                    _mm256_set1_ps(s.n2)));
    // Only the first `valid` lanes may change; past the row's end they are not even read.
    const __m256i lane = _mm256_set_epi32(7, 6, 5, 4, 3, 2, 1, 0);
    const __m256i in_span = _mm256_cmpgt_epi32(_mm256_set1_epi32(valid), lane);
    __m256 old;
    __m256i vis;
    if (in_row) {
      old = _mm256_loadu_ps(depth);
      vis = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(visible));
    } else {
      old = _mm256_maskload_ps(depth, in_span);
      vis = _mm256_maskload_epi32(visible, in_span);
    }
    const __m256i id = _mm256_set1_epi32(s.id);
    __m256 hit = _mm256_cmp_ps(_mm256_mul_ps(ln, ln), graze_rhs, _CMP_GE_OQ);
    hit = _mm256_and_ps(hit, _mm256_cmp_ps(t, _mm256_setzero_ps(), _CMP_GT_OQ));
    hit = _mm256_and_ps(hit, _mm256_cmp_ps(d2, _mm256_set1_ps(s.r2), _CMP_LE_OQ));
    const __m256 nearer =
        _mm256_cmp_ps(t, _mm256_mul_ps(old, _mm256_set1_ps(kDepthKeep)), _CMP_LT_OQ);
    const __m256 tie =
        _mm256_and_ps(_mm256_cmp_ps(t, _mm256_mul_ps(old, _mm256_set1_ps(kDepthNear)), _CMP_LE_OQ),
                      _mm256_castsi256_ps(_mm256_cmpgt_epi32(vis, id)));
    hit = _mm256_and_ps(hit, _mm256_or_ps(nearer, tie));
    hit = _mm256_and_ps(hit, _mm256_castsi256_ps(in_span));
    const __m256 new_depth = _mm256_blendv_ps(old, t, hit);
    const __m256i new_vis = _mm256_castps_si256(
        _mm256_blendv_ps(_mm256_castsi256_ps(vis), _mm256_castsi256_ps(id), hit));
    if (in_row) {
      _mm256_storeu_ps(depth, new_depth);
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(visible), new_vis);
    } else {
      _mm256_maskstore_ps(depth, in_span, new_depth);
      _mm256_maskstore_epi32(visible, in_span, new_vis);
    }
  }

  [[gnu::target("avx2")]] static bool row_nearer_than(float z, const float* d, int c_lo, int c_hi,
                                                      int w) {
    const __m256 zz = _mm256_set1_ps(z);
    int col = c_lo;
    for (; col <= c_hi && col + 8 <= w; col += 8) {
      const int valid_bits = (1 << std::min(8, c_hi - col + 1)) - 1;
      const __m256 lt = _mm256_cmp_ps(_mm256_loadu_ps(d + col), zz, _CMP_LT_OQ);
      if ((_mm256_movemask_ps(lt) & valid_bits) != valid_bits) return false;
    }
    for (; col <= c_hi; ++col)
      if (!(d[col] < z)) return false;
    return true;
  }
};

// Whether this CPU runs Avx2Lanes.
inline bool cpu_has_avx2() {
  return __builtin_cpu_supports("avx2");
}

#endif  // PARTGRASP_X86_LANES

}  // namespace partgrasp::detail
