// The CPU reference of a batch of label transfers, which the batch code (flat_transfer_labels(),
// CudaLabelBank) is compared with: transfer_labels() of each job in turn.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "partgrasp/kernels/flat_label_bank.hpp"
#include "partgrasp/kernels/label_transfer.hpp"

namespace partgrasp::test {

// One W·H plane per job (every mask one size, as a batch requires), plane k = transfer_labels()
// of job k with the label image labels[job.image].
inline std::vector<std::int16_t> transfer_each(std::span<const LabelTransferJob> jobs,
                                               std::span<const LabelRunImage* const> labels,
                                               const TransferOptions& options) {
  if (jobs.empty()) return {};
  const int W = jobs[0].mask.width, H = jobs[0].mask.height;
  const std::size_t pixels = std::size_t(W) * H;
  std::vector<std::int16_t> planes(jobs.size() * pixels, 77);
  std::vector<std::int16_t> scratch(std::size_t(W) + H);
  for (std::size_t k = 0; k < jobs.size(); ++k) {
    const LabelTransferJob& job = jobs[k];
    transfer_labels(job.mask, *job.test, *job.data, *job.match, *labels[job.image], options,
                    scratch, std::span(planes).subspan(k * pixels, pixels));
  }
  return planes;
}

}  // namespace partgrasp::test
