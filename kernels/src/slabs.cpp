// Slab decomposition (spec §2.3-2.4, quirk Q7).
//
// Three methods share the output stage (fill_slab_set) and the per-line hole classes
// (LineTable). The reference method (persistence) is a faithful re-statement of the reference's
// node array, stale values and index clamps included, because the vectors in
// bish-vectors/slabs.tsv depend on them; persistence_clean and topology are written plainly.
#include "partgrasp/kernels/slabs.hpp"

#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "partgrasp/kernels/row_distance.hpp"

namespace partgrasp {

namespace {

// The runs and hole classes of every line of a RunImage, so each distance costs only the sweep.
// Line i's hole class lives at holes[offsets[i] + i] (a non-empty line has runs + 1 holes).
class LineTable {
 public:
  explicit LineTable(const RunImage& image) : image_(image) {
    holes_.resize(image.runs.size() + std::size_t(image.lines));
    for (int i = 0; i < image.lines; ++i)
      hole_class(image.line(i),
                 std::span<Run>(holes_.data() + hole_begin(i), image.line(i).size() + 1));
  }
  int lines() const { return image_.lines; }
  bool empty(int i) const { return image_.empty_line(i); }
  std::span<const Run> runs(int i) const { return image_.line(i); }
  std::span<const Run> holes(int i) const {
    return {holes_.data() + hole_begin(i), empty(i) ? 0 : runs(i).size() + 1};
  }
  // spec §2.2: d(R_a, R_b). Most lines of a silhouette are one run, and for two single runs
  // [a, b] and [c, e] the distance is max(|a - c|, |b - e|): the foreground terms give exactly
  // that, and each hole point (a - 1 or b + 1) is within |a - c| or |b - e| of its counterpart
  // (c - 1 or e + 1), so the hole terms never exceed it (the row distance tests check this
  // identity against the brute force).
  int distance(int a, int b) const {
    const std::span<const Run> x = runs(a), y = runs(b);
    if (x.size() == 1 && y.size() == 1)
      return std::max(std::abs(x[0].first - y[0].first), std::abs(x[0].last - y[0].last));
    return bish_row_distance(x, holes(a), y, holes(b), image_.length);
  }
  // spec §2.3 step 3: the non-empty line of [start, end] nearest to floor((start + end) / 2),
  // the upper (lower index) one on ties; -1 if the range has none.
  int nearest_non_empty_to_middle(int start, int end) const {
    const int mid = (start + end) / 2;  // start >= 0: truncation is floor
    for (int offset = 0; mid - offset >= start || mid + offset <= end; ++offset) {
      if (mid - offset >= start && !empty(mid - offset)) return mid - offset;
      if (mid + offset <= end && !empty(mid + offset)) return mid + offset;
    }
    return -1;
  }

 private:
  std::size_t hole_begin(int i) const { return image_.offsets[i] + std::size_t(i); }
  const RunImage& image_;
  std::vector<Run> holes_;
};

// A tournament tree over per-node keys: argmin() is the first index holding the smallest key,
// which is what a linear scan with a strict `<` returns (the reference's findMinNode). Building
// costs O(N) and a batch update O(log N), so N - K merges cost O(N log N) instead of the
// reference's O(N^2).
template <typename Key>
class MinTree {
 public:
  explicit MinTree(int n) : leaves_(1) {
    while (leaves_ < n) leaves_ *= 2;
    keys_.assign(std::size_t(leaves_), std::numeric_limits<Key>::infinity());
    winner_.resize(std::size_t(2 * leaves_));
  }
  // Sets a key without repairing the tree; call rebuild() or repair() afterwards.
  void set_key(int i, Key key) { keys_[std::size_t(i)] = key; }
  void rebuild() {
    for (int i = 0; i < leaves_; ++i) winner_[std::size_t(leaves_ + i)] = i;
    for (int v = leaves_ - 1; v >= 1; --v) winner_[std::size_t(v)] = play(v);
  }
  // Repairs the paths above the given leaves, whose keys changed (-1 entries are ignored).
  // Leaves are repaired one after another, each path stopping where its winner stays the same
  // index and that index is not the leaf itself: above that point nothing reads its key.
  template <std::size_t N>
  void repair(const std::array<int, N>& changed) {
    for (int i : changed) {
      if (i < 0) continue;
      for (int v = (leaves_ + i) / 2; v >= 1; v /= 2) {
        const int before = winner_[std::size_t(v)];
        winner_[std::size_t(v)] = play(v);
        if (winner_[std::size_t(v)] == before && before != i) break;
      }
    }
  }
  int argmin() const { return winner_[1]; }
  Key min_key() const { return keys_[std::size_t(winner_[1])]; }

