// The 1-D bi-class distance (spec §2.2), the hole class and the run images, against the
// brute-force definitions and the reference's values in bish-vectors/rows.tsv.
#include "partgrasp/kernels/row_distance.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "partgrasp/kernels/runs.hpp"
#include "slab_fixtures.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

// A run list (named so: inside a TEST body `Run` is testing::Test::Run).
using RunList = std::vector<partgrasp::Run>;

// ----- brute force (spec §2.2 "Brute-force definition") -----------------------------------------

using Positions = std::vector<int>;  // sorted integer set

Positions expand(std::span<const Run> runs) {
  Positions out;
  for (const Run& r : runs)
    for (int p = r.first; p <= r.last; ++p) out.push_back(p);
  return out;
}

// Hc(X): the positions of [min X - 1, max X + 1] that are not in X.
Positions brute_hole_class(const Positions& x) {
  Positions out;
  if (x.empty()) return out;
  for (int p = x.front() - 1; p <= x.back() + 1; ++p)
    if (!std::binary_search(x.begin(), x.end(), p)) out.push_back(p);
  return out;
}

// h(P→Q) by the double loop; 0 for empty P, `empty_value` for empty Q only.
int brute_directed(const Positions& p, const Positions& q, int empty_value) {
  if (p.empty()) return 0;
  if (q.empty()) return empty_value;
  int result = 0;
  for (int a : p) {
    int nearest = INT32_MAX;
    for (int b : q) nearest = std::min(nearest, std::abs(a - b));
    result = std::max(result, nearest);
  }
  return result;
}

int brute_distance(const Positions& x, const Positions& y, int length) {
  if (x.empty() || y.empty()) return x.empty() && y.empty() ? 0 : length + 1;  // D_∅ = W + 1
  const Positions hx = brute_hole_class(x), hy = brute_hole_class(y);
  return std::max({brute_directed(x, y, length + 1), brute_directed(y, x, length + 1),
                   brute_directed(hx, hy, length + 1), brute_directed(hy, hx, length + 1)});
}

// Maximal runs of a sorted set.
RunList runs_of(const Positions& x) {
  RunList out;
  for (int p : x) {
    if (!out.empty() && out.back().last + 1 == p)
      out.back().last = std::int16_t(p);
    else
      out.push_back({std::int16_t(p), std::int16_t(p)});
  }
  return out;
}

RunList holes_of(std::span<const Run> runs) {
  RunList out(runs.size() + 1);
  out.resize(hole_class(runs, out));
  return out;
}

// ----- random lines ----------------------------------------------------------------------------

