// BiSH matching (spec §2.5-2.6) and its lower bound (spec §8.2) against brute-force definitions.
#include "partgrasp/kernels/bish.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <climits>
#include <cstdlib>
#include <new>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

#include "partgrasp/kernels/row_distance.hpp"
#include "slab_fixtures.hpp"

// Counts every heap allocation of this program, so a test can show that the BiSH kernels make
// none (style.md: "Test the no-allocation promise").
namespace {
std::atomic<long>& allocation_count() {
  static std::atomic<long> count{0};
  return count;
}
}  // namespace

[[gnu::noinline]] void* operator new(std::size_t size) {
  allocation_count().fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
// Out of line, so that GCC does not see free() meet a pointer from operator new.
[[gnu::noinline]] void operator delete(void* p) noexcept {
  std::free(p);
}
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}

namespace partgrasp {
namespace {

using Matrix = std::vector<int>;  // row-major m×n, C(i, j) = c[i * n + j]
using Path = std::vector<std::pair<int, int>>;

// ---- Brute-force definitions ------------------------------------------------------------------

// spec §2.2 brute force: lines expanded to integer sets, directed distances by double loops.
std::vector<int> expand(const std::vector<Run>& runs) {
  std::vector<int> out;
  for (const Run& r : runs)
    for (int p = r.first; p <= r.last; ++p) out.push_back(p);
  return out;
}

// Hc(X): the background positions within [min X − 1, max X + 1] (spec §2.2), read off the set.
std::vector<int> hole_positions(const std::vector<int>& x) {
  std::vector<int> out;
  if (x.empty()) return out;
  for (int p = x.front() - 1; p <= x.back() + 1; ++p)
    if (!std::binary_search(x.begin(), x.end(), p)) out.push_back(p);
  return out;
}

int brute_directed(const std::vector<int>& p, const std::vector<int>& q) {
  int result = 0;
  for (int a : p) {
    int nearest = INT_MAX;
    for (int b : q) nearest = std::min(nearest, std::abs(a - b));
    result = std::max(result, nearest);
  }
  return result;
}

int brute_line_distance(const std::vector<Run>& x_runs, const std::vector<Run>& y_runs,
                        int length) {
  if (x_runs.empty() || y_runs.empty()) return x_runs.empty() && y_runs.empty() ? 0 : length + 1;
  const std::vector<int> x = expand(x_runs), y = expand(y_runs);
  const std::vector<int> hx = hole_positions(x), hy = hole_positions(y);
  return std::max(
      {brute_directed(x, y), brute_directed(y, x), brute_directed(hx, hy), brute_directed(hy, hx)});
}

std::vector<Run> line_of(const SlabSet& set, int k) {
  const auto line = set.line(k);
  return {line.begin(), line.end()};
}

Matrix brute_cost_matrix(const SlabSet& test, const SlabSet& data) {
  Matrix c;
  for (int i = 0; i < test.count(); ++i)
    for (int j = 0; j < data.count(); ++j)
      c.push_back(brute_line_distance(line_of(test, i), line_of(data, j), test.length));
  return c;
}

// min over every assignment of spec §2.5 (σ(0) = 0, σ(rows-1) = cols-1, steps 0 or 1) of
// Σ cost(i, σ(i)), rows ≥ cols, by enumerating which of the rows − 1 steps move.
template <typename Cost>
int enumerate_best(int rows, int cols, const Cost& cost) {
  int best = INT_MAX;
  for (unsigned steps = 0; steps < (1u << (rows - 1)); ++steps) {
    if (std::popcount(steps) != cols - 1) continue;
    int sum = cost(0, 0), j = 0;
    for (int i = 1; i < rows; ++i) {
      j += int((steps >> (i - 1)) & 1u);
      sum += cost(i, j);
    }
    best = std::min(best, sum);
  }
  return best;
}

// The reference's findMincost (HausdorffImageMatch.cpp) restated: the full table with row 0 left
// at zero beyond (0, 0), the first column filled, "move" forced where j >= i, otherwise the
// smaller of move and stay with ties to stay, and its backtrack that ends by appending (0, 0).
// Returns T[m-1][n-1] and the path from (m-1, n-1).
std::pair<int, Path> reference_dp(const Matrix& c, int m, int n) {
  std::vector<std::vector<int>> t(m, std::vector<int>(n, 0));
  std::vector<std::vector<std::pair<int, int>>> from(m, std::vector<std::pair<int, int>>(n));
  t[0][0] = c[0];
  for (int i = 1; i < m; ++i) {
    t[i][0] = t[i - 1][0] + c[std::size_t(i) * n];
    from[i][0] = {i - 1, 0};
  }
  for (int i = 1; i < m; ++i)
    for (int j = 1; j < n; ++j) {
      const int cost = c[std::size_t(i) * n + j];
      if (j >= i) {
        from[i][j] = {i - 1, j - 1};
        t[i][j] = t[i - 1][j - 1] + cost;
        continue;
      }
      int low = std::min(t[i - 1][j - 1], t[i - 1][j]);
      if (low == t[i - 1][j]) {
        // The reference also moves when the cell above came from (i-1, j-1) itself, which a
        // cell of row i-1 never does; kept so that this stays a plain restatement.
        if (from[i - 1][j] == std::pair<int, int>(i - 1, j - 1)) {
          from[i][j] = {i - 1, j - 1};
          low = t[i - 1][j - 1];
        } else {
          from[i][j] = {i - 1, j};
        }
      } else {
        from[i][j] = {i - 1, j - 1};
      }
      t[i][j] = low + cost;
    }
  Path path;
  std::pair<int, int> cell(m - 1, n - 1);
  for (;;) {
    path.push_back(cell);
    cell = from[cell.first][cell.second];
    if (cell == std::pair<int, int>(0, 0)) {
      path.push_back(cell);
      break;
    }
  }
  return {t[m - 1][n - 1], path};
}

Matrix transposed(const Matrix& c, int m, int n) {
  Matrix out(c.size());
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j) out[std::size_t(j) * m + i] = c[std::size_t(i) * n + j];
  return out;
}

// Checks that `a` (rows entries) is an assignment of spec §2.5 onto `cols` columns.
::testing::AssertionResult feasible(const SlabPairing& p, int rows, int cols) {
  if (p.assignment[0] != 0) return ::testing::AssertionFailure() << "first entry not 0";
  if (p.assignment[rows - 1] != cols - 1) return ::testing::AssertionFailure() << "last not n-1";
  for (int i = 1; i < rows; ++i) {
    const int step = p.assignment[i] - p.assignment[i - 1];
    if (step != 0 && step != 1) return ::testing::AssertionFailure() << "step " << step;
  }
  return ::testing::AssertionSuccess();
}

Matrix random_matrix(std::mt19937_64& rng, int m, int n, int max_cost) {
  Matrix c(std::size_t(m) * n);
  for (int& v : c) v = int(rng() % std::uint64_t(max_cost + 1));
  return c;
}

// ---- monotone_assignment ---------------------------------------------------------------------

TEST(MonotoneAssignment, MatchesEnumerationAndTheReferenceTable) {
  std::mt19937_64 rng(0x5eed2025);
  const int max_costs[] = {1, 3, 20, 257, 100000};
  long checked = 0, swapped_cases = 0, compat_short_cases = 0;
  for (int trial = 0; trial < 100000; ++trial) {
    const int m = 1 + int(rng() % 8), n = 1 + int(rng() % 8);
    const Matrix c = random_matrix(rng, m, n, max_costs[rng() % 5]);
    auto cost = [&](int i, int j) { return c[std::size_t(i) * n + j]; };

    // compat: the reference table exactly, values and path, m < n included (Q9).
    SlabPairing compat;
    const int compat_value = monotone_assignment(c, m, n, true, compat);
    const auto [ref_value, ref_path] = reference_dp(c, m, n);
    ASSERT_EQ(compat_value, ref_value) << "m=" << m << " n=" << n << " trial " << trial;
    ASSERT_EQ(compat.cost, compat_value);
    ASSERT_EQ(test::reference_path(compat), ref_path)
        << "m=" << m << " n=" << n << " trial " << trial;
    ASSERT_FALSE(compat.swapped);
    ASSERT_EQ(compat.m, m);
    ASSERT_EQ(compat.n, n);
    for (int i = 0; i < m; ++i) ASSERT_EQ(compat.pair_cost[i], cost(i, compat.assignment[i]));
    if (m < n) ++compat_short_cases;

    // clean: the least cost over all feasible assignments, the roles swapped when m < n.
    SlabPairing clean;
    const int clean_value = monotone_assignment(c, m, n, false, clean);
    ASSERT_EQ(clean.cost, clean_value);
    if (m >= n) {
      ASSERT_EQ(clean_value, enumerate_best(m, n, cost)) << "m=" << m << " n=" << n;
      ASSERT_EQ(clean_value, compat_value);
      ASSERT_FALSE(clean.swapped);
      ASSERT_TRUE(feasible(clean, m, n));
      int sum = 0;
      for (int i = 0; i < m; ++i) {
        ASSERT_EQ(clean.pair_cost[i], cost(i, clean.assignment[i]));
        sum += clean.pair_cost[i];
      }
      ASSERT_EQ(sum, clean_value);
      ASSERT_EQ(clean.assignment, compat.assignment);  // the same DP and tie rule
    } else {
      ++swapped_cases;
      ASSERT_TRUE(clean.swapped);
      ASSERT_EQ(clean_value, enumerate_best(n, m, [&](int j, int i) { return cost(i, j); }));
      ASSERT_TRUE(feasible(clean, n, m));
      int sum = 0;
      for (int j = 0; j < n; ++j) {
        ASSERT_EQ(clean.pair_cost[j], cost(clean.assignment[j], j));
        sum += clean.pair_cost[j];
      }
      ASSERT_EQ(sum, clean_value);
      // Ties resolved as the reference's table does on the transposed matrix ("stay").
      ASSERT_EQ(test::reference_path(clean), reference_dp(transposed(c, m, n), n, m).second);
    }
    ++checked;
  }
  EXPECT_EQ(checked, 100000);
  EXPECT_GT(swapped_cases, 30000);
  EXPECT_GT(compat_short_cases, 30000);
}

TEST(MonotoneAssignment, Q9CompatShortSideIsTheReferenceDiagonal) {
  // m = 1 < n scores 0 whatever the costs (Q9); m = 3, n = 5 sums C(1, 3) + C(2, 4).
  SlabPairing p;
  EXPECT_EQ(monotone_assignment(std::vector<int>{7, 8, 9}, 1, 3, true, p), 0);
  EXPECT_EQ(p.assignment[0], 2);
  EXPECT_EQ(p.pair_cost[0], 9);
  Matrix c(15);
  for (int k = 0; k < 15; ++k) c[k] = 10 * (k / 5) + k % 5;  // C(i, j) = 10 i + j
  EXPECT_EQ(monotone_assignment(c, 3, 5, true, p), 13 + 24);
  EXPECT_EQ(test::reference_path(p), (Path{{2, 4}, {1, 3}, {0, 2}, {0, 0}}));
  // clean: τ over the 5 dataset slabs, least Σ τ(j): τ = 0, 0, 0, 1, 2.
  EXPECT_EQ(monotone_assignment(c, 3, 5, false, p), 0 + 1 + 2 + 13 + 24);
  EXPECT_TRUE(p.swapped);
  const std::int8_t tau[] = {0, 0, 0, 1, 2};
  for (int j = 0; j < 5; ++j) EXPECT_EQ(p.assignment[j], tau[j]) << j;
}

TEST(MonotoneAssignment, TiesPreferStay) {
  // All costs equal: every assignment ties. Read back from (m-1, n-1), "stay" wins each tie,
  // so the path stays on the last dataset slab as long as it can: σ = 0, 1, 2, 2, 2.
  const Matrix c(5 * 3, 4);
  SlabPairing p;
  EXPECT_EQ(monotone_assignment(c, 5, 3, true, p), 20);
  const std::int8_t expected[] = {0, 1, 2, 2, 2};
  for (int i = 0; i < 5; ++i) EXPECT_EQ(p.assignment[i], expected[i]) << i;
}

TEST(MonotoneAssignment, RejectsBadSizes) {
  SlabPairing p;
  EXPECT_THROW(monotone_assignment(std::vector<int>{}, 0, 1, true, p), std::invalid_argument);
  EXPECT_THROW(monotone_assignment(std::vector<int>(65), 65, 1, true, p), std::invalid_argument);
  EXPECT_THROW(monotone_assignment(std::vector<int>(5), 2, 3, true, p), std::invalid_argument);
}

TEST(MonotoneAssignment, MaxSlabs) {
  // 64 × 64 and 64 × 1: the band and the 64-bit move masks at their limits.
  std::mt19937_64 rng(64);
  for (const auto& [m, n] : {std::pair{64, 64}, std::pair{64, 1}, std::pair{64, 33}}) {
    const Matrix c = random_matrix(rng, m, n, 50);
    SlabPairing p;
    const int value = monotone_assignment(c, m, n, false, p);
    EXPECT_TRUE(feasible(p, m, n));
    int sum = 0;
    for (int i = 0; i < m; ++i) sum += c[std::size_t(i) * n + p.assignment[i]];
    EXPECT_EQ(sum, value);
    EXPECT_EQ(value, reference_dp(c, m, n).first);
  }
}

// ---- bish on slab images ---------------------------------------------------------------------

SlabImage random_image(std::mt19937_64& rng, int width, int height, int max_row_slabs,
                       int max_col_slabs) {
  SlabImage image;
  image.rows = test::random_slab_set(rng, Direction::rows, int(rng() % (max_row_slabs + 1)), width);
  image.cols =
      test::random_slab_set(rng, Direction::cols, int(rng() % (max_col_slabs + 1)), height);
  return image;
}

// One direction by the definitions: brute-force costs, then the reference table (compat) or the
// enumeration (clean); a side without slabs scores D_∅ per slab of the other.
int brute_direction(const SlabSet& test, const SlabSet& data, bool compat) {
  const int m = test.count(), n = data.count();
  if (m == 0 || n == 0) return std::max(m, n) * (test.length + 1);
  const Matrix c = brute_cost_matrix(test, data);
  auto cost = [&](int i, int j) { return c[std::size_t(i) * n + j]; };
  if (compat) return reference_dp(c, m, n).first;
  if (m >= n) return enumerate_best(m, n, cost);
  return enumerate_best(n, m, [&](int j, int i) { return cost(i, j); });
}

void expect_same_pairing(const SlabPairing& a, const SlabPairing& b) {
  EXPECT_EQ(a.cost, b.cost);
  EXPECT_EQ(a.m, b.m);
  EXPECT_EQ(a.n, b.n);
  EXPECT_EQ(a.swapped, b.swapped);
  const int entries = a.swapped ? a.n : a.m;
  for (int k = 0; k < entries; ++k) {
    EXPECT_EQ(a.assignment[k], b.assignment[k]) << k;
    EXPECT_EQ(a.pair_cost[k], b.pair_cost[k]) << k;
  }
}

TEST(Bish, MatchesBruteForceOnRandomSlabImages) {
  std::mt19937_64 rng(20251214);
  long pairs = 0, empty_sides = 0, short_sides = 0;
  for (int trial = 0; trial < 6000; ++trial) {
    const int width = 1 + int(rng() % 40), height = 1 + int(rng() % 40);
    const SlabImage test = random_image(rng, width, height, 10, 10);
    const SlabImage data = random_image(rng, width, height, 6, 6);
    for (const bool compat : {true, false}) {
      for (const bool both : {true, false}) {
        const BishOptions options{compat, both};
        const int rows = brute_direction(test.rows, data.rows, compat);
        const int cols = both ? brute_direction(test.cols, data.cols, compat) : 0;
        const int value = bish(test, data, options);
        ASSERT_EQ(value, rows + cols) << "trial " << trial << " compat " << compat;
        const BishMatch match = bish_match(test, data, options);
        ASSERT_EQ(match.total, value);
        ASSERT_EQ(match.rows.cost, rows);
        ASSERT_EQ(match.cols.cost, cols);
        // The pairing is the one monotone_assignment gives on the brute-force matrix.
        if (test.rows.count() > 0 && data.rows.count() > 0) {
          SlabPairing expected;
          monotone_assignment(brute_cost_matrix(test.rows, data.rows), test.rows.count(),
                              data.rows.count(), compat, expected);
          expect_same_pairing(match.rows, expected);
        }
        if (!both) {
          EXPECT_EQ(match.cols.m + match.cols.n, 0);
        }
        // spec §8.2 Lemma 2.
        ASSERT_LE(bish_lower_bound(test, data, options), value) << "trial " << trial;
        ++pairs;
      }
    }
    if (test.rows.count() == 0 || data.rows.count() == 0) ++empty_sides;
    if (test.rows.count() < data.rows.count()) ++short_sides;
  }
  EXPECT_EQ(pairs, 24000);
  EXPECT_GT(empty_sides, 500);
  EXPECT_GT(short_sides, 1000);
}

TEST(Bish, LowerBoundIsExactForSingleRunLines) {
  // With one run per line d = LB₁ (spec §8.2 Lemma 1 is tight), so the two DPs agree.
  std::mt19937_64 rng(11);
  int checked = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const int length = 2 + int(rng() % 60);
    auto single_run_set = [&](Direction dir, int count) {
      std::vector<test::SlabSpec> specs;
      for (int k = 0; k < count; ++k) {
        const int a = int(rng() % length);
        const int b = a + int(rng() % (length - a));
        specs.push_back({k, k, k, {{std::int16_t(a), std::int16_t(b)}}});
      }
      return test::make_slab_set(dir, count, length, specs);
    };
    SlabImage test{single_run_set(Direction::rows, 1 + int(rng() % 10)),
                   single_run_set(Direction::cols, 1 + int(rng() % 10))};
    SlabImage data{single_run_set(Direction::rows, 1 + int(rng() % 5)),
                   single_run_set(Direction::cols, 1 + int(rng() % 5))};
    for (const bool compat : {true, false}) {
      const BishOptions options{compat, true};
      const int value = bish(test, data, options);
      ASSERT_EQ(bish_lower_bound(test, data, options), value);
      ASSERT_EQ(value, brute_direction(test.rows, data.rows, compat) +
                           brute_direction(test.cols, data.cols, compat));
      ++checked;
    }
  }
  EXPECT_EQ(checked, 6000);
}

