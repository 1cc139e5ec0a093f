// Slab decomposition (spec §2.3-2.4): the reference method against bish-vectors/slabs.tsv, the
// clean method against a plain O(N^2) statement of its rule, the topology method on hand-made
// masks, and the properties every slab set must have.
#include "partgrasp/kernels/slabs.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "partgrasp/kernels/row_distance.hpp"
#include "partgrasp/kernels/runs.hpp"
#include "slab_fixtures.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

// A run list (named so: inside a TEST body `Run` is testing::Test::Run).
using RunList = std::vector<partgrasp::Run>;

struct Mask {
  int width = 0, height = 0;
  std::vector<std::uint8_t> pixels;  // row-major, stride = width

  MaskView view() const { return {width, height, pixels.data(), width}; }
  void set(int r, int c) { pixels[std::size_t(r) * std::size_t(width) + std::size_t(c)] = 1; }
  bool at(int r, int c) const {
    return pixels[std::size_t(r) * std::size_t(width) + std::size_t(c)] != 0;
  }
};

Mask blank(int width, int height) {
  return {width, height, std::vector<std::uint8_t>(std::size_t(width) * std::size_t(height), 0)};
}

void fill_rect(Mask& m, int r0, int r1, int c0, int c1) {
  for (int r = r0; r <= r1; ++r)
    for (int c = c0; c <= c1; ++c) m.set(r, c);
}

struct Range {
  int start = 0, end = 0, rep = 0;
  friend bool operator==(const Range&, const Range&) = default;
};

std::ostream& operator<<(std::ostream& os, const Range& r) {
  return os << "[" << r.start << "," << r.end << " rep " << r.rep << "]";
}

std::vector<Range> ranges_of(const SlabSet& set) {
  std::vector<Range> out;
  for (const Slab& s : set.slabs) out.push_back({s.start, s.end, s.rep});
  return out;
}

std::string format_runs(std::span<const Run> runs) {
  std::string out;
  for (const Run& r : runs) {
    if (!out.empty()) out += ',';
    out += std::to_string(r.first) + "-" + std::to_string(r.last);
  }
  return out;
}

// ----- properties every slab set has ---------------------------------------------------------

// Slabs in line order, disjoint, inside [0, lines), each rep a non-empty line of its slab, and
// the stored line data equal to that line's runs and hole class.
void expect_valid_slab_set(const SlabSet& set, const RunImage& image, int target,
                           const std::string& where) {
  ASSERT_EQ(set.direction, image.direction) << where;
  ASSERT_EQ(set.lines, image.lines) << where;
  ASSERT_EQ(set.length, image.length) << where;
  ASSERT_LE(set.count(), target) << where;
  for (int k = 0; k < set.count(); ++k) {
    const Slab& s = set.slabs[std::size_t(k)];
    ASSERT_LE(0, s.start) << where << " slab " << k;
    ASSERT_LE(s.start, s.end) << where << " slab " << k;
    ASSERT_LT(s.end, image.lines) << where << " slab " << k;
    ASSERT_LE(s.start, s.rep) << where << " slab " << k;
    ASSERT_LE(s.rep, s.end) << where << " slab " << k;
    ASSERT_FALSE(image.empty_line(s.rep)) << where << " slab " << k;
    if (k > 0) {
      ASSERT_GT(s.start, set.slabs[std::size_t(k - 1)].end) << where << " slab " << k;
    }
    ASSERT_EQ(s.height(), s.end - s.start + 1);
    const std::span<const Run> rep_line = image.line(s.rep);
    const RunList runs(set.line(k).begin(), set.line(k).end());
    ASSERT_EQ(runs, RunList(rep_line.begin(), rep_line.end())) << where << " slab " << k;
    RunList holes(rep_line.size() + 1);
    holes.resize(hole_class(rep_line, holes));
    ASSERT_EQ(RunList(set.holes(k).begin(), set.holes(k).end()), holes) << where << " slab " << k;
    ASSERT_EQ(s.run_count, int(rep_line.size()));
    ASSERT_EQ(s.hole_count, int(rep_line.size()) + 1);
    ASSERT_EQ(s.first, rep_line.front().first);
    ASSERT_EQ(s.last, rep_line.back().last);
    int pixels = 0;
    for (const Run& r : rep_line) pixels += r.last - r.first + 1;
    ASSERT_EQ(s.pixels, pixels);
  }
}

