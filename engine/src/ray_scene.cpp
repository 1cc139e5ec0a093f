// RayScene on Embree 3: one scene of disc and triangle geometries, built once in commit(), then
// read-only. Batched queries go to Embree as streams (rtcIntersect1M / rtcOccluded1M) of
// kStreamChunk rays per oneTBB task; depth images as 4 x 4 packets per 16 x 16 tile.
#include "partgrasp/engine/ray_scene.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "embree_device.hpp"
#include "partgrasp/engine/error.hpp"

namespace partgrasp {
namespace {

using detail::GeometryHandle;
using detail::PixelRect;

// Rays per Embree stream call and per task: large enough to amortise the call, small enough to
// keep both cores busy on a few thousand queries.
constexpr std::size_t kStreamChunk = 256;

bool finite(const Eigen::Vector3f& v) {
  return v.allFinite();
}

std::string fmt(const Eigen::Vector3f& v) {
  return "(" + std::to_string(v.x()) + ", " + std::to_string(v.y()) + ", " + std::to_string(v.z()) +
         ")";
}

void require_size(const char* query, const char* plane, std::size_t got, std::size_t want) {
  if (got != want)
    throw InvalidInput(std::string("RayScene::") + query + ": " + plane + " has " +
                       std::to_string(got) + " elements, expected " + std::to_string(want));
}

}  // namespace

struct RayScene::Impl {
  detail::EmbreeDevice device{"RayScene"};
  detail::SceneHandle scene;
  bool committed = false;
  bool has_primitives = false;
  int next_geometry = 0;
  RTCBounds bounds{};

  Impl() {
    scene.reset(rtcNewScene(device.get()));
    if (!scene) device.fail("creating a scene");
    rtcSetSceneBuildQuality(scene.get(), RTC_BUILD_QUALITY_MEDIUM);
  }

  void require_committed(const char* query) const {
    if (!committed)
      throw Error(std::string("RayScene::") + query + ": call commit() before querying");
  }

  void require_open(const char* call) const {
    if (committed)
      throw Error(std::string("RayScene::") + call +
                  ": the scene is committed, add before commit()");
  }

  // Attaches `geometry` (null for an empty one, which only takes an id) under the next id.
  int attach(GeometryHandle geometry) {
    const int id = next_geometry++;
    if (geometry) {
      rtcCommitGeometry(geometry.get());
      rtcAttachGeometryByID(scene.get(), geometry.get(), unsigned(id));
      device.check("attaching a geometry");
      has_primitives = true;
    }
    return id;
  }
};

RayScene::RayScene() : impl_(std::make_unique<Impl>()) {}
RayScene::~RayScene() = default;
RayScene::RayScene(RayScene&&) noexcept = default;
RayScene& RayScene::operator=(RayScene&&) noexcept = default;

int RayScene::add_surfels(const SurfelCloud& cloud, float radius_scale) {
  if (!impl_) throw Error("RayScene::add_surfels: the scene was moved from");
  impl_->require_open("add_surfels");
  validate(cloud);
  if (!std::isfinite(radius_scale) || !(radius_scale > 0.f))
    throw InvalidInput("RayScene::add_surfels: radius_scale " + std::to_string(radius_scale) +
                       ", expected a finite number > 0");
  const std::size_t n = cloud.size();
  if (n == 0) return impl_->attach(nullptr);

  const detail::EmbreeDevice& device = impl_->device;
  GeometryHandle geometry = detail::make_disc_geometry(device, cloud, radius_scale);
  return impl_->attach(std::move(geometry));
}

int RayScene::add_mesh(const TriMesh& mesh) {
  if (!impl_) throw Error("RayScene::add_mesh: the scene was moved from");
  impl_->require_open("add_mesh");
  validate(mesh);
  if (mesh.faces.empty()) return impl_->attach(nullptr);

  const detail::EmbreeDevice& device = impl_->device;
  GeometryHandle geometry(rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_TRIANGLE));
  if (!geometry) device.fail("creating a triangle geometry");
  auto* vertices = static_cast<float*>(
      detail::set_padded_buffer(device, geometry.get(), RTC_BUFFER_TYPE_VERTEX, RTC_FORMAT_FLOAT3,
                                3 * sizeof(float), mesh.vertices.size()));
  auto* indices = static_cast<std::uint32_t*>(
      detail::set_padded_buffer(device, geometry.get(), RTC_BUFFER_TYPE_INDEX, RTC_FORMAT_UINT3,
                                3 * sizeof(std::uint32_t), mesh.faces.size()));
  if (vertices == nullptr || indices == nullptr) device.fail("allocating triangle buffers");
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    for (int k = 0; k < 3; ++k) vertices[3 * i + k] = mesh.vertices[i][k];
  for (std::size_t f = 0; f < mesh.faces.size(); ++f)
    for (int k = 0; k < 3; ++k) indices[3 * f + k] = std::uint32_t(mesh.faces[f][k]);
  return impl_->attach(std::move(geometry));
}

