#include "partgrasp/kernels/runs.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace partgrasp {

namespace {

// Word-at-a-time scans of a row of bytes (nonzero = object): most of a mask is long stretches of
// background or of object, so 8 positions are skipped per step.
constexpr std::uint64_t kOnes = 0x0101010101010101ull;
constexpr std::uint64_t kHighs = 0x8080808080808080ull;

std::uint64_t load8(const std::uint8_t* p) {
  std::uint64_t w;
  std::memcpy(&w, p, sizeof w);
  return w;
}
bool has_zero_byte(std::uint64_t w) {
  return ((w - kOnes) & ~w & kHighs) != 0;
}

// The first position in [p, hi) that is object, or hi.
int skip_background(const std::uint8_t* row, int p, int hi) {
  while (p + 8 <= hi && load8(row + p) == 0) p += 8;
  while (p < hi && row[p] == 0) ++p;
  return p;
}
// The first position in [p, hi) that is background, or hi.
int skip_object(const std::uint8_t* row, int p, int hi) {
  while (p + 8 <= hi && !has_zero_byte(load8(row + p))) p += 8;
  while (p < hi && row[p] != 0) ++p;
  return p;
}

// Appends the maximal object runs of row[lo, hi).
void append_row_runs(const std::uint8_t* row, int lo, int hi, std::vector<Run>& runs) {
  int p = lo;
  while (p < hi) {
    p = skip_background(row, p, hi);
    if (p == hi) break;
    const int first = p;
    p = skip_object(row, p, hi);
    runs.push_back({std::int16_t(first), std::int16_t(p - 1)});
  }
}

// Calls f(first, last) for each maximal interval of a \ b (sorted disjoint run lists).
template <typename F>
void for_each_difference(std::span<const Run> a, std::span<const Run> b, F f) {
  std::size_t j = 0;
  for (const Run& run : a) {
    int s = run.first;
    while (j < b.size() && b[j].last < s) ++j;
    for (std::size_t k = j; s <= run.last; ++k) {
      if (k == b.size() || b[k].first > run.last) {
        f(s, int(run.last));
        break;
      }
      if (b[k].first > s) f(s, b[k].first - 1);
      s = std::max(s, b[k].last + 1);
    }
  }
}

// Columns read top-down, built from the row runs so that the mask is read row by row: a column
// run starts at row r in column c iff c is in R_r \ R_(r-1), and ends there iff c is in
// R_r \ R_(r+1). Rows outside [lo, hi) count as empty. Costs O(row runs + column runs) after the
// row scan, instead of a strided pass over every pixel.
void make_column_runs(MaskView mask, int lo, int hi, RunImage& out) {
  const int width = mask.width;
  std::vector<Run> row_runs;
  std::vector<std::uint32_t> row_offsets(std::size_t(std::max(hi - lo, 0)) + 1, 0);
  for (int r = lo; r < hi; ++r) {
    append_row_runs(mask.data + std::size_t(r) * std::size_t(mask.stride), 0, width, row_runs);
    row_offsets[std::size_t(r - lo) + 1] = std::uint32_t(row_runs.size());
  }
  auto row = [&](int r) -> std::span<const Run> {
    if (r < lo || r >= hi) return {};
    return {row_runs.data() + row_offsets[std::size_t(r - lo)],
            row_runs.data() + row_offsets[std::size_t(r - lo) + 1]};
  };
  // Pass 1: runs per column, from their starts.
  for (int r = lo; r < hi; ++r)
    for_each_difference(row(r), row(r - 1), [&](int first, int last) {
      for (int c = first; c <= last; ++c) ++out.offsets[std::size_t(c) + 1];
    });
  for (int c = 0; c < width; ++c) out.offsets[std::size_t(c) + 1] += out.offsets[std::size_t(c)];
  out.runs.resize(out.offsets.back());
  // Pass 2: each column's runs in row order; in one row a start is written before an end.
  std::vector<std::uint32_t> cursor(out.offsets.begin(), out.offsets.end() - 1);
  for (int r = lo; r < hi; ++r) {
    for_each_difference(row(r), row(r - 1), [&](int first, int last) {
      for (int c = first; c <= last; ++c) out.runs[cursor[std::size_t(c)]].first = std::int16_t(r);
    });
    for_each_difference(row(r), row(r + 1), [&](int first, int last) {
      for (int c = first; c <= last; ++c) out.runs[cursor[std::size_t(c)]++].last = std::int16_t(r);
    });
  }
}

}  // namespace

void make_run_image(MaskView mask, Direction direction, bool drop_border, RunImage& out) {
  if (mask.width < 0 || mask.height < 0 || mask.width > 32000 || mask.height > 32000)
    throw std::invalid_argument("make_run_image: image size out of range");
  out.direction = direction;
  out.lines = direction == Direction::rows ? mask.height : mask.width;
  out.length = direction == Direction::rows ? mask.width : mask.height;
  out.runs.clear();
  out.offsets.assign(std::size_t(out.lines) + 1, 0);
  // spec §2.2 / Q5: compat leaves positions 0 and length-1 out of every line.
  const int lo = drop_border ? 1 : 0;
  const int hi = drop_border ? out.length - 1 : out.length;
  if (direction == Direction::cols) {
    make_column_runs(mask, lo, hi, out);
    return;
  }
  for (int i = 0; i < out.lines; ++i) {
    append_row_runs(mask.data + std::size_t(i) * std::size_t(mask.stride), lo, hi, out.runs);
    out.offsets[i + 1] = std::uint32_t(out.runs.size());
  }
}

RunImage make_run_image(MaskView mask, Direction direction, bool drop_border) {
  RunImage out;
  make_run_image(mask, direction, drop_border, out);
  return out;
}

std::size_t hole_class(std::span<const Run> runs, std::span<Run> out) {
  if (runs.empty()) return 0;
  if (out.size() < runs.size() + 1) throw std::invalid_argument("hole_class: output too small");
  // spec §2.2: Hc(X) = {a_1 − 1} ∪ ⋃ [b_i + 1, a_{i+1} − 1] ∪ {b_m + 1}.
  std::size_t k = 0;
  const std::int16_t left = std::int16_t(runs.front().first - 1);
  out[k++] = {left, left};
  for (std::size_t i = 0; i + 1 < runs.size(); ++i)
    out[k++] = {std::int16_t(runs[i].last + 1), std::int16_t(runs[i + 1].first - 1)};
  const std::int16_t right = std::int16_t(runs.back().last + 1);
  out[k++] = {right, right};
  return k;
}

}  // namespace partgrasp
