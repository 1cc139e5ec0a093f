// Internal: what the two Embree users (projector_embree.cpp, ray_scene.cpp) share — a device
// that reports its errors as exceptions, an owning scene handle, and the packet loop that casts
// one ray per pixel centre of a camera.
#pragma once

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "partgrasp/engine/camera.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/surfel_cloud.hpp"

namespace partgrasp::detail {

inline const char* embree_error_name(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE:
      return "no error";
    case RTC_ERROR_UNKNOWN:
      return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION:
      return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "unsupported CPU (Embree needs at least SSE2)";
    case RTC_ERROR_CANCELLED:
      return "cancelled";
  }
  return "unrecognised error code";
}

// An Embree device whose error callback keeps the last message, so that failures surface as
// partgrasp exceptions instead of Embree's silent per-thread error codes. Neither copyable nor
// movable: the callback holds `this`.
class EmbreeDevice {
 public:
  // Throws Unavailable naming `who` when Embree cannot make a device here.
  explicit EmbreeDevice(std::string_view who) : who_(who) {
    device_ = rtcNewDevice(nullptr);
    if (device_ == nullptr)
      throw Unavailable(who_ +
                        ": no Embree device: " + embree_error_name(rtcGetDeviceError(nullptr)));
    rtcSetDeviceErrorFunction(device_, &EmbreeDevice::on_error, this);
  }
  ~EmbreeDevice() { rtcReleaseDevice(device_); }
  EmbreeDevice(const EmbreeDevice&) = delete;
  EmbreeDevice& operator=(const EmbreeDevice&) = delete;

  RTCDevice get() const { return device_; }
  const std::string& who() const { return who_; }

  // Throws Unavailable unless the device supports `property` (a build-time Embree feature).
  void require(RTCDeviceProperty property, std::string_view feature) const {
    if (rtcGetDeviceProperty(device_, property) == 0)
      throw Unavailable(who_ + ": this Embree build lacks " + std::string(feature));
  }

  // Throws Error when the calling thread's last Embree call on this device failed. Embree keeps
  // one error code per thread and device; reading it clears it.
  void check(std::string_view doing) const {
    const RTCError code = rtcGetDeviceError(device_);
    if (code == RTC_ERROR_NONE) return;
    std::string message;
    {
      std::lock_guard lock(mutex_);
      message = last_message_;
    }
    throw Error(who_ + ": " + std::string(doing) + ": Embree: " + embree_error_name(code) +
                (message.empty() ? "" : ": " + message));
  }

  // For an Embree call that returned null: throws check()'s Error, or a plain one when Embree
  // left no error code.
  [[noreturn]] void fail(std::string_view doing) const {
    check(doing);
    throw Error(who_ + ": " + std::string(doing) + ": Embree returned nothing");
  }

 private:
  static void on_error(void* self, RTCError /*code*/, const char* message) {
    auto* device = static_cast<EmbreeDevice*>(self);
    std::lock_guard lock(device->mutex_);
    device->last_message_ = message ? message : "";
  }

  std::string who_;
  RTCDevice device_ = nullptr;
  mutable std::mutex mutex_;
  std::string last_message_;
};

struct SceneRelease {
  void operator()(RTCScene scene) const { rtcReleaseScene(scene); }
};
using SceneHandle = std::unique_ptr<RTCSceneTy, SceneRelease>;

struct GeometryRelease {
  void operator()(RTCGeometry geometry) const { rtcReleaseGeometry(geometry); }
};
using GeometryHandle = std::unique_ptr<RTCGeometryTy, GeometryRelease>;

// Sets a new buffer of `count` items of `stride` bytes on slot 0 of `type` and returns its
// memory. The buffer has 16 bytes of slack: Embree reads elements with 16-byte loads and pads only
// the vertex buffers it allocates itself, so a float3 normal buffer from rtcSetNewGeometryBuffer
// is read 4 bytes past its end.
inline void* set_padded_buffer(const EmbreeDevice& device, RTCGeometry geometry, RTCBufferType type,
                               RTCFormat format, std::size_t stride, std::size_t count) {
  RTCBuffer buffer = rtcNewBuffer(device.get(), stride * count + 16);
  if (buffer == nullptr) device.fail("allocating a geometry buffer");
  rtcSetGeometryBuffer(geometry, type, 0, format, buffer, 0, stride, count);
  void* data = rtcGetBufferData(buffer);
  rtcReleaseBuffer(buffer);  // the geometry keeps its own reference
  device.check("setting a geometry buffer");
  return data;
}

