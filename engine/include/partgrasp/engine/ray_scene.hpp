// RayScene: the Embree ray-casting service for everything besides projection that casts rays
// (architecture.md §4): segment occlusion for the viewpoint filter (condition 4) and grasp
// clearance, first hits, and depth images for the scan simulator.
//
// Usage: add surfel clouds and triangle meshes, commit() once (this builds the BVH), then query.
// After commit() every query is const and may run from many threads at once; each batched query
// is itself parallel (oneTBB) over chunks of its input. All positions are in the world frame, in
// metres. Surfels are double-sided discs and triangles are double-sided.
//
// Errors: Unavailable when Embree cannot make a device here (constructor); InvalidInput for bad
// values (non-finite coordinates, a zero direction, an output span of the wrong size, a bad
// radius scale, an invalid cloud or mesh); Error for adding after commit() or querying before it,
// and for failures Embree reports (out of memory), with Embree's message.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <span>

#include <Eigen/Core>

#include "partgrasp/engine/camera.hpp"
#include "partgrasp/engine/surfel_cloud.hpp"
#include "partgrasp/engine/tri_mesh.hpp"

namespace partgrasp {

// A straight segment between two world points, metres.
struct Segment {
  Eigen::Vector3f from_W;
  Eigen::Vector3f to_W;
};

class RayScene {
 public:
  // The first surface along a ray. A miss has t = +inf and geometry = primitive = -1.
  struct Hit {
    float t = std::numeric_limits<float>::infinity();  // hit point = origin + t * dir
    int geometry = -1;                                 // the id add_surfels / add_mesh returned
    int primitive = -1;  // surfel index or face index within that geometry
    Eigen::Vector3f normal_W = Eigen::Vector3f::Zero();  // unit geometric normal; for a
    // triangle (v0, v1, v2) the direction of (v1 - v0) x (v2 - v0), for a surfel its normal
  };

  // An empty scene on a fresh Embree device. Throws Unavailable when there is none.
  RayScene();
  ~RayScene();
  RayScene(RayScene&&) noexcept;
  RayScene& operator=(RayScene&&) noexcept;

  // Adds one disc per surfel (centre, normal, radius * radius_scale) and returns the geometry
  // id (0, 1, ... in the order of the add calls). The cloud must pass validate(); radius_scale
  // must be finite and > 0. The data is copied. Throws Error after commit().
  int add_surfels(const SurfelCloud& cloud, float radius_scale = 1.f);
  // Adds the mesh's triangles (copied) and returns the geometry id. The mesh must pass
  // validate(). Throws Error after commit().
  int add_mesh(const TriMesh& mesh);
  // Builds the BVH. Afterwards the scene is read-only; a second commit() does nothing.
  void commit();
  bool committed() const;

  // occluded[i] = 1 if some surface meets segment i strictly inside it, 0 otherwise. The
  // segment is shortened by `epsilon` metres at both ends, so surfaces at (or within epsilon of)
  // the end points, such as the surfel a segment starts on, do not count; a segment no longer
  // than 2 epsilon is never occluded. `occluded` must have segments.size() elements.
  void occluded(std::span<const Segment> segments, std::span<std::uint8_t> occluded,
                float epsilon = 1e-4f) const;

  // The first hit along each ray origins_W[i] + t dirs_W[i] with t in [t_min, t_max]. t is in
  // units of |dirs_W[i]| (metres when the directions are unit vectors); directions must be
  // finite and non-zero. `hits` must have origins_W.size() == dirs_W.size() elements.
  void intersect(std::span<const Eigen::Vector3f> origins_W,
                 std::span<const Eigen::Vector3f> dirs_W, std::span<Hit> hits, float t_min = 0.f,
                 float t_max = std::numeric_limits<float>::infinity()) const;

  // A depth image from `camera`: one ray per pixel centre (spec §1.4 convention), and per pixel
  // the camera-space z (metres) of the first hit, +inf where the ray hits nothing. Planes are
  // row-major W x H (pixel (row, col) at row * W + col) in caller-owned buffers; `depth` must
  // have W * H elements, `primitive` and `geometry` are either empty (not wanted) or W * H, and
  // receive the hit's ids or -1.
  void render_depth(const Camera& camera, std::span<float> depth,
                    std::span<std::int32_t> primitive = {},
                    std::span<std::int32_t> geometry = {}) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace partgrasp