 private:
  // The left child covers lower indices, so `<=` keeps the first index on ties.
  int play(int v) const {
    const int a = winner_[std::size_t(2 * v)], b = winner_[std::size_t(2 * v + 1)];
    return keys_[std::size_t(a)] <= keys_[std::size_t(b)] ? a : b;
  }
  int leaves_;
  std::vector<Key> keys_;
  std::vector<int> winner_;
};

struct LineRange {
  int start = 0, end = 0, rep = 0;
};

// spec §2.3 step 1: V = { i in [1, lines-1] : R_i and R_(i-1) non-empty }.
std::vector<int> adjacent_non_empty_lines(const LineTable& table) {
  std::vector<int> v;
  for (int i = 1; i < table.lines(); ++i)
    if (!table.empty(i) && !table.empty(i - 1)) v.push_back(i);
  return v;
}

// ---------------------------------------------------------------------------------------------
// SlabMethod::persistence: the reference (ref: HausdorffImageSimplify.cpp linkage, mergeNodes,
// mergeTwoNodes), spec §2.3 "Persistence method (ref)" and Q7.
//
// Persistences are single-precision floats, as in the reference: a merged persistence is
// float(sqrt(float(|rep - rep_nb + 1|))) * float(d), and the comparisons that pick and direct a
// merge see float rounding, ties included. FLT_MAX stands for +infinity, and a node whose min is
// FLT_MAX is never picked (the reference's strict `<` against an initial FLT_MAX).
//
// Rules that the spec text leaves implicit, read from the reference's code. Against slabs.tsv
// (276 slab sets) each of these matters: the weight |Δ + 1| (86 sets match with |Δ| + 1), node 0
// starting at v_0 - 1 (0 match without), missing down = 0 (272 with +inf), the +inf override
// toward index 0 (259 without), ties going down (270 with ties up), the first node on equal
// minima (96 with the last), the stable step-4 order (250 in index order) and the vanishing last
// slab (272 without). The vectors do not tell float from double, nor test the override toward
// the array's last node; both are kept as in the reference.
// - Neighbours are found by scanning for unmerged nodes and the scans are clamped: `up` and
//   `up_prev` to index 0, `below` to the last index of the array (which may be the node itself or
//   an already merged node); `below_next` is scanned from the unclamped `below`. A node merged
//   "down" into a clamped `below` marks itself merged and writes its range onto a node that is
//   already gone, so the last slab vanishes (syn_full, syn_comb cols). Merging "up" into a
//   clamped, already merged node 0 loses both.
// - Merging up: the survivor is `up`; its rep is recomputed, its persistence toward `up_prev` is
//   recomputed only if up > 0 (else +inf) and toward `below` only if below is not the last index
//   of the array (else +inf, and below's own up-persistence is left stale). Its end becomes the
//   merged node's end; its start is kept.
// - Merging down: the survivor is `below`; its persistence toward `up` is recomputed only if
//   up > 0 (else +inf, and node 0's down-persistence is left stale), and toward `below_next`
//   only if below is not the last index and below_next exists (else +inf). Its start becomes the
//   merged node's start.
// - The rep is computed from min/max of the two nodes' start/end, even when the survivor is a
//   clamped node that was already merged.
// - Heights: the reference's `height` field (used only by the k_over rule) starts at 1 for every
//   node, node 0 included although it spans two lines.
// - Step 4 runs on the compacted array of the nodes that survived step 3, so "index 0" and "the
//   last index" refer to that array; the visiting order is the stable ascending order of min
//   persistence at the start of step 4 (a bubble sort in the reference), and each node's height
//   end - start + 1 is read when it is visited.
// - If no node can be picked in step 3 the reference loops forever (Decision here): when k_over
//   made every live node too tall, the height limit is dropped for the remaining merges; when
//   every live min is +inf (only reachable through the overrides), the merging stops, and only
//   then can more than `target` slabs remain.
// ---------------------------------------------------------------------------------------------

constexpr float kRefInfinity = FLT_MAX;

struct RefNode {
  int start = 0, end = 0, rep = 0;
  int height = 1;
  float up = 0.f, down = 0.f, min = 0.f;
  bool merged = false;
};

float ref_min(const RefNode& n) {
  return n.up > n.down ? n.down : n.up;
}

// Q7: the length weight is sqrt(|rep - rep_nb + 1|), the +1 inside the absolute value.
float ref_persistence(const LineTable& table, int rep, int rep_neighbour) {
  const float length_weight = std::sqrt(float(std::abs(rep - rep_neighbour + 1)));
  return length_weight * float(table.distance(rep, rep_neighbour));
}

// Indices whose fields a merge may have written; the caller refreshes them in its MinTree.
using Touched = std::array<int, 5>;

// The unmerged nodes as a doubly linked list, so that the reference's scans for the nearest
// unmerged neighbour (O(N) each, O(N^2) in all when a run of merged nodes builds up) cost O(1).
// -1: no such node.
struct RefLinks {
  std::vector<int> prev, next;
  explicit RefLinks(int n) : prev(std::size_t(n)), next(std::size_t(n)) {
    for (int i = 0; i < n; ++i) {
      prev[std::size_t(i)] = i - 1;
      next[std::size_t(i)] = i + 1 < n ? i + 1 : -1;
    }
  }
  void unlink(int i) {
    const int p = prev[std::size_t(i)], q = next[std::size_t(i)];
    if (p >= 0) next[std::size_t(p)] = q;
    if (q >= 0) prev[std::size_t(q)] = p;
  }
};

// ref: mergeTwoNodes; `index` is unmerged.
Touched ref_merge_two(std::vector<RefNode>& nodes, RefLinks& links, int index,
                      const LineTable& table) {
  const int n = int(nodes.size());
  // The reference scans for unmerged nodes and clamps: up and up_prev to 0, below to n - 1;
  // below_next is scanned from the unclamped below (n when there is none).
  const int up_unclamped = links.prev[std::size_t(index)];
  const int up = std::max(up_unclamped, 0);
  const int up_prev = std::max(up_unclamped >= 0 ? links.prev[std::size_t(up_unclamped)] : -1, 0);
  const int below_unclamped =
      links.next[std::size_t(index)] >= 0 ? links.next[std::size_t(index)] : n;
  int below_next = n + 1;
  if (below_unclamped < n)
    below_next = links.next[std::size_t(below_unclamped)] >= 0
                     ? links.next[std::size_t(below_unclamped)]
                     : n;
  // May be `index` itself, or a merged node: the Q7 vanishing slab.
  const int below = std::min(below_unclamped, n - 1);

  RefNode& self = nodes[index];
  const bool into_upper = self.up < self.down;  // a tie goes down
  const RefNode& other = nodes[into_upper ? up : below];
  const int start = std::min(other.start, self.start);
  const int end = std::max(other.end, self.end);
  // The reference scans outward from the middle; start and end are always non-empty lines, so
  // the scan stays inside [start, end] and finds the nearest, the upper one on ties.
  const int rep = table.nearest_non_empty_to_middle(start, end);

  if (into_upper) {
    RefNode& survivor = nodes[up];
    survivor.rep = rep;
    if (up > 0) {  // the reference also tests up_prev >= 0, always true after the clamp
      survivor.up = ref_persistence(table, rep, nodes[up_prev].rep);
      nodes[up_prev].down = survivor.up;
      nodes[up_prev].min = ref_min(nodes[up_prev]);
    } else {
      survivor.up = kRefInfinity;
    }
    if (below < n - 1) {
      survivor.down = ref_persistence(table, rep, nodes[below].rep);
      nodes[below].up = survivor.down;
      nodes[below].min = ref_min(nodes[below]);
    } else {
      survivor.down = kRefInfinity;  // Q7 override: the next node is the array's last
    }
    survivor.min = ref_min(survivor);
    survivor.end = self.end;
    survivor.height = survivor.end - survivor.start + 1;
    self.merged = true;
  } else {
    self.merged = true;
    RefNode& survivor = nodes[below];
    survivor.rep = rep;
    if (up > 0) {
      survivor.up = ref_persistence(table, rep, nodes[up].rep);
      nodes[up].down = survivor.up;
      nodes[up].min = ref_min(nodes[up]);
    } else {
      survivor.up = kRefInfinity;  // Q7 override: the previous node has index 0
    }
    if (below < n - 1 && below_next < n) {
      survivor.down = ref_persistence(table, rep, nodes[below_next].rep);
      nodes[below_next].up = survivor.down;
      nodes[below_next].min = ref_min(nodes[below_next]);
    } else {
      survivor.down = kRefInfinity;
    }
    survivor.min = ref_min(survivor);
    survivor.start = self.start;
    survivor.height = survivor.end - survivor.start + 1;
  }
  links.unlink(index);  // both branches mark `index` merged
  return {index, up, up_prev, below, std::min(below_next, n - 1)};
}

std::vector<RefNode> ref_compact(const std::vector<RefNode>& nodes) {
  std::vector<RefNode> live;
  live.reserve(nodes.size());
  for (const RefNode& node : nodes)
    if (!node.merged) live.push_back(node);
  return live;
}

std::vector<LineRange> persistence_ref(const LineTable& table, int target,
                                       const SlabOptions& options) {
  // spec §2.3 steps 1-2 (ref: computeRCDists, constructInitialNodes).
  const std::vector<int> v = adjacent_non_empty_lines(table);
  const int n = int(v.size());
  if (n == 0) return {};
  std::vector<float> delta(v.size());  // δ(v_k) = d(R_(v_k), R_(v_k - 1))
  for (int k = 0; k < n; ++k) delta[std::size_t(k)] = float(table.distance(v[k], v[k] - 1));

  std::vector<RefNode> nodes(v.size());
  for (int k = 0; k < n; ++k) {
    RefNode& node = nodes[std::size_t(k)];
    node.start = node.end = v[k];
    if (k == 0) node.start = v[0] - 1;
    node.rep = node.start;
    // Q7: down_k = δ(v_k + 1), 0 where v_k + 1 is not in V (the map's default value).
    const bool next_adjacent = k + 1 < n && v[k + 1] == v[k] + 1;
    node.down = next_adjacent ? delta[std::size_t(k + 1)] : 0.f;
    node.up = k == 0 ? kRefInfinity : delta[std::size_t(k)];
  }
  // With a single node, the reference's "last node" rule is not applied (node 0 keeps down = 0).
  if (n > 1) nodes.back().down = kRefInfinity;
  for (RefNode& node : nodes) node.min = ref_min(node);

  // spec §2.3 step 3 (ref: linkage, findMinNode). The optional over-segmentation rule only lets
  // nodes at most max_lines_over tall be picked.
  bool over_segment = options.k_over > 0 && target >= options.k_over;
  auto key = [&](const RefNode& node) {
    if (node.merged || (over_segment && node.height > options.max_lines_over))
      return std::numeric_limits<float>::infinity();
    return node.min;
  };
  RefLinks links(n);
  MinTree<float> pick(n);
  auto refresh_all = [&] {
    for (int k = 0; k < n; ++k) pick.set_key(k, key(nodes[std::size_t(k)]));
    pick.rebuild();
  };
  refresh_all();
  for (int merges = 0; merges < n - target; ++merges) {
    if (!(pick.min_key() < kRefInfinity) && over_segment) {
      over_segment = false;  // every live node is too tall: the reference would loop forever
      refresh_all();
    }
    if (!(pick.min_key() < kRefInfinity)) break;  // likewise
    const Touched touched = ref_merge_two(nodes, links, pick.argmin(), table);
    for (int i : touched) pick.set_key(i, key(nodes[std::size_t(i)]));
    pick.repair(touched);
  }

  // spec §2.3 step 4 (ref: mergeNodes), on the compacted node list.
  nodes = ref_compact(nodes);
  if (options.small_slab_lines > 0 && !nodes.empty()) {
    RefLinks compact_links(int(nodes.size()));
    std::vector<int> order(nodes.size());
    std::iota(order.begin(), order.end(), 0);
    // Ascending min, ties by index: what a stable sort of the ascending indices gives. (std::sort
    // with the explicit tie-break: libstdc++'s stable_sort buffer trips AddressSanitizer's
    // new/free mismatch check, scripts/sanitize.sh.)
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      const auto ka = nodes[std::size_t(a)].min, kb = nodes[std::size_t(b)].min;
      return ka < kb || (ka == kb && a < b);
    });
    for (int i : order) {
      const RefNode& node = nodes[std::size_t(i)];
      if (node.end - node.start + 1 > options.small_slab_lines || node.merged) continue;
      ref_merge_two(nodes, compact_links, i, table);
    }
    nodes = ref_compact(nodes);
  }

