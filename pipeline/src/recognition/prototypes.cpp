#include "partgrasp/pipeline/recognition/prototypes.hpp"

#include <algorithm>
#include <limits>
#include <random>

#include <tbb/parallel_for.h>

#include "partgrasp/kernels/image_search.hpp"
#include "partgrasp/pipeline/recognition/part_dataset.hpp"

namespace partgrasp {

std::vector<std::int64_t> cloud_distance_matrix(const PartDataset& ds, int category) {
  const std::vector<std::int32_t>& clouds = ds.categories.at(category).clouds;
  const int n = int(clouds.size());
  std::vector<std::vector<const SlabImage*>> banks(n);
  for (int a = 0; a < n; ++a) {
    const DatasetCloud& c = ds.clouds[clouds[a]];
    for (int v = 0; v < c.image_count; ++v) banks[a].push_back(&ds.images[c.first_image + v].slabs);
  }
  // D→(a, b) for every ordered pair, in parallel over pairs (each search sequential).
  std::vector<std::int64_t> directed(std::size_t(n) * n, 0);
  SearchOptions search;
  search.bish = ds.params.bish_options();
  search.parallel = false;
  tbb::parallel_for(0, n * n, [&](int ab) {
    const int a = ab / n, b = ab % n;
    if (a == b) return;
    std::int64_t sum = 0;
    for (const SlabImage* g : banks[a]) sum += nearest_image(*g, banks[b], search).value;
    directed[ab] = sum;
  });
  std::vector<std::int64_t> d(std::size_t(n) * n, 0);
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      d[std::size_t(a) * n + b] =
          std::min(directed[std::size_t(a) * n + b], directed[std::size_t(b) * n + a]);
  return d;
}

namespace {

// Assigns every row to its nearest medoid (ties to the earlier medoid in `medoids`).
std::vector<int> assign(const std::vector<std::int64_t>& d, int n,
                        const std::vector<int>& medoids) {
  std::vector<int> cluster(n, 0);
  for (int i = 0; i < n; ++i) {
    std::int64_t best = std::numeric_limits<std::int64_t>::max();
    for (int m = 0; m < int(medoids.size()); ++m) {
      const std::int64_t v = d[std::size_t(i) * n + medoids[m]];
      if (v < best) {
        best = v;
        cluster[i] = m;
      }
    }
  }
  return cluster;
}

// The member with the least total (compat: integer mean) distance to the cluster's members, the
// first member on ties.
std::vector<int> update(const std::vector<std::int64_t>& d, int n, const std::vector<int>& cluster,
                        int k, bool compat) {
  std::vector<int> medoids(k, -1);
  std::vector<std::int64_t> best(k, std::numeric_limits<std::int64_t>::max());
  std::vector<int> size(k, 0);
  for (int i = 0; i < n; ++i) ++size[cluster[i]];
  for (int i = 0; i < n; ++i) {
    const int c = cluster[i];
    std::int64_t sum = 0;
    for (int j = 0; j < n; ++j)
      if (cluster[j] == c) sum += d[std::size_t(i) * n + j];
    // The reference sums in an int and divides by the member count (integer division).
    const std::int64_t score = compat ? std::int64_t(std::int32_t(sum)) / size[c] : sum;
    if (score < best[c]) {
      best[c] = score;
      medoids[c] = i;
    }
  }
  return medoids;
}

}  // namespace

std::vector<int> k_medoids(const std::vector<std::int64_t>& d, int n, int k, bool compat,
                           std::uint64_t seed) {
  std::vector<int> all(n);
  for (int i = 0; i < n; ++i) all[i] = i;
  if (n <= k) return all;
  std::vector<int> medoids;
  if (compat) {
    // The reference draws distinct medoids at random (its seed is the clock; ours is given).
    std::mt19937_64 rng(seed);
    std::shuffle(all.begin(), all.end(), rng);
    medoids.assign(all.begin(), all.begin() + k);
  } else {
    // PAM BUILD: the most central row, then greedily the row that lowers the total most.
    std::vector<std::int64_t> nearest(n, std::numeric_limits<std::int64_t>::max());
    for (int step = 0; step < k; ++step) {
      int pick = -1;
      std::int64_t pick_total = std::numeric_limits<std::int64_t>::max();
      for (int c = 0; c < n; ++c) {
        if (std::find(medoids.begin(), medoids.end(), c) != medoids.end()) continue;
        std::int64_t total = 0;
        for (int i = 0; i < n; ++i) total += std::min(nearest[i], d[std::size_t(i) * n + c]);
        if (total < pick_total) {
          pick_total = total;
          pick = c;
        }
      }
      medoids.push_back(pick);
      for (int i = 0; i < n; ++i) nearest[i] = std::min(nearest[i], d[std::size_t(i) * n + pick]);
    }
  }
  if (!compat) {
    // PAM SWAP: apply the best cost-lowering (medoid, non-medoid) swap until none lowers the
    // total; ties to the first pair in (medoid slot, row) order. Deterministic.
    auto total = [&](const std::vector<int>& m) {
      std::int64_t sum = 0;
      for (int i = 0; i < n; ++i) {
        std::int64_t best = std::numeric_limits<std::int64_t>::max();
        for (int j : m) best = std::min(best, d[std::size_t(i) * n + j]);
        sum += best;
      }
      return sum;
    };
    std::int64_t current = total(medoids);
    for (int round = 0; round < 1000; ++round) {
      int best_slot = -1, best_row = -1;
      std::int64_t best_total = current;
      for (int slot = 0; slot < k; ++slot)
        for (int o = 0; o < n; ++o) {
          if (std::find(medoids.begin(), medoids.end(), o) != medoids.end()) continue;
          std::vector<int> trial = medoids;
          trial[slot] = o;
          const std::int64_t t = total(trial);
          if (t < best_total) {
            best_total = t;
            best_slot = slot;
            best_row = o;
          }
        }
      if (best_slot < 0) break;
      medoids[best_slot] = best_row;
      current = best_total;
    }
  } else {
    // The reference: alternate assignment and update until the medoids stay the same for 5
    // iterations in a row (bounded here).
    int unchanged = 0;
    for (int iteration = 0; iteration < 1000 && unchanged < 5; ++iteration) {
      const std::vector<int> cluster = assign(d, n, medoids);
      std::vector<int> next = update(d, n, cluster, k, compat);
      for (int m = 0; m < k; ++m)
        if (next[m] < 0) next[m] = medoids[m];  // an empty cluster keeps its medoid
      unchanged = next == medoids ? unchanged + 1 : 0;
      medoids = std::move(next);
    }
  }
  std::sort(medoids.begin(), medoids.end());
  medoids.erase(std::unique(medoids.begin(), medoids.end()), medoids.end());
  return medoids;
}

std::vector<std::int32_t> choose_prototypes(const PartDataset& ds, int category) {
  const std::vector<std::int32_t>& clouds = ds.categories.at(category).clouds;
  const int n = int(clouds.size());
  const int k = ds.params.prototypes;
  std::vector<int> rows;
  if (n <= k) {
    for (int i = 0; i < n; ++i) rows.push_back(i);
  } else {
    rows = k_medoids(cloud_distance_matrix(ds, category), n, k, ds.params.prototypes_compat,
                     ds.params.seed + std::uint64_t(category));
  }
  std::vector<std::int32_t> out;
  for (int r : rows) out.push_back(clouds[r]);
  return out;
}

}  // namespace partgrasp
