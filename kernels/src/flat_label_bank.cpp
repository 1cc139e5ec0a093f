// The flat label bank, the preparation of a batch of transfers, and the batch's per-pixel code
// run on the host (flat_label_bank.hpp, transfer_batch.hpp).
#include "partgrasp/kernels/flat_label_bank.hpp"

#include <algorithm>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

#include "label_fill.hpp"
#include "transfer_batch.hpp"

namespace partgrasp {

namespace {

template <typename T>
std::size_t bytes_of(const std::vector<T>& v) {
  return v.size() * sizeof(T);
}

[[noreturn]] void fail(const std::string& what) {
  throw std::invalid_argument(what);
}

}  // namespace

std::size_t FlatLabelBank::bytes() const {
  return bytes_of(width) + bytes_of(height) + bytes_of(last_ring) + bytes_of(row_begin) +
         bytes_of(row_offsets) + bytes_of(runs);
}

FlatLabelBank make_flat_label_bank(std::span<const LabelRunImage* const> images) {
  constexpr std::size_t kMaxOffset = std::numeric_limits<std::uint32_t>::max();
  FlatLabelBank bank;
  std::size_t runs = 0, rows = 0;
  for (std::size_t i = 0; i < images.size(); ++i) {
    if (images[i] == nullptr) fail("make_flat_label_bank: image " + std::to_string(i) + " is null");
    runs += images[i]->runs.size();
    rows += std::size_t(images[i]->height) + 1;
  }
  if (runs > kMaxOffset || rows > kMaxOffset)
    fail("make_flat_label_bank: " + std::to_string(runs) + " runs in " + std::to_string(rows) +
         " row offsets, more than a 32-bit offset holds");
  bank.width.reserve(images.size());
  bank.height.reserve(images.size());
  bank.last_ring.reserve(images.size());
  bank.row_begin.reserve(images.size());
  bank.row_offsets.reserve(rows);
  bank.runs.reserve(runs);
  for (std::size_t i = 0; i < images.size(); ++i) {
    const LabelRunImage& image = *images[i];
    if (image.offsets.size() != std::size_t(image.height) + 1 ||
        image.offsets[image.height] != image.runs.size())
      fail("make_flat_label_bank: image " + std::to_string(i) +
           " has row offsets that do not fit its height and runs");
    bank.width.push_back(image.width);
    bank.height.push_back(image.height);
    bank.last_ring.push_back(label_fill::spiral_last_ring(image.width, image.height));
    bank.row_begin.push_back(std::uint32_t(bank.row_offsets.size()));
    const std::uint32_t base = std::uint32_t(bank.runs.size());
    for (int r = 0; r <= image.height; ++r) bank.row_offsets.push_back(base + image.offsets[r]);
    bank.runs.insert(bank.runs.end(), image.runs.begin(), image.runs.end());
  }
  return bank;
}

namespace label_fill {

TransferBatch make_transfer_batch(std::span<const std::int32_t> widths,
                                  std::span<const std::int32_t> heights,
                                  std::span<const LabelTransferJob> jobs,
                                  const TransferOptions& options, std::size_t out_size,
                                  const char* who) {
  const int images = int(widths.size());
  TransferBatch batch;
  if (jobs.empty()) return batch;
  batch.width = jobs[0].mask.width;
  batch.height = jobs[0].mask.height;
  const int W = batch.width, H = batch.height;
  if (W < 0 || H < 0) fail(std::string(who) + ": job 0 has a negative mask size");
  const std::size_t pixels = batch.pixels();
  if (out_size < jobs.size() * pixels)
    fail(std::string(who) + ": out has " + std::to_string(out_size) + " entries, expected " +
         std::to_string(jobs.size()) + " jobs x " + std::to_string(pixels) + " pixels");
  batch.masks.resize(jobs.size() * pixels);
  batch.lines.resize(jobs.size() * (std::size_t(H) + W));
  batch.images.resize(jobs.size());
  for (std::size_t k = 0; k < jobs.size(); ++k) {
    const LabelTransferJob& job = jobs[k];
    const std::string name = std::string(who) + ": job " + std::to_string(k);
    if (job.test == nullptr || job.data == nullptr || job.match == nullptr)
      fail(name + " has a null test, dataset or match pointer");
    if (job.image < 0 || job.image >= images)
      fail(name + " names label image " + std::to_string(job.image) + ", expected 0.." +
           std::to_string(images - 1));
    if (job.mask.width != W || job.mask.height != H)
      fail(name + " has a " + std::to_string(job.mask.width) + "x" +
           std::to_string(job.mask.height) + " mask, job 0 a " + std::to_string(W) + "x" +
           std::to_string(H) + " one");
    if (pixels > 0 && (job.mask.data == nullptr || job.mask.stride < W))
      fail(name + ": the mask has no data or a stride below its width");
    if (job.test->rows.lines != H || job.test->cols.lines != W)
      fail(name + ": the test slabs have " + std::to_string(job.test->rows.lines) + " rows and " +
           std::to_string(job.test->cols.lines) + " columns, the mask is " + std::to_string(W) +
           "x" + std::to_string(H));
    try {
      pixel_map(*job.test, *job.data, *job.match, widths[job.image], heights[job.image], options,
                std::span(batch.lines).subspan(k * (std::size_t(H) + W), H + W));
    } catch (const std::invalid_argument& e) {
      fail(name + ": " + e.what());
    }
    for (int r = 0; r < H; ++r)
      std::copy_n(job.mask.data + std::size_t(r) * job.mask.stride, W,
                  batch.masks.data() + k * pixels + std::size_t(r) * W);
    batch.images[k] = job.image;
  }
  return batch;
}

}  // namespace label_fill

void flat_transfer_labels(const FlatLabelBank& bank, std::span<const LabelTransferJob> jobs,
                          const TransferOptions& options, std::span<std::int16_t> out) {
  const label_fill::TransferBatch batch = label_fill::make_transfer_batch(
      bank.width, bank.height, jobs, options, out.size(), "flat_transfer_labels");
  const label_fill::FlatLabels labels = label_fill::host_view(bank);
  const label_fill::SpiralTable spiral = label_fill::spiral_offsets().table();
  const int W = batch.width, H = batch.height;
  const std::size_t pixels = batch.pixels();
  // Pixel by pixel, as the GPU threads take them: no run cursor and no fill cache.
  for (std::size_t k = 0; k < batch.jobs(); ++k) {
    const label_fill::LabelRows rows = labels.image(batch.images[k]);
    const std::uint8_t* mask = batch.masks.data() + k * pixels;
    const std::int16_t* lines = batch.lines.data() + k * (std::size_t(H) + W);
    for (int r = 0; r < H; ++r)
      for (int c = 0; c < W; ++c)
        out[k * pixels + std::size_t(r) * W + c] = std::int16_t(label_fill::transfer_pixel(
            mask, lines, W, H, rows, options.compat ? &spiral : nullptr, r, c));
  }
}

}  // namespace partgrasp