TEST(Bish, IdenticalImagesScoreZero) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 2000; ++trial) {
    const int width = 1 + int(rng() % 50), height = 1 + int(rng() % 50);
    const SlabImage image = random_image(rng, width, height, 12, 12);
    for (const bool compat : {true, false}) {
      const BishOptions options{compat, true};
      ASSERT_EQ(bish(image, image, options), 0);
      ASSERT_EQ(bish_lower_bound(image, image, options), 0);
      const BishMatch match = bish_match(image, image, options);
      for (int i = 0; i < image.rows.count(); ++i) ASSERT_EQ(match.rows.assignment[i], i);
    }
  }
}

TEST(Bish, EmptySides) {
  std::mt19937_64 rng(3);
  const SlabSet none = test::make_slab_set(Direction::rows, 0, 30, {});
  const SlabSet three = test::random_slab_set(rng, Direction::rows, 3, 30);
  const BishOptions options;
  const SlabImage empty_image{none, none};
  const SlabImage some{three, three};
  // Decision (bish.hpp): 0 for two empty sides, else D_∅ = length + 1 per slab of the other.
  EXPECT_EQ(bish(empty_image, empty_image, options), 0);
  EXPECT_EQ(bish(empty_image, some, options), 2 * 3 * 31);
  EXPECT_EQ(bish(some, empty_image, options), 2 * 3 * 31);
  EXPECT_EQ(bish_lower_bound(some, empty_image, options), 2 * 3 * 31);
  const SlabPairing p = match_slabs(none, three, options);
  EXPECT_EQ(p.cost, 93);
  EXPECT_TRUE(p.swapped);
  for (int j = 0; j < 3; ++j) {
    EXPECT_EQ(p.assignment[j], -1);
    EXPECT_EQ(p.pair_cost[j], 31);
  }
}