  std::vector<LineRange> out;
  out.reserve(nodes.size());
  for (const RefNode& node : nodes) out.push_back({node.start, node.end, node.rep});
  return out;
}

// ---------------------------------------------------------------------------------------------
// Clean agglomeration (persistence_clean, and topology above the target).
//
// A doubly linked list of live nodes; one persistence per pair of neighbouring live nodes, held
// as the lower node's `up` and the upper node's `down`. The first node has up = +inf and the last
// down = +inf (plain boundaries, not the reference's overrides). A merge picks the live node with
// the smallest min(up, down), the first on ties, merges it into its upper neighbour if up < down
// and into its lower one otherwise, takes the hull of the two ranges, sets the rep to the
// non-empty line nearest to the middle (the upper on ties), and recomputes the persistence toward
// each live neighbour as sqrt(|rep - rep_nb| + 1) * d(R_rep, R_rep_nb) (spec §2.3, clean).
// ---------------------------------------------------------------------------------------------

constexpr double kInfinity = std::numeric_limits<double>::infinity();

struct CleanNode {
  int start = 0, end = 0, rep = 0;
  double up = kInfinity, down = kInfinity;
  int prev = -1, next = -1;
  bool live = true;

  double min() const { return std::min(up, down); }
  int height() const { return end - start + 1; }
};