// ----- the reference vectors -----------------------------------------------------------------

// masks/<name>.txt: line r is row r's object columns as a run list (spec: bish-vectors README).
Mask load_vector_mask(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  Mask m = blank(256, int(lines.size()));
  for (int r = 0; r < m.height; ++r) {
    if (lines[std::size_t(r)].empty()) continue;
    for (const std::string& part : test::split_fields(lines[std::size_t(r)], ',')) {
      const std::size_t dash = part.find('-');
      const int a = std::stoi(part.substr(0, dash)), b = std::stoi(part.substr(dash + 1));
      for (int c = a; c <= b; ++c) m.set(r, c);
    }
  }
  return m;
}

struct ExpectedSlab {
  int start, end, rep;
  std::string rep_line;
};
using SlabKey = std::tuple<int, int, std::string>;  // mask id, K, dir

TEST(SlabsReference, PersistenceMatchesReferenceVectors) {
  const auto dir = test::bish_vectors_dir();
  if (!dir) GTEST_SKIP() << "../shared/data/bish-vectors not present: reference vectors skipped";

  std::map<SlabKey, std::vector<ExpectedSlab>> expected;
  {
    std::ifstream in(*dir / "slabs.tsv");
    ASSERT_TRUE(in);
    std::string line;
    std::getline(in, line);
    ASSERT_EQ(line, "mask_id\tmask\tK\tdir\tk\tstart\tend\trep\trep_line");
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      const std::vector<std::string> f = test::split_fields(line, '\t');
      ASSERT_EQ(f.size(), 9u) << line;
      auto& list = expected[{std::stoi(f[0]), std::stoi(f[2]), f[3]}];
      ASSERT_EQ(std::stoi(f[4]), int(list.size())) << "slabs.tsv out of order: " << line;
      list.push_back({std::stoi(f[5]), std::stoi(f[6]), std::stoi(f[7]), f[8]});
    }
  }

  std::ifstream index(*dir / "masks" / "index.tsv");
  ASSERT_TRUE(index);
  std::string line;
  std::getline(index, line);
  int sets = 0, matching_sets = 0, slabs = 0, masks = 0;
  while (std::getline(index, line)) {
    if (line.empty()) continue;
    const std::vector<std::string> f = test::split_fields(line, '\t');
    const int id = std::stoi(f[0]);
    const std::string& name = f[1];
    const Mask mask = load_vector_mask(*dir / "masks" / (name + ".txt"));
    ++masks;
    for (int k_target : {5, 10}) {
      const SlabImage image = make_slab_image(mask.view(), k_target, /*drop_border=*/true);
      for (const std::string direction : {"rows", "cols"}) {
        const SlabSet& set = direction == "rows" ? image.rows : image.cols;
        const std::vector<ExpectedSlab>& want = expected[{id, k_target, direction}];
        const std::string where = name + " K=" + std::to_string(k_target) + " " + direction;
        const RunImage lines = make_run_image(
            mask.view(), direction == "rows" ? Direction::rows : Direction::cols, true);
        expect_valid_slab_set(set, lines, k_target, where);
        bool same = set.count() == int(want.size());
        for (int k = 0; same && k < set.count(); ++k) {
          const Slab& s = set.slabs[std::size_t(k)];
          const ExpectedSlab& e = want[std::size_t(k)];
          same = s.start == e.start && s.end == e.end && s.rep == e.rep &&
                 format_runs(set.line(k)) == e.rep_line;
        }
        ++sets;
        slabs += int(want.size());
        if (same) {
          ++matching_sets;
          continue;
        }
        std::ostringstream got, exp;
        for (const Slab& s : set.slabs)
          got << " [" << s.start << "," << s.end << " " << s.rep << "]";
        for (const ExpectedSlab& e : want)
          exp << " [" << e.start << "," << e.end << " " << e.rep << "]";
        ADD_FAILURE() << where << "\n  got     " << got.str() << "\n  expected" << exp.str();
      }
    }
  }
  EXPECT_EQ(masks, 69);
  EXPECT_EQ(sets, 276);
  EXPECT_EQ(slabs, 1414);
  EXPECT_EQ(matching_sets, sets);
  std::printf("slabs.tsv: %d of %d slab sets match (%d slabs, %d masks)\n", matching_sets, sets,
              slabs, masks);
}

