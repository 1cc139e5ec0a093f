#include "partgrasp/pipeline/recognition/label_optimization.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <memory>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include <flann/algorithms/dist.h>
#include <flann/algorithms/kdtree_single_index.h>
#include <flann/util/matrix.h>
#include <flann/util/params.h>
#include <flann/util/result_set.h>
#include <maxflow/graph.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "partgrasp/engine/error.hpp"

namespace partgrasp {

bool PointVotes::voted(int j) const {
  const double* row = votes.data() + std::size_t(j) * labels;
  return std::any_of(row, row + labels, [](double v) { return v > 0.0; });
}

namespace {

// ---------------------------------------------------------------------------------------------
// Input checks shared by the public functions (architecture.md §8: InvalidInput names the value).

void check_positions(std::span<const float> positions, std::size_t points, const char* caller) {
  if (positions.size() != 3 * points)
    throw InvalidInput(std::string(caller) + ": positions hold " +
                       std::to_string(positions.size()) +
                       " floats, expected 3 N = " + std::to_string(3 * points) +
                       " for N = " + std::to_string(points) + " points");
  for (std::size_t i = 0; i < positions.size(); ++i)
    if (!std::isfinite(positions[i]))
      throw InvalidInput(std::string(caller) + ": point " + std::to_string(i / 3) +
                         ": position is not finite");
}

void check_votes(const PointVotes& votes, const char* caller) {
  if (votes.points < 0 || votes.labels < 0)
    throw InvalidInput(std::string(caller) + ": votes for " + std::to_string(votes.points) +
                       " points and " + std::to_string(votes.labels) +
                       " labels, expected counts >= 0");
  const std::size_t expected = std::size_t(votes.points) * std::size_t(votes.labels);
  if (votes.votes.size() != expected)
    throw InvalidInput(std::string(caller) + ": votes hold " + std::to_string(votes.votes.size()) +
                       " values, expected N L = " + std::to_string(expected));
  for (std::size_t i = 0; i < votes.votes.size(); ++i)
    if (!std::isfinite(votes.votes[i]) || votes.votes[i] < 0.0)
      throw InvalidInput(std::string(caller) + ": point " +
                         std::to_string(i / std::size_t(votes.labels)) + ", label " +
                         std::to_string(i % std::size_t(votes.labels)) + ": vote " +
                         std::to_string(votes.votes[i]) + ", expected a finite value >= 0");
}

void check_labelling(std::span<const int> labels, const PointVotes& votes, const char* caller,
                     const char* name) {
  if (labels.size() != std::size_t(votes.points))
    throw InvalidInput(std::string(caller) + ": " + name + " holds " +
                       std::to_string(labels.size()) + " labels, expected one per point (" +
                       std::to_string(votes.points) + ")");
  for (std::size_t j = 0; j < labels.size(); ++j)
    if (labels[j] < 0 || labels[j] >= votes.labels)
      throw InvalidInput(std::string(caller) + ": " + name + " point " + std::to_string(j) +
                         ": label " + std::to_string(labels[j]) + ", expected 0.." +
                         std::to_string(votes.labels - 1) +
                         " (fill unvoted points before refining)");
}

void check_inputs(std::span<const float> positions, const PointVotes& votes,
                  std::span<const int> labels, const char* caller, const char* name) {
  check_votes(votes, caller);
  check_positions(positions, std::size_t(votes.points), caller);
  check_labelling(labels, votes, caller, name);
}

void check_options(const IcmOptions& options) {
  if (options.neighbours < 1)
    throw InvalidInput("refine_icm: neighbours " + std::to_string(options.neighbours) +
                       ", expected >= 1");
  if (!std::isfinite(options.smoothness))
    throw InvalidInput("refine_icm: smoothness is not finite");
  if (options.max_iterations < 0)
    throw InvalidInput("refine_icm: max_iterations " + std::to_string(options.max_iterations) +
                       ", expected >= 0");
}

void check_options(const GraphCutOptions& options, const char* caller) {
  const std::string who(caller);
  if (options.neighbours < 1)
    throw InvalidInput(who + ": neighbours " + std::to_string(options.neighbours) +
                       ", expected >= 1");
  if (!std::isfinite(options.lambda) || options.lambda < 0.0)
    throw InvalidInput(who + ": lambda " + std::to_string(options.lambda) + ", expected >= 0");
  if (!std::isfinite(options.epsilon) || !(options.epsilon > 0.0))
    throw InvalidInput(who + ": epsilon " + std::to_string(options.epsilon) + ", expected > 0");
  if (!std::isfinite(options.forbidden) || !(options.forbidden > 0.0))
    throw InvalidInput(who + ": forbidden " + std::to_string(options.forbidden) + ", expected > 0");
  if (options.max_cycles < 1)
    throw InvalidInput(who + ": max_cycles " + std::to_string(options.max_cycles) +
                       ", expected >= 1");
}

// ---------------------------------------------------------------------------------------------
// Exact, deterministic k nearest neighbours over the kd-tree of PCL (FLANN).

struct Neighbour {
  int index;
  double squared_distance;  // m², in double from the float positions
};

double squared_distance(std::span<const float> positions, int a, int b) {
  const double dx = double(positions[3 * std::size_t(a)]) - positions[3 * std::size_t(b)];
  const double dy = double(positions[3 * std::size_t(a) + 1]) - positions[3 * std::size_t(b) + 1];
  const double dz = double(positions[3 * std::size_t(a) + 2]) - positions[3 * std::size_t(b) + 2];
  return dx * dx + dy * dy + dz * dz;
}

struct SearchScratch {
  std::vector<std::size_t> found;    // tree indices
  std::vector<float> found_squared;  // FLANN's float distances, only to see where ties end
  std::vector<Neighbour> sorted;
};

// An exact kd-tree over a subset of the points (`members`, ascending point indices): FLANN's
// single-index tree with ε = 0, the index behind pcl::KdTreeFLANN. It is queried through
// findNeighbors() rather than through pcl::KdTreeFLANN::nearestKSearch because the latter
// enters an OpenMP region per query (FLANN's knnSearch), which cost ~40% of the search time
// here in futex calls; the tree and the answers are the same.
//
// find() returns the k members nearest to a point sorted by (squared distance, point index),
// whatever order FLANN reports ties in: it asks for more than k until the next distance is
// clearly larger than the k-th (by more than float rounding), so every candidate for the k-th
// place is seen, then ranks them in double.
class NearestPoints {
 public:
  NearestPoints(std::span<const float> positions, std::vector<int> members)
      : positions_(positions), members_(std::move(members)), coordinates_(3 * members_.size()) {
    for (std::size_t i = 0; i < members_.size(); ++i)
      for (std::size_t c = 0; c < 3; ++c)
        coordinates_[3 * i + c] = positions[3 * std::size_t(members_[i]) + c];
    if (members_.empty()) return;
    tree_ = std::make_unique<Tree>(flann::Matrix<float>(coordinates_.data(), members_.size(), 3),
                                   flann::KDTreeSingleIndexParams(kLeafSize));
    tree_->buildIndex();
  }