// A random subset of [0, length), drawn from shapes that stress the sweep: runs with random
// gaps, sparse points, a single pixel, one-pixel holes, a full line, an empty line, and runs
// forced to touch 0 and length - 1.
Positions random_line(std::mt19937_64& rng, int length) {
  auto uniform = [&rng](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
  std::vector<char> on(std::size_t(length), 0);
  switch (uniform(0, 9)) {
    case 0:  // empty
      break;
    case 1:  // a single pixel
      on[std::size_t(uniform(0, length - 1))] = 1;
      break;
    case 2:  // sparse points
      for (int p = 0; p < length; ++p) on[std::size_t(p)] = uniform(0, 15) == 0;
      break;
    case 3: {  // one-pixel holes inside a run
      const int a = uniform(0, length - 1), b = uniform(a, length - 1);
      for (int p = a; p <= b; ++p) on[std::size_t(p)] = uniform(0, 3) != 0;
      break;
    }
    case 4:  // full line
      std::fill(on.begin(), on.end(), 1);
      break;
    case 5: {  // alternating pixels (1-px teeth and 1-px holes)
      const int phase = uniform(0, 1);
      for (int p = 0; p < length; ++p) on[std::size_t(p)] = (p + phase) % 2 == 0;
      break;
    }
    default: {  // runs with random run and gap lengths
      const int scale = uniform(1, std::max(1, length / 4));
      int p = uniform(0, scale);
      while (p < length) {
        const int run = uniform(1, scale);
        for (int q = p; q < std::min(length, p + run); ++q) on[std::size_t(q)] = 1;
        p += run + uniform(1, scale);
      }
      break;
    }
  }
  // Touch the borders now and then (positions 0 and W - 1).
  if (uniform(0, 4) == 0) on.front() = 1;
  if (uniform(0, 4) == 0) on.back() = 1;
  Positions out;
  for (int p = 0; p < length; ++p)
    if (on[std::size_t(p)]) out.push_back(p);
  return out;
}

// Widths from 1 to 512, log-uniform so that small widths (and their edge cases) are frequent;
// the extremes 1, 2 and 512 appear on their own.
int random_width(std::mt19937_64& rng) {
  const int pick = std::uniform_int_distribution<int>(0, 19)(rng);
  if (pick == 0) return 1;
  if (pick == 1) return 2;
  if (pick == 2) return 512;
  const double log_w = std::uniform_real_distribution<double>(0.0, std::log(512.0))(rng);
  return std::clamp(int(std::exp(log_w)), 1, 512);
}

// ----- the distance against the brute force --------------------------------------------------

TEST(RowDistance, MatchesBruteForceOnRandomLines) {
  std::mt19937_64 rng(20240611);
  constexpr int kCases = 120000;
  int empty_cases = 0, equal_cases = 0, border_cases = 0;
  for (int c = 0; c < kCases; ++c) {
    const int w = random_width(rng);
    const Positions x = random_line(rng, w);
    // A quarter of the cases compare a line with a small perturbation of itself.
    Positions y = random_line(rng, w);
    if (c % 4 == 0 && !x.empty()) {
      y = x;
      const int p = std::uniform_int_distribution<int>(0, w - 1)(rng);
      auto it = std::lower_bound(y.begin(), y.end(), p);
      if (it != y.end() && *it == p)
        y.erase(it);
      else
        y.insert(it, p);
    }
    empty_cases += x.empty() || y.empty();
    equal_cases += x == y;
    border_cases += (!x.empty() && (x.front() == 0 || x.back() == w - 1));
    const RunList rx = runs_of(x), ry = runs_of(y);
    const RunList hx = holes_of(rx), hy = holes_of(ry);
    const int expected = brute_distance(x, y, w);
    ASSERT_EQ(bish_row_distance(rx, ry, w), expected) << "case " << c << " W=" << w;
    ASSERT_EQ(bish_row_distance(rx, hx, ry, hy, w), expected) << "case " << c << " W=" << w;
    // Each directed term, on the lines and on their hole classes.
    const int empty = empty_line_distance(w);
    ASSERT_EQ(directed_hausdorff(rx, ry, empty), brute_directed(x, y, empty)) << "case " << c;
    ASSERT_EQ(directed_hausdorff(ry, rx, empty), brute_directed(y, x, empty)) << "case " << c;
    ASSERT_EQ(directed_hausdorff(hx, hy, empty),
              brute_directed(brute_hole_class(x), brute_hole_class(y), empty))
        << "case " << c;
  }
  // The generator really produced the edge cases.
  EXPECT_GT(empty_cases, kCases / 20);
  EXPECT_GT(equal_cases, 100);
  EXPECT_GT(border_cases, kCases / 10);
}

TEST(RowDistance, EdgeCases) {
  const RunList none;
  const RunList one{{5, 5}};
  EXPECT_EQ(bish_row_distance(none, none, 10), 0);
  EXPECT_EQ(bish_row_distance(one, none, 10), 11);  // D_∅ = W + 1
  EXPECT_EQ(bish_row_distance(none, one, 10), 11);
  EXPECT_EQ(empty_line_distance(256), 257);
  EXPECT_EQ(directed_hausdorff(none, one, 99), 0);
  EXPECT_EQ(directed_hausdorff(one, none, 99), 99);
  // Single pixels: the hole terms equal the foreground term.
  EXPECT_EQ(bish_row_distance(RunList{{0, 0}}, RunList{{255, 255}}, 256), 255);
  // A one-pixel hole against a solid run: the foreground terms are 0 and 1, but the hole at 4 is
  // 4 from the nearest hole of the solid run (Hc(X) = {0, 4, 9}, Hc(Y) = {0, 9}).
  const RunList holed{{1, 3}, {5, 8}}, solid{{1, 8}};
  EXPECT_EQ(bish_row_distance(holed, solid, 10), 4);
  // A run touching both ends of the line has hole class {-1, W}.
  const RunList full{{0, 9}};
  EXPECT_EQ(holes_of(full), (RunList{{-1, -1}, {10, 10}}));
  EXPECT_EQ(bish_row_distance(full, full, 10), 0);
}

// For two single runs the distance is the lower bound max(|a - c|, |b - e|): the hole terms
// never exceed the foreground terms (slabs.cpp relies on this shortcut).
TEST(RowDistance, SingleRunsEqualTheLowerBound) {
  // Exhaustive on short lines.
  for (int w : {1, 2, 3, 5, 9, 16}) {
    for (int a = 0; a < w; ++a)
      for (int b = a; b < w; ++b)
        for (int c = 0; c < w; ++c)
          for (int e = c; e < w; ++e) {
            const RunList x{{std::int16_t(a), std::int16_t(b)}};
            const RunList y{{std::int16_t(c), std::int16_t(e)}};
            const int expected = std::max(std::abs(a - c), std::abs(b - e));
            ASSERT_EQ(brute_distance(expand(x), expand(y), w), expected);
            ASSERT_EQ(bish_row_distance(x, y, w), expected);
            ASSERT_EQ(row_distance_lower_bound(x, y, w), expected);
          }
  }
  // Random on wide lines.
  std::mt19937_64 rng(77);
  for (int k = 0; k < 5000; ++k) {
    const int w = random_width(rng);
    auto pick = [&](int lo) { return std::uniform_int_distribution<int>(lo, w - 1)(rng); };
    const int a = pick(0), b = pick(a), c = pick(0), e = pick(c);
    const RunList x{{std::int16_t(a), std::int16_t(b)}}, y{{std::int16_t(c), std::int16_t(e)}};
    ASSERT_EQ(brute_distance(expand(x), expand(y), w), std::max(std::abs(a - c), std::abs(b - e)));
  }
}

// Lines with more than 255 runs take the heap path of the two-argument overload.
TEST(RowDistance, ManyRunsUseTheHeapPath) {
  std::mt19937_64 rng(7);
  for (int c = 0; c < 50; ++c) {
    Positions x, y;
    for (int p = 0; p < 1200; p += 2) {
      if (std::uniform_int_distribution<int>(0, 20)(rng) != 0) x.push_back(p);
      if (std::uniform_int_distribution<int>(0, 20)(rng) != 0) y.push_back(p + (c % 2));
    }
    const RunList rx = runs_of(x), ry = runs_of(y);
    ASSERT_GT(rx.size(), 256u);
    ASSERT_EQ(bish_row_distance(rx, ry, 1201), brute_distance(x, y, 1201)) << "case " << c;
  }
}

// ----- metric properties and the lower bound ------------------------------------------------

TEST(RowDistance, PropertiesAndLowerBound) {
  std::mt19937_64 rng(99);
  constexpr int kCases = 100000;
  int triangles = 0;
  for (int c = 0; c < kCases; ++c) {
    const int w = random_width(rng);
    const RunList x = runs_of(random_line(rng, w)), y = runs_of(random_line(rng, w));
    const int dxy = bish_row_distance(x, y, w);
    ASSERT_EQ(dxy, bish_row_distance(y, x, w)) << "symmetry, case " << c;
    ASSERT_EQ(dxy == 0, x == y) << "identity, case " << c;
    ASSERT_GE(dxy, 0);
    ASSERT_LE(dxy, w + 1);
    // spec §8.2 Lemma 1; exact when a line is empty.
    const int lb = row_distance_lower_bound(x, y, w);
    ASSERT_LE(lb, dxy) << "lower bound, case " << c;
    if (x.empty() || y.empty()) {
      ASSERT_EQ(lb, dxy);
    }
    ASSERT_EQ(lb, row_distance_lower_bound(y, x, w));
    if (c % 10 == 0) {
      const RunList z = runs_of(random_line(rng, w));
      const int dyz = bish_row_distance(y, z, w), dxz = bish_row_distance(x, z, w);
      ASSERT_LE(dxz, dxy + dyz) << "triangle inequality, case " << c;
      ++triangles;
    }
  }
  EXPECT_EQ(triangles, kCases / 10);
}

// ----- the reference's values ---------------------------------------------------------------

TEST(RowDistance, ReferenceVectors) {
  const auto dir = test::bish_vectors_dir();
  if (!dir) GTEST_SKIP() << "../shared/data/bish-vectors not present: reference vectors skipped";
  std::ifstream in(*dir / "rows.tsv");
  ASSERT_TRUE(in) << "cannot open rows.tsv";
  std::string line;
  std::getline(in, line);
  ASSERT_EQ(line, "id\tkind\tW\tA\tB\tdist\tdist_q5");
  int rows = 0, q5_rows = 0, q5_empty = 0;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const std::vector<std::string> f = test::split_fields(line, '\t');
    ASSERT_EQ(f.size(), 7u) << line;
    const int w = std::stoi(f[2]);
    const RunList a = test::parse_runs(f[3]), b = test::parse_runs(f[4]);
    ASSERT_FALSE(a.empty() || b.empty()) << line;
    EXPECT_EQ(bish_row_distance(a, b, w), std::stoi(f[5])) << "dist, id " << f[0] << " " << f[1];
    EXPECT_EQ(brute_distance(expand(a), expand(b), w), std::stoi(f[5])) << "id " << f[0];
    // dist_q5: positions 0 and W-1 removed, exactly what make_run_image(drop_border) gives
    // for a one-line mask.
    auto drop_border = [w](const RunList& runs) {
      std::vector<std::uint8_t> pixels(std::size_t(w), 0);
      for (const auto& r : runs)
        for (int p = r.first; p <= r.last; ++p) pixels[std::size_t(p)] = 1;
      const RunImage image =
          make_run_image(MaskView{w, 1, pixels.data(), w}, Direction::rows, true);
      return RunList(image.line(0).begin(), image.line(0).end());
    };
    const RunList a5 = drop_border(a), b5 = drop_border(b);
    if (f[6] == "-") {
      EXPECT_TRUE(a5.empty() || b5.empty()) << "id " << f[0];
      ++q5_empty;
    } else {
      ASSERT_FALSE(a5.empty() || b5.empty()) << "id " << f[0];
      EXPECT_EQ(bish_row_distance(a5, b5, w), std::stoi(f[6])) << "dist_q5, id " << f[0];
      ++q5_rows;
    }
    ++rows;
  }
  EXPECT_EQ(rows, 2860);
  std::printf("rows.tsv: %d dist values and %d dist_q5 values checked (%d dist_q5 are '-')\n", rows,
              q5_rows, q5_empty);
}

