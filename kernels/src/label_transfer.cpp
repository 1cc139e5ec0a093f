// The pixel map M(r, c), label transfer and vote weights (bish-pa-algorithm.md §3, §5, Q13, Q14).
#include "partgrasp/kernels/label_transfer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "label_fill.hpp"
#include "partgrasp/kernels/row_distance.hpp"

namespace partgrasp {

namespace {

[[noreturn]] void fail(const std::string& what) {
  throw std::invalid_argument(what);
}

// ---------------------------------------------------------------------------------------------
// Label runs

// A LabelRunImage as the per-pixel code (label_fill.hpp) reads it.
label_fill::LabelRows rows_of(const LabelRunImage& image) {
  return {image.runs.data(), image.offsets.data(), image.width, image.height,
          label_fill::spiral_last_ring(image.width, image.height)};
}

// ---------------------------------------------------------------------------------------------
// Pairings

// Checks that `pairing` belongs to the two slab sets and is a monotone assignment (spec §2.5):
// sizes agree, every entry is in range and never decreases. The compat DP may produce an
// assignment that does not start at 0 or end at the last slab (Q9); that is accepted.
void check_pairing(const SlabSet& test, const SlabSet& data, const SlabPairing& pairing,
                   const char* who) {
  // An empty pairing (m = n = 0) means "this direction was not matched" (dirs=rows).
  if (pairing.m == 0 && pairing.n == 0) return;
  if (pairing.m != test.count() || pairing.n != data.count())
    fail(std::string(who) + ": pairing is " + std::to_string(pairing.m) + "x" +
         std::to_string(pairing.n) + " slabs, the slab sets have " + std::to_string(test.count()) +
         " and " + std::to_string(data.count()));
  if (pairing.m > kMaxSlabs || pairing.n > kMaxSlabs)
    fail(std::string(who) + ": more than kMaxSlabs slabs");
  auto check_slabs = [who](const SlabSet& set, const char* side) {
    int previous_end = -1;
    for (const Slab& s : set.slabs) {
      if (s.start < 0 || s.end < s.start || s.end >= set.lines || s.start <= previous_end)
        fail(std::string(who) + ": " + side + " slab [" + std::to_string(s.start) + ", " +
             std::to_string(s.end) + "] out of order or outside " + std::to_string(set.lines) +
             " lines");
      previous_end = s.end;
    }
  };
  check_slabs(test, "test");
  check_slabs(data, "dataset");
  if (pairing.m == 0 || pairing.n == 0) return;
  const int count = pairing.swapped ? pairing.n : pairing.m;
  const int range = pairing.swapped ? pairing.m : pairing.n;
  int previous = 0;
  for (int k = 0; k < count; ++k) {
    const int a = pairing.assignment[k];
    if (a < 0 || a >= range || a < previous)
      fail(std::string(who) + ": assignment[" + std::to_string(k) + "] = " + std::to_string(a) +
           " is not a monotone map into " + std::to_string(range) + " slabs");
    previous = a;
  }
}

// spec §3: the test lines [t_first, t_last] map linearly onto the dataset lines
// [s_first, s_last]. compat (Q13) computes the stretch h^T/h^S in float and divides by it, as the
// reference does, which can fall one line short at exact multiples; clean is the integer formula.
void map_block(int t_first, int t_last, int s_first, int s_last, bool compat,
               std::span<std::int16_t> out) {
  const int h_test = t_last - t_first + 1;
  const int h_data = s_last - s_first + 1;
  if (compat) {
    const float stretch = float(h_test) / float(h_data);
    for (int t = t_first; t <= t_last; ++t) {
      const int offset = int(std::floor(float(t - t_first) / stretch));
      out[t] = std::int16_t(std::min(s_first + offset, s_last));
    }
  } else {
    for (int t = t_first; t <= t_last; ++t)
      out[t] = std::int16_t(s_first + (t - t_first) * h_data / h_test);
  }
}

// The map of one direction for transfer_labels: the slab map, or the identity when the pairing is
// empty on both sides (m = n = 0: dirs=rows leaves the column pairing empty, and the reference's
// rows-only transferLabels keeps the column, c ↦ c). Lines past the dataset image map to -1.
void direction_map(const SlabSet& test, const SlabSet& data, const SlabPairing& pairing,
                   const TransferOptions& options, int data_lines, std::span<std::int16_t> out) {
  if (pairing.m == 0 && pairing.n == 0) {
    for (int t = 0; t < test.lines; ++t) out[t] = std::int16_t(t < data_lines ? t : -1);
    return;
  }
  slab_line_map(test, data, pairing, options, out);
  for (int t = 0; t < test.lines; ++t)
    if (out[t] >= data_lines)
      fail("transfer_labels: the pixel map reaches dataset line " + std::to_string(out[t]) +
           " of a label image with " + std::to_string(data_lines));
}

// ---------------------------------------------------------------------------------------------
// Weights (spec §5)

void check_weight_inputs(MaskView test_mask, const SlabImage& test, const SlabImage& data,
                         const BishMatch& match, std::span<float> out) {
  if (test_mask.width < 0 || test_mask.height < 0) fail("vote_weights: negative image size");
  if (out.size() < std::size_t(test_mask.width) * test_mask.height)
    fail("vote_weights: out has " + std::to_string(out.size()) + " entries, expected W*H = " +
         std::to_string(std::size_t(test_mask.width) * test_mask.height));
  if (test_mask.width * test_mask.height > 0 &&
      (test_mask.data == nullptr || test_mask.stride < test_mask.width))
    fail("vote_weights: mask has no data or a stride below its width");
  check_pairing(test.rows, data.rows, match.rows, "vote_weights (rows)");
  check_pairing(test.cols, data.cols, match.cols, "vote_weights (cols)");
  auto check_pixels = [](const SlabSet& set) {
    for (const Slab& s : set.slabs)
      if (s.pixels <= 0) fail("vote_weights: a slab's representative line has no pixels");
  };
  check_pixels(test.rows);
  check_pixels(test.cols);
  check_pixels(data.rows);
  check_pixels(data.cols);
}

// C̄ of spec §5 (ref-clean): the direction's BiSH over the summed heights of the test slabs.
double clean_mean_cost(const SlabSet& test, const SlabPairing& pairing) {
  double heights = 0;
  for (const Slab& s : test.slabs) heights += s.height();
  return double(pairing.cost) / heights;
}

// weights=ref: one direction of the reference's getPointProbability, added into `p` (W·H, row
// major). Positions along the line are the reference's: for rows the column, for the columns
// the mirrored-transposed frame, where image row y sits at H−1−y (spec §2.6), so x_0 and y_0 are
// H−1 minus the last pixel of the line. For each pair (i, j) the rows start_i−1 .. end_i−1 and the
// columns x−1 of the pixels x of X_i are written (Q14: one row up, one column left), with
//   P = C̄ + C(i, j) + |x − round(y_0 + κ (x − x_0))|,  κ = |Y_j| / |X_i|,
// in the reference's float arithmetic. The column term lands at (t, x−1) of the rotated frame and
// is added there without being mapped back (Q14). The reference overwrites within a direction;
// writes of distinct test slabs never meet. Two pairs that share a test slab write the same
// pixels, and the last one wins: the reference's extra pair (0, 0) when the compat DP leaves
// σ(0) ≠ 0 (Q9), and in a swapped pairing (not a reference case) the last dataset slab of a test
// slab. Writes outside the image (row −1 when a slab starts at 0, column −1 for a pixel at
// position 0) are skipped; the reference writes out of bounds there.
void add_ref_direction(const SlabSet& test, const SlabSet& data, const SlabPairing& pairing,
                       bool mirrored, int width, int height, std::span<float> p) {
  if (pairing.m == 0 || pairing.n == 0) return;
  // The reference adds each test height once per dataset slab (its 1/n factor), in float.
  float heights = 0;
  for (const Slab& s : test.slabs)
    for (int k = 0; k < pairing.n; ++k) heights += float(s.height());
  const float mean_cost = float(pairing.cost) / heights;
  const int test_length = test.length, data_length = data.length;
  if (mirrored && (test_length != height || data_length <= 0))
    fail("vote_weights: column slabs of length " + std::to_string(test_length) +
         " for an image of height " + std::to_string(height));

  auto write_pair = [&](int i, int j, int cost_ij) {
    const Slab& x_slab = test.slabs[i];
    const Slab& y_slab = data.slabs[j];
    const int x0 = mirrored ? test_length - 1 - x_slab.last : x_slab.first;
    const int y0 = mirrored ? data_length - 1 - y_slab.last : y_slab.first;
    const float kappa = float(y_slab.pixels) / float(x_slab.pixels);
    const float base = mean_cost + float(cost_ij);
    auto value = [&](int x) {
      // κ·(x − x_0) is exact in double; the cast rounds it as a float multiply would, and keeps
      // the compiler from fusing it with the addition.
      const float scaled = float(double(kappa) * double(x - x0));
      return base + std::abs(float(x) - std::round(float(y0) + scaled));
    };
    const std::span<const Run> runs = test.line(i);
    for (int t = x_slab.start - 1; t <= x_slab.end - 1; ++t) {
      if (t < 0 || t >= height) continue;
      float* row = p.data() + std::size_t(t) * width;
      for (const Run& run : runs) {
        for (int pos = run.first; pos <= run.last; ++pos) {
          const int x = mirrored ? test_length - 1 - pos : pos;
          const int col = x - 1;
          if (col < 0 || col >= width) continue;
          if (mirrored)
            row[col] += value(x);  // P_cols is added to P_rows element-wise
          else
            row[col] = value(x);
        }
      }
    }
  };

  if (pairing.swapped) {
    for (int j = 0; j < pairing.n; ++j) {
      const int i = pairing.assignment[j];
      if (j + 1 < pairing.n && pairing.assignment[j + 1] == i) continue;  // a later j wins
      write_pair(i, j, pairing.pair_cost[j]);
    }
    return;
  }
  for (int i = 0; i < pairing.m; ++i) {
    if (i == 0 && pairing.assignment[0] != 0) {
      const int c00 =
          bish_row_distance(test.line(0), test.holes(0), data.line(0), data.holes(0), test.length);
      write_pair(0, 0, c00);
    } else {
      write_pair(i, pairing.assignment[i], pairing.pair_cost[i]);
    }
  }
}

// weights=ref-clean: a piece of test lines [first, last] that maps into one dataset slab, with
// the constants of its term C̄ + C(i, j) + |x − round(y_0 + κ (x − x_0))|.
struct WeightSegment {
  int first = 0, last = 0;
  int x0 = 0, y0 = 0;                     // first pixels of X_i and Y_j along the line
  std::int64_t x_count = 1, y_count = 1;  // |X_i|, |Y_j|: κ = y_count / x_count
  double base = 0;                        // C̄ + C(i, j)
};

// round(y_0 + κ (x − x_0)) for the rational κ = |Y|/|X|, halves away from zero like std::round:
// floor((2·num + den) / (2·den)) mirrored for negative num. The operands are integers below 2^40,
// exact in double, and a quotient that is not an integer lies at least 1/(2·den) from one, far
// more than the division's rounding error, so the floor is exact (and cheaper than an integer
// division).
std::int64_t rounded_target(const WeightSegment& s, int x) {
  const std::int64_t num = std::int64_t(s.y0) * s.x_count + s.y_count * (x - s.x0);
  const double den2 = 2.0 * double(s.x_count);
  const double half = double(s.x_count);
  return num >= 0 ? std::int64_t(std::floor((2.0 * double(num) + half) / den2))
                  : -std::int64_t(std::floor((-2.0 * double(num) + half) / den2));
}

double segment_term(const WeightSegment& s, int x) {
  return s.base + double(std::abs(std::int64_t(x) - rounded_target(s, x)));
}

// The segments of one direction in line order, at most kMaxSlabs of them: one per test slab,
// or, in a swapped pairing, one per dataset slab of each test slab (the part of the test slab
// whose clean line map lands at or after that dataset slab's start).
int make_segments(const SlabSet& test, const SlabSet& data, const SlabPairing& pairing,
                  std::span<WeightSegment> out) {
  if (pairing.m == 0 || pairing.n == 0) return 0;
  const double mean_cost = clean_mean_cost(test, pairing);
  int count = 0;
  auto segment = [&](int i, int j, int k, int first, int last) {
    const Slab& x_slab = test.slabs[i];
    const Slab& y_slab = data.slabs[j];
    WeightSegment& s = out[count++];
    s.first = first;
    s.last = last;
    s.x0 = x_slab.first;
    s.y0 = y_slab.first;
    s.x_count = x_slab.pixels;
    s.y_count = y_slab.pixels;
    s.base = mean_cost + double(pairing.pair_cost[k]);
  };
  if (!pairing.swapped) {
    for (int i = 0; i < pairing.m; ++i)
      segment(i, pairing.assignment[i], i, test.slabs[i].start, test.slabs[i].end);
    return count;
  }
  int j = 0;
  while (j < pairing.n) {
    const int i = pairing.assignment[j];
    int j_last = j;
    while (j_last + 1 < pairing.n && pairing.assignment[j_last + 1] == i) ++j_last;
    const Slab& x_slab = test.slabs[i];
    const int s_first = data.slabs[j].start;
    const int h_test = x_slab.height();
    const int h_data = data.slabs[j_last].end - s_first + 1;
    // Line t of the test slab maps to ρ(t) = s_first + (t − start)·h^S/h^T (clean, spec §3);
    // it belongs to the last dataset slab of the group that starts at or before ρ(t).
    int t = x_slab.start;
    for (int jj = j; jj <= j_last; ++jj) {
      const int first = t;
      const int next_start =
          jj < j_last ? data.slabs[jj + 1].start : std::numeric_limits<int>::max();
      while (t <= x_slab.end && s_first + (t - x_slab.start) * h_data / h_test < next_start) ++t;
      if (t > first) segment(i, jj, jj, first, t - 1);
    }
    j = j_last + 1;
  }
  return count;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The compat spiral's table (label_fill.hpp). An offset that was already sampled gives the same
// answer again (unlabelled, or skipped), so the offsets are kept once each, in the order they
// first occur: the result is the same as the reference's full sampling, at a fraction of the
// cost.

namespace label_fill {

namespace {

SpiralOffsets make_spiral_offsets() {
  SpiralOffsets s;
  for (int a = 0; a < 360; ++a) {
    // The reference's precision: θ is a float, θ/180 a float division, × M_PI in double.
    const double angle = double(float(a) / 180.0f) * std::numbers::pi;
    s.cos_theta[a] = std::cos(angle);
    s.sin_theta[a] = std::sin(angle);
  }
  const int reach = kSpiralRings + 2;  // |floor(ρ cos θ)| <= ρ + 1
  const int side = 2 * reach + 1;
  std::vector<char> seen(std::size_t(side) * side, 0);
  seen[std::size_t(reach) * side + reach] = 1;  // (0, 0) is the unlabelled pixel itself
  s.ring_end.assign(kSpiralRings + 1, 0);
  for (int ring = 1; ring <= kSpiralRings; ++ring) {
    for (int a = 0; a < 360; ++a) {
      const int dr = int(std::floor(double(ring) * s.cos_theta[a]));
      const int dc = int(std::floor(double(ring) * s.sin_theta[a]));
      char& mark = seen[std::size_t(dr + reach) * side + (dc + reach)];
      if (mark) continue;
      mark = 1;
      s.d_row.push_back(std::int16_t(dr));
      s.d_col.push_back(std::int16_t(dc));
      s.norm2.push_back(dr * dr + dc * dc);
    }
    s.ring_end[ring] = std::uint32_t(s.d_row.size());
  }
  return s;
}

}  // namespace

const SpiralOffsets& spiral_offsets() {
  static const SpiralOffsets table = make_spiral_offsets();
  return table;
}

int spiral_last_ring(int width, int height) {
  return int(std::ceil(std::hypot(double(height), double(width)))) + 2;
}

}  // namespace label_fill

// ---------------------------------------------------------------------------------------------

int LabelRunImage::at(int r, int c) const {
  if (r < 0 || r >= height || c < 0 || c >= width) return -1;
  return label_fill::label_at({runs.data(), offsets.data(), width, height}, r, c);
}

LabelRunImage make_label_run_image(std::span<const std::int16_t> labels, int width, int height) {
  if (width < 0 || height < 0 || width > 32000 || height > 32000)
    fail("make_label_run_image: image size " + std::to_string(width) + "x" +
         std::to_string(height) + " out of range");
  if (labels.size() != std::size_t(width) * height)
    fail("make_label_run_image: " + std::to_string(labels.size()) + " labels for a " +
         std::to_string(width) + "x" + std::to_string(height) + " image");
  LabelRunImage image;
  image.width = width;
  image.height = height;
  std::vector<LabelRun> runs;
  std::vector<std::uint32_t> offsets(std::size_t(height) + 1, 0);
  for (int r = 0; r < height; ++r) {
    const std::int16_t* row = labels.data() + std::size_t(r) * width;
    int c = 0;
    while (c < width) {
      if (row[c] < 0) {
        ++c;
        continue;
      }
      const int first = c;
      const std::int16_t label = row[c];
      while (c < width && row[c] == label) ++c;
      runs.push_back({std::int16_t(first), std::int16_t(c - 1), label});
    }
    offsets[r + 1] = std::uint32_t(runs.size());
  }
  image.runs = std::move(runs);
  image.offsets = std::move(offsets);
  return image;
}

void expand_label_run_image(const LabelRunImage& image, std::span<std::int16_t> out) {
  const std::size_t size = std::size_t(image.width) * image.height;
  if (out.size() < size)
    fail("expand_label_run_image: out has " + std::to_string(out.size()) + " entries, expected " +
         std::to_string(size));
  std::fill(out.begin(), out.begin() + std::ptrdiff_t(size), std::int16_t(-1));
  for (int r = 0; r < image.height; ++r) {
    std::int16_t* row = out.data() + std::size_t(r) * image.width;
    for (const LabelRun& run : image.row(r))
      std::fill(row + run.first, row + run.last + 1, run.label);
  }
}

void slab_line_map(const SlabSet& test, const SlabSet& data, const SlabPairing& pairing,
                   const TransferOptions& options, std::span<std::int16_t> out) {
  if (out.size() < std::size_t(std::max(test.lines, 0)))
    fail("slab_line_map: out has " + std::to_string(out.size()) + " entries for " +
         std::to_string(test.lines) + " test lines");
  check_pairing(test, data, pairing, "slab_line_map");
  std::fill(out.begin(), out.begin() + test.lines, std::int16_t(-1));
  if (pairing.m == 0 || pairing.n == 0) return;
  // spec §3: each group of slabs assigned together forms one block that maps linearly. Not
  // swapped: the test slabs with σ(i) = j span [min start, max end] and map onto dataset slab j.
  // Swapped (clean, m < n, spec §2.5): test slab i maps onto the union of the dataset slabs
  // with τ(j) = i.
  const int count = pairing.swapped ? pairing.n : pairing.m;
  const SlabSet& grouped = pairing.swapped ? data : test;  // the side indexed by `assignment`
  const SlabSet& target = pairing.swapped ? test : data;
  int k = 0;
  while (k < count) {
    const int partner = pairing.assignment[k];
    int k_last = k;
    while (k_last + 1 < count && pairing.assignment[k_last + 1] == partner) ++k_last;
    const int group_first = grouped.slabs[k].start, group_last = grouped.slabs[k_last].end;
    const int partner_first = target.slabs[partner].start, partner_last = target.slabs[partner].end;
    if (pairing.swapped)
      map_block(partner_first, partner_last, group_first, group_last, options.compat, out);
    else
      map_block(group_first, group_last, partner_first, partner_last, options.compat, out);
    k = k_last + 1;
  }
  // Q9: the reference's backtrack always ends by appending the pair (0, 0). When the compat DP
  // (m < n) leaves σ(0) ≠ 0, that extra pair maps test slab 0 onto dataset slab 0, and its block
  // is written last.
  if (!pairing.swapped && pairing.assignment[0] != 0)
    map_block(test.slabs[0].start, test.slabs[0].end, data.slabs[0].start, data.slabs[0].end,
              options.compat, out);
}

void pixel_map(const SlabImage& test, const SlabImage& data, const BishMatch& match, int data_width,
               int data_height, const TransferOptions& options, std::span<std::int16_t> out) {
  const int height = test.rows.lines, width = test.cols.lines;
  if (height < 0 || width < 0) fail("pixel_map: negative test image size");
  if (out.size() < std::size_t(height) + std::size_t(width))
    fail("pixel_map: out has " + std::to_string(out.size()) +
         " entries, expected H + W = " + std::to_string(std::size_t(height) + std::size_t(width)));
  direction_map(test.rows, data.rows, match.rows, options, data_height,
                out.subspan(0, std::size_t(height)));
  direction_map(test.cols, data.cols, match.cols, options, data_width,
                out.subspan(std::size_t(height), std::size_t(width)));
}

void transfer_labels(MaskView test_mask, const SlabImage& test, const SlabImage& data,
                     const BishMatch& match, const LabelRunImage& data_labels,
                     const TransferOptions& options, std::span<std::int16_t> scratch,
                     std::span<std::int16_t> out) {
  const int width = test_mask.width, height = test_mask.height;
  if (width < 0 || height < 0) fail("transfer_labels: negative image size");
  if (test.rows.lines != height || test.cols.lines != width)
    fail("transfer_labels: the test slabs have " + std::to_string(test.rows.lines) + " rows and " +
         std::to_string(test.cols.lines) + " columns, the mask is " + std::to_string(width) + "x" +
         std::to_string(height));
  const std::size_t pixels = std::size_t(width) * height;
  if (out.size() < pixels)
    fail("transfer_labels: out has " + std::to_string(out.size()) + " entries, expected " +
         std::to_string(pixels));
  if (scratch.size() < std::size_t(height) + width)
    fail("transfer_labels: scratch has " + std::to_string(scratch.size()) +
         " entries, expected H + W = " + std::to_string(height + width));
  if (pixels > 0 && (test_mask.data == nullptr || test_mask.stride < width))
    fail("transfer_labels: mask has no data or a stride below its width");

  pixel_map(test, data, match, data_labels.width, data_labels.height, options, scratch);
  const std::span<const std::int16_t> rho = scratch.subspan(0, std::size_t(height));
  const std::span<const std::int16_t> gamma =
      scratch.subspan(std::size_t(height), std::size_t(width));

  std::fill(out.begin(), out.begin() + std::ptrdiff_t(pixels), std::int16_t(-1));
  const label_fill::LabelRows rows = rows_of(data_labels);
  const bool any_label = !rows.empty();
  // Neighbouring test pixels often map to one dataset pixel (h^S < h^T); the fill is then the
  // same.
  int cached_row = -1, cached_col = -1, cached_label = -1;
  const label_fill::SpiralTable spiral = label_fill::spiral_offsets().table();
  const label_fill::SpiralTable* fill_spiral = options.compat ? &spiral : nullptr;
  for (int r = 0; r < height; ++r) {
    const int ii = rho[r];
    if (ii < 0) continue;
    const std::uint8_t* mask_row = test_mask.data + std::size_t(r) * test_mask.stride;
    const std::span<const LabelRun> runs = data_labels.row(ii);
    std::int16_t* out_row = out.data() + std::size_t(r) * width;
    std::size_t k = 0;  // γ never decreases along a row, so the run cursor only moves forward
    int previous_jj = -1;
    for (int c = 0; c < width; ++c) {
      const int jj = gamma[c];
      if (!mask_row[c] || jj < 0) continue;
      if (jj < previous_jj) k = 0;
      previous_jj = jj;
      while (k < runs.size() && runs[k].last < jj) ++k;
      int label = k < runs.size() && runs[k].first <= jj ? runs[k].label : -1;
      if (label < 0 && any_label) {
        if (ii != cached_row || jj != cached_col) {
          cached_row = ii;
          cached_col = jj;
          cached_label = label_fill::fill_label(rows, fill_spiral, ii, jj);
        }
        label = cached_label;
      }
      out_row[c] = std::int16_t(label);
    }
  }
}

void vote_weights(MaskView test_mask, const SlabImage& test, const SlabImage& data,
                  const BishMatch& match, WeightMode mode, float sigma, std::span<float> out) {
  check_weight_inputs(test_mask, test, data, match, out);
  const int width = test_mask.width, height = test_mask.height;
  const std::size_t pixels = std::size_t(width) * height;
  if (mode == WeightMode::uniform) {
    for (int r = 0; r < height; ++r)
      for (int c = 0; c < width; ++c)
        out[std::size_t(r) * width + c] = test_mask.at(r, c) ? 1.0f : 0.0f;
    return;
  }
  if (!(sigma > 0)) fail("vote_weights: sigma " + std::to_string(sigma) + ", expected > 0");

  if (mode == WeightMode::ref) {
    // P starts at 0: pixels no pair writes keep w = 1, the largest weight (Q14). Every pixel is
    // written, as the reference's map covers the whole image.
    std::fill(out.begin(), out.begin() + std::ptrdiff_t(pixels), 0.0f);
    if (test.rows.lines != height || test.cols.lines != width)
      fail("vote_weights: the test slabs do not match the mask size");
    add_ref_direction(test.rows, data.rows, match.rows, false, width, height, out);
    add_ref_direction(test.cols, data.cols, match.cols, true, width, height, out);
    const float sigma2 = sigma * sigma;
    // Most pixels keep P = 0, where exp(−0) = 1 exactly: skip the call there.
    for (std::size_t p = 0; p < pixels; ++p)
      if (out[p] != 0.0f)
        out[p] = std::exp(-(out[p] * out[p]) / sigma2);
      else
        out[p] = 1.0f;
    return;
  }

  // weights=ref-clean (spec §5): for an object pixel (r, c) in test row slab i (matched to j)
  // and test column slab i' (matched to j'),
  //   P = [C̄_rows + C(i, j) + |c − round(y_0 + κ (c − x_0))|]
  //     + [C̄_cols + C(i', j') + |r − round(y_0' + κ' (r − x_0'))|]
  // in the image frame (columns read top-down), with C̄ = BiSH_dir / Σ_i h_i. A direction with an
  // empty pairing (dirs=rows) adds nothing. Pixels outside the mask, and object pixels whose row
  // or column lies in no test slab, get w = 0 (Decision). Most of those get no label from
  // transfer_labels anyway; the exception is a non-empty line in a gap between two test slabs
  // that share a dataset slab, which the block maps but which has no slab term, and casts no
  // vote here.
  if (test.rows.lines != height || test.cols.lines != width)
    fail("vote_weights: the test slabs do not match the mask size");
  std::array<WeightSegment, kMaxSlabs> row_segments, col_segments;
  const int row_count = make_segments(test.rows, data.rows, match.rows, row_segments);
  const int col_count = make_segments(test.cols, data.cols, match.cols, col_segments);
  const bool rows_identity = match.rows.m == 0 && match.rows.n == 0;
  const bool cols_identity = match.cols.m == 0 && match.cols.n == 0;
  const float sigma2 = sigma * sigma;
  int rs = 0;
  for (int r = 0; r < height; ++r) {
    float* out_row = out.data() + std::size_t(r) * width;
    while (rs < row_count && row_segments[rs].last < r) ++rs;
    const WeightSegment* row_segment =
        rs < row_count && row_segments[rs].first <= r ? &row_segments[rs] : nullptr;
    if (!row_segment && !rows_identity) {
      std::fill(out_row, out_row + width, 0.0f);
      continue;
    }
    const std::uint8_t* mask_row = test_mask.data + std::size_t(r) * test_mask.stride;
    int cs = 0, term_cs = -1;  // the column term depends on the segment alone within a row
    double col_term = 0;
    for (int c = 0; c < width; ++c) {
      while (cs < col_count && col_segments[cs].last < c) ++cs;
      const WeightSegment* col_segment =
          cs < col_count && col_segments[cs].first <= c ? &col_segments[cs] : nullptr;
      if (!mask_row[c] || (!col_segment && !cols_identity)) {
        out_row[c] = 0.0f;
        continue;
      }
      double p = 0;
      if (row_segment) p += segment_term(*row_segment, c);
      if (col_segment) {
        if (cs != term_cs) {
          col_term = segment_term(*col_segment, r);
          term_cs = cs;
        }
        p += col_term;
      }
      const float pf = float(p);
      out_row[c] = std::exp(-(pf * pf) / sigma2);
    }
  }
}

}  // namespace partgrasp