  int size() const { return static_cast<int>(members_.size()); }

  // Appends the min(k, size()) nearest members to point `query` to `out`.
  void find(int query, int k, std::vector<Neighbour>& out, SearchScratch& scratch) const {
    const int count = size();
    k = std::min(k, count);
    if (k <= 0) return;
    const float* q = positions_.data() + 3 * std::size_t(query);
    const flann::SearchParams exact(flann::FLANN_CHECKS_UNLIMITED, 0.0f, true);
    int asked = std::min(k + 1, count);
    for (;;) {
      flann::KNNSimpleResultSet<float> result(static_cast<std::size_t>(asked));
      tree_->findNeighbors(result, q, exact);
      const std::size_t found = result.size();
      scratch.found.resize(found);
      scratch.found_squared.resize(found);
      result.copy(scratch.found.data(), scratch.found_squared.data(), found);  // ascending
      if (asked >= count || found < std::size_t(asked)) break;
      // Every member left out is at least as far (in float) as the last one found. Float
      // distances err by a few ulps (relative ~2.4e-7): when the last one is farther than the
      // k-th by more than 1e-5 relative, no member left out can rank among the first k in
      // double; otherwise ask for more.
      const double kth = scratch.found_squared[std::size_t(k) - 1];
      const double last = scratch.found_squared[found - 1];
      if (last > kth * (1.0 + 1e-5) + 1e-30) break;
      asked = std::min(2 * asked, count);
    }
    scratch.sorted.clear();
    for (const std::size_t tree_index : scratch.found) {
      const int point = members_[tree_index];
      scratch.sorted.push_back({point, squared_distance(positions_, query, point)});
    }
    std::sort(scratch.sorted.begin(), scratch.sorted.end(),
              [](const Neighbour& a, const Neighbour& b) {
                if (a.squared_distance != b.squared_distance)
                  return a.squared_distance < b.squared_distance;
                return a.index < b.index;
              });
    const std::size_t keep = std::min<std::size_t>(std::size_t(k), scratch.sorted.size());
    out.insert(out.end(), scratch.sorted.begin(), scratch.sorted.begin() + std::ptrdiff_t(keep));
  }

