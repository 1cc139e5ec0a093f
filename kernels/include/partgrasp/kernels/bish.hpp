// The BiSH distance between a test image and a dataset image (spec §2.5-2.6):
// per direction, the slab cost matrix C(i, j) = d(X_i, Y_j) and the least-cost monotone
// many-to-one assignment by dynamic programming; BiSH = BiSH_rows + BiSH_cols.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "partgrasp/kernels/slabs.hpp"

namespace partgrasp {

struct BishOptions {
  // compat (Q9): with m < n the reference's DP leaves row 0 of T at zero; the value is
  // meaningless but deterministic. clean: swap the roles so each dataset slab is assigned.
  bool dp_compat = true;
  bool both_directions = true;  // false: rows only (option dirs=rows)
};

// The matching of one direction.
//
// compat with m < n (Q9) reproduces the reference exactly: its DP leaves row 0 of T at zero and
// forces the "move" step wherever j >= i, so the only path into (m-1, n-1) is the diagonal
// σ(i) = n - m + i and cost = Σ_{i>=1} C(i, n - m + i) (C(0, n - m) is not counted; m = 1 gives 0).
// The reference's returned path is (i, σ(i)) for i = m-1 … 0, followed by an extra (0, 0) when
// σ(0) != 0 or m = 1 (its backtrack always ends on (0, 0)).
struct SlabPairing {
  int cost = 0;          // BiSH in this direction, T[m-1][n-1]
  int m = 0, n = 0;      // test and dataset slab counts
  bool swapped = false;  // clean mode with m < n: assignment is dataset slab -> test slab
  // Not swapped: assignment[i] = σ(i), the dataset slab of test slab i (i < m).
  // Swapped: assignment[j] = τ(j), the test slab of dataset slab j (j < n).
  std::array<std::int8_t, kMaxSlabs> assignment{};
  // C of each assigned pair, in the same indexing as `assignment`. Σ pair_cost = cost, except in
  // compat with m < n, where pair_cost[0] = C(0, n - m) is listed but not counted.
  // With one side empty (no slabs), the entries index the other side (swapped when that is the
  // dataset): assignment -1, pair_cost D_∅.
  std::array<std::int32_t, kMaxSlabs> pair_cost{};
};

struct BishMatch {
  int total = 0;
  SlabPairing rows, cols;  // cols is empty (m = n = 0, cost 0) with both_directions off
};

// The least-cost monotone assignment of spec §2.5 on an explicit cost matrix:
// cost[i * n + j] = C(i, j), m·n entries (row-major), 1 <= m, n <= kMaxSlabs, costs >= 0 and
// small enough that m·max C fits an int. Ties prefer "stay" (σ(i) = σ(i-1)). With m < n, compat
// reproduces the reference (see SlabPairing) and clean swaps the roles (out.swapped, assignment
// = τ). Fills `out` and returns out.cost; allocation-free. Throws std::invalid_argument on bad
// sizes.
int monotone_assignment(std::span<const int> cost, int m, int n, bool compat, SlabPairing& out);

// One direction. A side without slabs: 0 when both have none, else D_∅ times the other side's
// slab count (a Decision; the reference crashes or scores 0, see bish-vectors README).
// D_∅ uses the longer of the two line lengths (they are equal for images of one size; only D_∅
// depends on it). At most kMaxSlabs slabs a side (std::invalid_argument otherwise). Costs are
// computed only on the cells that lie on some feasible assignment (spec §2.5's other cells never
// reach T[m-1][n-1]).
SlabPairing match_slabs(const SlabSet& test, const SlabSet& data, const BishOptions& options);

// BiSH(G_T, G_S) with both pairings.
BishMatch bish_match(const SlabImage& test, const SlabImage& data, const BishOptions& options);
// The value alone, the same number as bish_match().total, without the path bookkeeping.
int bish(const SlabImage& test, const SlabImage& data, const BishOptions& options);

// spec §8.2 Lemma 2: the DP run on LB₁ costs, summed over the directions. Never above
// bish(test, data, options), compat included: the compat m < n value is a fixed sum of C along
// the reference's diagonal, so the same sum of LB₁ bounds it. Exactly bish() when every
// representative line is one run (then d = LB₁). Costs O(m·n) integer operations.
int bish_lower_bound(const SlabImage& test, const SlabImage& data, const BishOptions& options);

}  // namespace partgrasp
