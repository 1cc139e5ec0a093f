// Label optimisation (spec §5 "Normalisation and the unrefined label", spec §6), checked against
// brute-force definitions written plainly here: O(N²) neighbour search, a direct transcription
// of the reference's ICM rule, and exhaustive minimisation of E(l) on small clouds.
#include "partgrasp/pipeline/recognition/label_optimization.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/threads.hpp"

namespace partgrasp {
namespace {

// ---------------------------------------------------------------------------------------------
// Random inputs.

std::vector<float> random_positions(int n, std::mt19937_64& rng, float extent = 1.f) {
  std::uniform_real_distribution<float> coordinate(0.f, extent);
  std::vector<float> positions(3 * std::size_t(n));
  for (float& x : positions) x = coordinate(rng);
  return positions;
}

// Integer coordinates on a small grid: many exactly equal distances, and duplicate points.
std::vector<float> grid_positions(int n, int side, std::mt19937_64& rng) {
  std::uniform_int_distribution<int> coordinate(0, side - 1);
  std::vector<float> positions(3 * std::size_t(n));
  for (float& x : positions) x = float(coordinate(rng));
  return positions;
}

// Each point is unvoted with probability `unvoted`; otherwise it votes for each label with
// probability `density` (at least one), with weights in [0.05, 3).
PointVotes random_votes(int n, int labels, std::mt19937_64& rng, double unvoted, double density) {
  PointVotes votes(n, labels);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_real_distribution<double> weight(0.05, 3.0);
  std::uniform_int_distribution<int> any_label(0, labels - 1);
  for (int j = 0; j < n; ++j) {
    if (unit(rng) < unvoted) continue;
    bool any = false;
    for (int l = 0; l < labels; ++l)
      if (unit(rng) < density) {
        votes.at(j, l) = weight(rng);
        any = true;
      }
    if (!any) votes.at(j, any_label(rng)) = weight(rng);
  }
  // Segmentation needs one voted point (spec §5); small clouds may draw none.
  if (std::none_of(votes.votes.begin(), votes.votes.end(), [](double v) { return v > 0.0; }))
    votes.at(0, any_label(rng)) = weight(rng);
  return votes;
}

// ---------------------------------------------------------------------------------------------
// Brute-force definitions.

double squared_distance(const std::vector<float>& p, int a, int b) {
  double sum = 0.0;
  for (int c = 0; c < 3; ++c) {
    const double d = double(p[3 * std::size_t(a) + c]) - double(p[3 * std::size_t(b) + c]);
    sum += d * d;
  }
  return sum;
}

// All candidates of `query` sorted by (d², index), the first k kept.
std::vector<int> brute_nearest(const std::vector<float>& p, int query,
                               const std::vector<int>& candidates, int k) {
  std::vector<std::pair<double, int>> ranked;
  for (const int c : candidates) ranked.emplace_back(squared_distance(p, query, c), c);
  std::sort(ranked.begin(), ranked.end());
  std::vector<int> nearest;
  for (int i = 0; i < k && i < int(ranked.size()); ++i) nearest.push_back(ranked[i].second);
  return nearest;
}

std::vector<int> provisional_then_filled(const std::vector<float>& positions,
                                         const PointVotes& votes) {
  std::vector<int> labels = provisional_labels(votes);
  fill_unlabelled_nearest(positions, labels);
  return labels;
}

// The reference's ICM (spec §6 "Reference (compat)"), transcribed as literally as possible.
struct SlowIcm {
  std::vector<int> labels;
  int iterations = 0;
};

SlowIcm slow_icm(const std::vector<float>& p, const PointVotes& votes,
                 const std::vector<int>& initial, int neighbours, double w, int max_iterations) {
  const int n = votes.points;
  std::vector<int> lambda_set;  // Λ, by first appearance
  for (const int l : initial)
    if (std::find(lambda_set.begin(), lambda_set.end(), l) == lambda_set.end())
      lambda_set.push_back(l);
  double total = 0.0;
  for (const double v : votes.votes) total += v;
  const auto psi = [](double x) { return -std::log10(x + 0.1) + std::log10(1.1); };
  const auto data = [&](int j, int l) {
    bool voted = false;
    for (int m = 0; m < votes.labels; ++m) voted = voted || votes.at(j, m) > 0.0;
    if (!voted) return psi(1.0 / double(lambda_set.size()));
    return psi(votes.at(j, l) / total);
  };
  const int k = std::min(neighbours, n);
  std::vector<int> everyone(n);
  std::iota(everyone.begin(), everyone.end(), 0);
  std::vector<std::vector<int>> near(n);
  for (int j = 0; j < n; ++j) near[j] = brute_nearest(p, j, everyone, k);

  SlowIcm result{initial, 0};
  std::vector<bool> change_flag(n, false);
  std::vector<bool> old_change_flag(n, false);
  for (int iteration = 0; iteration < max_iterations; ++iteration) {
    const std::vector<int> old = result.labels;
    for (int j = 0; j < n; ++j) {
      double min_energy = std::numeric_limits<double>::infinity();
      int min_label = old[j];
      for (const int l : lambda_set) {
        double energy = data(j, l);
        for (const int other : near[j]) {
          energy += data(other, old[other]);
          const double s = psi(squared_distance(p, j, other));
          if (old[other] != l)
            energy += w * s;
          else
            energy -= w * s;
        }
        if (energy < min_energy) {
          min_energy = energy;
          min_label = l;
        }
      }
      change_flag[j] = min_label != old[j];
      result.labels[j] = min_label;
    }
    result.iterations = iteration + 1;
    if (change_flag == old_change_flag) break;
    old_change_flag = change_flag;
  }
  return result;
}

// E(l) of spec §6 from its definition: symmetrised kNN graph, w, D, λ.
struct SlowModel {
  int labels = 0;
  double lambda = 1.0;
  std::vector<std::vector<double>> data;   // D_j(l)
  std::vector<std::pair<int, int>> edges;  // j < k
  std::vector<double> weights;             // w_jk
};

SlowModel slow_model(const std::vector<float>& p, const PointVotes& votes,
                     const GraphCutOptions& options) {
  const int n = votes.points;
  SlowModel model;
  model.labels = votes.labels;
  model.lambda = options.lambda;
  model.data.assign(n, std::vector<double>(votes.labels, 0.0));
  for (int j = 0; j < n; ++j) {
    double total = 0.0;
    for (int l = 0; l < votes.labels; ++l) total += votes.at(j, l);
    if (!(total > 0.0)) continue;  // unvoted: D ≡ 0
    for (int l = 0; l < votes.labels; ++l)
      model.data[j][l] = votes.at(j, l) > 0.0 ? -std::log((votes.at(j, l) + options.epsilon) /
                                                          (total + votes.labels * options.epsilon))
                                              : options.forbidden;
  }
  if (n < 2) return model;
  const int k = std::min(options.neighbours, n - 1);
  std::vector<std::vector<int>> near(n);
  double spacing = 0.0;
  for (int j = 0; j < n; ++j) {
    std::vector<int> others;
    for (int o = 0; o < n; ++o)
      if (o != j) others.push_back(o);
    near[j] = brute_nearest(p, j, others, k);
    spacing += std::sqrt(squared_distance(p, j, near[j].front()));
  }
  spacing /= n;
  std::set<std::pair<int, int>> edge_set;
  for (int j = 0; j < n; ++j)
    for (const int o : near[j]) edge_set.emplace(std::min(j, o), std::max(j, o));
  for (const auto& [a, b] : edge_set) {
    const double d2 = squared_distance(p, a, b);
    model.edges.emplace_back(a, b);
    model.weights.push_back(d2 == 0.0 ? 1.0 : std::exp(-d2 / (2.0 * spacing * spacing)));
  }
  return model;
}

double slow_energy(const SlowModel& model, const std::vector<int>& labels) {
  double energy = 0.0;
  for (std::size_t j = 0; j < labels.size(); ++j) energy += model.data[j][labels[j]];
  for (std::size_t e = 0; e < model.edges.size(); ++e)
    if (labels[model.edges[e].first] != labels[model.edges[e].second])
      energy += model.lambda * model.weights[e];
  return energy;
}

// min over all L^N labellings.
double brute_minimum(const SlowModel& model, int n) {
  std::vector<int> labels(n, 0);
  double best = std::numeric_limits<double>::infinity();
  for (;;) {
    best = std::min(best, slow_energy(model, labels));
    int i = 0;
    while (i < n && ++labels[i] == model.labels) labels[i++] = 0;
    if (i == n) break;
  }
  return best;
}

// min over every α-expansion move from `labels` (all subsets of the non-α points switching).
double best_expansion(const SlowModel& model, const std::vector<int>& labels, int alpha) {
  std::vector<int> movable;
  for (int j = 0; j < int(labels.size()); ++j)
    if (labels[j] != alpha) movable.push_back(j);
  double best = std::numeric_limits<double>::infinity();
  for (std::uint64_t mask = 0; mask < (std::uint64_t(1) << movable.size()); ++mask) {
    std::vector<int> moved = labels;
    for (std::size_t b = 0; b < movable.size(); ++b)
      if (mask >> b & 1) moved[movable[b]] = alpha;
    best = std::min(best, slow_energy(model, moved));
  }
  return best;
}

double tolerance(double energy) {
  return 1e-9 * std::max(1.0, std::fabs(energy));
}

// ---------------------------------------------------------------------------------------------
// provisional_labels

TEST(ProvisionalLabels, ArgmaxTiesToLowerIndexUnvotedMinusOne) {
  PointVotes votes(5, 3);
  votes.at(0, 1) = 2.0;
  votes.at(0, 2) = 2.0;  // tie 1/2 -> 1
  votes.at(2, 0) = 5.0;
  votes.at(2, 1) = 1.0;
  votes.at(2, 2) = 5.0;  // tie 0/2 -> 0
  votes.at(3, 2) = 1e-300;
  votes.at(4, 0) = 0.0;  // explicit zeros are no vote
  EXPECT_EQ(provisional_labels(votes), (std::vector<int>{1, -1, 0, 2, -1}));
  EXPECT_TRUE(votes.voted(0));
  EXPECT_FALSE(votes.voted(1));
  EXPECT_TRUE(votes.voted(3));
  EXPECT_FALSE(votes.voted(4));
}

TEST(ProvisionalLabels, MatchesBruteForceOnRandomIntegerVotes) {
  std::mt19937_64 rng(1101);
  std::uniform_int_distribution<int> small(0, 2);  // many ties and many unvoted points
  for (int trial = 0; trial < 50; ++trial) {
    const int labels = 1 + trial % 5;
    PointVotes votes(300, labels);
    for (double& v : votes.votes) v = small(rng) == 2 ? double(small(rng)) : 0.0;
    const std::vector<int> got = provisional_labels(votes);
    for (int j = 0; j < votes.points; ++j) {
      double top = 0.0;
      for (int l = 0; l < labels; ++l) top = std::max(top, votes.at(j, l));
      int expected = -1;
      if (top > 0.0)
        for (int l = labels - 1; l >= 0; --l)
          if (votes.at(j, l) == top) expected = l;
      ASSERT_EQ(got[j], expected) << "trial " << trial << " point " << j;
    }
  }
}

TEST(ProvisionalLabels, RejectsBadVotes) {
  PointVotes votes(2, 2);
  votes.at(1, 0) = -1.0;
  EXPECT_THROW(provisional_labels(votes), InvalidInput);
  votes.at(1, 0) = std::nan("");
  EXPECT_THROW(provisional_labels(votes), InvalidInput);
  PointVotes short_votes(2, 2);
  short_votes.votes.pop_back();
  EXPECT_THROW(provisional_labels(short_votes), InvalidInput);
}

// ---------------------------------------------------------------------------------------------
// fill_unlabelled_nearest

void check_fill(const std::vector<float>& positions, const std::vector<int>& labels) {
  std::vector<int> filled = labels;
  fill_unlabelled_nearest(positions, filled);
  std::vector<int> labelled;
  for (int j = 0; j < int(labels.size()); ++j)
    if (labels[j] >= 0) labelled.push_back(j);
  for (int j = 0; j < int(labels.size()); ++j) {
    if (labels[j] >= 0) {
      ASSERT_EQ(filled[j], labels[j]) << "labelled point " << j << " changed";
      continue;
    }
    const int nearest = brute_nearest(positions, j, labelled, 1).front();
    ASSERT_EQ(filled[j], labels[nearest]) << "point " << j << " nearest " << nearest;
  }
}

TEST(FillUnlabelledNearest, MatchesBruteForceOnRandomClouds) {
  std::mt19937_64 rng(2202);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<int> label(0, 6);
  int cases = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int n = 1 + trial * 7;
    const std::vector<float> positions = random_positions(n, rng);
    const double missing = trial % 3 == 0 ? 0.9 : 0.4;
    std::vector<int> labels(n);
    for (int& l : labels) l = unit(rng) < missing ? -1 : label(rng);
    labels[std::size_t(trial) % std::size_t(n)] = label(rng);  // at least one labelled
    check_fill(positions, labels);
    ++cases;
  }
  EXPECT_EQ(cases, 60);
}

TEST(FillUnlabelledNearest, TiesGoToTheLowerIndexOnAGrid) {
  std::mt19937_64 rng(2203);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<int> label(0, 9);
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 50 + 10 * trial;
    const std::vector<float> positions = grid_positions(n, 3 + trial % 4, rng);
    std::vector<int> labels(n);
    for (int& l : labels) l = unit(rng) < 0.5 ? -1 : label(rng);
    labels[0] = label(rng);
    check_fill(positions, labels);
  }
}

