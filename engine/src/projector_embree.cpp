// Embree backend: one ray per pixel centre against oriented discs (spec §1.5), in packets of
// 4 x 4 rays, parallel over (view, 16 x 16 tile) with oneTBB.
//
// It makes the images of the CPU splatter (projector_cpu.cpp) by ray casting instead of
// splatting:
//   - steps 1 and 2 depend on the view, the BVH does not: one scene serves all views of a call
//     and an intersection filter rejects hits on the surfels culled in the current view (one
//     bit per surfel and view, computed up front with surfel_culled) and hits on pixels outside
//     the surfel's square footprint (a disc seen obliquely off-axis can reach beyond it);
//   - step 3's grazing rejection (|l.n| < 0.05 |l| |n|) is the same filter's next test. A
//     rejected hit lets the ray go on to the next disc, as the z-buffer would;
//   - step 3's coverage test is Embree's disc test; the ray direction is R_WC (lx, ly, 1), not
//     normalised, so the hit distance t is the depth q_z;
//   - step 4's z-buffer with the backends' depth-tie rule (kDepthTieTolerance,
//     projector_backends.hpp: a pixel shows the lowest-index surfel among those whose depth is
//     within a relative 1e-5 of the nearest) takes two casts per packet. The first finds the
//     nearest valid hit t*. The second recasts the rays that hit over the short interval
//     [t* (1 - 2e-5), t* (1 + 1e-5)] as an occlusion query whose filter applies the same tests,
//     lowers the pixel's index (and depth) to any valid hit of lower index, and rejects every
//     hit, so traversal visits all candidates in the interval. The lower bound's extra margin
//     only makes sure the second cast meets the first's disc again; nothing valid lies nearer.
// Coplanar overlapping discs (flat faces) so show the same surfel as on the CPU backend, and the
// index planes agree to >= 99.5 % on general clouds and >= 99.9 % on coplanar overlaps (tests/
// engine/projector_embree_test.cpp); only float rounding at disc edges and bounds differs. The
// tie pass costs about half again the first cast's time.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "embree_device.hpp"
#include "partgrasp/engine/error.hpp"
#include "projector_backends.hpp"

