// Surfel fusion with known sensor poses: depth frames → the scene's surfel map Σ (paper.md §III,
// "fused ... using ElasticFusion"; architecture.md, pipeline/perception).
//
// This is the map-update half of ElasticFusion (Whelan et al., RSS 2015 / IJRR 2016, §3 and
// §5.1; after Keller et al., 3DV 2013), without tracking, loop closure or colour: the poses come
// with the frames. Per frame, in frame order:
//   1. Measurements. Every `pixel_stride`-th pixel in each direction (row and column 0, s, 2s,
//      ...) with a depth in [min_depth, max_depth] is back-projected to a point v_C; its normal
//      n_C comes from the neighbouring samples (differences of back-projected points, averaged
//      over a (2 normal_window + 1)² window of samples; where the window holds a hole or a depth
//      jump, only the samples whose depth is continuous with the centre's)
//      and is turned towards the sensor. Measurements seen more grazing than max_view_angle are
//      dropped. Each gets the confidence weight w = exp(−γ² / (2 σ_γ²)), γ the distance of the
//      pixel from the principal point divided by the half-diagonal of the image (ElasticFusion's
//      radial weight, σ_γ = 0.6), and the radius r = √2 · s · z / (f · |n_z|) (n_z the normal's
//      camera z component, f the mean focal length), clamped to max_radius: ElasticFusion's
//      √2 z / (f |n_z|) for the footprint of s × s pixels.
//   2. Association. The map is projected into the frame: a z-buffer over the sample grid keeps,
//      per cell, the nearest front-facing surfel whose centre falls in it. A measurement looks at
//      the cells within ±search_cells of its own and takes the candidate nearest to it (measured
//      in the candidate's tangent plane) among those with |z_surfel − z| ≤ δ(z) = max(
//      depth_threshold_min, depth_threshold_per_m2 · z²), normals within max_normal_angle, and
//      the measurement inside the candidate's disc (tangential distance ≤ its radius).
//   3. Update. Each surfel takes at most one measurement per frame: of the measurements that
//      chose it, the one nearest its centre (ties: the lower pixel index). It becomes the
//      confidence-weighted running average of position and normal (renormalised), its radius
//      the smaller of old and new (ElasticFusion), confidence += w, observations += 1, and one
//      vote for the measurement's ground truth. Measurements that chose a surfel and lost are
//      dropped: the surface there is already in the map, adding them would only duplicate it.
//   4. Every measurement that chose no surfel becomes a new surfel (in pixel order).
// After the last frame the unstable surfels are removed: those with confidence < c_stable or
// fewer than min_observations observations (ElasticFusion keeps c_stable = 10 for 30 Hz streams
// of hundreds of frames; see FusionOptions for the values chosen for scans of ~20–40 poses).
// Not done: ElasticFusion's free-space violation removal and surfel merging.
//
// Determinism: the result depends only on the frames and options, never on the thread count
// (partgrasp::set_thread_count): per-sample work runs in parallel (oneTBB) but each sample's
// result is computed alone, and every step that combines samples runs in a fixed order.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "partgrasp/engine/surfel_cloud.hpp"
#include "partgrasp/pipeline/scan/depth_frame.hpp"

namespace partgrasp {

struct FusionOptions {
  // Process every k-th pixel in each direction (k ≥ 1). 2 for 640 × 480 gives 320 × 240
  // samples: at 1 m and f ≈ 525 px a spacing of 3.8 mm, enough for 5 mm-scale parts while
  // keeping a 2-object tabletop map (0.6 m table, 30 poses at 0.9 m) near 2 · 10⁴ surfels.
  int pixel_stride = 2;
  // Depths outside [min_depth, max_depth] (metres) are ignored, like no return. The defaults are
  // a structured-light sensor's working range.
  float min_depth = 0.1f;
  float max_depth = 3.f;
  // Association depth tolerance δ(z) = max(depth_threshold_min, depth_threshold_per_m2 · z²),
  // metres: about 3σ of a Kinect-type sensor, whose axial noise grows with z² (Nguyen et al.
  // 2012: σ ≈ 1.5 mm at 1 m, ≈ 6 mm at 2 m), but never below 1 cm.
  float depth_threshold_min = 0.01f;
  float depth_threshold_per_m2 = 0.01f;
  // A measurement and a surfel are the same surface only if their normals are this close
  // (degrees); 20° as ElasticFusion.
  float max_normal_angle_deg = 20.f;
  // Cells of the sample grid searched around a measurement's own (each side). A surfel's disc
  // spans about √2 / |cos| samples, so ±1 finds every disc that covers a measurement unless the
  // surface is strongly oblique.
  int search_cells = 1;
  // Measurements whose normal is more than this from the viewing ray (degrees) are dropped: at
  // grazing incidence depth and normals are unreliable.
  float max_view_angle_deg = 75.f;
  // Normals average the sample differences over (2 w + 1)² samples. 2 keeps the normal error
  // near 3° for σ = 2 mm noise at 1 m; 0 uses the sample's own differences only.
  int normal_window = 2;
  // Neighbouring samples whose depths differ by more than depth_jump_per_m · z · (their distance
  // in samples) are on different surfaces: not used for normals.
  float depth_jump_per_m = 0.02f;
  // σ_γ of the radial confidence weight (ElasticFusion: 0.6).
  float confidence_sigma = 0.6f;
  // Radii never exceed this (metres): oblique measurements would otherwise make huge discs.
  float max_radius = 0.01f;
  // Stability after the last frame: a surfel is kept only with confidence ≥ c_stable and at
  // least min_observations observations. One frame gives at most 1 (an image-centre pixel), two
  // frames at least 0.5, so c_stable = 1 with min_observations = 2 removes everything seen in a
  // single frame (and surfels seen twice at the image border only), while a surface seen
  // from a few of ~20-40 scan poses stays. Set both to 0 to keep every surfel.
  float c_stable = 1.f;
  int min_observations = 2;
};

// The fused map. All vectors have one entry per surfel of `cloud`, in the same order.
struct SurfelMap {
  // Positions and normals in the world frame (metres); no labels or colours.
  SurfelCloud cloud;
  // Σ of the radial weights w of the measurements fused into each surfel.
  std::vector<float> confidence;
  // How many frames updated each surfel (the frame that created it counts).
  std::vector<std::int32_t> observations;
  // Filled only when some frame has ground truth (DepthFrame::has_truth), else empty: per
  // surfel the (object, part) pair that most of its measurements carried (ties: the one seen
  // first), counting only frames with ground truth; -1 where none did or the pair was -1.
  // The pair is voted jointly so part always belongs to object.
  std::vector<std::int32_t> object, part;

  std::size_t size() const { return cloud.size(); }
  bool has_truth() const { return !object.empty(); }
};

// Fuses the frames in order (see the file comment). An empty span gives an empty map. NaN or
// ±inf depth counts as no return, like 0. Throws InvalidInput, naming the frame index, for bad
// intrinsics (non-positive size or focal length, non-finite values), a non-finite pose, a depth
// vector whose size is not width × height, or ground-truth vectors (object, part) that are
// neither empty nor width × height; and for bad options (naming the field). Frames may differ in
// size and intrinsics.
SurfelMap fuse(std::span<const DepthFrame> frames, const FusionOptions& options = {});

// Throws InvalidInput naming the first bad field of `options`.
void validate(const FusionOptions& options);

}  // namespace partgrasp