// ----- random masks --------------------------------------------------------------------------

// Discs, rectangles, rings and combs, with empty bands cut through them now and then, so that
// lines change topology, gaps appear and objects touch the borders.
Mask random_mask(std::mt19937_64& rng) {
  auto uniform = [&rng](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
  const int w = uniform(0, 3) == 0 ? uniform(3, 40) : uniform(40, 256);
  const int h = uniform(0, 3) == 0 ? uniform(3, 40) : uniform(40, 256);
  Mask m = blank(w, h);
  const int shapes = uniform(1, 6);
  for (int s = 0; s < shapes; ++s) {
    const int cr = uniform(0, h - 1), cc = uniform(0, w - 1);
    const int radius = uniform(1, std::max(1, std::min(w, h) / 2));
    switch (uniform(0, 3)) {
      case 0:  // disc
        for (int r = 0; r < h; ++r)
          for (int c = 0; c < w; ++c)
            if ((r - cr) * (r - cr) + (c - cc) * (c - cc) <= radius * radius) m.set(r, c);
        break;
      case 1:  // rectangle
        fill_rect(m, std::max(0, cr - radius), std::min(h - 1, cr + uniform(0, radius)),
                  std::max(0, cc - uniform(0, radius)), std::min(w - 1, cc + radius));
        break;
      case 2: {  // ring
        const int inner = uniform(0, radius);
        for (int r = 0; r < h; ++r)
          for (int c = 0; c < w; ++c) {
            const int d2 = (r - cr) * (r - cr) + (c - cc) * (c - cc);
            if (d2 <= radius * radius && d2 > inner * inner) m.set(r, c);
          }
        break;
      }
      default: {  // comb: 1-px teeth
        const int step = uniform(2, 4);
        for (int r = std::max(0, cr - radius); r <= std::min(h - 1, cr + radius); ++r)
          for (int c = std::max(0, cc - radius); c <= std::min(w - 1, cc + radius); c += step)
            m.set(r, c);
        break;
      }
    }
  }
  if (uniform(0, 2) == 0) {  // an empty band of rows
    const int r0 = uniform(0, h - 1), r1 = std::min(h - 1, r0 + uniform(0, h / 4));
    for (int r = r0; r <= r1; ++r)
      for (int c = 0; c < w; ++c) m.pixels[std::size_t(r) * std::size_t(w) + std::size_t(c)] = 0;
  }
  if (uniform(0, 2) == 0) {  // an empty band of columns
    const int c0 = uniform(0, w - 1), c1 = std::min(w - 1, c0 + uniform(0, w / 4));
    for (int r = 0; r < h; ++r)
      for (int c = c0; c <= c1; ++c) m.pixels[std::size_t(r) * std::size_t(w) + std::size_t(c)] = 0;
  }
  return m;
}

// |V| of spec §2.3 step 1 and the number of non-empty lines.
int adjacent_pairs(const RunImage& image) {
  int n = 0;
  for (int i = 1; i < image.lines; ++i) n += !image.empty_line(i) && !image.empty_line(i - 1);
  return n;
}
int non_empty_lines(const RunImage& image) {
  int n = 0;
  for (int i = 0; i < image.lines; ++i) n += !image.empty_line(i);
  return n;
}

// ----- persistence_clean against a plain statement of its rule --------------------------------

// The clean rule of slabs.cpp written as plainly as possible: a vector of live nodes, a linear
// scan for the node to merge, erase on merge. O(N^2).
std::vector<Range> brute_persistence_clean(const RunImage& image, int target, int small_lines) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  auto d = [&](int a, int b) {
    return bish_row_distance(image.line(a), image.line(b), image.length);
  };
  auto weighted = [&](int a, int b) { return std::sqrt(double(std::abs(a - b)) + 1.0) * d(a, b); };
  auto nearest_to_middle = [&](int start, int end) {
    const int mid = (start + end) / 2;
    int best = -1;
    for (int i = start; i <= end; ++i)
      if (!image.empty_line(i) && (best < 0 || std::abs(i - mid) < std::abs(best - mid))) best = i;
    return best;
  };
  struct Node {
    int id, start, end, rep;
    double up, down;
    double min() const { return std::min(up, down); }
  };
  std::vector<int> v;
  for (int i = 1; i < image.lines; ++i)
    if (!image.empty_line(i) && !image.empty_line(i - 1)) v.push_back(i);
  std::vector<Node> nodes;
  for (int k = 0; k < int(v.size()); ++k) {
    const int start = k == 0 ? v[0] - 1 : v[k];
    nodes.push_back({k, start, v[k], start, inf, inf});
  }
  // Adjacent lines: δ; across a gap: the weighted rep-to-rep distance.
  for (std::size_t k = 0; k + 1 < nodes.size(); ++k) {
    const double edge =
        v[k + 1] == v[k] + 1 ? double(d(v[k + 1], v[k])) : weighted(nodes[k + 1].rep, nodes[k].rep);
    nodes[k].down = nodes[k + 1].up = edge;
  }
  auto merge = [&](std::size_t i) {
    const bool into_upper = nodes[i].up < nodes[i].down;
    if (!into_upper && i + 1 == nodes.size()) return;  // a lone node
    const std::size_t j = into_upper ? i - 1 : i + 1;
    nodes[j].start = std::min(nodes[j].start, nodes[i].start);
    nodes[j].end = std::max(nodes[j].end, nodes[i].end);
    nodes[j].rep = nearest_to_middle(nodes[j].start, nodes[j].end);
    nodes.erase(nodes.begin() + std::ptrdiff_t(i));
    const std::size_t s = into_upper ? j : i;  // the survivor's new position
    nodes[s].up = s > 0 ? weighted(nodes[s].rep, nodes[s - 1].rep) : inf;
    if (s > 0) nodes[s - 1].down = nodes[s].up;
    nodes[s].down = s + 1 < nodes.size() ? weighted(nodes[s].rep, nodes[s + 1].rep) : inf;
    if (s + 1 < nodes.size()) nodes[s + 1].up = nodes[s].down;
  };
  while (int(nodes.size()) > target) {
    std::size_t best = 0;
    for (std::size_t i = 1; i < nodes.size(); ++i)
      if (nodes[i].min() < nodes[best].min()) best = i;
    if (nodes[best].min() == inf) break;
    merge(best);
  }
  if (small_lines > 0) {
    std::vector<Node> order = nodes;
    std::stable_sort(order.begin(), order.end(),
                     [](const Node& a, const Node& b) { return a.min() < b.min(); });
    for (const Node& visit : order) {
      const auto it =
          std::find_if(nodes.begin(), nodes.end(), [&](const Node& n) { return n.id == visit.id; });
      if (it == nodes.end() || it->end - it->start + 1 > small_lines) continue;
      merge(std::size_t(it - nodes.begin()));
    }
  }
  std::vector<Range> out;
  for (const Node& n : nodes) out.push_back({n.start, n.end, n.rep});
  return out;
}

