// The viewpoint-aware filter of BiSH-PA (paper.md §III-B, conditions (1)-(4); spec §1.4 "User
// poses"): of the virtual views A = {A_k} around an object cluster T, keep the subset B of views
// that roughly match a real pose P_i of the eye-in-hand sensor along the scan path, so that the
// categoriser and segmenter only compare projections of T that show what the robot really saw.
//
// Geometry. O_Ak = c + rho_max * w_k is the point of T's bounding sphere (centre c = the centroid
// of T, radius rho_max) in A_k's direction w_k. The observation ray is o = O_Ak - O_Pi, from the
// real sensor centre to O_Ak. paper.md calls o "the vector from O_A to O_P" but writes
// o = O_A - O_P; only the latter makes its angles meaningful (the sensor looks along +z at the
// point, so alpha ~ 0; the virtual camera looks inward, so beta ~ 0 when the sensor sits on the
// virtual camera's side), so the latter is what is implemented. A_k is compatible with P_i when
//   (1) alpha = angle(o, z_Pi) < alpha_max   O_Ak lies in the sensor's field of view,
//   (2) beta  = angle(o, z_Ak) < beta_max    the real and virtual viewing directions agree,
//   (3) r_min < |o| < r_max                  O_Ak is within the sensor's range,
//   (4) no surfel of the scene map Sigma meets the segment from O_Pi towards O_Ak,
// and A_k is in B when it is compatible with at least one P_i.
//
// Direction of a view. w_k = -z_Ak, the reverse of the virtual camera's principal axis. For every
// view set of engine/view_set.hpp the axis passes through the framing centre, so this is A_k's
// azimuth and elevation about that centre, and it stays defined when the framing centre (the box
// centre in CentreMode::ref) is not the centroid the filter's sphere is centred on.
//
// Self-occlusion (condition 4). The occluder scene is the WHOLE map Sigma, T included: one scene
// per map serves every cluster in it. T's own surfels must not hide O_Ak, which lies on T's
// bounding sphere. Every disc of T lies in the ball of radius rho_max + shell about c (shell =
// T's largest surfel radius times the occluder scene's radius scale), so the segment tested runs
// from O_Pi along the ray towards O_Ak only up to where that ray enters this ball (nothing is
// tested when O_Pi is inside it). Then no surfel of T can ever count. When beta < pi/2 the ray
// enters T's bounding sphere at O_Ak itself, so all that is cut off is a stub next to O_Ak of
// length about shell / cos(beta) (< 1.5 shell with beta_max = pi/4), where only an object
// touching T could be. A scene built without T's surfels (make_occluder_scene with T's indices)
// works as well, with shell = 0. T hiding its own far side is left to condition (2).
#pragma once

#include <cstdint>
#include <numbers>
#include <span>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "partgrasp/engine/camera.hpp"
#include "partgrasp/engine/ray_scene.hpp"
#include "partgrasp/engine/surfel_cloud.hpp"

namespace partgrasp {

// The thresholds of paper.md §III-B / Table I. All comparisons are strict, as in the paper.
struct ViewpointFilterOptions {
  double alpha_max = std::numbers::pi / 6;  // radians, in (0, pi]; condition (1)
  double beta_max = std::numbers::pi / 4;   // radians, in (0, pi]; condition (2)
  double r_min = 0.5;                       // metres, >= 0; condition (3)
  double r_max = 2.0;                       // metres, > r_min (may be +inf); condition (3)
  // RayScene::occluded shortens each segment by this much at both ends (metres, >= 0).
  float occlusion_epsilon = 1e-3f;
};

// T's bounding sphere as the filter sees it (paper.md §III-B: centroid and rho_max).
struct ObjectSphere {
  Eigen::Vector3f centre_W = Eigen::Vector3f::Zero();  // the centroid of T, world frame
  float rho_max = 0;  // metres, > 0: the largest distance of a surfel centre of T from centre_W
  // Metres, >= 0: how far T's discs in the occluder scene can reach beyond rho_max (T's largest
  // radius times the scene's radius scale); 0 when the scene leaves T out.
  float shell = 0;
};

// The centroid, rho_max and shell of `object` (a cloud that passes validate()). A single
// surfel (rho_max = 0) gets rho_max = its radius, so the sphere is never empty. Throws
// InvalidInput on an empty cloud or a bad radius_scale.
ObjectSphere object_sphere(const SurfelCloud& object, float radius_scale = 1.f);

// Why a view is not in B: the furthest condition, in the order (1) (2) (3) (4), that some pose
// reached. `field_of_view`: no pose has O_Ak in its cone; `orientation`: some do, but none of
// those also pass (2); and so on.
enum class ViewRejection : std::uint8_t {
  accepted = 0,
  no_scan_poses,
  field_of_view,  // (1) fails for every pose
  orientation,    // (1) holds for some pose, (1)+(2) for none
  range,          // (1)+(2) hold for some pose, (1)+(2)+(3) for none
  occluded,       // (1)-(3) hold for some poses, and every one of those segments is occluded
};
std::string_view to_string(ViewRejection reason);

struct ViewpointFilterResult {
  std::vector<int> accepted;          // indices into the virtual views (B), increasing
  std::vector<int> rejected;          // the other indices, increasing
  std::vector<ViewRejection> reason;  // per view; `accepted` for the views of B
  // Per (view k, pose i) at k * pose_count + i: how many of the conditions (1), (2), (3), (4)
  // hold in that order before the first that fails (4 = compatible). For pictures and
  // debugging: which poses made a view compatible, and why the others did not.
  std::vector<std::uint8_t> stage;
  int pose_count = 0;
  int occlusion_queries = 0;  // segments sent to RayScene::occluded (pairs passing (1)-(3))
  double seconds = 0;         // wall time of filter_viewpoints, this call only

  // The number of poses view k is compatible with.
  int compatible_pose_count(int k) const;
  // The views recognition projects the cluster into: B, or all of A when the filter left
  // nothing (a cluster is still recognised, with every view, rather than dropped).
  std::vector<int> recognition_views() const;
};

// Filters `virtual_views` (cameras looking at the object, OpenCV axes) against the scan poses
// X_WS (world from sensor, OpenCV axes: z forward; each rotation must be orthonormal with
// determinant +1 within 1e-3). `occluders`, when not null, must be committed and hold the scene
// map Sigma in the world frame (see the file comment on T's own surfels); null skips condition
// (4). Deterministic; conditions (1)-(3) run on all (k, i) pairs in this thread, condition (4) as
// one batched RayScene::occluded call for the pairs that pass (1)-(3).
// Throws InvalidInput for a non-finite centre or camera, rho_max <= 0, a negative shell, a pose
// that is not a rigid transform, or bad options, naming the element and the value.
ViewpointFilterResult filter_viewpoints(std::span<const Camera> virtual_views,
                                        const ObjectSphere& sphere,
                                        std::span<const Eigen::Isometry3f> scan_poses_WS,
                                        const RayScene* occluders,
                                        const ViewpointFilterOptions& options = {});

// A committed occluder scene of `scene_map` (Sigma) without the surfels at `exclude` (indices
// into scene_map, e.g. those of T; empty = keep all; duplicates allowed). This is the RayScene
// build, done once per map; reuse it for every cluster when `exclude` is empty. Throws
// InvalidInput for an index out of range or an invalid cloud, Unavailable without Embree.
RayScene make_occluder_scene(const SurfelCloud& scene_map, std::span<const int> exclude = {},
                             float radius_scale = 1.f);

}  // namespace partgrasp
