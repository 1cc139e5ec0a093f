// The dataset's label images in one flat structure-of-arrays layout (issue 12): what the CUDA
// label transfer uploads once (cuda_label_transfer.hpp), as FlatSlabBank is for the search.
// Every image's rows are ranges of one offset table, and every row's label runs ranges of one run
// table.
//
// flat_transfer_labels() runs, on the host, the very per-pixel code the CUDA kernel runs
// (kernels/src/label_fill.hpp) over a batch of transfers, so the tests check that code against
// transfer_labels() on machines without a GPU.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "partgrasp/kernels/bish.hpp"
#include "partgrasp/kernels/label_transfer.hpp"
#include "partgrasp/kernels/mask_view.hpp"
#include "partgrasp/kernels/slabs.hpp"

namespace partgrasp {

struct FlatLabelBank {
  // Per image: its size, the compat spiral's last ring for that size, and where its height + 1
  // row offsets start in `row_offsets`.
  std::vector<std::int32_t> width, height, last_ring;
  std::vector<std::uint32_t> row_begin;
  // Per row of every image: where its runs start in `runs` (the image's last entry ends its last
  // row).
  std::vector<std::uint32_t> row_offsets;
  std::vector<LabelRun> runs;

  int images() const { return int(width.size()); }
  std::size_t bytes() const;  // the device memory the arrays take
};

// Flattens `images` in order (entry i is image i). Throws std::invalid_argument on a null entry
// or more runs or rows than a 32-bit offset holds.
FlatLabelBank make_flat_label_bank(std::span<const LabelRunImage* const> images);

// One transfer of a batch: the arguments of transfer_labels(), the dataset image's labels given
// by their index in the bank.
struct LabelTransferJob {
  MaskView mask;                     // the test view's object pixels
  const SlabImage* test = nullptr;   // its slabs
  const SlabImage* data = nullptr;   // the matched dataset image's slabs
  const BishMatch* match = nullptr;  // bish_match(*test, *data)
  std::int32_t image = 0;            // the matched image's labels: bank entry `image`
};

// transfer_labels() of every job, computed by the batch's per-pixel code: out holds one W·H plane
// per job (every mask one size), plane k for job k, equal to transfer_labels() of that job
// pixel for pixel. Throws std::invalid_argument, naming the job, on a null pointer, an image
// index outside the bank, masks of different sizes, slabs that do not fit the mask, a pairing
// that does not belong to the slabs, or a short `out`. For the tests; transfer_labels() is the
// CPU's transfer.
void flat_transfer_labels(const FlatLabelBank& bank, std::span<const LabelTransferJob> jobs,
                          const TransferOptions& options, std::span<std::int16_t> out);

}  // namespace partgrasp