void RayScene::commit() {
  if (!impl_) throw Error("RayScene::commit: the scene was moved from");
  if (impl_->committed) return;
  rtcCommitScene(impl_->scene.get());
  impl_->device.check("building the BVH");
  rtcGetSceneBounds(impl_->scene.get(), &impl_->bounds);
  impl_->committed = true;
}

bool RayScene::committed() const {
  return impl_ && impl_->committed;
}

void RayScene::occluded(std::span<const Segment> segments, std::span<std::uint8_t> occluded,
                        float epsilon) const {
  if (!impl_) throw Error("RayScene::occluded: the scene was moved from");
  const Impl& impl = *impl_;
  impl.require_committed("occluded");
  require_size("occluded", "the output", occluded.size(), segments.size());
  if (!std::isfinite(epsilon) || epsilon < 0.f)
    throw InvalidInput("RayScene::occluded: epsilon " + std::to_string(epsilon) +
                       " m, expected a finite number >= 0");
  // Checked serially up front so the message names the first bad segment on any thread count.
  for (std::size_t i = 0; i < segments.size(); ++i)
    if (!finite(segments[i].from_W) || !finite(segments[i].to_W))
      throw InvalidInput("RayScene::occluded: segment " + std::to_string(i) + " from " +
                         fmt(segments[i].from_W) + " to " + fmt(segments[i].to_W) +
                         ", expected finite coordinates");

  const std::size_t chunks = (segments.size() + kStreamChunk - 1) / kStreamChunk;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chunks), [&](const auto& r) {
    std::array<RTCRay, kStreamChunk> rays;
    std::array<std::size_t, kStreamChunk> which;  // rays[k] is segment which[k]
    for (std::size_t chunk = r.begin(); chunk != r.end(); ++chunk) {
      const std::size_t i0 = chunk * kStreamChunk;
      const std::size_t i1 = std::min(segments.size(), i0 + kStreamChunk);
      unsigned m = 0;
      for (std::size_t i = i0; i < i1; ++i) {
        occluded[i] = 0;
        const Eigen::Vector3f d = segments[i].to_W - segments[i].from_W;
        const float length = d.norm();
        // Parameterised by the segment itself, t in [0, 1]; the ends shrink by epsilon / length.
        if (!(length > 2.f * epsilon)) continue;
        RTCRay& ray = rays[m];
        ray.org_x = segments[i].from_W.x(), ray.org_y = segments[i].from_W.y();
        ray.org_z = segments[i].from_W.z();
        ray.dir_x = d.x(), ray.dir_y = d.y(), ray.dir_z = d.z();
        ray.tnear = epsilon / length;
        ray.tfar = 1.f - epsilon / length;
        ray.time = 0.f;
        ray.mask = 0xFFFFFFFFu;
        ray.id = m;
        ray.flags = 0;
        which[m++] = i;
      }
      if (m == 0) continue;
      RTCIntersectContext context;
      rtcInitIntersectContext(&context);
      rtcOccluded1M(impl.scene.get(), &context, rays.data(), m, sizeof(RTCRay));
      // Embree marks an occluded ray by setting tfar to -inf.
      for (unsigned k = 0; k < m; ++k)
        occluded[which[k]] = rays[k].tfar == -std::numeric_limits<float>::infinity() ? 1 : 0;
    }
  });
}

