// Prototype clouds of a category (spec §4): k-medoids on the cloud distance
//   D(a, b) = min(D→(a, b), D→(b, a)),  D→(a, b) = Σ_{views k of a} min_{views κ of b} BiSH(G_k^a,
//   G_κ^b)
// (eq. (3) on the clouds' dataset images, K_S slabs on both sides).
#pragma once

#include <cstdint>
#include <vector>

namespace partgrasp {

struct PartDataset;

// D between every pair of a category's clouds, row-major over DatasetCategory::clouds order.
std::vector<std::int64_t> cloud_distance_matrix(const PartDataset& dataset, int category);

// k-medoids with k = dataset.params.prototypes over a symmetric n x n matrix. Clean: PAM (BUILD,
// then SWAP until no swap lowers the total cost; deterministic) or compat (the reference: random
// distinct initial medoids from `seed`, integer mean distances, stop after 5 unchanged iterations).
// Returns the medoids' row indices, ascending; all rows when n <= k.
std::vector<int> k_medoids(const std::vector<std::int64_t>& distance, int n, int k, bool compat,
                           std::uint64_t seed);

// The prototype clouds of `category` (indices into dataset.clouds, ascending).
std::vector<std::int32_t> choose_prototypes(const PartDataset& dataset, int category);

}  // namespace partgrasp