TEST(SlabsClean, MatchesPlainStatementOfTheRule) {
  std::mt19937_64 rng(5150);
  int cases = 0, with_gaps = 0, cleaned = 0;
  for (int c = 0; c < 300; ++c) {
    const Mask mask = random_mask(rng);
    for (Direction direction : {Direction::rows, Direction::cols}) {
      const bool drop_border = c % 2 == 0;
      const RunImage image = make_run_image(mask.view(), direction, drop_border);
      for (int target : {1, 2, 5, 10, 20, kMaxSlabs}) {
        for (int small : {0, 8}) {
          SlabOptions options;
          options.method = SlabMethod::persistence_clean;
          options.small_slab_lines = small;
          const SlabSet set = make_slabs(image, target, options);
          const std::string where = "case " + std::to_string(c) + " K=" + std::to_string(target) +
                                    " small=" + std::to_string(small);
          expect_valid_slab_set(set, image, target, where);
          ASSERT_EQ(ranges_of(set), brute_persistence_clean(image, target, small)) << where;
          const int n = adjacent_pairs(image);
          if (small == 0) {
            ASSERT_EQ(set.count(), std::min(target, n)) << where;
          }
          cleaned += small > 0 && set.count() < std::min(target, n);
          ++cases;
        }
      }
      with_gaps += adjacent_pairs(image) + 1 < non_empty_lines(image);
    }
  }
  EXPECT_EQ(cases, 300 * 2 * 6 * 2);
  EXPECT_GT(with_gaps, 50);  // the masks exercise merges across empty lines
  EXPECT_GT(cleaned, 50);    // and the small-slab clean-up
}

