#include "partgrasp/kernels/bish.hpp"

#include <algorithm>
#include <climits>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "partgrasp/kernels/row_distance.hpp"

namespace partgrasp {

namespace {

// spec §8.2 Lemma 1 from the stored extremes of two representative lines.
inline int extremes_bound(const Slab& x, const Slab& y) {
  return std::max(std::abs(x.first - y.first), std::abs(x.last - y.last));
}

// dist(x, Q) = min_{q∈Q} |x − q| over a non-empty sorted interval list: the first interval
// ending at or after x, or the one before it, is the nearest. (Written with an early exit: these
// lists hold two or three intervals, where a vectorised reduction costs more than it saves.)
inline int distance_to(int x, std::span<const Run> q) {
  int left = INT_MAX;  // x − the end of the last interval before x
  for (const Run& r : q) {
    if (r.last >= x) return std::min(left, std::max(r.first - x, 0));
    left = x - r.last;
  }
  return left;
}

// d([a, b], Y) of spec §2.2 for a one-run line X = [a, b] and a non-empty line Y with hole class
// hy, each directed term in closed form (the sweep's end-point-plus-tent-top argument, with
// X's side known). Cheaper than the four general sweeps, and it is the common case: on the
// PSB-like vector masks most multi-run costs pair a one-run line with a two- or three-run one.
int one_run_distance(int a, int b, std::span<const Run> y, std::span<const Run> hy) {
  // h(Y→X): the distance to one interval grows away from it, so Y's extremes decide.
  int d = std::max({0, a - y.front().first, y.back().last - b});
  // h(X→Y): at a, at b, or at the top of one of Y's gap tents lying inside [a, b] (the tops
  // increase with g).
  d = std::max({d, distance_to(a, y), distance_to(b, y)});
  for (std::size_t g = 0; g + 1 < y.size(); ++g) {
    const int top = (y[g].last + y[g + 1].first) >> 1;
    if (top > b) break;
    if (top >= a) d = std::max(d, top - y[g].last);
  }
  // h(Hc(X)→Hc(Y)) with Hc(X) = {a − 1, b + 1}.
  const int u = a - 1, v = b + 1;
  d = std::max({d, distance_to(u, hy), distance_to(v, hy)});
  // h(Hc(Y)→Hc(X)): dist(p, {u, v}) is a tent on [u, v] with its integer top at
  // floor((u + v) / 2), so a hole interval's maximum is at one of its ends or at the top. Outside
  // [u, v] it is u − p or p − v, at most u − min Hc(Y) = a − c_1 or max Hc(Y) − v = e_n − b,
  // both already in d: hole intervals beyond v add nothing.
  const int top = (u + v) >> 1;
  auto to_holes = [u, v](int p) { return std::min(std::abs(p - u), std::abs(p - v)); };
  for (const Run& h : hy) {
    if (h.first > v) break;
    d = std::max({d, to_holes(h.first), to_holes(h.last)});
    if (h.first <= top && top <= h.last) d = std::max(d, top - u);
  }
  return d;
}

// C(i, j) of spec §2.5: d of the representative lines of test slab i and dataset slab j (Q8:
// one line per slab, not weighted by height).
struct SlabCost {
  const SlabSet& test;
  const SlabSet& data;
  int operator()(int i, int j) const {
    const Slab& x = test.slabs[i];
    const Slab& y = data.slabs[j];
    // Two single runs [a, b] and [c, e]: the foreground terms give max(|a − c|, |b − e|) = LB₁,
    // and each hole point (a − 1 or b + 1) lies within |a − c| or |b − e| of c − 1 or e + 1, so
    // the hole terms never exceed it: d = LB₁ exactly. Most silhouette lines are one run.
    if (x.run_count == 1 && y.run_count == 1) return extremes_bound(x, y);
    if (x.run_count == 1 && y.run_count > 1)
      return one_run_distance(x.first, x.last, data.line(j), data.holes(j));
    if (y.run_count == 1 && x.run_count > 1)
      return one_run_distance(y.first, y.last, test.line(i), test.holes(i));
    return bish_row_distance(test.line(i), test.holes(i), data.line(j), data.holes(j),
                             std::max(test.length, data.length));
  }
};

// LB₁(X_i, Y_j) ≤ C(i, j) (spec §8.2 Lemma 1); exactly d when a line is empty.
struct SlabCostBound {
  const SlabSet& test;
  const SlabSet& data;
  int operator()(int i, int j) const {
    const Slab& x = test.slabs[i];
    const Slab& y = data.slabs[j];
    if (x.run_count == 0 || y.run_count == 0)  // not a valid slab, but keep LB ≤ d regardless
      return x.run_count == y.run_count ? 0
                                        : empty_line_distance(std::max(test.length, data.length));
    return extremes_bound(x, y);
  }
};

// C(i, j) read from a row-major m×n matrix.
struct MatrixCost {
  const int* cost;
  int n;
  int operator()(int i, int j) const { return cost[std::size_t(i) * n + j]; }
};

// The DP of spec §2.5 on `rows` × `cols` cells (rows ≥ cols ≥ 1), cost(i, j) for row i and
// column j. Only the band lo(i) = max(0, i − (rows − cols)) ≤ j ≤ hi(i) = min(i, cols − 1) is
// visited: those are the cells some feasible assignment passes through, a band cell reads only
// band cells, so T[rows-1][cols-1] and its path are those of the full table. T is kept as one
// row updated in place from the right (T[i-1][j-1] is still unwritten when T[i][j] is made).
// With `moved`, bit j of moved[i] says that (i, j) came from (i-1, j-1). Ties prefer "stay"
// (ref: findMincost).
template <typename Cost>
int band_dp(int rows, int cols, const Cost& cost, std::uint64_t* moved) {
  int t[kMaxSlabs];
  const int slack = rows - cols;
  t[0] = cost(0, 0);
  if (moved != nullptr) moved[0] = 0;
  for (int i = 1; i < rows; ++i) {
    const int lo = std::max(0, i - slack);
    const int hi = std::min(i, cols - 1);
    std::uint64_t bits = 0;
    int j = hi;
    if (hi == i) {  // the diagonal: stay (j ≤ i − 1) is infeasible, so move
      t[j] = t[j - 1] + cost(i, j);
      bits |= std::uint64_t{1} << j;
      --j;
    }
    for (; j >= std::max(lo, 1); --j) {
      const int stay = t[j], move = t[j - 1];
      const bool take_move = move < stay;
      t[j] = (take_move ? move : stay) + cost(i, j);
      bits |= std::uint64_t(take_move) << j;
    }
    if (lo == 0) t[0] += cost(i, 0);  // column 0 can only stay
    if (moved != nullptr) moved[i] = bits;
  }
  return t[cols - 1];
}

// σ from the `moved` bits: from (rows-1, cols-1) back to row 0.
void backtrack(int rows, int cols, const std::uint64_t* moved, std::int8_t* assignment) {
  int j = cols - 1;
  for (int i = rows - 1; i > 0; --i) {
    assignment[i] = std::int8_t(j);
    j -= int((moved[i] >> j) & 1);
  }
  assignment[0] = std::int8_t(j);
}

// BiSH in one direction (spec §2.5) without the path: m test slabs, n dataset slabs, m, n ≥ 1.
template <typename Cost>
int direction_value(int m, int n, bool compat, const Cost& cost) {
  if (m >= n) return band_dp(m, n, cost, nullptr);
  if (compat) {
    // Q9: the reference's only path into (m-1, n-1) is the diagonal j = i + (n − m), which
    // starts on the zero row 0 of its table.
    const int shift = n - m;
    int sum = 0;
    for (int i = 1; i < m; ++i) sum += cost(i, i + shift);
    return sum;
  }
  // clean: swap the roles, each dataset slab j goes to a test slab τ(j).
  return band_dp(
      n, m, [&cost](int j, int i) { return cost(i, j); }, nullptr);
}

// The same with the assignment and the cost of each assigned pair.
template <typename Cost>
void direction_pairing(int m, int n, bool compat, const Cost& cost, SlabPairing& out) {
  out = SlabPairing{};
  out.m = m;
  out.n = n;
  if (m < n && compat) {
    const int shift = n - m;
    for (int i = 0; i < m; ++i) {
      out.assignment[i] = std::int8_t(i + shift);
      out.pair_cost[i] = cost(i, i + shift);
      if (i > 0) out.cost += out.pair_cost[i];  // row 0 of the reference's table is zero
    }
    return;
  }
  const bool swap = m < n;
  const int rows = swap ? n : m, cols = swap ? m : n;
  // Each band cell's cost is computed once and kept for pair_cost.
  int seen[kMaxSlabs][kMaxSlabs];
  auto remember = [&](int r, int c) {
    const int value = swap ? cost(c, r) : cost(r, c);
    seen[r][c] = value;
    return value;
  };
  std::uint64_t moved[kMaxSlabs];
  out.swapped = swap;
  out.cost = band_dp(rows, cols, remember, moved);
  backtrack(rows, cols, moved, out.assignment.data());
  for (int r = 0; r < rows; ++r) out.pair_cost[r] = seen[r][out.assignment[r]];
}

void check_count(int count, const char* what) {
  if (count < 0 || count > kMaxSlabs)
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(count) +
                                " slabs, expected 0.." + std::to_string(kMaxSlabs));
}

// Decision (bish.hpp): a side without slabs scores D_∅ per slab of the other side.
int empty_side_value(const SlabSet& test, const SlabSet& data) {
  const int slabs = std::max(test.count(), data.count());  // one of them is 0
  return slabs * empty_line_distance(std::max(test.length, data.length));
}

int set_value(const SlabSet& test, const SlabSet& data, bool compat) {
  const int m = test.count(), n = data.count();
  check_count(m, "bish: test");
  check_count(n, "bish: dataset");
  if (m == 0 || n == 0) return empty_side_value(test, data);
  return direction_value(m, n, compat, SlabCost{test, data});
}

int set_lower_bound(const SlabSet& test, const SlabSet& data, bool compat) {
  const int m = test.count(), n = data.count();
  check_count(m, "bish_lower_bound: test");
  check_count(n, "bish_lower_bound: dataset");
  if (m == 0 || n == 0) return empty_side_value(test, data);
  return direction_value(m, n, compat, SlabCostBound{test, data});
}

}  // namespace