TEST(FillUnlabelledNearest, LargeCloud) {
  std::mt19937_64 rng(2204);
  const int n = 6000;
  const std::vector<float> positions = random_positions(n, rng);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<int> labels(n);
  for (int& l : labels) l = unit(rng) < 0.2 ? -1 : int(unit(rng) * 4);
  check_fill(positions, labels);
}

TEST(FillUnlabelledNearest, NoLabelledPointIsNoSolution) {
  std::vector<int> labels(4, -1);
  const std::vector<float> positions(12, 0.f);
  EXPECT_THROW(fill_unlabelled_nearest(positions, labels), NoSolution);
  std::vector<int> none;
  EXPECT_THROW(fill_unlabelled_nearest({}, none), NoSolution);
}

TEST(FillUnlabelledNearest, RejectsBadInput) {
  std::vector<int> labels{0, -1, 1};
  EXPECT_THROW(fill_unlabelled_nearest(std::vector<float>(8, 0.f), labels), InvalidInput);
  std::vector<float> positions(9, 0.f);
  positions[4] = std::numeric_limits<float>::infinity();
  EXPECT_THROW(fill_unlabelled_nearest(positions, labels), InvalidInput);
  std::vector<int> bad{0, -2, 1};
  EXPECT_THROW(fill_unlabelled_nearest(std::vector<float>(9, 0.f), bad), InvalidInput);
}