// The clean method has no vanishing slab: every object line of the last block stays covered.
TEST(SlabsClean, FullImageKeepsEveryLine) {
  Mask mask = blank(64, 64);
  fill_rect(mask, 0, 63, 0, 63);
  SlabOptions options;
  options.method = SlabMethod::persistence_clean;
  for (int target : {1, 5, 10}) {
    const SlabImage image = make_slab_image(mask.view(), target, /*drop_border=*/true, options);
    for (const SlabSet* set : {&image.rows, &image.cols}) {
      ASSERT_GE(set->count(), 1);
      // With drop_border every line still holds positions 1..62: all 64 lines are covered.
      EXPECT_EQ(set->slabs.front().start, 0);
      EXPECT_EQ(set->slabs.back().end, 63);
      for (int k = 1; k < set->count(); ++k)
        EXPECT_EQ(set->slabs[std::size_t(k)].start, set->slabs[std::size_t(k - 1)].end + 1);
    }
  }
}

// ----- properties of all three methods -------------------------------------------------------

TEST(Slabs, PropertiesOnRandomMasks) {
  std::mt19937_64 rng(8086);
  int sets = 0, compat_below_target = 0;
  for (int c = 0; c < 200; ++c) {
    const Mask mask = random_mask(rng);
    const bool drop_border = c % 3 != 0;
    for (SlabMethod method :
         {SlabMethod::persistence, SlabMethod::persistence_clean, SlabMethod::topology}) {
      for (int target : {1, 3, 5, 10, 20}) {
        for (int small : {0, 8}) {
          SlabOptions options;
          options.method = method;
          options.small_slab_lines = small;
          if (c % 5 == 0) options.k_over = 10;  // the over-segmentation rule, for targets >= 10
          const SlabImage image = make_slab_image(mask.view(), target, drop_border, options);
          for (Direction direction : {Direction::rows, Direction::cols}) {
            const RunImage lines = make_run_image(mask.view(), direction, drop_border);
            const SlabSet& set = direction == Direction::rows ? image.rows : image.cols;
            const std::string where = "case " + std::to_string(c) + " method " +
                                      std::to_string(int(method)) + " K=" + std::to_string(target);
            expect_valid_slab_set(set, lines, target, where);
            // make_slab_image is make_run_image + make_slabs.
            ASSERT_EQ(ranges_of(set), ranges_of(make_slabs(lines, target, options))) << where;
            const int n = adjacent_pairs(lines);
            switch (method) {
              case SlabMethod::persistence:
                ASSERT_LE(set.count(), std::min(target, n)) << where;
                compat_below_target += set.count() < std::min(target, n);
                break;
              case SlabMethod::persistence_clean:
                if (small == 0) {
                  ASSERT_EQ(set.count(), std::min(target, n)) << where;
                }
                break;
              case SlabMethod::topology:
                ASSERT_EQ(set.count(), std::min(target, non_empty_lines(lines))) << where;
                break;
            }
            ++sets;
          }
        }
      }
    }
  }
  EXPECT_EQ(sets, 200 * 3 * 5 * 2 * 2);
  EXPECT_GT(compat_below_target, 0);  // Q7: the reference method can end below the target
}