// One oriented disc per surfel of `cloud` (radius times `radius_scale`), uncommitted, so the
// caller may add filter functions first. Shared by the projector and RayScene.
inline GeometryHandle make_disc_geometry(const EmbreeDevice& device, const SurfelCloud& cloud,
                                         float radius_scale) {
  GeometryHandle geometry(rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_ORIENTED_DISC_POINT));
  if (!geometry) device.fail("creating a disc geometry");
  const std::size_t n = cloud.size();
  auto* discs = static_cast<float*>(set_padded_buffer(
      device, geometry.get(), RTC_BUFFER_TYPE_VERTEX, RTC_FORMAT_FLOAT4, 4 * sizeof(float), n));
  auto* normals = static_cast<float*>(set_padded_buffer(
      device, geometry.get(), RTC_BUFFER_TYPE_NORMAL, RTC_FORMAT_FLOAT3, 3 * sizeof(float), n));
  if (discs == nullptr || normals == nullptr) device.fail("allocating disc buffers");
  for (std::size_t j = 0; j < n; ++j) {
    discs[4 * j + 0] = cloud.positions[3 * j + 0];
    discs[4 * j + 1] = cloud.positions[3 * j + 1];
    discs[4 * j + 2] = cloud.positions[3 * j + 2];
    discs[4 * j + 3] = cloud.radii[j] * radius_scale;
  }
  std::copy(cloud.normals.begin(), cloud.normals.end(), normals);
  return geometry;
}

// A half-open pixel rectangle [row0, row1) x [col0, col1).
struct PixelRect {
  int row0 = 0, row1 = 0, col0 = 0, col1 = 0;
  bool empty() const { return row0 >= row1 || col0 >= col1; }
  PixelRect intersect(const PixelRect& o) const {
    return {std::max(row0, o.row0), std::min(row1, o.row1), std::max(col0, o.col0),
            std::min(col1, o.col1)};
  }
};

// The pixels whose centre rays can meet the world box `b`: the bounding rectangle of the
// projected corners when all lie in front of the camera (the box then projects inside their
// convex hull), the whole image otherwise. One pixel of margin absorbs rounding.
inline PixelRect pixels_seeing_box(const Camera& cam, const RTCBounds& b) {
  const PixelRect full{0, cam.K.height, 0, cam.K.width};
  if (!(b.lower_x <= b.upper_x && b.lower_y <= b.upper_y && b.lower_z <= b.upper_z))
    return {};  // an empty scene
  const Eigen::Isometry3f X_CW = cam.X_CW();
  float u_lo = std::numeric_limits<float>::infinity(), u_hi = -u_lo, v_lo = u_lo, v_hi = -u_lo;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3f p_W(corner & 1 ? b.upper_x : b.lower_x,
                              corner & 2 ? b.upper_y : b.lower_y,
                              corner & 4 ? b.upper_z : b.lower_z);
    const Eigen::Vector3f p_C = X_CW * p_W;
    if (!(p_C.z() > 1e-6f)) return full;
    const float u = cam.K.fx * p_C.x() / p_C.z() + cam.K.cx;
    const float v = cam.K.fy * p_C.y() / p_C.z() + cam.K.cy;
    u_lo = std::min(u_lo, u), u_hi = std::max(u_hi, u);
    v_lo = std::min(v_lo, v), v_hi = std::max(v_hi, v);
  }
  // Pixel c is in when its centre c + 0.5 lies in [u_lo, u_hi] (clamped before the int cast).
  auto lo = [](float x, int n) {
    return int(std::clamp(std::floor(x - 0.5f) - 1.f, 0.f, float(n)));
  };
  auto hi = [](float x, int n) {
    return int(std::clamp(std::floor(x - 0.5f) + 2.f, 0.f, float(n)));
  };
  return {lo(v_lo, full.row1), hi(v_hi, full.row1), lo(u_lo, full.col1), hi(u_hi, full.col1)};
}