namespace partgrasp::detail {
namespace {

// The reference's grazing-ray rejection (spec §1.5 step 3), as in projector_cpu.cpp.
constexpr float kMinRayCos = 0.05f;

// The tie pass's ray interval around the nearest valid depth t*, from kDepthTieTolerance
// (projector_backends.hpp), the tolerance projector_cpu.cpp's z-buffer test uses: hits up to
// t* (1 + tolerance) are tied with t*. Below t* there are no valid hits, but the same disc met
// again may round differently: twice the tolerance of margin.
constexpr float kTieFar = 1.f + kDepthTieTolerance;
constexpr float kTieNear = 1.f - 2.f * kDepthTieTolerance;

// Surfels per task of the culling pass: a multiple of 64 so tasks own whole mask words.
constexpr std::size_t kCullChunk = 2048;

// What the intersection filter needs about the view being traced.
struct ViewFilter {
  const std::uint64_t* culled;  // bit j of word j / 64: surfel j is culled in this view
  const float* positions;       // the cloud's, 3 per surfel, world frame
  const float* radii;
  float radius_scale;
  Eigen::Matrix3f R_CW;
  Eigen::Vector3f t_CW;
  float fx, fy, cx, cy;
  int width;        // ray ids are pixel indices row * width + col
  unsigned pixels;  // width * height: ids at or above it are lanes outside the image
};

// Embree hands the filters the context pointer given to rtcIntersect16 / rtcOccluded16, so the
// view rides behind it: the context must be the first member of a standard-layout struct.
struct ViewContext {
  RTCIntersectContext embree;
  const ViewFilter* view;
  // The view's index and depth planes, pixel row * width + col (the ray id): the tie pass's
  // per-ray state. Each pixel's ray is cast by one task only, so the filter writes unlocked.
  std::int32_t* index;
  float* depth;
};
static_assert(std::is_standard_layout_v<ViewContext> && offsetof(ViewContext, embree) == 0);

// Whether the CPU backend would let surfel j = the hit's primID cover the pixel of ray i: j is
// not culled (step 1), the pixel lies in j's square footprint (step 2, the CPU's integer bounds
// recomputed exactly) and the ray is not grazing (step 3).
bool covers_like_the_splatter(const ViewFilter& view, const RTCFilterFunctionNArguments* args,
                              unsigned i) {
  const unsigned n = args->N;
  const unsigned j = RTCHitN_primID(args->hit, n, i);
  if ((view.culled[j / 64] >> (j % 64)) & 1u) return false;
  const float dx = RTCRayN_dir_x(args->ray, n, i), dy = RTCRayN_dir_y(args->ray, n, i),
              dz = RTCRayN_dir_z(args->ray, n, i);
  const float nx = RTCHitN_Ng_x(args->hit, n, i), ny = RTCHitN_Ng_y(args->hit, n, i),
              nz = RTCHitN_Ng_z(args->hit, n, i);
  const float dn = dx * nx + dy * ny + dz * nz;
  const float d_len = std::sqrt(dx * dx + dy * dy + dz * dz);
  const float n_len = std::sqrt(nx * nx + ny * ny + nz * nz);
  if (std::fabs(dn) < kMinRayCos * d_len * n_len) return false;
  const unsigned pixel = RTCRayN_id(args->ray, n, i);
  const float row = float(pixel / unsigned(view.width)), col = float(pixel % unsigned(view.width));
  const Eigen::Vector3f p =
      view.R_CW * Eigen::Map<const Eigen::Vector3f>(view.positions + 3 * std::size_t(j)) +
      view.t_CW;
  const float r = view.radii[j] * view.radius_scale;
  const float inv_z = 1.f / p.z();
  const float u0 = view.fx * p.x() * inv_z + view.cx, v0 = view.fy * p.y() * inv_z + view.cy;
  const float hx = r * view.fx * inv_z, hy = r * view.fy * inv_z;
  return col >= std::ceil(u0 - hx - 0.5f) && col <= std::floor(u0 + hx - 0.5f) &&
         row >= std::ceil(v0 - hy - 0.5f) && row <= std::floor(v0 + hy - 0.5f);
}

// The first cast's intersection filter: rejects the hits the splatter would not draw, so the
// ray goes on to the next disc.
void reject_like_the_splatter(const RTCFilterFunctionNArguments* args) {
  const ViewFilter& view = *reinterpret_cast<const ViewContext*>(args->context)->view;
  for (unsigned i = 0; i < args->N; ++i)
    if (args->valid[i] != 0 && (RTCRayN_id(args->ray, args->N, i) >= view.pixels ||
                                !covers_like_the_splatter(view, args, i)))
      args->valid[i] = 0;
}

// The tie pass's occlusion filter: a valid hit of lower index than the pixel shows takes the
// pixel (with its depth, the hit distance Embree passes as tfar); every hit is rejected, so the
// query never stops and the interval's candidates are all seen (in any order: the minimum does
// not depend on it, nor on a disc reported twice).
void record_lowest_tied_index(const RTCFilterFunctionNArguments* args) {
  const auto* context = reinterpret_cast<const ViewContext*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] == 0) continue;
    args->valid[i] = 0;
    const unsigned pixel = RTCRayN_id(args->ray, args->N, i);
    // Embree has been seen (AddressSanitizer, 101 x 67 images) to call this filter for a lane
    // of the packet's padding below the image, whose id is past the view's planes.
    if (pixel >= context->view->pixels) continue;
    if (!covers_like_the_splatter(*context->view, args, i)) continue;
    const auto j = static_cast<std::int32_t>(RTCHitN_primID(args->hit, args->N, i));
    if (j < context->index[pixel]) {
      context->index[pixel] = j;
      context->depth[pixel] = RTCRayN_tfar(args->ray, args->N, i);
    }
  }
}

// Per view: which surfels step 1 culls, and the union of the kept surfels' step-2 footprints.
// Rays outside that union cannot be covered in the CPU backend, so they are not cast.
struct ViewCulling {
  std::vector<std::uint64_t> culled;
  PixelRect footprint;
};

class EmbreeProjector final : public Projector {
 public:
  EmbreeProjector() : device_("embree projector") {
    device_.require(RTC_DEVICE_PROPERTY_POINT_GEOMETRY_SUPPORTED, "point (disc) geometry");
    device_.require(RTC_DEVICE_PROPERTY_FILTER_FUNCTION_SUPPORTED, "filter functions");
  }

  std::string_view name() const override { return "embree"; }

