// Where the nearest-image searches of categorisation and segmentation run (issue 12): the CPU
// (nearest_image(), the default) or an NVIDIA GPU (CudaImageBank), with the same answers.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "partgrasp/kernels/cuda_search.hpp"
#include "partgrasp/pipeline/recognition/part_dataset.hpp"

namespace partgrasp {

enum class SearchDevice : std::uint8_t { cpu, cuda };

// "cpu" / "cuda"; from_string throws InvalidInput listing the accepted names.
std::string_view to_string(SearchDevice device);
SearchDevice search_device_from_string(std::string_view name);

// The dataset's images on the GPU, uploaded on the first call and cached in dataset.gpu. Throws
// Unavailable with the reason (no driver, no device, built without CUDA) when the GPU path
// cannot run here.
const CudaImageBank& gpu_images(const PartDataset& dataset);

// For callers that fall back: `requested`, or cpu when it is cuda and the GPU path cannot run
// here, with *note (when given) saying why: "cuda unavailable (REASON); searching on the CPU".
SearchDevice usable_search_device(SearchDevice requested, std::string* note = nullptr);

}  // namespace partgrasp