// ---------------------------------------------------------------------------------------------
// refine_icm

TEST(RefineIcm, MatchesTheSpecRuleOnRandomClouds) {
  std::mt19937_64 rng(3303);
  std::uniform_int_distribution<int> size(150, 250);
  int cases = 0;
  int changed_points = 0;
  for (int trial = 0; trial < 48; ++trial) {
    const int n = size(rng);
    const int labels = 2 + trial % 4;
    const int neighbours = trial % 3 == 0 ? 50 : (trial % 3 == 1 ? 8 : 20);
    const double w = trial % 2 == 0 ? 0.1 : 0.002;  // 0.002: the data term matters
    const std::vector<float> positions = random_positions(n, rng, 0.3f);
    const PointVotes votes = random_votes(n, labels, rng, 0.3, 0.35);
    const std::vector<int> initial = provisional_then_filled(positions, votes);
    const IcmOptions options{neighbours, w, 100};
    const IcmResult got = refine_icm_detailed(positions, votes, initial, options);
    const SlowIcm expected = slow_icm(positions, votes, initial, neighbours, w, 100);
    ASSERT_EQ(got.labels, expected.labels) << "trial " << trial;
    ASSERT_EQ(got.iterations, expected.iterations) << "trial " << trial;
    EXPECT_EQ(got.converged, got.iterations < 100);
    EXPECT_EQ(refine_icm(positions, votes, initial, options), got.labels);
    for (int j = 0; j < n; ++j) changed_points += got.labels[j] != initial[j];
    ++cases;
  }
  EXPECT_EQ(cases, 48);
  EXPECT_GT(changed_points, 0) << "the ICM never changed a label: the test is vacuous";
}