double clean_persistence(const LineTable& table, int rep, int rep_neighbour) {
  return std::sqrt(double(std::abs(rep - rep_neighbour)) + 1.0) *
         double(table.distance(rep, rep_neighbour));
}

class CleanMerger {
 public:
  CleanMerger(const LineTable& table, std::vector<CleanNode> nodes, const SlabOptions& options,
              int target)
      : table_(table),
        nodes_(std::move(nodes)),
        pick_(int(nodes_.size())),
        over_segment_(options.k_over > 0 && target >= options.k_over),
        max_lines_over_(options.max_lines_over),
        live_(int(nodes_.size())) {
    for (int i = 0; i < int(nodes_.size()); ++i) {
      nodes_[i].prev = i - 1;
      nodes_[i].next = i + 1 < int(nodes_.size()) ? i + 1 : -1;
      set_key(i);
    }
    pick_.rebuild();
  }

  // Step 3 down to `target` live nodes. If the k_over rule leaves no node that may be picked
  // (the reference would loop forever), the height limit is dropped for the remaining merges.
  void merge_down_to(int target) {
    while (live_ > target) {
      if (!(pick_.min_key() < kInfinity) && over_segment_) {
        over_segment_ = false;
        for (int i = 0; i < int(nodes_.size()); ++i) set_key(i);
        pick_.rebuild();
      }
      if (!(pick_.min_key() < kInfinity)) break;  // a lone node: nothing left to merge
      merge(pick_.argmin());
    }
  }