// Square tiles for parallel work over an image, and the packet of 4 x 4 = 16 rays.
constexpr int kTileSide = 16;
constexpr int kPacketSide = 4;

inline int tiles_across(int pixels) {
  return (pixels + kTileSide - 1) / kTileSide;
}

// Casts one ray per pixel centre of `rect` from the camera centre in packets of 16 and calls
// on_packet(rays, valid, r0, c0) after each rtcIntersect16: lane k is the pixel
// (r0 + k / 4, c0 + k % 4), cast when valid[k] != 0, hit when its geomID is valid. The
// direction is R_WC (lx, ly, 1), not normalised, so t is the camera-space depth z of the hit;
// the ray id is the pixel's index row * width + col, so intersection filters know the pixel.
// on_packet may recast the packet (it owns `rays` until it returns).
template <class OnPacket>
void trace_pixel_packets(RTCScene scene, RTCIntersectContext* context, const Camera& cam,
                         const PixelRect& rect, OnPacket&& on_packet) {
  const Eigen::Matrix3f R_WC = cam.X_WC.linear();
  const Eigen::Vector3f c_W = cam.centre_W();
  const float inv_fx = 1.f / cam.K.fx, inv_fy = 1.f / cam.K.fy;
  constexpr int kLanes = kPacketSide * kPacketSide;
  RTCRayHit16 rh;                 // RTC_ALIGN(64) by declaration
  alignas(64) int valid[kLanes];  // Embree wants the mask aligned like the packet
  for (int r0 = rect.row0; r0 < rect.row1; r0 += kPacketSide) {
    for (int c0 = rect.col0; c0 < rect.col1; c0 += kPacketSide) {
      for (int k = 0; k < kLanes; ++k) {
        const int row = r0 + k / kPacketSide, col = c0 + k % kPacketSide;
        valid[k] = row < rect.row1 && col < rect.col1 ? -1 : 0;
        const float lx = (col + 0.5f - cam.K.cx) * inv_fx, ly = (row + 0.5f - cam.K.cy) * inv_fy;
        const Eigen::Vector3f d_W = R_WC.col(0) * lx + R_WC.col(1) * ly + R_WC.col(2);
        rh.ray.org_x[k] = c_W.x(), rh.ray.org_y[k] = c_W.y(), rh.ray.org_z[k] = c_W.z();
        rh.ray.dir_x[k] = d_W.x(), rh.ray.dir_y[k] = d_W.y(), rh.ray.dir_z[k] = d_W.z();
        // A padding lane (outside rect) gets an empty interval as well as valid = 0.
        rh.ray.tnear[k] = valid[k] != 0 ? 0.f : std::numeric_limits<float>::infinity();
        rh.ray.tfar[k] = valid[k] != 0 ? std::numeric_limits<float>::infinity()
                                       : -std::numeric_limits<float>::infinity();
        rh.ray.time[k] = 0.f;
        rh.ray.mask[k] = 0xFFFFFFFFu;
        rh.ray.id[k] = unsigned(row * cam.K.width + col);  // the pixel, for filters
        rh.ray.flags[k] = 0;
        rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.primID[k] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
      }
      rtcIntersect16(valid, scene, context, &rh);
      on_packet(rh, valid, r0, c0);
    }
  }
}

// trace_pixel_packets, calling on_hit(row, col, t, geomID, primID) for each pixel whose ray hit.
template <class OnHit>
void trace_pixels(RTCScene scene, RTCIntersectContext* context, const Camera& cam,
                  const PixelRect& rect, OnHit&& on_hit) {
  trace_pixel_packets(scene, context, cam, rect,
                      [&](const RTCRayHit16& rh, const int* valid, int r0, int c0) {
                        for (int k = 0; k < kPacketSide * kPacketSide; ++k) {
                          if (valid[k] == 0 || rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID)
                            continue;
                          on_hit(r0 + k / kPacketSide, c0 + k % kPacketSide, rh.ray.tfar[k],
                                 rh.hit.geomID[k], rh.hit.primID[k]);
                        }
                      });
}

}  // namespace partgrasp::detail
