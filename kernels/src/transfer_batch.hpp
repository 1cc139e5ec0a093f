// What a batch of label transfers hands the per-pixel code (label_fill.hpp): the flat bank's
// arrays as pointers, and per job its mask packed to W·H bytes and its line maps ρ, γ. Shared by
// flat_transfer_labels() (flat_label_bank.cpp) and the CUDA label transfer
// (cuda_label_transfer.cu), so both validate and prepare a batch alike.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "label_fill.hpp"
#include "partgrasp/kernels/flat_label_bank.hpp"

namespace partgrasp::label_fill {

// A FlatLabelBank's arrays, wherever they lie (host or device).
struct FlatLabels {
  const std::int32_t* width = nullptr;
  const std::int32_t* height = nullptr;
  const std::int32_t* last_ring = nullptr;
  const std::uint32_t* row_begin = nullptr;
  const std::uint32_t* row_offsets = nullptr;
  const LabelRun* runs = nullptr;

  PARTGRASP_HD LabelRows image(int i) const {
    return {runs, row_offsets + row_begin[i], width[i], height[i], last_ring[i]};
  }
};

inline FlatLabels host_view(const FlatLabelBank& bank) {
  return {bank.width.data(),     bank.height.data(),      bank.last_ring.data(),
          bank.row_begin.data(), bank.row_offsets.data(), bank.runs.data()};
}

struct TransferBatch {
  int width = 0, height = 0;         // every job's mask
  std::vector<std::uint8_t> masks;   // jobs × W·H, nonzero on object pixels (as in MaskView)
  std::vector<std::int16_t> lines;   // jobs × (H + W): ρ then γ (pixel_map())
  std::vector<std::int32_t> images;  // per job, its bank image

  std::size_t jobs() const { return images.size(); }
  std::size_t pixels() const { return std::size_t(width) * std::size_t(height); }
};

// Validates the jobs against the bank's label image sizes (widths[i] × heights[i] for image i;
// the checks flat_transfer_labels() documents, `who` prefixing the messages) and `out_size`
// against jobs × W·H, and prepares the batch.
TransferBatch make_transfer_batch(std::span<const std::int32_t> widths,
                                  std::span<const std::int32_t> heights,
                                  std::span<const LabelTransferJob> jobs,
                                  const TransferOptions& options, std::size_t out_size,
                                  const char* who);

}  // namespace partgrasp::label_fill
