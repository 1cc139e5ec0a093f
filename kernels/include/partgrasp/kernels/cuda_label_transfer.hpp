// Label transfer (spec §3) on an NVIDIA GPU (issue 12): the dataset's label images uploaded once
// in the flat layout of flat_label_bank.hpp, then, per call, a batch of transfers — one thread a
// test pixel — with labels identical to transfer_labels(). Segmentation transfers all its views
// in one call (segmenter.cpp).
//
// No CUDA type appears here; a build without CUDA, or a machine without a usable GPU, reports
// the GPU path unavailable (CudaUnavailable, cuda_search.hpp), as the search does.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include "partgrasp/kernels/cuda_search.hpp"
#include "partgrasp/kernels/flat_label_bank.hpp"
#include "partgrasp/kernels/label_transfer.hpp"

namespace partgrasp {

class CudaLabelBank {
 public:
  // Flattens and uploads `images` (entry i is bank image i) and the compat spiral's table. Throws
  // CudaUnavailable (with the reason of cuda_device_info()) when there is no usable GPU,
  // std::invalid_argument on a null entry.
  explicit CudaLabelBank(std::span<const LabelRunImage* const> images);
  ~CudaLabelBank();
  CudaLabelBank(CudaLabelBank&&) noexcept;
  CudaLabelBank& operator=(CudaLabelBank&&) noexcept;
  CudaLabelBank(const CudaLabelBank&) = delete;
  CudaLabelBank& operator=(const CudaLabelBank&) = delete;

  int size() const;                  // bank images
  std::size_t device_bytes() const;  // GPU memory the bank holds

  // Plane k of `out` (one W·H plane per job, every mask one size) = transfer_labels() of job k,
  // label for label. Throws std::invalid_argument as flat_transfer_labels() does. Safe to call
  // from several threads at once.
  void transfer_labels(std::span<const LabelTransferJob> jobs, const TransferOptions& options,
                       std::span<std::int16_t> out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace partgrasp
