// Internal: the CUDA splatter behind the "cuda" projector (projector_cuda.cpp), with plain types
// only so that nvcc compiles cuda_splatter.cu without Eigen. Built with PARTGRASP_CUDA.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include "splat_disc.hpp"

namespace partgrasp::detail {

// A cloud's planes as SurfelCloud holds them (positions and normals 3 floats a surfel).
struct SplatCloud {
  std::size_t size = 0;
  const float* positions = nullptr;
  const float* normals = nullptr;
  const float* radii = nullptr;
  const std::int32_t* labels = nullptr;  // null: no labels
};

// The caller's planes, `views` × width × height each, as ImageBatch holds them.
struct SplatTarget {
  int views = 0, width = 0, height = 0;
  std::int32_t* index = nullptr;
  float* depth = nullptr;
  std::uint8_t* mask = nullptr;
  std::int16_t* label = nullptr;  // null: not written
};

class CudaSplatter {
 public:
  // Throws CudaUnavailable (cuda_search.hpp) with cuda_device_info()'s reason without a GPU.
  CudaSplatter();
  ~CudaSplatter();
  CudaSplatter(const CudaSplatter&) = delete;
  CudaSplatter& operator=(const CudaSplatter&) = delete;

  // Uploads the cloud, runs the two passes and the resolve for every view (in chunks of views
  // that keep the device buffers below a bound) and copies the planes into `target`. Not
  // thread-safe: the projector serialises calls. Throws CudaUnavailable when a CUDA call fails.
  void project(const SplatCloud& cloud, std::span<const splat::View> views,
               const SplatTarget& target);

 private:
  struct Buffers;
  std::unique_ptr<Buffers> buffers_;
};

}  // namespace partgrasp::detail