TEST(RefineIcm, MatchesTheSpecRuleWithTiedDistances) {
  // Integer grid: the K-th neighbour is often tied; N(j) is the first K by (d², index).
  std::mt19937_64 rng(3304);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 120 + 5 * trial;
    const int labels = 2 + trial % 3;
    const std::vector<float> positions = grid_positions(n, 6, rng);
    const PointVotes votes = random_votes(n, labels, rng, 0.3, 0.4);
    const std::vector<int> initial = provisional_then_filled(positions, votes);
    const int neighbours = 5 + trial % 4 * 5;
    const IcmOptions options{neighbours, 0.1, 100};
    const IcmResult got = refine_icm_detailed(positions, votes, initial, options);
    const SlowIcm expected = slow_icm(positions, votes, initial, neighbours, 0.1, 100);
    ASSERT_EQ(got.labels, expected.labels) << "trial " << trial;
    ASSERT_EQ(got.iterations, expected.iterations) << "trial " << trial;
  }
}

TEST(RefineIcm, TiesGoToTheFirstLabelOfLambda) {
  // Without smoothness E_j(l) = ψ_j(l) + a constant. Point 2 votes equally for labels 0 and 2;
  // Λ = (2, 0) by first appearance, so ICM picks 2 though the provisional argmax picked 0.
  const std::vector<float> positions{0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 2.f, 0.f, 0.f};
  PointVotes votes(3, 3);
  votes.at(0, 2) = 1.0;
  votes.at(1, 0) = 1.0;
  votes.at(2, 0) = 1.0;
  votes.at(2, 2) = 1.0;
  const std::vector<int> initial = provisional_then_filled(positions, votes);
  ASSERT_EQ(initial, (std::vector<int>{2, 0, 0}));
  const IcmResult got = refine_icm_detailed(positions, votes, initial, {50, 0.0, 100});
  EXPECT_EQ(got.labels, (std::vector<int>{2, 0, 2}));
  // Sweep 1 changes point 2, sweep 2 nothing (differs from sweep 1), sweep 3 nothing: stop.
  EXPECT_EQ(got.iterations, 3);
  EXPECT_TRUE(got.converged);

  // The same on random clouds with integer votes (many equal ψ).
  std::mt19937_64 rng(3306);
  std::uniform_int_distribution<int> small(0, 3);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 100 + trial;
    const int labels = 2 + trial % 4;
    const std::vector<float> cloud = random_positions(n, rng);
    PointVotes integer_votes(n, labels);
    for (double& v : integer_votes.votes) v = small(rng) == 3 ? double(1 + small(rng) % 2) : 0.0;
    integer_votes.at(0, 0) = 1.0;
    const std::vector<int> start = provisional_then_filled(cloud, integer_votes);
    const double w = trial % 2 == 0 ? 0.0 : 1e-3;
    const IcmResult result = refine_icm_detailed(cloud, integer_votes, start, {10, w, 100});
    const SlowIcm expected = slow_icm(cloud, integer_votes, start, 10, w, 100);
    ASSERT_EQ(result.labels, expected.labels) << "trial " << trial;
    ASSERT_EQ(result.iterations, expected.iterations) << "trial " << trial;
  }
}