  // Step 4: visit the live nodes in the stable ascending order of their min persistence at the
  // start of the step; merge each that is still live and at most `max_lines` tall.
  void merge_small_slabs(int max_lines) {
    if (max_lines <= 0) return;
    std::vector<int> order;
    order.reserve(std::size_t(live_));
    for (int i = 0; i < int(nodes_.size()); ++i)
      if (nodes_[i].live) order.push_back(i);
    // Ascending min, ties by index (as stable_sort would order the ascending indices).
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      const auto ka = nodes_[a].min(), kb = nodes_[b].min();
      return ka < kb || (ka == kb && a < b);
    });
    for (int i : order)
      if (nodes_[i].live && nodes_[i].height() <= max_lines) merge(i);
  }

  std::vector<LineRange> result() const {
    std::vector<LineRange> out;
    out.reserve(std::size_t(live_));
    for (const CleanNode& node : nodes_)
      if (node.live) out.push_back({node.start, node.end, node.rep});
    return out;
  }

 private:
  void set_key(int i) {
    const CleanNode& node = nodes_[i];
    const bool eligible = node.live && !(over_segment_ && node.height() > max_lines_over_);
    pick_.set_key(i, eligible ? node.min() : kInfinity);
  }

  // Merges node k into the neighbour its persistences point to; false if there is none (a lone
  // node, both persistences +inf).
  bool merge(int k) {
    CleanNode& self = nodes_[k];
    const int into = self.up < self.down ? self.prev : self.next;  // a tie goes down
    if (into < 0) return false;
    CleanNode& survivor = nodes_[into];
    survivor.start = std::min(survivor.start, self.start);
    survivor.end = std::max(survivor.end, self.end);
    survivor.rep = table_.nearest_non_empty_to_middle(survivor.start, survivor.end);
    // Unlink k.
    self.live = false;
    if (self.prev >= 0) nodes_[self.prev].next = self.next;
    if (self.next >= 0) nodes_[self.next].prev = self.prev;
    --live_;
    // Recompute the persistences toward the survivor's live neighbours.
    survivor.up = kInfinity;
    if (survivor.prev >= 0) {
      CleanNode& above = nodes_[survivor.prev];
      survivor.up = above.down = clean_persistence(table_, survivor.rep, above.rep);
    }
    survivor.down = kInfinity;
    if (survivor.next >= 0) {
      CleanNode& under = nodes_[survivor.next];
      survivor.down = under.up = clean_persistence(table_, survivor.rep, under.rep);
    }
    const std::array<int, 4> changed{k, into, survivor.prev, survivor.next};
    for (int i : changed)
      if (i >= 0) set_key(i);
    pick_.repair(changed);
    return true;
  }

  const LineTable& table_;
  std::vector<CleanNode> nodes_;
  MinTree<double> pick_;
  bool over_segment_;
  int max_lines_over_;
  int live_;
};

