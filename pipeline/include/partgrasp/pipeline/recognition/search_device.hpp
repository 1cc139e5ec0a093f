// Where the nearest-image searches of categorisation and segmentation run (issue 12): the CPU
// (nearest_image(), the default) or an NVIDIA GPU (CudaImageBank), with the same answers.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "partgrasp/kernels/cuda_label_transfer.hpp"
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

// The dataset's label images on the GPU (CudaLabelBank), uploaded on the first call and cached
// in dataset.gpu_labels; throws as gpu_images().
const CudaLabelBank& gpu_labels(const PartDataset& dataset);

// The label transfers of `jobs` (their `image` a dataset image index) on the GPU, as
// CudaLabelBank::transfer_labels: one W·H plane of `out` per job, identical to transfer_labels().
// Throws Unavailable, naming `who`, when the GPU path cannot run or a CUDA call fails.
void transfer_labels_on_gpu(const PartDataset& dataset, std::span<const LabelTransferJob> jobs,
                            const TransferOptions& options, std::span<std::int16_t> out,
                            const char* who);

// Every view of `views` against the dataset images `ids` on the GPU (gpu_images()), as
// CudaImageBank::nearest: out[k].index is a position in `ids`. Throws Unavailable, naming `who`,
// when the GPU path cannot run or a CUDA call fails.
std::vector<NearestImage> nearest_on_gpu(const PartDataset& dataset,
                                         std::span<const SlabImage> views,
                                         std::span<const std::int32_t> ids,
                                         const SearchOptions& options, SearchStats* stats,
                                         const char* who);

// Every view against each sub-bank of `ids` (CudaImageBank::nearest_per_sub_bank): out[s *
// views.size() + k] is view k's nearest among ids [sub_banks[s], sub_banks[s + 1]). Throws as
// nearest_on_gpu.
std::vector<NearestImage> nearest_per_sub_bank_on_gpu(const PartDataset& dataset,
                                                      std::span<const SlabImage> views,
                                                      std::span<const std::int32_t> ids,
                                                      std::span<const std::int32_t> sub_banks,
                                                      const SearchOptions& options,
                                                      SearchStats* stats, const char* who);

// The reverse search (CudaImageBank::nearest_queries): for each dataset image of `ids`, the view
// of least BiSH(view, image); out[j].index is a position in `views`. Throws as nearest_on_gpu.
std::vector<NearestImage> nearest_views_on_gpu(const PartDataset& dataset,
                                               std::span<const SlabImage> views,
                                               std::span<const std::int32_t> ids,
                                               const SearchOptions& options, SearchStats* stats,
                                               const char* who);

// For callers that fall back: `requested`, or cpu when it is cuda and the GPU path cannot run
// here, with *note (when given) saying why: "cuda unavailable (REASON); running on the CPU".
SearchDevice usable_search_device(SearchDevice requested, std::string* note = nullptr);

}  // namespace partgrasp