TEST(RefineIcm, FewerPointsThanNeighboursAndIterationCap) {
  std::mt19937_64 rng(3305);
  for (const int n : {1, 2, 7, 30}) {
    const std::vector<float> positions = random_positions(n, rng);
    const PointVotes votes = random_votes(n, 3, rng, 0.2, 0.5);
    const std::vector<int> initial = provisional_then_filled(positions, votes);
    for (const int cap : {0, 1, 2, 100}) {
      const IcmResult got = refine_icm_detailed(positions, votes, initial, {50, 0.1, cap});
      const SlowIcm expected = slow_icm(positions, votes, initial, 50, 0.1, cap);
      EXPECT_EQ(got.labels, expected.labels) << "n " << n << " cap " << cap;
      EXPECT_EQ(got.iterations, expected.iterations) << "n " << n << " cap " << cap;
    }
  }
}

TEST(RefineIcm, RejectsBadInput) {
  const std::vector<float> positions(9, 0.f);
  PointVotes votes(3, 2);
  votes.at(0, 0) = 1.0;
  EXPECT_THROW(refine_icm(positions, votes, std::vector<int>{0, -1, 0}), InvalidInput);
  EXPECT_THROW(refine_icm(positions, votes, std::vector<int>{0, 2, 0}), InvalidInput);
  EXPECT_THROW(refine_icm(positions, votes, std::vector<int>{0, 0}), InvalidInput);
  EXPECT_THROW(refine_icm(std::vector<float>(6, 0.f), votes, std::vector<int>{0, 0, 0}),
               InvalidInput);
  EXPECT_THROW(refine_icm(positions, votes, std::vector<int>{0, 0, 0}, {0, 0.1, 100}),
               InvalidInput);
}