int monotone_assignment(std::span<const int> cost, int m, int n, bool compat, SlabPairing& out) {
  if (m < 1 || n < 1 || m > kMaxSlabs || n > kMaxSlabs)
    throw std::invalid_argument("monotone_assignment: " + std::to_string(m) + "x" +
                                std::to_string(n) + " costs, expected 1.." +
                                std::to_string(kMaxSlabs) + " each way");
  if (cost.size() != std::size_t(m) * std::size_t(n))
    throw std::invalid_argument("monotone_assignment: " + std::to_string(cost.size()) +
                                " costs for " + std::to_string(m) + "x" + std::to_string(n));
  direction_pairing(m, n, compat, MatrixCost{cost.data(), n}, out);
  return out.cost;
}

SlabPairing match_slabs(const SlabSet& test, const SlabSet& data, const BishOptions& options) {
  const int m = test.count(), n = data.count();
  check_count(m, "match_slabs: test");
  check_count(n, "match_slabs: dataset");
  SlabPairing out;
  if (m == 0 || n == 0) {
    out.m = m;
    out.n = n;
    out.cost = empty_side_value(test, data);
    const int d_empty = empty_line_distance(std::max(test.length, data.length));
    for (int k = 0; k < std::max(m, n); ++k) {
      out.assignment[k] = -1;
      out.pair_cost[k] = d_empty;
    }
    out.swapped = m == 0 && n > 0;  // the entries then index dataset slabs
    return out;
  }
  direction_pairing(m, n, options.dp_compat, SlabCost{test, data}, out);
  return out;
}

BishMatch bish_match(const SlabImage& test, const SlabImage& data, const BishOptions& options) {
  BishMatch out;
  out.rows = match_slabs(test.rows, data.rows, options);
  if (options.both_directions) out.cols = match_slabs(test.cols, data.cols, options);
  out.total = out.rows.cost + out.cols.cost;  // spec §2.6
  return out;
}

int bish(const SlabImage& test, const SlabImage& data, const BishOptions& options) {
  int total = set_value(test.rows, data.rows, options.dp_compat);
  if (options.both_directions) total += set_value(test.cols, data.cols, options.dp_compat);
  return total;
}

int bish_lower_bound(const SlabImage& test, const SlabImage& data, const BishOptions& options) {
  // spec §8.2 Lemma 2. Each direction's value is a min over a fixed set of assignments of sums
  // of C (one fixed sum in compat with m < n), so the same procedure on LB₁ ≤ C is a bound.
  int total = set_lower_bound(test.rows, data.rows, options.dp_compat);
  if (options.both_directions) total += set_lower_bound(test.cols, data.cols, options.dp_compat);
  return total;
}

}  // namespace partgrasp