 private:
  using Tree = flann::KDTreeSingleIndex<flann::L2_Simple<float>>;
  static constexpr int kLeafSize = 15;  // pcl::KdTreeFLANN's choice

  std::span<const float> positions_;
  std::vector<int> members_;
  std::vector<float> coordinates_;  // the members' x y z; the tree keeps pointers into it
  std::unique_ptr<Tree> tree_;
};

std::vector<int> all_points(int n) {
  std::vector<int> points(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) points[std::size_t(j)] = j;
  return points;
}

// For every point, its k = min(k, N) nearest points (itself included when it ranks), as a
// fixed-stride table of N k entries. Parallel over points; the result does not depend on it.
std::vector<Neighbour> neighbour_table(std::span<const float> positions, int n, int k) {
  const NearestPoints search(positions, all_points(n));
  std::vector<Neighbour> table(std::size_t(n) * std::size_t(k));
  tbb::parallel_for(tbb::blocked_range<int>(0, n, 64), [&](const tbb::blocked_range<int>& range) {
    SearchScratch scratch;
    std::vector<Neighbour> row;
    for (int j = range.begin(); j != range.end(); ++j) {
      row.clear();
      search.find(j, k, row, scratch);
      std::copy(row.begin(), row.end(), table.begin() + std::ptrdiff_t(std::size_t(j) * k));
    }
  });
  return table;
}

// ---------------------------------------------------------------------------------------------
// Graph-cut model of spec §6: D_j(l) and the weighted, symmetrised kNN edges.

struct GraphCutModel {
  int points = 0;
  int labels = 0;
  double lambda = 1.0;
  std::vector<double> unary;  // D_j(l), N L row-major
  struct Edge {
    int a, b;       // a < b
    double weight;  // w_ab, without λ
  };
  std::vector<Edge> edges;