// ---------------------------------------------------------------------------------------------
// refine_graphcut and graphcut_energy

TEST(GraphCutEnergy, MatchesTheDefinition) {
  std::mt19937_64 rng(4404);
  std::uniform_int_distribution<int> size(2, 80);
  for (int trial = 0; trial < 60; ++trial) {
    const int n = size(rng);
    const int labels = 2 + trial % 4;
    const std::vector<float> positions =
        trial % 4 == 3 ? grid_positions(n, 4, rng) : random_positions(n, rng);
    const PointVotes votes = random_votes(n, labels, rng, 0.25, 0.5);
    GraphCutOptions options;
    options.neighbours = trial % 2 == 0 ? 10 : 4;
    options.lambda = 0.5 + trial % 3;
    const SlowModel model = slow_model(positions, votes, options);
    std::uniform_int_distribution<int> any_label(0, labels - 1);
    for (int draw = 0; draw < 5; ++draw) {
      std::vector<int> labelling(n);
      for (int& l : labelling) l = any_label(rng);
      const double expected = slow_energy(model, labelling);
      EXPECT_NEAR(graphcut_energy(positions, votes, labelling, options), expected,
                  1e-12 * std::max(1.0, expected))
          << "trial " << trial;
    }
  }
}

TEST(RefineGraphCut, TwoLabelsReachTheGlobalMinimum) {
  std::mt19937_64 rng(5505);
  std::uniform_int_distribution<int> size(2, 12);
  std::uniform_real_distribution<double> lambda(0.2, 4.0);
  int cases = 0;
  int improved = 0;
  for (int trial = 0; trial < 240; ++trial) {
    const int n = size(rng);
    const std::vector<float> positions = random_positions(n, rng);
    const PointVotes votes = random_votes(n, 2, rng, 0.3, 0.6);
    GraphCutOptions options;
    options.neighbours = trial % 3 == 0 ? 3 : 10;
    options.lambda = trial % 2 == 0 ? 1.0 : lambda(rng);
    const std::vector<int> initial = provisional_then_filled(positions, votes);
    const GraphCutResult got = refine_graphcut_detailed(positions, votes, initial, options);
    const SlowModel model = slow_model(positions, votes, options);
    const double minimum = brute_minimum(model, n);
    ASSERT_NEAR(slow_energy(model, got.labels), minimum, tolerance(minimum)) << "trial " << trial;
    EXPECT_NEAR(got.energy, slow_energy(model, got.labels), tolerance(minimum));
    EXPECT_NEAR(got.initial_energy, slow_energy(model, initial), tolerance(minimum));
    improved += got.accepted > 0;
    ++cases;
  }
  EXPECT_EQ(cases, 240);
  EXPECT_GT(improved, 20) << "few instances needed a move: the test is weak";
}

