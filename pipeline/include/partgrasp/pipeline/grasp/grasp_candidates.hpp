// Part-based grasp candidates (paper.md §III-E, step 6, Fig. 5): parallel-jaw grasps sampled on
// the target object's points that carry the target part label l*, checked for collisions
// against the whole scene surfel map Σ (and, optionally, the occupancy octree Ω).
//
// The paper used GPD (ten Pas et al.), which samples hands from local reference frames, keeps
// those that are collision free and hold points between the fingers, and scores them with a
// CNN. This is the same sampling and the same geometric tests with a hand-written score in
// place of the learned classifier; docs/grasping.md describes the algorithm and the score.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "partgrasp/engine/surfel_cloud.hpp"
#include "partgrasp/pipeline/grasp/gripper.hpp"

namespace partgrasp {

class OccupancyMap;

struct GraspOptions {
  ParallelJawGripper gripper;

  // Sampling (deterministic for a seed, on any thread count).
  int seeds = 64;               // seed points drawn among the target's l* points (all when fewer)
  std::uint64_t seed = 0;       // SplitMix64 seed of the draw
  double frame_radius = 0.015;  // neighbours within this radius (metres) set a seed's frame
  int rotations = 8;            // closing-axis angles about the approach, over [0, π)
  // Approach tilts (radians) about the seed frame's curvature axis; 0 = along -normal.
  std::vector<double> tilts = {0.0, -0.5235987755982988, 0.5235987755982988};
  // Hand offsets along the closing axis from the seed (metres).
  std::vector<double> offsets = {-0.01, 0.0, 0.01};
  // Openings the hand approaches with, as fractions of max_aperture, each a candidate: a
  // narrower pre-grasp opening lets the fingers pass between a handle and its body.
  std::vector<double> opening_fractions = {1.0, 0.5};

  // Approach until contact: the hand starts with its fingertips `standoff` metres in front of the
  // seed and slides along +z until a finger or the palm would touch a surfel (centre grown by
  // its radius and the gripper's clearance); it then backs off by `backoff`. It never goes
  // deeper than the seed reaching the palm.
  double standoff = 0.02;
  double backoff = 0.001;

  // Acceptance.
  int min_points = 5;              // target points in the closing region, at least
  double min_part_fraction = 0.9;  // of which at least this fraction carry l*
  bool contacts_on_part = true;    // both contact points must carry l*
  double friction = 0.8;           // μ: contact normals within atan(μ) of ∓closing axis
  double contact_band = 0.003;     // points this close to the outermost one are contact candidates
  // A scene point in the closing region counts as the target's own when a target point lies
  // within this distance (Σ normally holds the target too); any other point rejects the grasp.
  double own_point_distance = 0.006;

  // Score weights (docs/grasping.md §3) and the world "up" for the approach-from-above term.
  double weight_antipodal = 1.0;
  double weight_part = 1.0;
  double weight_centring = 0.5;
  double weight_from_above = 0.5;
  Eigen::Vector3d up_W = Eigen::Vector3d::UnitZ();

  // Duplicates: a candidate whose centre lies within dedup_distance of a better one and whose
  // approach and closing axes are within dedup_angle (radians; the closing axis up to sign).
  double dedup_distance = 0.005;
  double dedup_angle = 0.2617993877991494;  // 15°
  int max_grasps = 0;                       // keep at most this many (best first); 0 = all
};

// How a grasp scored, for inspection and tests.
struct GraspDiagnostics {
  int seed_surfel = -1;              // index into the target of the seed point it grew from
  int contact_surfel[2] = {-1, -1};  // indices into the target of contact_W[0], contact_W[1]
  double opening = 0.0;              // finger opening while approaching (metres)
  double approach_travel = 0.0;      // how far the hand slid from its start (metres)
  bool stopped_by_contact = false;   // the slide ended on a surfel (else at full depth)
  double antipodal = 0.0;            // [0, 1]: 1 = both contact normals along ∓x
  double part_fraction = 0.0;        // l* points / points in the closing region
  double centring = 0.0;             // [0, 1]: 1 = the grasped extent centred between the fingers
  double from_above = 0.0;           // [0, 1]: max(0, -z · up)
};

struct GraspCandidate {
  Eigen::Isometry3d X_WG = Eigen::Isometry3d::Identity();  // world from gripper (gripper.hpp)
  double width = 0.0;  // jaw opening at contact: the grasped extent along x (surfel centres)
  double score = 0.0;  // higher is better
  Eigen::Vector3d contact_W[2] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};  // -x, +x
  int points_in_closing_region = 0;       // target points
  int part_points_in_closing_region = 0;  // of which carry l*
  GraspDiagnostics diagnostics;
};

// Why candidates were dropped, counted over one call.
struct GraspStats {
  std::int64_t candidates = 0;  // hands evaluated
  std::int64_t start_in_collision = 0;
  std::int64_t no_room = 0;  // contact before the hand could advance at all
  std::int64_t too_few_points = 0;
  std::int64_t off_part = 0;  // part fraction or contact labels failed
  std::int64_t too_wide = 0;
  std::int64_t foreign_points = 0;  // another object's point between the fingers
  std::int64_t not_antipodal = 0;
  std::int64_t octree_blocked = 0;  // a finger or palm sample in unknown or occupied space
  std::int64_t accepted = 0;
  std::int64_t duplicates = 0;
  double seconds = 0.0;
};

// Grasps of `target` (one object's cluster, world frame, with labels) by its part
// `target_label`, ranked best first. `scene` is Σ (world frame), used for collisions; it may or
// may not contain the target's surfels (the target is collision-checked in any case). With an
// `octree`, no finger or palm sample point (a grid at the octree resolution) may lie in unknown or
// occupied space: pass Ω after clear_near(target), as the motion planner uses it, or the
// target's own voxels block the fingers. Normals must point out of the surfaces.
//
// Returns an empty vector when no candidate passes, including when no target surfel carries
// `target_label` (a valid label the segmentation did not assign). Throws InvalidInput for an
// unlabelled target, target_label < 0 or >= target.label_set.size() (when the label set is not
// empty), invalid clouds (validate()), an invalid gripper or out-of-range options.
// Parallel over seed points; the result is the same on any thread count. `stats`, when given,
// is overwritten.
std::vector<GraspCandidate> generate_grasps(const SurfelCloud& target, int target_label,
                                            const SurfelCloud& scene, const OccupancyMap* octree,
                                            const GraspOptions& options = {},
                                            GraspStats* stats = nullptr);

}  // namespace partgrasp