  double data(int j, int l) const { return unary[std::size_t(j) * labels + l]; }
};

GraphCutModel build_model(std::span<const float> positions, const PointVotes& votes,
                          const GraphCutOptions& options) {
  GraphCutModel model;
  const int n = votes.points;
  const int labels = votes.labels;
  model.points = n;
  model.labels = labels;
  model.lambda = options.lambda;

  // D_j(l) = -ln((V_j[l] + ε) / (Σ_l' V_j[l'] + |L| ε)) for l ∈ λ_j, `forbidden` for l ∉ λ_j,
  // and 0 for every label of an unvoted point (λ_j = ∅).
  model.unary.assign(std::size_t(n) * labels, 0.0);
  for (int j = 0; j < n; ++j) {
    if (!votes.voted(j)) continue;
    double total = 0.0;
    for (int l = 0; l < labels; ++l) total += votes.at(j, l);
    const double denominator = total + labels * options.epsilon;
    for (int l = 0; l < labels; ++l) {
      const double v = votes.at(j, l);
      model.unary[std::size_t(j) * labels + l] =
          v > 0.0 ? -std::log((v + options.epsilon) / denominator) : options.forbidden;
    }
  }
  if (n < 2) return model;

  // 𝓔: the k nearest other points of each point (k = min(k, N - 1)), symmetrised. Asking for
  // k + 1 with the point itself then dropping it (or the last, when k + 1 duplicates of lower
  // index push it out) gives the k nearest others under the same (d², index) order.
  const int k = std::min(options.neighbours, n - 1);
  const std::vector<Neighbour> with_self = neighbour_table(positions, n, k + 1);
  std::vector<Neighbour> others(std::size_t(n) * k);
  for (int j = 0; j < n; ++j) {
    const Neighbour* row = with_self.data() + std::size_t(j) * (k + 1);
    Neighbour* out = others.data() + std::size_t(j) * k;
    int written = 0;
    for (int i = 0; i <= k && written < k; ++i)
      if (row[i].index != j) out[written++] = row[i];
  }

  // s̄: the mean distance to the nearest other point.
  double distance_sum = 0.0;
  for (int j = 0; j < n; ++j)
    distance_sum += std::sqrt(others[std::size_t(j) * k].squared_distance);
  const double mean_spacing = distance_sum / n;
  const double two_s2 = 2.0 * mean_spacing * mean_spacing;

  // Each undirected edge once: from its lower end, or from its higher end when the lower end
  // does not list it (then the lower end never emitted it).
  const auto lists = [&](int from, int to) {
    const Neighbour* row = others.data() + std::size_t(from) * k;
    return std::any_of(row, row + k, [to](const Neighbour& nb) { return nb.index == to; });
  };
  model.edges.reserve(std::size_t(n) * k);
  for (int j = 0; j < n; ++j) {
    const Neighbour* row = others.data() + std::size_t(j) * k;
    for (int i = 0; i < k; ++i) {
      const int other = row[i].index;
      if (other < j && lists(other, j)) continue;
      const double d2 = row[i].squared_distance;
      // w = exp(-d²/(2 s̄²)); a coincident pair is w = 1 even when s̄ = 0 (0/0 otherwise).
      const double weight = d2 == 0.0 ? 1.0 : std::exp(-d2 / two_s2);
      model.edges.push_back({std::min(j, other), std::max(j, other), weight});
    }
  }
  return model;
}

double model_energy(const GraphCutModel& model, std::span<const int> labels) {
  double data = 0.0;
  for (int j = 0; j < model.points; ++j) data += model.data(j, labels[std::size_t(j)]);
  double smooth = 0.0;
  for (const GraphCutModel::Edge& e : model.edges)
    if (labels[std::size_t(e.a)] != labels[std::size_t(e.b)]) smooth += e.weight;
  return data + model.lambda * smooth;
}

[[noreturn]] void maxflow_error(const char* message) {
  // libmaxflow's only error is a failed reallocation; without a handler it calls exit(1).
  (void)message;
  throw std::bad_alloc();
}

using FlowGraph = maxflow::Graph<double, double, double>;

// One α-expansion move (Boykov–Veksler–Zabih) from `labels`: the binary choice x_j = keep l_j
// (SOURCE) or switch to α (SINK) for every point, solved exactly by one max-flow (Kolmogorov–
// Zabih construction of the Potts terms). Writes the optimal move into `candidate`; returns
// false when no point can switch. `pairwise_bound[j]` = λ Σ_k w_jk.
bool expansion_move(const GraphCutModel& model, std::span<const int> labels, int alpha,
                    const std::vector<double>& pairwise_bound, FlowGraph& graph,
                    std::vector<int>& node_of, std::vector<int>& point_of,
                    std::vector<double>& keep_cost, std::vector<double>& alpha_cost,
                    std::vector<int>& candidate) {
  const int n = model.points;
  // Points already labelled α have nothing to choose. A point whose data cost rises by more
  // than everything its edges could save never switches in an optimal move (keeping it instead
  // is strictly cheaper), so fixing it is exact and keeps the graph small: mostly the points
  // that received a vote for α, and the unvoted ones.
  point_of.clear();
  for (int j = 0; j < n; ++j) {
    const int current = labels[std::size_t(j)];
    const bool can_switch = current != alpha && model.data(j, alpha) - model.data(j, current) <=
                                                    pairwise_bound[std::size_t(j)];
    node_of[std::size_t(j)] = can_switch ? static_cast<int>(point_of.size()) : -1;
    if (can_switch) point_of.push_back(j);
  }
  if (point_of.empty()) return false;

  const int nodes = static_cast<int>(point_of.size());
  keep_cost.assign(std::size_t(nodes), 0.0);
  alpha_cost.assign(std::size_t(nodes), 0.0);
  for (int i = 0; i < nodes; ++i) {
    const int j = point_of[std::size_t(i)];
    keep_cost[std::size_t(i)] = model.data(j, labels[std::size_t(j)]);
    alpha_cost[std::size_t(i)] = model.data(j, alpha);
  }
  graph.reset();
  graph.add_node(nodes);
  for (const GraphCutModel::Edge& e : model.edges) {
    const int na = node_of[std::size_t(e.a)];
    const int nb = node_of[std::size_t(e.b)];
    if (na < 0 && nb < 0) continue;  // constant for this move
    const double c = model.lambda * e.weight;
    const int la = labels[std::size_t(e.a)];
    const int lb = labels[std::size_t(e.b)];
    if (na >= 0 && nb >= 0) {
      if (la == lb) {
        graph.add_edge(na, nb, c, c);  // c [x_a ≠ x_b]
      } else {
        // E(0,0) = E(0,1) = E(1,0) = c, E(1,1) = 0, written as c (1 - x_b) + c (1 - x_a) x_b:
        // the first is paid when b keeps, the second cuts a→b (a keeps, b switches).
        keep_cost[std::size_t(nb)] += c;
        graph.add_edge(na, nb, c, 0.0);
      }
    } else {
      // One end fixed at its label: the term is unary on the free end.
      const int free_node = na >= 0 ? na : nb;
      const int free_label = na >= 0 ? la : lb;
      const int fixed_label = na >= 0 ? lb : la;
      if (free_label != fixed_label) keep_cost[std::size_t(free_node)] += c;
      if (alpha != fixed_label) alpha_cost[std::size_t(free_node)] += c;
    }
  }
  // add_tweights(i, cost of SINK = switch, cost of SOURCE = keep).
  for (int i = 0; i < nodes; ++i)
    graph.add_tweights(i, alpha_cost[std::size_t(i)], keep_cost[std::size_t(i)]);
  graph.maxflow();

  candidate.assign(labels.begin(), labels.end());
  bool any_switch = false;
  for (int i = 0; i < nodes; ++i)
    if (graph.what_segment(i, FlowGraph::SOURCE) == FlowGraph::SINK) {
      candidate[std::size_t(point_of[std::size_t(i)])] = alpha;
      any_switch = true;
    }
  return any_switch;
}

// One point's ICM choice (spec §6 "Reference (compat)"): E_j(l) = ψ_j(l) + Σ_{k∈N(j)}
// [ψ_k(l_k^old) ± 0.1 s_jk] for every l ∈ Λ, each summed in the reference's order (ψ_j first,
// then the neighbours by distance), so the result is bit-for-bit the reference rule's. Four
// labels' sums run side by side in registers, which hides the latency of the additions.
// Returns the first minimum in Λ.
int icm_choice(const int* neighbour, const double* smooth, int k, const double* data_j,
               const std::vector<int>& candidates, const std::vector<int>& old_labels,
               const std::vector<double>& old_psi, int current) {
  constexpr std::size_t kLanes = 4;
  const std::size_t ranks = candidates.size();
  double best_energy = std::numeric_limits<double>::infinity();
  int best = current;
  for (std::size_t first = 0; first < ranks; first += kLanes) {
    const std::size_t width = std::min(kLanes, ranks - first);
    double energy[kLanes];
    int label[kLanes];
    for (std::size_t lane = 0; lane < kLanes; ++lane) {
      energy[lane] = lane < width ? data_j[first + lane] : 0.0;
      label[lane] = lane < width ? candidates[first + lane] : -1;  // unused lanes
    }
    for (int i = 0; i < k; ++i) {
      const int other = neighbour[i];
      const int other_label = old_labels[std::size_t(other)];
      const double other_psi = old_psi[std::size_t(other)];
      const double s = smooth[i];
      for (std::size_t lane = 0; lane < kLanes; ++lane) {
        energy[lane] += other_psi;
        energy[lane] += other_label != label[lane] ? s : -s;  // a - b is a + (-b) in IEEE
      }
    }
    for (std::size_t lane = 0; lane < width; ++lane)
      if (energy[lane] < best_energy) {
        best_energy = energy[lane];
        best = label[lane];
      }
  }
  return best;
}

}  // namespace

// -------------------------------------------------------------------------------------------------

std::vector<int> provisional_labels(const PointVotes& votes) {
  check_votes(votes, "provisional_labels");
  std::vector<int> labels(std::size_t(votes.points), -1);
  for (int j = 0; j < votes.points; ++j) {
    int best = -1;
    double best_vote = 0.0;  // a label needs V > 0; strict > keeps the lower index on ties
    for (int l = 0; l < votes.labels; ++l)
      if (votes.at(j, l) > best_vote) {
        best_vote = votes.at(j, l);
        best = l;
      }
    labels[std::size_t(j)] = best;
  }
  return labels;
}

void fill_unlabelled_nearest(std::span<const float> positions, std::vector<int>& labels) {
  check_positions(positions, labels.size(), "fill_unlabelled_nearest");
  std::vector<int> labelled;
  std::vector<int> unlabelled;
  for (std::size_t j = 0; j < labels.size(); ++j) {
    if (labels[j] < -1)
      throw InvalidInput("fill_unlabelled_nearest: point " + std::to_string(j) + ": label " +
                         std::to_string(labels[j]) + ", expected >= -1");
    (labels[j] >= 0 ? labelled : unlabelled).push_back(static_cast<int>(j));
  }
  // spec §5: with no voted point at all, segmentation fails (the reference returns false).
  if (labelled.empty())
    throw NoSolution("fill_unlabelled_nearest: no point of " + std::to_string(labels.size()) +
                     " received a label vote");
  if (unlabelled.empty()) return;

  const NearestPoints search(positions, std::move(labelled));
  std::vector<int> filled(unlabelled.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, unlabelled.size(), 256),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      SearchScratch scratch;
                      std::vector<Neighbour> nearest;
                      for (std::size_t i = range.begin(); i != range.end(); ++i) {
                        nearest.clear();
                        search.find(unlabelled[i], 1, nearest, scratch);
                        filled[i] = labels[std::size_t(nearest.front().index)];
                      }
                    });
  for (std::size_t i = 0; i < unlabelled.size(); ++i)
    labels[std::size_t(unlabelled[i])] = filled[i];
}