// Reading the columns bottom-up (the reference's mirrored frame) gives the same slabs: the
// distance is invariant to reversing the positions (spec §2.6).
TEST(Slabs, ColumnsAreInvariantToTheMirror) {
  std::mt19937_64 rng(1234);
  for (int c = 0; c < 60; ++c) {
    const Mask mask = random_mask(rng);
    Mask flipped = blank(mask.width, mask.height);
    for (int r = 0; r < mask.height; ++r)
      for (int col = 0; col < mask.width; ++col)
        if (mask.at(r, col)) flipped.set(mask.height - 1 - r, col);
    for (SlabMethod method :
         {SlabMethod::persistence, SlabMethod::persistence_clean, SlabMethod::topology}) {
      SlabOptions options;
      options.method = method;
      const SlabImage a = make_slab_image(mask.view(), 5, true, options);
      const SlabImage b = make_slab_image(flipped.view(), 5, true, options);
      ASSERT_EQ(ranges_of(a.cols), ranges_of(b.cols)) << "case " << c;
    }
  }
}

TEST(Slabs, NoAdjacentObjectLinesMeansNoPersistenceSlabs) {
  Mask mask = blank(32, 32);
  for (int r = 2; r < 30; r += 2) fill_rect(mask, r, r, 4, 20);  // every other row
  for (SlabMethod method : {SlabMethod::persistence, SlabMethod::persistence_clean}) {
    SlabOptions options;
    options.method = method;
    const SlabImage image = make_slab_image(mask.view(), 5, false, options);
    EXPECT_EQ(image.rows.count(), 0);
    EXPECT_GT(image.cols.count(), 0);
  }
  const SlabImage blank_image = make_slab_image(blank(16, 16).view(), 5, false);
  EXPECT_EQ(blank_image.rows.count(), 0);
  EXPECT_EQ(blank_image.cols.count(), 0);
  EXPECT_TRUE(blank_image.rows.runs.empty());
}

// Q7 on a hand-made mask: a bar of 3..8 rows has no row slabs after the clean-up, 9 rows one.
TEST(SlabsReference, ShortBarsVanish) {
  for (int rows = 3; rows <= 9; ++rows) {
    Mask mask = blank(64, 64);
    fill_rect(mask, 20, 20 + rows - 1, 10, 50);
    const SlabImage image = make_slab_image(mask.view(), 5, true);
    EXPECT_EQ(image.rows.count(), rows <= 8 ? 0 : 1) << rows << " rows";  // bish-vectors README
    SlabOptions no_cleanup;
    no_cleanup.small_slab_lines = 0;
    EXPECT_GE(make_slab_image(mask.view(), 5, true, no_cleanup).rows.count(), 1) << rows;
  }
}

// ----- topology: hand-made masks --------------------------------------------------------------

// A square ring: rows 2-5 one run, rows 6-13 two runs, rows 14-17 one run.
Mask square_ring() {
  Mask m = blank(20, 20);
  fill_rect(m, 2, 17, 2, 17);
  for (int r = 6; r <= 13; ++r)
    for (int c = 6; c <= 13; ++c) m.pixels[std::size_t(r) * 20 + std::size_t(c)] = 0;
  return m;
}

SlabSet topology_slabs(const Mask& mask, Direction direction, int target) {
  SlabOptions options;
  options.method = SlabMethod::topology;
  return make_slabs(make_run_image(mask.view(), direction, false), target, options);
}