void RayScene::intersect(std::span<const Eigen::Vector3f> origins_W,
                         std::span<const Eigen::Vector3f> dirs_W, std::span<Hit> hits, float t_min,
                         float t_max) const {
  if (!impl_) throw Error("RayScene::intersect: the scene was moved from");
  const Impl& impl = *impl_;
  impl.require_committed("intersect");
  require_size("intersect", "dirs_W", dirs_W.size(), origins_W.size());
  require_size("intersect", "hits", hits.size(), origins_W.size());
  if (!(t_min >= 0.f) || std::isnan(t_max) || !std::isfinite(t_min))
    throw InvalidInput("RayScene::intersect: t range [" + std::to_string(t_min) + ", " +
                       std::to_string(t_max) + "], expected 0 <= t_min finite and t_max not nan");
  for (std::size_t i = 0; i < origins_W.size(); ++i) {
    if (!finite(origins_W[i]))
      throw InvalidInput("RayScene::intersect: ray " + std::to_string(i) + ": origin " +
                         fmt(origins_W[i]) + ", expected finite coordinates");
    if (!finite(dirs_W[i]) || !(dirs_W[i].squaredNorm() > 0.f))
      throw InvalidInput("RayScene::intersect: ray " + std::to_string(i) + ": direction " +
                         fmt(dirs_W[i]) + ", expected finite and non-zero");
  }

  const std::size_t chunks = (origins_W.size() + kStreamChunk - 1) / kStreamChunk;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chunks), [&](const auto& r) {
    std::array<RTCRayHit, kStreamChunk> rays;
    for (std::size_t chunk = r.begin(); chunk != r.end(); ++chunk) {
      const std::size_t i0 = chunk * kStreamChunk;
      const unsigned m = unsigned(std::min(origins_W.size(), i0 + kStreamChunk) - i0);
      for (unsigned k = 0; k < m; ++k) {
        RTCRayHit& rh = rays[k];
        const Eigen::Vector3f& o = origins_W[i0 + k];
        const Eigen::Vector3f& d = dirs_W[i0 + k];
        rh.ray.org_x = o.x(), rh.ray.org_y = o.y(), rh.ray.org_z = o.z();
        rh.ray.dir_x = d.x(), rh.ray.dir_y = d.y(), rh.ray.dir_z = d.z();
        rh.ray.tnear = t_min;
        rh.ray.tfar = t_max;
        rh.ray.time = 0.f;
        rh.ray.mask = 0xFFFFFFFFu;
        rh.ray.id = k;
        rh.ray.flags = 0;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
      }
      RTCIntersectContext context;
      rtcInitIntersectContext(&context);
      rtcIntersect1M(impl.scene.get(), &context, rays.data(), m, sizeof(RTCRayHit));
      for (unsigned k = 0; k < m; ++k) {
        const RTCRayHit& rh = rays[k];
        Hit& hit = hits[i0 + k];
        if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
          hit = Hit{};
          continue;
        }
        hit.t = rh.ray.tfar;
        hit.geometry = int(rh.hit.geomID);
        hit.primitive = int(rh.hit.primID);
        const Eigen::Vector3f ng(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
        const float len = ng.norm();
        hit.normal_W = len > 0.f ? Eigen::Vector3f(ng / len) : Eigen::Vector3f::Zero();
      }
    }
  });
}

void RayScene::render_depth(const Camera& camera, std::span<float> depth,
                            std::span<std::int32_t> primitive,
                            std::span<std::int32_t> geometry) const {
  if (!impl_) throw Error("RayScene::render_depth: the scene was moved from");
  const Impl& impl = *impl_;
  impl.require_committed("render_depth");
  const int w = camera.K.width, h = camera.K.height;
  if (w <= 0 || h <= 0)
    throw InvalidInput("RayScene::render_depth: image size " + std::to_string(w) + "x" +
                       std::to_string(h) + ", expected positive");
  const std::size_t pixels = std::size_t(w) * h;
  require_size("render_depth", "depth", depth.size(), pixels);
  if (!primitive.empty()) require_size("render_depth", "primitive", primitive.size(), pixels);
  if (!geometry.empty()) require_size("render_depth", "geometry", geometry.size(), pixels);

  std::fill(depth.begin(), depth.end(), std::numeric_limits<float>::infinity());
  std::fill(primitive.begin(), primitive.end(), -1);
  std::fill(geometry.begin(), geometry.end(), -1);
  if (!impl.has_primitives) return;

  const PixelRect visible = detail::pixels_seeing_box(camera, impl.bounds);
  const int tiles_x = detail::tiles_across(w), tiles = tiles_x * detail::tiles_across(h);
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles), [&](const tbb::blocked_range<int>& r) {
    for (int tile = r.begin(); tile != r.end(); ++tile) {
      const int ty = tile / tiles_x, tx = tile % tiles_x;
      constexpr int s = detail::kTileSide;
      const PixelRect rect =
          PixelRect{ty * s, std::min(h, (ty + 1) * s), tx * s, std::min(w, (tx + 1) * s)}.intersect(
              visible);
      if (rect.empty()) continue;
      RTCIntersectContext context;
      rtcInitIntersectContext(&context);
      context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
      detail::trace_pixels(impl.scene.get(), &context, camera, rect,
                           [&](int row, int col, float t, unsigned geom, unsigned prim) {
                             const std::size_t px = std::size_t(row) * w + col;
                             depth[px] = t;  // = camera z: the direction has camera z = 1
                             if (!primitive.empty()) primitive[px] = std::int32_t(prim);
                             if (!geometry.empty()) geometry[px] = std::int32_t(geom);
                           });
    }
  });
}

}  // namespace partgrasp