// ----- hole_class and make_run_image --------------------------------------------------------

TEST(HoleClass, MatchesBruteForce) {
  std::mt19937_64 rng(31337);
  for (int c = 0; c < 20000; ++c) {
    const int w = random_width(rng);
    const Positions x = random_line(rng, w);
    const RunList runs = runs_of(x);
    RunList out(runs.size() + 1, partgrasp::Run{-7, -7});
    const std::size_t n = hole_class(runs, out);
    if (x.empty()) {
      ASSERT_EQ(n, 0u);
      continue;
    }
    ASSERT_EQ(n, runs.size() + 1);
    out.resize(n);
    // The brute-force hole set, as maximal intervals (single points -1 / W included).
    ASSERT_EQ(out, runs_of(brute_hole_class(x))) << "case " << c;
  }
  RunList runs{{2, 3}, {6, 6}};
  RunList small(2);
  EXPECT_THROW(hole_class(runs, small), std::invalid_argument);
}

// The runs of line i of `mask`, by the definition: the object positions of the line, borders
// excluded with drop_border.
RunList brute_line_runs(const std::vector<std::uint8_t>& pixels, int width, int height, int stride,
                        Direction direction, int i, bool drop_border) {
  const int length = direction == Direction::rows ? width : height;
  Positions x;
  for (int p = 0; p < length; ++p) {
    if (drop_border && (p == 0 || p == length - 1)) continue;
    const int r = direction == Direction::rows ? i : p, c = direction == Direction::rows ? p : i;
    if (pixels[std::size_t(r) * std::size_t(stride) + std::size_t(c)] != 0) x.push_back(p);
  }
  return runs_of(x);
}

