// OccupancyMap: the occupancy octree Ω of the scene (paper.md §III steps 1-2), over OctoMap.
//
// Every voxel is free, occupied or unknown. Depth frames are inserted as point clouds with their
// sensor origin: the voxel of each return is a hit, the voxels the ray crosses before it are
// misses (OctoMap's log-odds update, one update per voxel per frame). The motion planner later
// treats occupied AND unknown voxels as obstacles, and before planning every voxel near an
// object to grasp is set free (clear_near), since the grasp must touch that object.
//
// Frames and units: all points in the world frame, metres. A voxel with integer key k covers
// [k·res, (k+1)·res) on each axis around the origin (OctoMap's keys, depth 16: the map reaches
// ±32768·res, ±655 m at 2 cm). OctoMap types stay in the .cpp file (architecture.md §1).
//
// Thread contract: the const queries may run from many threads at once; insert, clear_near and
// read/assignment must not run concurrently with anything else on the same map.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "partgrasp/engine/surfel_cloud.hpp"
#include "partgrasp/pipeline/scan/depth_frame.hpp"

namespace partgrasp {

// An axis-aligned box in the world frame, metres; min <= max on every axis.
struct WorldBox {
  Eigen::Vector3f min_W = Eigen::Vector3f::Zero();
  Eigen::Vector3f max_W = Eigen::Vector3f::Zero();
};

enum class VoxelState : std::uint8_t { free, occupied, unknown };

struct OccupancyMapOptions {
  float resolution = 0.02f;  // voxel edge, metres (R_octree); finite and > 0
  // The workspace to map. When set, only voxels whose centre lies in the box are ever updated
  // (rays are clipped to it, hits outside it are dropped), so everything outside stays unknown.
  std::optional<WorldBox> workspace_W;
};

struct InsertOptions {
  int stride = 4;          // use every stride-th row and column of the frame; >= 1
  float max_range = 3.0f;  // metres, > 0: a return farther than this from the sensor marks
                           // free space up to max_range and no hit (OctoMap's maxrange rule)
  // Pixels with no return (depth 0, or not finite). By default they change nothing: a real
  // sensor also drops returns on black, shiny or grazing surfaces, and calling those rays free
  // could erase an object. With true, each such ray marks free space up to max_range — right
  // only for simulated frames where "no return" means "nothing within range".
  bool no_return_is_free = false;
  // Rays that end in the same voxel are cast once, to that voxel's centre (OctoMap's
  // "discretize"): many times faster at close range, and the same hits.
  bool discretize = true;
};

// Voxel counts in units of finest voxels (a pruned inner leaf of 8^k voxels counts 8^k), so the
// numbers do not depend on how the tree happens to be pruned; leaves = stored leaf nodes.
struct OccupancyCounts {
  std::uint64_t occupied = 0;
  std::uint64_t free = 0;
  std::size_t occupied_leaves = 0;
  std::size_t free_leaves = 0;
};

// Centres of finest voxels, world frame, with their edge length (for collision worlds).
struct VoxelCentres {
  float voxel_size = 0.f;
  std::vector<Eigen::Vector3f> centres_W;
};

class OccupancyMap {
 public:
  // An empty map (every voxel unknown). Throws InvalidInput for a resolution that is not finite
  // and > 0, or a workspace box with min > max on some axis or a non-finite corner.
  explicit OccupancyMap(const OccupancyMapOptions& options = {});
  ~OccupancyMap();
  OccupancyMap(OccupancyMap&&) noexcept;
  OccupancyMap& operator=(OccupancyMap&&) noexcept;
  OccupancyMap(const OccupancyMap&);  // deep copy of the tree
  OccupancyMap& operator=(const OccupancyMap&);

  float resolution() const;
  const std::optional<WorldBox>& workspace() const;

  // Inserts one frame (see InsertOptions). Throws InvalidInput when the depth plane does not
  // hold W·H values, the intrinsics are not positive, or the options are out of range. The
  // rays are built in parallel; the tree update itself is sequential and applied in a fixed
  // order, so the map is the same on any thread count.
  void insert(const DepthFrame& frame, const InsertOptions& options = {});
  // Inserts the frames in the order given (one OctoMap update per frame, as if insert() were
  // called for each); their rays are built in parallel across frames.
  void insert(std::span<const DepthFrame> frames, const InsertOptions& options = {});

  // The state of the voxel holding p_W (unknown outside the workspace when one is set).
  VoxelState state(const Eigen::Vector3f& p_W) const;
  OccupancyCounts counts() const;

  // Sets free every voxel of the workspace whose centre is closer than `distance` metres to
  // some surfel centre of `cloud` (paper.md §III: "any voxel closer than 2 R_octree to a point
  // in T_i is set to empty"); distance < 0 means 2·resolution. Returns how many voxels were
  // set. Throws InvalidInput for non-finite positions.
  std::size_t clear_near(const SurfelCloud& cloud, float distance = -1.f);

  // Centres of the finest voxels in `state` whose centre lies in `box` (world frame), in key
  // order (z slowest, then y, then x). Throws InvalidInput for an inverted or non-finite box,
  // or one holding more than 64 million voxels.
  VoxelCentres voxel_centres(VoxelState state, const WorldBox& box) const;

  // Writes OctoMap's binary .bt format (maximum-likelihood states: free, occupied, unknown;
  // the log-odds are not kept) through a temporary file renamed over `path`, so a reader never
  // sees half a file. Throws Error when the file cannot be written.
  void write_bt(const std::filesystem::path& path) const;
  // Reads a .bt file (gzip-compressed ones too). The resolution comes from the file; the
  // workspace is not stored in .bt and is taken from the argument. Throws ParseError naming
  // the file for a missing file, a wrong header, a bad resolution, or truncated or malformed
  // tree data.
  static OccupancyMap read_bt(const std::filesystem::path& path,
                              std::optional<WorldBox> workspace_W = std::nullopt);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace partgrasp