IcmResult refine_icm_detailed(std::span<const float> positions, const PointVotes& votes,
                              std::span<const int> initial, const IcmOptions& options) {
  check_inputs(positions, votes, initial, "refine_icm", "initial");
  check_options(options);
  IcmResult result;
  result.labels.assign(initial.begin(), initial.end());
  const int n = votes.points;
  if (n == 0) {
    result.converged = true;
    return result;
  }

  // Λ: the labels present in l⁰, in order of first appearance; rank_of maps a label to Λ.
  std::vector<int> candidates;
  std::vector<int> rank_of(std::size_t(votes.labels), -1);
  for (const int l : initial)
    if (rank_of[std::size_t(l)] < 0) {
      rank_of[std::size_t(l)] = static_cast<int>(candidates.size());
      candidates.push_back(l);
    }
  const int ranks = static_cast<int>(candidates.size());

  // ψ(p) = -log10(p + 0.1) + log10(1.1) with p_j(l) = V_j[l] / Σ_all V (the global sum);
  // unvoted points get ψ(1/|Λ|) for every label. s_jk below has the same form in d²_jk.
  const auto psi = [](double x) { return -std::log10(x + 0.1) + std::log10(1.1); };
  double total = 0.0;
  for (const double v : votes.votes) total += v;
  const double psi_unvoted = psi(1.0 / ranks);
  std::vector<double> data(std::size_t(n) * ranks);  // ψ_j(Λ[r])
  for (int j = 0; j < n; ++j) {
    const bool voted = votes.voted(j);
    for (int r = 0; r < ranks; ++r)
      data[std::size_t(j) * ranks + r] =
          voted ? psi(votes.at(j, candidates[std::size_t(r)]) / total) : psi_unvoted;
  }

  // N(j): the K nearest, j itself included; the smoothness 0.1 s_jk with
  // s_jk = -log10(d²_jk + 0.1) + log10(1.1), d² in m².
  const int k = std::min(options.neighbours, n);
  const std::vector<Neighbour> table = neighbour_table(positions, n, k);
  std::vector<int> neighbour(table.size());
  std::vector<double> smooth(table.size());
  for (std::size_t i = 0; i < table.size(); ++i) {
    neighbour[i] = table[i].index;
    smooth[i] = options.smoothness * psi(table[i].squared_distance);
  }

  // Synchronous sweeps: E_j(l) = ψ_j(l) + Σ_{k∈N(j)} [ψ_k(l_k^old) ± 0.1 s_jk] summed in the
  // reference's order (its own ψ first, then neighbours by distance), the first minimum in Λ.
  std::vector<int> old_labels(result.labels);
  std::vector<double> old_psi(static_cast<std::size_t>(n));
  std::vector<char> changed(std::size_t(n), 0);
  std::vector<char> previous_changed(std::size_t(n), 0);
  for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
    old_labels = result.labels;
    for (int j = 0; j < n; ++j)
      old_psi[std::size_t(j)] =
          data[std::size_t(j) * ranks + rank_of[std::size_t(old_labels[std::size_t(j)])]];
    tbb::parallel_for(
        tbb::blocked_range<int>(0, n, 128), [&](const tbb::blocked_range<int>& range) {
          for (int j = range.begin(); j != range.end(); ++j) {
            const std::size_t row = std::size_t(j) * k;
            const int best = icm_choice(neighbour.data() + row, smooth.data() + row, k,
                                        data.data() + std::size_t(j) * ranks, candidates,
                                        old_labels, old_psi, old_labels[std::size_t(j)]);
            result.labels[std::size_t(j)] = best;
            changed[std::size_t(j)] = best != old_labels[std::size_t(j)] ? 1 : 0;
          }
        });
    result.iterations = iteration + 1;
    // Stop when this sweep changed exactly the points the previous one did (all false at the
    // start, so a first sweep without changes stops too).
    if (changed == previous_changed) {
      result.converged = true;
      break;
    }
    std::swap(changed, previous_changed);
  }
  return result;
}