// SlabMethod::persistence_clean. The initial nodes are those of the reference (spec §2.3 step 2:
// one per v_k, node 0 starting at v_0 - 1). Between neighbouring nodes on adjacent lines the
// persistence is δ(v_(k+1)), as in the reference. Across a gap (v_(k+1) > v_k + 1) the reference
// has down_k = 0 and up_(k+1) = d(R_(v_(k+1)), R_(v_(k+1) - 1)), a line that is in neither node;
// clean computes the missing neighbour distance instead, between the two nodes' reps, with the
// clean weight: sqrt(|rep_(k+1) - rep_k| + 1) * d(R_rep_k, R_rep_(k+1)), used as both down_k and
// up_(k+1) (Decision). As in the reference, the first line of a later block of non-empty lines
// (v_(k+1) - 1) is in no initial node; it joins a slab only when a merge spans the gap.
std::vector<LineRange> persistence_clean(const LineTable& table, int target,
                                         const SlabOptions& options) {
  const std::vector<int> v = adjacent_non_empty_lines(table);
  const int n = int(v.size());
  if (n == 0) return {};
  std::vector<CleanNode> nodes(v.size());
  for (int k = 0; k < n; ++k) {
    nodes[k].start = nodes[k].end = nodes[k].rep = v[k];
    if (k == 0) nodes[k].start = nodes[k].rep = v[0] - 1;
  }
  for (int k = 0; k + 1 < n; ++k) {
    const double edge = v[k + 1] == v[k] + 1
                            ? double(table.distance(v[k + 1], v[k]))
                            : clean_persistence(table, nodes[k + 1].rep, nodes[k].rep);
    nodes[k].down = nodes[k + 1].up = edge;
  }
  CleanMerger merger(table, std::move(nodes), options, target);
  merger.merge_down_to(target);
  merger.merge_small_slabs(options.small_slab_lines);
  return merger.result();
}