  ImageBatch project(const SurfelCloud& cloud, std::span<const Camera> cameras,
                     const ProjectOptions& options) const override {
    validate(cloud);
    if (!std::isfinite(options.radius_scale) || !(options.radius_scale > 0.f))
      throw InvalidInput("embree projector: radius_scale " + std::to_string(options.radius_scale) +
                         ", expected a finite number > 0");
    const auto [w, h] = common_image_size(cameras);
    const int V = static_cast<int>(cameras.size());
    ImageBatch out(V, w, h, cloud.has_labels());
    if (V == 0 || cloud.empty()) return out;

    const SceneHandle scene = build_scene(cloud, options.radius_scale);
    const std::vector<ViewCulling> culling = cull_views(cloud, cameras, options);

    std::vector<ViewFilter> filters(V);
    for (int v = 0; v < V; ++v) {
      const Camera& cam = cameras[v];
      const Eigen::Isometry3f X_CW = cam.X_CW();
      filters[v] = {culling[v].culled.data(),
                    cloud.positions.data(),
                    cloud.radii.data(),
                    options.radius_scale,
                    X_CW.linear(),
                    X_CW.translation(),
                    cam.K.fx,
                    cam.K.fy,
                    cam.K.cx,
                    cam.K.cy,
                    w,
                    unsigned(w) * unsigned(h)};
    }

    const int tiles_x = tiles_across(w), tiles_y = tiles_across(h);
    const int tiles = tiles_x * tiles_y;
    const std::size_t pixels = out.pixels_per_view();
    tbb::parallel_for(tbb::blocked_range<int>(0, V * tiles), [&](const tbb::blocked_range<int>& r) {
      for (int task = r.begin(); task != r.end(); ++task) {
        const int v = task / tiles, tile = task % tiles;
        const int ty = tile / tiles_x, tx = tile % tiles_x;
        const PixelRect rect = PixelRect{ty * kTileSide, std::min(h, (ty + 1) * kTileSide),
                                         tx * kTileSide, std::min(w, (tx + 1) * kTileSide)}
                                   .intersect(culling[v].footprint);
        if (rect.empty()) continue;
        const std::size_t base = v * pixels;
        ViewContext context{{}, &filters[v], out.index.data() + base, out.depth.data() + base};
        rtcInitIntersectContext(&context.embree);
        context.embree.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;

        trace_pixel_packets(
            scene.get(), &context.embree, cameras[v], rect,
            [&](RTCRayHit16& rh, int* valid, int /*r0*/, int /*c0*/) {
              constexpr int kLanes = kPacketSide * kPacketSide;
              // The first cast's nearest valid hits; the tie pass recasts their rays only.
              bool any = false;
              for (int k = 0; k < kLanes; ++k) {
                if (valid[k] == 0 || rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) {
                  valid[k] = 0;  // not recast: off, with an empty interval
                  rh.ray.tnear[k] = std::numeric_limits<float>::infinity();
                  rh.ray.tfar[k] = -std::numeric_limits<float>::infinity();
                  continue;
                }
                const unsigned pixel = rh.ray.id[k];
                out.mask[base + pixel] = 1;
                context.index[pixel] = static_cast<std::int32_t>(rh.hit.primID[k]);
                context.depth[pixel] = rh.ray.tfar[k];  // = q_z: the direction has camera z = 1
                const float t = rh.ray.tfar[k];
                rh.ray.tnear[k] = t * kTieNear;
                rh.ray.tfar[k] = t * kTieFar;
                any = true;
              }
              if (!any) return;
              rtcOccluded16(valid, scene.get(), &context.embree, &rh.ray);
              if (out.label.empty()) return;
              for (int k = 0; k < kLanes; ++k) {
                if (valid[k] == 0) continue;
                const std::size_t px = base + rh.ray.id[k];
                out.label[px] = static_cast<std::int16_t>(cloud.labels[out.index[px]]);
              }
            });
      }
    });
    return out;
  }

 private:
  // One oriented disc per surfel, radius scaled; the BVH all views of this call share.
  SceneHandle build_scene(const SurfelCloud& cloud, float radius_scale) const {
    const RTCDevice device = device_.get();
    SceneHandle scene(rtcNewScene(device));
    if (!scene) device_.fail("creating a scene");
    // Rebuilt on every call and traced only 40 x 256^2 times: a fast build beats a tight tree.

    GeometryHandle geometry = make_disc_geometry(device_, cloud, radius_scale);
    rtcSetGeometryIntersectFilterFunction(geometry.get(), &reject_like_the_splatter);
    rtcSetGeometryOccludedFilterFunction(geometry.get(), &record_lowest_tied_index);
    rtcCommitGeometry(geometry.get());
    rtcAttachGeometryByID(scene.get(), geometry.get(), 0);
    rtcCommitScene(scene.get());
    device_.check("building the disc BVH");
    return scene;
  }

