// The 1-D bi-class symmetric Hausdorff distance between two lines (spec §2.2).
//
//   d(X, Y) = max{ h(X→Y), h(Y→X), h(Hc(X)→Hc(Y)), h(Hc(Y)→Hc(X)) }
//
// computed by the exact O(runs) two-pointer sweep. Integer valued; d(∅, ∅) = 0 and
// d(X, ∅) = d(∅, X) = length + 1 (D_∅, a Decision: larger than any distance between non-empty
// lines).
#pragma once

#include <span>

#include "partgrasp/kernels/runs.hpp"

namespace partgrasp {

// D_∅ for lines of `length` positions.
constexpr int empty_line_distance(int length) {
  return length + 1;
}

// h(P→Q) = max_{p∈P} min_{q∈Q} |p − q| over sorted disjoint intervals; 0 when P is empty and
// `empty_value` when only Q is.
int directed_hausdorff(std::span<const Run> p, std::span<const Run> q, int empty_value);

// d(X, Y) from the runs alone (the hole classes are built on the stack).
int bish_row_distance(std::span<const Run> x, std::span<const Run> y, int length);

// d(X, Y) when the hole classes are already known (dataset lines store them).
int bish_row_distance(std::span<const Run> x, std::span<const Run> x_holes, std::span<const Run> y,
                      std::span<const Run> y_holes, int length);

// spec §8.2 Lemma 1: LB₁(X, Y) = max(|a_X − a_Y|, |b_X − b_Y|) ≤ d(X, Y) for non-empty lines
// with extremes a = min, b = max; exactly d when either is empty.
int row_distance_lower_bound(std::span<const Run> x, std::span<const Run> y, int length);

}  // namespace partgrasp