std::vector<int> refine_icm(std::span<const float> positions, const PointVotes& votes,
                            std::span<const int> initial, const IcmOptions& options) {
  return refine_icm_detailed(positions, votes, initial, options).labels;
}

GraphCutResult refine_graphcut_detailed(std::span<const float> positions, const PointVotes& votes,
                                        std::span<const int> initial,
                                        const GraphCutOptions& options) {
  check_inputs(positions, votes, initial, "refine_graphcut", "initial");
  check_options(options, "refine_graphcut");
  GraphCutResult result;
  result.labels.assign(initial.begin(), initial.end());
  const GraphCutModel model = build_model(positions, votes, options);
  result.initial_energy = model_energy(model, result.labels);
  result.energy = result.initial_energy;
  const int n = votes.points;
  const int labels = votes.labels;
  if (n == 0 || labels < 2) return result;

  std::vector<double> pairwise_bound(std::size_t(n), 0.0);
  for (const GraphCutModel::Edge& e : model.edges) {
    pairwise_bound[std::size_t(e.a)] += model.lambda * e.weight;
    pairwise_bound[std::size_t(e.b)] += model.lambda * e.weight;
  }
  FlowGraph graph(n,
                  static_cast<int>(std::min<std::size_t>(
                      model.edges.size(), std::size_t(std::numeric_limits<int>::max()))),
                  &maxflow_error);
  std::vector<int> node_of(std::size_t(n), -1);
  std::vector<int> point_of;
  std::vector<double> keep_cost;
  std::vector<double> alpha_cost;
  std::vector<int> candidate;

  // Visit α = 0, 1, …, L-1, 0, …; stop once L moves in a row lowered nothing. That is the
  // spec's "a full cycle with no decrease": after L failures the labelling is unchanged since
  // each label's last try, and a move is a deterministic function of (labelling, α), so
  // finishing the cycle could not lower E either.
  int failures_in_a_row = 0;
  int alpha = 0;
  while (failures_in_a_row < labels) {
    if (alpha == 0) {
      if (result.cycles == options.max_cycles) break;
      ++result.cycles;
    }
    ++result.expansions;
    bool lowered = false;
    if (expansion_move(model, result.labels, alpha, pairwise_bound, graph, node_of, point_of,
                       keep_cost, alpha_cost, candidate)) {
      const double energy = model_energy(model, candidate);
      if (energy < result.energy) {
        result.energy = energy;
        result.labels.swap(candidate);
        ++result.accepted;
        lowered = true;
      }
    }
    failures_in_a_row = lowered ? 0 : failures_in_a_row + 1;
    alpha = (alpha + 1) % labels;
  }
  return result;
}

std::vector<int> refine_graphcut(std::span<const float> positions, const PointVotes& votes,
                                 std::span<const int> initial, const GraphCutOptions& options) {
  return refine_graphcut_detailed(positions, votes, initial, options).labels;
}

double graphcut_energy(std::span<const float> positions, const PointVotes& votes,
                       std::span<const int> labels, const GraphCutOptions& options) {
  check_inputs(positions, votes, labels, "graphcut_energy", "labels");
  check_options(options, "graphcut_energy");
  return model_energy(build_model(positions, votes, options), labels);
}

}  // namespace partgrasp