TEST(RefineGraphCut, MoreLabelsWithinTheExpansionBoundAndLocallyOptimal) {
  std::mt19937_64 rng(6606);
  int cases = 0;
  int improved = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const int labels = 3 + trial % 2;
    const int n = 2 + trial % (labels == 3 ? 7 : 6);  // 3^8 and 4^7 labellings at most
    const std::vector<float> positions = random_positions(n, rng);
    const PointVotes votes = random_votes(n, labels, rng, 0.35, 0.5);
    GraphCutOptions options;
    options.neighbours = trial % 3 == 0 ? 2 : 10;
    options.lambda = trial % 4 == 0 ? 3.0 : 1.0;
    const std::vector<int> initial = provisional_then_filled(positions, votes);
    const GraphCutResult got = refine_graphcut_detailed(positions, votes, initial, options);
    const SlowModel model = slow_model(positions, votes, options);
    const double energy = slow_energy(model, got.labels);
    const double minimum = brute_minimum(model, n);
    EXPECT_LE(energy, slow_energy(model, initial) + tolerance(energy)) << "trial " << trial;
    // Boykov–Veksler–Zabih: a local minimum w.r.t. expansions is within 2 c of the optimum,
    // c = 1 for Potts.
    EXPECT_LE(energy, 2.0 * minimum + tolerance(minimum)) << "trial " << trial;
    EXPECT_GE(energy, minimum - tolerance(minimum));
    for (int alpha = 0; alpha < labels; ++alpha)
      ASSERT_GE(best_expansion(model, got.labels, alpha), energy - tolerance(energy))
          << "trial " << trial << ": an α = " << alpha << " move lowers E";
    improved += got.accepted > 0;
    ++cases;
  }
  EXPECT_EQ(cases, 200);
  EXPECT_GT(improved, 20);
}

TEST(RefineGraphCut, DeterministicAcrossRunsAndThreadCounts) {
  std::mt19937_64 rng(7707);
  const int n = 3000;
  const std::vector<float> positions = random_positions(n, rng);
  const PointVotes votes = random_votes(n, 4, rng, 0.3, 0.4);
  const std::vector<int> initial = provisional_then_filled(positions, votes);
  const GraphCutResult first = refine_graphcut_detailed(positions, votes, initial);
  const GraphCutResult second = refine_graphcut_detailed(positions, votes, initial);
  set_thread_count(1);
  const GraphCutResult single = refine_graphcut_detailed(positions, votes, initial);
  const IcmResult icm_single = refine_icm_detailed(positions, votes, initial);
  set_thread_count(0);
  const IcmResult icm_all = refine_icm_detailed(positions, votes, initial);
  EXPECT_EQ(first.labels, second.labels);
  EXPECT_EQ(first.labels, single.labels);
  EXPECT_EQ(first.energy, single.energy);
  EXPECT_EQ(first.expansions, single.expansions);
  EXPECT_EQ(icm_single.labels, icm_all.labels);
  EXPECT_LT(first.energy, first.initial_energy);
  EXPECT_NEAR(first.energy, graphcut_energy(positions, votes, first.labels), 1e-9 * first.energy);
}