TEST(Bish, RejectsTooManySlabs) {
  std::mt19937_64 rng(5);
  const SlabSet big = test::random_slab_set(rng, Direction::rows, kMaxSlabs + 1, 20);
  const SlabSet small = test::random_slab_set(rng, Direction::rows, 2, 20);
  const SlabImage a{big, small}, b{small, small};
  EXPECT_THROW(bish(a, b, {}), std::invalid_argument);
  EXPECT_THROW(bish(b, a, {}), std::invalid_argument);
  EXPECT_THROW(bish_lower_bound(a, b, {}), std::invalid_argument);
  EXPECT_THROW(match_slabs(big, small, {}), std::invalid_argument);
}

TEST(Bish, DoesNotAllocate) {
  std::mt19937_64 rng(9);
  std::vector<SlabImage> images;
  for (int k = 0; k < 50; ++k) images.push_back(random_image(rng, 64, 64, 10, 10));
  std::vector<int> costs(25, 1);
  long sum = 0;
  const long before = allocation_count().load();
  for (const SlabImage& a : images)
    for (const SlabImage& b : images)
      for (const bool compat : {true, false}) {
        const BishOptions options{compat, true};
        sum += bish(a, b, options) + bish_lower_bound(a, b, options);
        sum += bish_match(a, b, options).total;
        SlabPairing p;
        sum += monotone_assignment(costs, 5, 5, compat, p);
      }
  EXPECT_EQ(allocation_count().load(), before);
  EXPECT_GT(sum, 0);
}

}  // namespace
}  // namespace partgrasp