TEST(SlabsTopology, RingHasThreeBlocks) {
  const Mask ring = square_ring();
  for (Direction direction : {Direction::rows, Direction::cols}) {
    EXPECT_EQ(ranges_of(topology_slabs(ring, direction, 3)),
              (std::vector<Range>{{2, 5, 3}, {6, 13, 9}, {14, 17, 15}}));
    // Fewer blocks than the target: split the tallest, the upper on ties, at its middle line.
    EXPECT_EQ(ranges_of(topology_slabs(ring, direction, 4)),
              (std::vector<Range>{{2, 5, 3}, {6, 9, 7}, {10, 13, 11}, {14, 17, 15}}));
    EXPECT_EQ(ranges_of(topology_slabs(ring, direction, 5)),
              (std::vector<Range>{{2, 3, 2}, {4, 5, 4}, {6, 9, 7}, {10, 13, 11}, {14, 17, 15}}));
    // More blocks than the target: both persistences are sqrt(7) * 8 (the hole [6, 13] is 8 from
    // the solid row's holes {1, 18}); the first node on the tie merges down.
    EXPECT_EQ(ranges_of(topology_slabs(ring, direction, 2)),
              (std::vector<Range>{{2, 13, 7}, {14, 17, 15}}));
    EXPECT_EQ(ranges_of(topology_slabs(ring, direction, 1)), (std::vector<Range>{{2, 17, 9}}));
  }
}

TEST(SlabsTopology, BlocksAcrossEmptyLines) {
  Mask m = blank(16, 16);
  fill_rect(m, 2, 5, 3, 10);
  fill_rect(m, 10, 13, 3, 10);
  EXPECT_EQ(ranges_of(topology_slabs(m, Direction::rows, 2)),
            (std::vector<Range>{{2, 5, 3}, {10, 13, 11}}));
  // The merge takes the hull; the middle line 7 and its neighbours are empty, 5 is nearest.
  EXPECT_EQ(ranges_of(topology_slabs(m, Direction::rows, 1)), (std::vector<Range>{{2, 13, 5}}));
  EXPECT_EQ(ranges_of(topology_slabs(m, Direction::rows, 4)),
            (std::vector<Range>{{2, 3, 2}, {4, 5, 4}, {10, 11, 10}, {12, 13, 12}}));
  // Columns 3-10 have two runs each: one block.
  EXPECT_EQ(ranges_of(topology_slabs(m, Direction::cols, 1)), (std::vector<Range>{{3, 10, 6}}));
}

TEST(SlabsTopology, SplitsStopAtOneLine) {
  Mask m = blank(16, 16);
  fill_rect(m, 4, 6, 2, 12);
  EXPECT_EQ(ranges_of(topology_slabs(m, Direction::rows, 10)),
            (std::vector<Range>{{4, 4, 4}, {5, 5, 5}, {6, 6, 6}}));
  // A single line is a block of its own.
  Mask line = blank(16, 16);
  fill_rect(line, 7, 7, 2, 12);
  EXPECT_EQ(ranges_of(topology_slabs(line, Direction::rows, 5)), (std::vector<Range>{{7, 7, 7}}));
}

// ----- invalid targets --------------------------------------------------------------------------

TEST(Slabs, InvalidTargetThrows) {
  const Mask ring = square_ring();
  const RunImage image = make_run_image(ring.view(), Direction::rows, false);
  for (SlabMethod method :
       {SlabMethod::persistence, SlabMethod::persistence_clean, SlabMethod::topology}) {
    SlabOptions options;
    options.method = method;
    for (int target : {0, -1, kMaxSlabs + 1, 1000}) {
      EXPECT_THROW(make_slabs(image, target, options), std::invalid_argument) << target;
      EXPECT_THROW(make_slab_image(ring.view(), target, false, options), std::invalid_argument);
    }
    EXPECT_NO_THROW(make_slabs(image, 1, options));
    EXPECT_NO_THROW(make_slabs(image, kMaxSlabs, options));
  }
}

}  // namespace
}  // namespace partgrasp
