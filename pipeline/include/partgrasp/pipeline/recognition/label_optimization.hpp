// From per-point label votes to one label per point (spec §5 "normalisation and the unrefined
// label", spec §6): the provisional argmax, the 1-NN fill of unvoted points, and the two
// refinements — the reference's kNN ICM (compat) and α-expansion graph cut (clean).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace partgrasp {

// Votes V_j[l] for N points and L labels, row-major: votes[j * labels + l].
struct PointVotes {
  int points = 0;
  int labels = 0;
  std::vector<double> votes;

  PointVotes() = default;
  PointVotes(int points, int labels)
      : points(points), labels(labels), votes(std::size_t(points) * labels, 0.0) {}
  double& at(int j, int l) { return votes[std::size_t(j) * labels + l]; }
  double at(int j, int l) const { return votes[std::size_t(j) * labels + l]; }
  bool voted(int j) const;  // any V_j[l] > 0
};

enum class Refinement : std::uint8_t { none, icm, graphcut };

struct IcmOptions {
  int neighbours = 50;      // K = min(neighbours, N), the point itself included
  double smoothness = 0.1;  // the 0.1 in front of s_jk
  int max_iterations = 100;
};

struct GraphCutOptions {
  int neighbours = 10;  // kNN graph, symmetrised
  // Weight of the Potts term. The spec's Decision was 1; on PSB with P1, 4 measures best
  // (segmentation 90.29 / 90.38 / 90.40 / 90.01 % for λ = 1 / 2 / 4 / 8).
  double lambda = 4.0;
  double epsilon = 1e-3;   // in D_j(l) = -ln((V_j[l] + ε) / (Σ V_j + |L| ε))
  double forbidden = 1e6;  // D_j(l) for labels the point received no vote for
  // A guard only: α-expansion stops by itself (every accepted move strictly lowers E).
  int max_cycles = 1000;
};

struct IcmResult {
  std::vector<int> labels;
  int iterations = 0;      // synchronous sweeps run (the last one included)
  bool converged = false;  // stopped by the changed-vector rule, not by max_iterations
};

struct GraphCutResult {
  std::vector<int> labels;
  double initial_energy = 0.0;  // E(l⁰)
  double energy = 0.0;          // E(labels)
  int expansions = 0;           // α-expansion moves tried (one max-flow each, unless no point
                                // could switch)
  int accepted = 0;             // moves that strictly lowered E
  int cycles = 0;               // passes over the labels, the last (partial) one included
};

// l⁰_j = argmax_l V_j[l], ties to the lower label index; -1 for points without votes.
std::vector<int> provisional_labels(const PointVotes& votes);

// Gives every point labelled -1 the label of the nearest labelled point (Euclidean, ties to the
// lower point index). `positions` is 3N floats (x y z per point). Throws NoSolution when no
// point is labelled (N = 0 included: spec §5, segmentation fails), InvalidInput for a size
// mismatch, a non-finite position or a label below -1.
void fill_unlabelled_nearest(std::span<const float> positions, std::vector<int>& labels);

// Neighbourhoods below are exact and deterministic: the k nearest by (squared distance, point
// index), squared distances computed in double from the float positions.
//
// Common checks (InvalidInput): positions.size() == 3 N with N = votes.points, all finite;
// votes.votes.size() == N L, all finite and >= 0; initial.size() == N with every label in
// [0, L) (fill the provisional labels first); option values in range.

// The reference's kNN ICM (spec §6 "Reference (compat)"), from the filled provisional labels.
std::vector<int> refine_icm(std::span<const float> positions, const PointVotes& votes,
                            std::span<const int> initial, const IcmOptions& options = {});
IcmResult refine_icm_detailed(std::span<const float> positions, const PointVotes& votes,
                              std::span<const int> initial, const IcmOptions& options = {});

// α-expansion over the symmetrised kNN graph (spec §6 "Graph cut"), from the filled provisional
// labels; labels visited in ascending order until a full cycle lowers no energy. A move is
// kept only when E, recomputed in double, strictly decreases.
std::vector<int> refine_graphcut(std::span<const float> positions, const PointVotes& votes,
                                 std::span<const int> initial, const GraphCutOptions& options = {});
GraphCutResult refine_graphcut_detailed(std::span<const float> positions, const PointVotes& votes,
                                        std::span<const int> initial,
                                        const GraphCutOptions& options = {});

// E(l) of spec §6 for `labels` (for tests and reports): Σ_j D_j(l_j) in point order, then
// λ Σ w_jk [l_j ≠ l_k] over the edges, in double.
double graphcut_energy(std::span<const float> positions, const PointVotes& votes,
                       std::span<const int> labels, const GraphCutOptions& options = {});

}  // namespace partgrasp