TEST(RunImage, MatchesBruteForce) {
  std::mt19937_64 rng(4242);
  RunImage reused;  // the overload that reuses storage, fed images of changing sizes
  for (int c = 0; c < 400; ++c) {
    const int width = std::uniform_int_distribution<int>(1, c % 10 == 0 ? 3 : 300)(rng);
    const int height = std::uniform_int_distribution<int>(1, c % 10 == 1 ? 3 : 300)(rng);
    const int stride = width + std::uniform_int_distribution<int>(0, 5)(rng);
    const int density = std::uniform_int_distribution<int>(1, 9)(rng);
    std::vector<std::uint8_t> pixels(std::size_t(stride) * std::size_t(height));
    for (auto& p : pixels)
      p = std::uniform_int_distribution<int>(0, 9)(rng) < density ? std::uint8_t(1 + c % 200) : 0;
    // Padding past the width must never be read as object; fill it with object.
    for (int r = 0; r < height; ++r)
      for (int x = width; x < stride; ++x) pixels[std::size_t(r) * stride + std::size_t(x)] = 1;
    const MaskView mask{width, height, pixels.data(), stride};
    for (Direction direction : {Direction::rows, Direction::cols}) {
      for (bool drop_border : {false, true}) {
        const RunImage image = make_run_image(mask, direction, drop_border);
        make_run_image(mask, direction, drop_border, reused);
        const int lines = direction == Direction::rows ? height : width;
        ASSERT_EQ(image.direction, direction);
        ASSERT_EQ(image.lines, lines);
        ASSERT_EQ(image.length, direction == Direction::rows ? width : height);
        ASSERT_EQ(image.offsets.size(), std::size_t(lines) + 1);
        ASSERT_EQ(image.offsets.back(), image.runs.size());
        for (int i = 0; i < lines; ++i) {
          const RunList expected =
              brute_line_runs(pixels, width, height, stride, direction, i, drop_border);
          const RunList got(image.line(i).begin(), image.line(i).end());
          ASSERT_EQ(got, expected) << "case " << c << " line " << i;
          ASSERT_EQ(image.empty_line(i), expected.empty());
        }
        ASSERT_EQ(reused.runs, image.runs);
        ASSERT_EQ(reused.offsets, image.offsets);
        ASSERT_EQ(reused.lines, image.lines);
        ASSERT_EQ(reused.length, image.length);
      }
    }
  }
}

TEST(RunImage, EmptyAndInvalidImages) {
  const RunImage none = make_run_image(MaskView{0, 0, nullptr, 0}, Direction::rows, false);
  EXPECT_EQ(none.lines, 0);
  EXPECT_EQ(none.offsets.size(), 1u);
  std::vector<std::uint8_t> one{1};
  // A 1x1 object pixel is dropped as a border pixel with drop_border.
  EXPECT_EQ(make_run_image(MaskView{1, 1, one.data(), 1}, Direction::rows, false).runs.size(), 1u);
  EXPECT_EQ(make_run_image(MaskView{1, 1, one.data(), 1}, Direction::cols, true).runs.size(), 0u);
  EXPECT_THROW(make_run_image(MaskView{-1, 3, one.data(), 1}, Direction::rows, false),
               std::invalid_argument);
}

}  // namespace
}  // namespace partgrasp