  // Step 1 and step 2's footprints for every view, parallel over (view, chunk of surfels).
  // The arithmetic is the CPU backend's, so both cull exactly the same surfels.
  static std::vector<ViewCulling> cull_views(const SurfelCloud& cloud,
                                             std::span<const Camera> cameras,
                                             const ProjectOptions& options) {
    const int V = static_cast<int>(cameras.size());
    const std::size_t n = cloud.size();
    const std::size_t words = (n + 63) / 64;
    const int chunks = static_cast<int>((n + kCullChunk - 1) / kCullChunk);
    std::vector<ViewCulling> culling(V);
    for (auto& c : culling) c.culled.assign(words, 0);
    std::vector<PixelRect> chunk_footprints(std::size_t(V) * chunks);

    tbb::parallel_for(
        tbb::blocked_range<int>(0, V * chunks), [&](const tbb::blocked_range<int>& r) {
          for (int task = r.begin(); task != r.end(); ++task) {
            const int v = task / chunks, chunk = task % chunks;
            const Camera& cam = cameras[v];
            const Eigen::Isometry3f X_CW = cam.X_CW();
            const Eigen::Matrix3f R_CW = X_CW.linear();
            const Eigen::Vector3f t_CW = X_CW.translation();
            const float fx = cam.K.fx, fy = cam.K.fy, cx = cam.K.cx, cy = cam.K.cy;
            const float w = float(cam.K.width), h = float(cam.K.height);
            std::uint64_t* culled = culling[v].culled.data();
            float c_lo = w, c_hi = -1.f, r_lo = h, r_hi = -1.f;  // inclusive, empty to start
            const std::size_t j0 = std::size_t(chunk) * kCullChunk;
            const std::size_t j1 = std::min(n, j0 + kCullChunk);
            for (std::size_t j = j0; j < j1; ++j) {
              const Eigen::Vector3f p = R_CW * cloud.position(j) + t_CW;
              const Eigen::Vector3f nrm = R_CW * cloud.normal(j);
              if (surfel_culled(p, nrm, options)) {
                culled[j / 64] |= std::uint64_t{1} << (j % 64);
                continue;
              }
              const float r = cloud.radii[j] * options.radius_scale;
              const float inv_z = 1.f / p.z();
              const float u0 = fx * p.x() * inv_z + cx, v0 = fy * p.y() * inv_z + cy;
              const float hx = r * fx * inv_z, hy = r * fy * inv_z;
              c_lo = std::min(c_lo, std::ceil(u0 - hx - 0.5f));
              c_hi = std::max(c_hi, std::floor(u0 + hx - 0.5f));
              r_lo = std::min(r_lo, std::ceil(v0 - hy - 0.5f));
              r_hi = std::max(r_hi, std::floor(v0 + hy - 0.5f));
            }
            // Clamp in float before converting: far-off footprints must not overflow an int.
            auto clamp_to = [](float x, float size) { return int(std::clamp(x, 0.f, size)); };
            chunk_footprints[task] = {clamp_to(r_lo, h), clamp_to(r_hi + 1.f, h), clamp_to(c_lo, w),
                                      clamp_to(c_hi + 1.f, w)};
          }
        });

    for (int v = 0; v < V; ++v) {
      PixelRect u{cameras[v].K.height, 0, cameras[v].K.width, 0};  // empty
      for (int chunk = 0; chunk < chunks; ++chunk) {
        const PixelRect& f = chunk_footprints[std::size_t(v) * chunks + chunk];
        if (f.empty()) continue;
        u = {std::min(u.row0, f.row0), std::max(u.row1, f.row1), std::min(u.col0, f.col0),
             std::max(u.col1, f.col1)};
      }
      culling[v].footprint = u;
    }
    return culling;
  }

  EmbreeDevice device_;
};

}  // namespace

std::unique_ptr<Projector> make_embree_projector() {
  return std::make_unique<EmbreeProjector>();
}

}  // namespace partgrasp::detail