TEST(RefineGraphCut, CleansANoisyTwoPartCloud) {
  // Two clusters, the boxes [0,1]³ (part 0) and [1.25,2.25]×[0,1]² (part 1). Every point votes
  // for both parts, 2:1 for its own (±20%); 10% of points have the ratio flipped.
  std::mt19937_64 rng(8808);
  const int n = 4000;
  std::uniform_real_distribution<float> unit_f(0.f, 1.f);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_real_distribution<double> jitter(0.8, 1.2);
  std::vector<float> positions(3 * std::size_t(n));
  std::vector<int> truth(n);
  PointVotes votes(n, 2);
  for (int j = 0; j < n; ++j) {
    truth[j] = j % 2;
    positions[3 * j] = unit_f(rng) + 1.25f * float(truth[j]);
    positions[3 * j + 1] = unit_f(rng);
    positions[3 * j + 2] = unit_f(rng);
    const bool flipped = unit(rng) < 0.1;
    votes.at(j, truth[j]) = (flipped ? 1.0 : 2.0) * jitter(rng);
    votes.at(j, 1 - truth[j]) = (flipped ? 2.0 : 1.0) * jitter(rng);
  }
  const std::vector<int> initial = provisional_then_filled(positions, votes);
  const auto accuracy = [&](const std::vector<int>& labels) {
    int correct = 0;
    for (int j = 0; j < n; ++j) correct += labels[j] == truth[j];
    return double(correct) / n;
  };
  const GraphCutResult got = refine_graphcut_detailed(positions, votes, initial);
  EXPECT_LT(accuracy(initial), 0.92);
  EXPECT_GT(accuracy(got.labels), 0.99) << "from " << accuracy(initial);
  EXPECT_LT(got.energy, got.initial_energy);
  EXPECT_LE(got.energy, graphcut_energy(positions, votes, truth) + 1e-9 * got.energy);
}

TEST(RefineGraphCut, UnvotedPointsFollowTheirNeighbours) {
  // D ≡ 0 for unvoted points: only the Potts term decides, so an unvoted point inside a region
  // of one label takes it, whatever the 1-NN fill gave.
  std::mt19937_64 rng(8809);
  const int n = 400;
  const std::vector<float> positions = random_positions(n, rng);
  PointVotes votes(n, 2);
  std::vector<int> initial(n, 0);
  for (int j = 0; j < n; ++j) {
    const bool voted = j % 5 != 0;
    if (voted) votes.at(j, 0) = 1.0;
    initial[j] = voted ? 0 : 1;  // a deliberately bad start for the unvoted points
  }
  const GraphCutResult got = refine_graphcut_detailed(positions, votes, initial);
  EXPECT_EQ(got.labels, std::vector<int>(n, 0));
  const double data_only = -std::log((1.0 + 1e-3) / (1.0 + 2e-3)) * (n - n / 5);
  EXPECT_NEAR(got.energy, data_only, 1e-12) << "only the data terms of the voted points remain";
}

TEST(RefineGraphCut, RejectsBadInput) {
  const std::vector<float> positions(9, 0.f);
  PointVotes votes(3, 2);
  votes.at(0, 0) = 1.0;
  const std::vector<int> labels{0, 0, 0};
  EXPECT_THROW(refine_graphcut(positions, votes, std::vector<int>{0, -1, 0}), InvalidInput);
  EXPECT_THROW(graphcut_energy(positions, votes, std::vector<int>{0, 0, 5}), InvalidInput);
  GraphCutOptions options;
  options.epsilon = 0.0;
  EXPECT_THROW(refine_graphcut(positions, votes, labels, options), InvalidInput);
  options = {};
  options.lambda = -1.0;
  EXPECT_THROW(refine_graphcut(positions, votes, labels, options), InvalidInput);
  options = {};
  options.neighbours = 0;
  EXPECT_THROW(graphcut_energy(positions, votes, labels, options), InvalidInput);
}

}  // namespace
}  // namespace partgrasp