// SlabMethod::topology (spec §2.3 topology method, §2.4). Blocks of consecutive non-empty lines
// with equal run count, rep = middle line. Above the target they merge by the clean rule (every
// persistence, initial ones included, is the weighted rep-to-rep value, since blocks are not
// single lines; a merge across empty lines takes the hull, so its slab then contains them).
// Below the target the tallest slab (the upper on ties) is split at its middle line until there
// are `target` slabs or all are one line tall. No small-slab clean-up: that is step 4 of the
// persistence method. A single isolated non-empty line is a block here (Decision; the
// persistence methods need two adjacent non-empty lines).
std::vector<LineRange> topology(const LineTable& table, int target, const SlabOptions& options) {
  std::vector<LineRange> blocks;
  for (int i = 0; i < table.lines();) {
    if (table.empty(i)) {
      ++i;
      continue;
    }
    const std::size_t signature = table.runs(i).size();
    int end = i;
    while (end + 1 < table.lines() && !table.empty(end + 1) &&
           table.runs(end + 1).size() == signature)
      ++end;
    blocks.push_back({i, end, (i + end) / 2});
    i = end + 1;
  }
  if (int(blocks.size()) > target) {
    std::vector<CleanNode> nodes(blocks.size());
    for (std::size_t k = 0; k < blocks.size(); ++k) {
      nodes[k].start = blocks[k].start;
      nodes[k].end = blocks[k].end;
      nodes[k].rep = blocks[k].rep;
    }
    for (std::size_t k = 0; k + 1 < nodes.size(); ++k)
      nodes[k].down = nodes[k + 1].up = clean_persistence(table, nodes[k + 1].rep, nodes[k].rep);
    CleanMerger merger(table, std::move(nodes), options, target);
    merger.merge_down_to(target);
    return merger.result();
  }
  while (int(blocks.size()) < target) {
    // The tallest slab, the first (upper) on ties; slabs here hold only non-empty lines.
    std::size_t tallest = 0;
    for (std::size_t k = 1; k < blocks.size(); ++k)
      if (blocks[k].end - blocks[k].start > blocks[tallest].end - blocks[tallest].start)
        tallest = k;
    if (blocks.empty() || blocks[tallest].end == blocks[tallest].start) break;
    const LineRange whole = blocks[tallest];
    const int mid = (whole.start + whole.end) / 2;
    const LineRange upper{whole.start, mid, table.nearest_non_empty_to_middle(whole.start, mid)};
    const LineRange lower{mid + 1, whole.end,
                          table.nearest_non_empty_to_middle(mid + 1, whole.end)};
    blocks[tallest] = upper;
    blocks.insert(blocks.begin() + std::ptrdiff_t(tallest) + 1, lower);
  }
  return blocks;
}

// Copies each slab's representative line and its hole class into the SlabSet.
void fill_slab_set(const LineTable& table, const std::vector<LineRange>& ranges, SlabSet& set) {
  std::size_t total = 0;
  for (const LineRange& r : ranges) total += 2 * table.runs(r.rep).size() + 1;
  std::vector<Slab> slabs;
  slabs.reserve(ranges.size());
  std::vector<Run> all_runs;
  all_runs.reserve(total);
  for (const LineRange& r : ranges) {
    const std::span<const Run> runs = table.runs(r.rep);
    const std::span<const Run> holes = table.holes(r.rep);
    Slab slab;
    slab.start = std::int16_t(r.start);
    slab.end = std::int16_t(r.end);
    slab.rep = std::int16_t(r.rep);
    slab.first = runs.front().first;
    slab.last = runs.back().last;
    slab.run_count = std::int16_t(runs.size());
    slab.hole_count = std::int16_t(holes.size());
    for (const Run& run : runs) slab.pixels += run.last - run.first + 1;
    slab.run_offset = std::uint32_t(all_runs.size());
    all_runs.insert(all_runs.end(), runs.begin(), runs.end());
    slab.hole_offset = std::uint32_t(all_runs.size());
    all_runs.insert(all_runs.end(), holes.begin(), holes.end());
    slabs.push_back(slab);
  }
  set.slabs = std::move(slabs);
  set.runs = std::move(all_runs);
}

void check_target(int target) {
  if (target < 1 || target > kMaxSlabs)
    throw std::invalid_argument("make_slabs: target slab count " + std::to_string(target) +
                                ", expected 1.." + std::to_string(kMaxSlabs));
}

}  // namespace

SlabSet make_slabs(const RunImage& lines, int target, const SlabOptions& options) {
  check_target(target);
  const LineTable table(lines);
  std::vector<LineRange> ranges;
  switch (options.method) {
    case SlabMethod::persistence:
      ranges = persistence_ref(table, target, options);
      break;
    case SlabMethod::persistence_clean:
      ranges = persistence_clean(table, target, options);
      break;
    case SlabMethod::topology:
      ranges = topology(table, target, options);
      break;
  }
  SlabSet set;
  set.direction = lines.direction;
  set.lines = lines.lines;
  set.length = lines.length;
  fill_slab_set(table, ranges, set);
  return set;
}

SlabImage make_slab_image(MaskView mask, int target, bool drop_border, const SlabOptions& options) {
  check_target(target);
  // spec §2.6: columns are read top-down; the reference's mirrored transpose gives the same
  // distances and line indices, and Q5 drops rows 0 and H-1 there as well.
  const RunImage rows = make_run_image(mask, Direction::rows, drop_border);
  const RunImage cols = make_run_image(mask, Direction::cols, drop_border);
  return {make_slabs(rows, target, options), make_slabs(cols, target, options)};
}

}  // namespace partgrasp
