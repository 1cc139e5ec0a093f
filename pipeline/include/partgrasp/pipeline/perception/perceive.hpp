// Steps 1-3 of the paper's pipeline strung together (paper.md §III, §III-B): depth frames with
// known poses -> surfel map Σ and occupancy octree Ω -> table and object clusters T_i -> for each
// cluster the virtual views B ⊂ A the viewpoint-aware filter accepts. Recognition then projects
// each T_i into its B only (make_partial_test_views).
#pragma once

#include <optional>
#include <span>
#include <vector>

#include <Eigen/Geometry>

#include "partgrasp/pipeline/perception/occupancy_map.hpp"
#include "partgrasp/pipeline/perception/surfel_fusion.hpp"
#include "partgrasp/pipeline/perception/table_clusters.hpp"
#include "partgrasp/pipeline/perception/viewpoint_filter.hpp"
#include "partgrasp/pipeline/recognition/bish_pa_params.hpp"
#include "partgrasp/pipeline/scan/depth_frame.hpp"
#include "partgrasp/pipeline/synth/scene.hpp"

namespace partgrasp {

struct PerceptionOptions {
  FusionOptions fusion;
  OccupancyMapOptions octree;  // R_octree = 2 cm
  // Stride 8: at 0.5-1 m a 640×480 sensor's 8-pixel step is 7-14 mm, finer than the 2 cm voxels.
  InsertOptions octree_insert{8};
  bool build_octree = true;
  ObjectOptions objects;  // th_plane = th_cl = 2 cm
  ViewpointFilterOptions filter;
  bool viewpoint_filter = true;  // off: every cluster keeps all of A
};

// One object as perception found it.
struct PerceivedObject {
  SurfelCloud cloud;                  // T_i, a subset of Σ
  std::vector<std::int32_t> indices;  // into Σ
  // The viewpoint-aware filter on the parameters' view set A (make_param_views(T_i)): accepted =
  // B (all of A when the filter is off), rejected = A \ B, reason per view of A.
  ViewpointFilterResult views;
  // Ground truth when the frames carried it: the scene object most of T_i's surfels came from
  // (-1: mostly table or unknown) and that fraction.
  int truth_object = -1;
  double truth_fraction = 0;
};

struct Perception {
  SurfelMap map;                       // Σ (with per-surfel ground truth when available)
  std::optional<OccupancyMap> octree;  // Ω, when build_octree
  TableFit table;
  float table_sigma = 0.f;               // ObjectClusters::table_sigma
  float objects_min_height = 0.f;        // ObjectClusters::min_height: clusters start this high
  std::vector<PerceivedObject> objects;  // in ObjectClusters order
  // Seconds. viewpoint_filter: the filter itself over all clusters (the paper's 0.01 s);
  // occluders: building the Embree scene of Σ it casts against, once per map.
  struct Times {
    double fusion = 0, octree = 0, clusters = 0, viewpoint_filter = 0, occluders = 0;
  } times;
};

// The octree workspace for a scene's table: the table top grown by 5 cm on every side, from 5 cm
// below its top to 60 cm above it (where objects and grasp approaches are).
WorldBox table_workspace(const Table& table);

// Runs the stages on `frames` (their X_WC are the scan path P for the filter). `params` gives
// the view set A. Throws what the stages throw: InvalidInput for bad frames, NoSolution when no
// table is found.
Perception perceive(std::span<const DepthFrame> frames, const BishPaParams& params,
                    const PerceptionOptions& options = {});

// The same from a ready scene cloud Σ (a recorded PCD/PLY): no fusion and no octree; the filter
// uses `scan_poses` (may be empty: then it is skipped and every cluster keeps A).
Perception perceive_cloud(SurfelCloud scene, std::span<const Eigen::Isometry3f> scan_poses,
                          const BishPaParams& params, const PerceptionOptions& options = {});

}  // namespace partgrasp
