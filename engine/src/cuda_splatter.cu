// The CUDA splatter (docs/gpu.md): spec §1.5 with one thread per (view, surfel), in two passes
// of per-pixel atomicMin and a resolve, as splat_passes.cpp runs the same code on the host.
//
// - depth pass: every thread computes its surfel's disc and footprint in its view
//   (splat::make_disc) and, for each pixel its disc covers (splat::hit_disc), lowers the pixel's
//   nearest q_z (float bits: q_z > 0, so they order as the floats do);
// - index pass: the same hits again; those within the tie tolerance of the nearest lower the
//   pixel's key (index << 32 | q_z bits), which leaves the lowest index and its own depth;
// - resolve: one thread per pixel writes the index, depth, mask and label planes.
//
// Atomic minima give the same answer in any order, so the images do not depend on scheduling.
// This file is built with -fmad=false (engine/CMakeLists.txt): with fused multiply-adds the
// products would round differently from the CPU's, and q_z would not be the CPU's float.
#include "cuda_splatter.hpp"

#include <cuda_runtime.h>

#include <algorithm>
#include <string>

#include "partgrasp/kernels/cuda_search.hpp"

namespace partgrasp::detail {
namespace {

namespace s = splat;

constexpr int kThreads = 256;
// Device bytes per pixel: nearest (4), key (8), index (4), depth (4), mask (1), label (2).
constexpr std::size_t kBytesPerPixel = 23;
// A chunk of views keeps its per-pixel buffers below this.
constexpr std::size_t kMaxChunkBytes = std::size_t{512} << 20;

void check(cudaError_t status, const char* call) {
  if (status != cudaSuccess)
    throw CudaUnavailable(std::string("cuda splatter: ") + call + ": " + cudaGetErrorName(status) +
                          ": " + cudaGetErrorString(status));
}

// A device allocation that only grows (the same projector projects many clouds).
template <class T>
struct DeviceBuffer {
  T* data = nullptr;
  std::size_t capacity = 0;
  void reserve(std::size_t n, const char* what) {
    if (n <= capacity) return;
    if (data) cudaFree(data);
    data = nullptr;
    capacity = 0;
    check(cudaMalloc(&data, std::max<std::size_t>(n, 1) * sizeof(T)), what);
    capacity = n;
  }
  ~DeviceBuffer() {
    if (data) cudaFree(data);
  }
};

struct CloudArgs {
  const float* positions;
  const float* normals;
  const float* radii;
  int size;
};

// Pass 0 (kIndexPass false) or pass 1 of the views [first_view, first_view + gridDim.y).
template <bool kIndexPass>
__global__ void splat_pass(CloudArgs cloud, const s::View* views, int first_view,
                           std::uint32_t* nearest, unsigned long long* keys) {
  const int j = blockIdx.x * blockDim.x + threadIdx.x;
  if (j >= cloud.size) return;
  const int local_view = blockIdx.y;
  const s::View view = views[first_view + local_view];
  const s::Disc d = s::make_disc(view, cloud.positions + 3 * std::size_t(j),
                                 cloud.normals + 3 * std::size_t(j), cloud.radii[j]);
  if (d.c_lo > d.c_hi) return;  // culled, or off the image
  const std::size_t base = std::size_t(local_view) * std::size_t(view.width) * view.height;
  for (int row = d.r_lo; row <= d.r_hi; ++row) {
    const float ly = s::ray_y(view, row);
    for (int col = d.c_lo; col <= d.c_hi; ++col) {
      float t;
      if (!s::hit_disc(d, s::ray_x(view, col), ly, &t)) continue;
      const std::size_t p = base + std::size_t(row) * view.width + col;
      if constexpr (!kIndexPass) {
        atomicMin(&nearest[p], __float_as_uint(t));
      } else if (s::near_enough(t, __uint_as_float(nearest[p]))) {
        atomicMin(&keys[p], static_cast<unsigned long long>(s::pixel_key(j, __float_as_uint(t))));
      }
    }
  }
}

__global__ void resolve(const unsigned long long* keys, std::size_t pixels,
                        const std::int32_t* labels, std::int32_t* index, float* depth,
                        std::uint8_t* mask, std::int16_t* label) {
  const std::size_t p = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (p >= pixels) return;
  s::resolve_pixel(keys[p], labels, index + p, depth + p, mask + p, labels ? label + p : nullptr);
}

}  // namespace

struct CudaSplatter::Buffers {
  cudaStream_t stream = nullptr;
  DeviceBuffer<float> positions, normals, radii;
  DeviceBuffer<std::int32_t> labels;
  DeviceBuffer<s::View> views;
  DeviceBuffer<std::uint32_t> nearest;
  DeviceBuffer<unsigned long long> keys;
  DeviceBuffer<std::int32_t> index;
  DeviceBuffer<float> depth;
  DeviceBuffer<std::uint8_t> mask;
  DeviceBuffer<std::int16_t> label;
  ~Buffers() {
    if (stream) cudaStreamDestroy(stream);
  }
};

CudaSplatter::CudaSplatter() {
  const CudaDeviceInfo info = cuda_device_info();
  if (!info.available) throw CudaUnavailable("cuda: " + info.reason);
  buffers_ = std::make_unique<Buffers>();
  check(cudaStreamCreateWithFlags(&buffers_->stream, cudaStreamNonBlocking), "cudaStreamCreate");
}

CudaSplatter::~CudaSplatter() = default;

void CudaSplatter::project(const SplatCloud& cloud, std::span<const s::View> views,
                           const SplatTarget& target) {
  Buffers& b = *buffers_;
  cudaStream_t st = b.stream;
  const std::size_t n = cloud.size;
  const std::size_t ppv = std::size_t(target.width) * target.height;
  if (n == 0 || views.empty() || ppv == 0) return;

  b.positions.reserve(3 * n, "cudaMalloc(positions)");
  b.normals.reserve(3 * n, "cudaMalloc(normals)");
  b.radii.reserve(n, "cudaMalloc(radii)");
  b.views.reserve(views.size(), "cudaMalloc(views)");
  check(cudaMemcpyAsync(b.positions.data, cloud.positions, 3 * n * sizeof(float),
                        cudaMemcpyHostToDevice, st),
        "cudaMemcpyAsync(positions)");
  check(cudaMemcpyAsync(b.normals.data, cloud.normals, 3 * n * sizeof(float),
                        cudaMemcpyHostToDevice, st),
        "cudaMemcpyAsync(normals)");
  check(cudaMemcpyAsync(b.radii.data, cloud.radii, n * sizeof(float), cudaMemcpyHostToDevice, st),
        "cudaMemcpyAsync(radii)");
  check(cudaMemcpyAsync(b.views.data, views.data(), views.size() * sizeof(s::View),
                        cudaMemcpyHostToDevice, st),
        "cudaMemcpyAsync(views)");
  const std::int32_t* labels = nullptr;
  if (cloud.labels && target.label) {
    b.labels.reserve(n, "cudaMalloc(labels)");
    check(cudaMemcpyAsync(b.labels.data, cloud.labels, n * sizeof(std::int32_t),
                          cudaMemcpyHostToDevice, st),
          "cudaMemcpyAsync(labels)");
    labels = b.labels.data;
  }

  const int V = int(views.size());
  const int chunk = int(std::clamp<std::size_t>(kMaxChunkBytes / (kBytesPerPixel * ppv), 1,
                                                std::size_t(std::min(V, 65535))));
  const std::size_t chunk_pixels = std::size_t(chunk) * ppv;
  b.nearest.reserve(chunk_pixels, "cudaMalloc(nearest)");
  b.keys.reserve(chunk_pixels, "cudaMalloc(keys)");
  b.index.reserve(chunk_pixels, "cudaMalloc(index)");
  b.depth.reserve(chunk_pixels, "cudaMalloc(depth)");
  b.mask.reserve(chunk_pixels, "cudaMalloc(mask)");
  if (labels) b.label.reserve(chunk_pixels, "cudaMalloc(label)");

  const CloudArgs args{b.positions.data, b.normals.data, b.radii.data, int(n)};
  for (int first = 0; first < V; first += chunk) {
    const int count = std::min(chunk, V - first);
    const std::size_t pixels = std::size_t(count) * ppv;
    // 0x7f7f7f7f is a huge finite float: above every q_z, as +inf would be.
    check(cudaMemsetAsync(b.nearest.data, 0x7f, pixels * sizeof(std::uint32_t), st),
          "cudaMemsetAsync(nearest)");
    check(cudaMemsetAsync(b.keys.data, 0xff, pixels * sizeof(unsigned long long), st),
          "cudaMemsetAsync(keys)");
    const dim3 grid(unsigned((n + kThreads - 1) / kThreads), unsigned(count));
    splat_pass<false>
        <<<grid, kThreads, 0, st>>>(args, b.views.data, first, b.nearest.data, b.keys.data);
    check(cudaGetLastError(), "depth pass launch");
    splat_pass<true>
        <<<grid, kThreads, 0, st>>>(args, b.views.data, first, b.nearest.data, b.keys.data);
    check(cudaGetLastError(), "index pass launch");
    resolve<<<unsigned((pixels + kThreads - 1) / kThreads), kThreads, 0, st>>>(
        b.keys.data, pixels, labels, b.index.data, b.depth.data, b.mask.data, b.label.data);
    check(cudaGetLastError(), "resolve launch");
    const std::size_t at = std::size_t(first) * ppv;
    check(cudaMemcpyAsync(target.index + at, b.index.data, pixels * sizeof(std::int32_t),
                          cudaMemcpyDeviceToHost, st),
          "cudaMemcpyAsync(index)");
    check(cudaMemcpyAsync(target.depth + at, b.depth.data, pixels * sizeof(float),
                          cudaMemcpyDeviceToHost, st),
          "cudaMemcpyAsync(depth)");
    check(cudaMemcpyAsync(target.mask + at, b.mask.data, pixels, cudaMemcpyDeviceToHost, st),
          "cudaMemcpyAsync(mask)");
    if (labels)
      check(cudaMemcpyAsync(target.label + at, b.label.data, pixels * sizeof(std::int16_t),
                            cudaMemcpyDeviceToHost, st),
            "cudaMemcpyAsync(label)");
  }
  check(cudaStreamSynchronize(st), "cudaStreamSynchronize");
}

}  // namespace partgrasp::detail
