// The pixel map M(r, c) and label transfer from a matched dataset image to a test image
// (spec §3), and the per-pixel vote weights of spec §5.
#pragma once

#include <cstdint>
#include <span>
#include <type_traits>
#include <vector>

#include "partgrasp/kernels/bish.hpp"
#include "partgrasp/kernels/shared_array.hpp"

namespace partgrasp {

// One labelled interval of a row: columns [first, last] all carry `label` (>= 0).
struct LabelRun {
  std::int16_t first = 0, last = 0;
  std::int16_t label = 0;
  friend bool operator==(const LabelRun&, const LabelRun&) = default;
};
static_assert(sizeof(LabelRun) == 6 && std::has_unique_object_representations_v<LabelRun>);

// A label image (a dataset view's L plane) stored as label runs per row: a few kB per view
// instead of W·H·2 bytes, so a dataset keeps thousands of them in memory. The arrays are shared
// and immutable (shared_array.hpp): a dataset's point into its mapped file.
struct LabelRunImage {
  int width = 0, height = 0;
  SharedArray<LabelRun> runs;
  SharedArray<std::uint32_t> offsets;  // height + 1 entries

  std::span<const LabelRun> row(int r) const {
    return {runs.data() + offsets[r], runs.data() + offsets[r + 1]};
  }
  // The label at (r, c), -1 outside every run or outside the image.
  int at(int r, int c) const;
};

// From a W·H row-major plane; values < 0 mean "no label".
LabelRunImage make_label_run_image(std::span<const std::int16_t> labels, int width, int height);
// Back to a W·H plane (-1 where unlabelled).
void expand_label_run_image(const LabelRunImage& image, std::span<std::int16_t> out);

struct TransferOptions {
  // compat (Q13): float stretch floor((t − s)/(h^T/h^S)), spiral fill in rings of 1° steps with
  // the reference's 512 bound. clean: integer stretch, exactly nearest labelled pixel (Euclidean,
  // ties to the smallest (row, col)).
  bool compat = true;
};

// The line map of one direction (spec §3): out[t] = the dataset line that test line t maps to,
// or -1 when t lies outside every matched block. out has test.lines entries.
void slab_line_map(const SlabSet& test, const SlabSet& data, const SlabPairing& pairing,
                   const TransferOptions& options, std::span<std::int16_t> out);

// The pixel map M(r, c) = (ρ(r), γ(c)) of spec §3 as its two line maps: out[0..H) = ρ, the
// dataset row of each test row, out[H..H + W) = γ, the dataset column of each test column; -1
// outside every matched block. An empty pairing (m = n = 0) is the identity, clipped to the
// dataset image (data_width × data_height). Throws std::invalid_argument on a pairing that does
// not belong to the slab sets or a map past the dataset image.
void pixel_map(const SlabImage& test, const SlabImage& data, const BishMatch& match, int data_width,
               int data_height, const TransferOptions& options, std::span<std::int16_t> out);

// L_T (spec §3): for each test object pixel (G_T = 1) inside a mapped rectangle, the label of
// the dataset pixel M(r, c), or of the nearest labelled pixel when M lands on background; -1
// elsewhere. `out` is the caller's W·H buffer. `scratch` holds test.rows.lines +
// test.cols.lines entries.
void transfer_labels(MaskView test_mask, const SlabImage& test, const SlabImage& data,
                     const BishMatch& match, const LabelRunImage& data_labels,
                     const TransferOptions& options, std::span<std::int16_t> scratch,
                     std::span<std::int16_t> out);

enum class WeightMode : std::uint8_t {
  uniform,    // w = 1
  ref,        // the reference's map, quirk Q14 included (offset by one, column term unmapped)
  ref_clean,  // the same formula at the right pixel and in the right frame (clean default)
};

// The per-pixel vote weight w(r, c) = exp(−P(r, c)² / σ²) of spec §5 for one matched pair
// (σ = 150 in the reference). `out` is the caller's W·H buffer.
void vote_weights(MaskView test_mask, const SlabImage& test, const SlabImage& data,
                  const BishMatch& match, WeightMode mode, float sigma, std::span<float> out);

}  // namespace partgrasp
