// The tabletop and the objects on it (paper.md §III step 2): "the tabletop is detected as the
// dominant plane using RANSAC plane fitting, with a threshold th_plane (2 cm). After removing
// the points in Σ that belong to the tabletop the remaining points are partitioned into clusters
// T_i using Euclidean clustering, with distance threshold th_cl (2 cm)."
//
// All points are in the world frame, metres. PCL stays in the .cpp file (architecture.md §1).
// Results depend only on the inputs and options (the seed included), never on the thread count.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "partgrasp/engine/surfel_cloud.hpp"

namespace partgrasp {

// The plane n·p + offset = 0, n of unit length. find_table() orients n toward the expected
// normal (+z by default), so objects on the table have signed_distance > 0.
struct TablePlane {
  Eigen::Vector3f normal_W = Eigen::Vector3f::UnitZ();
  float offset = 0.f;
  float signed_distance(const Eigen::Vector3f& p_W) const { return normal_W.dot(p_W) + offset; }
};

struct TableOptions {
  float distance_threshold = 0.02f;  // th_plane, metres: a surfel within it is a table inlier
  int max_iterations = 1000;         // RANSAC hypotheses at most (>= 1)
  double probability = 0.999;        // stop early once an all-inlier sample is this likely
  std::uint64_t seed = 0;            // RANSAC draws: SplitMix64(seed, iteration)
  // Only planes whose normal lies within max_angle_deg of this direction are taken, so that a
  // wall or a big object face is not mistaken for the table; nullopt accepts any plane (then n
  // is oriented toward +z when it has a z component, else left as fitted).
  std::optional<Eigen::Vector3f> expected_normal_W = Eigen::Vector3f::UnitZ();
  float max_angle_deg = 15.f;
  // Hypotheses are scored on at most this many surfels drawn once from the cloud (0: all); the
  // winner is then refined on the whole cloud.
  int score_sample = 20000;
  // Least-squares refits of the plane on its inliers after RANSAC (0: none).
  int refine_iterations = 3;
  int min_inliers = 100;  // fewer inliers than this: NoSolution
};

struct TableFit {
  TablePlane plane;
  std::vector<std::int32_t> inliers;  // indices into the cloud, ascending
  int iterations = 0;                 // RANSAC hypotheses drawn
};

// RANSAC plane fit (three-point hypotheses, SplitMix64 draws, scored by inlier count, ties to
// the earlier hypothesis) followed by least-squares refits on the inliers. Throws InvalidInput
// for an invalid cloud (validate()) or options out of range, NoSolution when fewer than
// min_inliers surfels (or fewer than 3) fit a plane with an acceptable normal.
TableFit find_table(const SurfelCloud& scene, const TableOptions& options = {});

struct ObjectOptions {
  TableOptions table;
  float cluster_tolerance = 0.02f;  // th_cl, metres: voxels closer than this join a cluster
  // Surfels are binned into cubic voxels of this edge (metres) before clustering, and each
  // surfel goes to the cluster of its voxel; 0 clusters the surfels themselves.
  float voxel_leaf = 0.005f;
  // Kept: surfels with signed distance to the table greater than this (metres). Negative (the
  // default): automatic, the table's own thickness in the map, 4 σ̂ clamped into
  // [min_height_floor, table.distance_threshold], where σ̂ = 1.4826 · MAD of the up-facing
  // inliers' distances to the plane. The paper removes every inlier of the 2 cm RANSAC band
  // (th_plane), which cuts the lower 2 cm off every object: all of a hammer lying on its side.
  float min_height = -1.f;
  float min_height_floor = 0.008f;
  float max_height = 1.0f;  // and at most this far above the table (metres)
  // Kept only when their projection onto the table plane lies inside the convex hull of the
  // table inliers (grown by extent_margin metres): drops what stands beside the table.
  bool within_table_extent = true;
  float extent_margin = 0.0f;
  // Clusters with fewer / more surfels (not voxels) than these are dropped.
  int min_cluster_points = 50;
  int max_cluster_points = 10'000'000;
};

struct ObjectClusters {
  TableFit table;
  float table_sigma = 0.f;  // σ̂: the robust spread of the table's surfels about the plane (m)
  float min_height = 0.f;   // the height the clusters start at (ObjectOptions::min_height)
  // One cloud per object, each a subset of the scene with all its attributes, in the order of
  // `indices`. Clusters are sorted by surfel count (descending), then by centroid x, y, z.
  std::vector<SurfelCloud> clusters;
  std::vector<std::vector<std::int32_t>> indices;  // into the scene, ascending per cluster
};

// find_table(), then the surfels above the table (see ObjectOptions), voxelised, split into
// Euclidean clusters (pcl::EuclideanClusterExtraction on a kd-tree; clusters are the connected
// components of "closer than cluster_tolerance", so objects that touch or come closer than the
// tolerance merge into one cluster). Throws as find_table() does, and InvalidInput for options
// out of range.
ObjectClusters extract_objects(const SurfelCloud& scene, const ObjectOptions& options = {});

}  // namespace partgrasp
