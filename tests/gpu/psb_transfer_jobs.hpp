// Label transfers on exported PSB images (flat_bank_file.hpp's LabelledImages), for the GPU check:
// every 10th labelled image is a test view, its mask its labelled pixels (the object's silhouette
// as the dataset rendered it), matched by BiSH to its nearest among the other labelled images
// (the CPU search), as segmentation's step 1 would. psb_search_test.cpp checks the CUDA transfer
// against transfer_labels() on them; gpu_bench.cpp times both.
#pragma once

#include <cstdint>
#include <vector>

#include "flat_bank_file.hpp"
#include "partgrasp/kernels/bish.hpp"
#include "partgrasp/kernels/flat_label_bank.hpp"
#include "partgrasp/kernels/image_search.hpp"
#include "partgrasp/kernels/label_transfer.hpp"

namespace partgrasp::test {

struct PsbTransferJobs {
  std::vector<LabelRunImage> labels;  // per labelled image
  std::vector<std::vector<std::uint8_t>> masks;
  std::vector<BishMatch> matches;
  std::vector<LabelTransferJob> jobs;  // job.image: a labelled image's index
  int width = 0, height = 0;
};

// At most `max_jobs` jobs; `l` must outlive the result (the jobs point into its slabs).
inline PsbTransferJobs make_psb_transfer_jobs(const LabelledImages& l, int max_jobs) {
  PsbTransferJobs out;
  out.labels = label_run_images_of(l.labels);
  std::vector<int> queries;
  std::vector<const SlabImage*> bank;
  std::vector<int> bank_ids;
  for (int i = 0; i < int(l.slabs.size()); ++i) {
    if (i % 10 == 3 && int(queries.size()) < max_jobs) {
      queries.push_back(i);
    } else {
      bank.push_back(&l.slabs[i]);
      bank_ids.push_back(i);
    }
  }
  if (queries.empty() || bank.empty()) return out;
  out.width = out.labels[queries[0]].width;
  out.height = out.labels[queries[0]].height;
  const BishOptions bish_options{false, true};
  SearchOptions search;
  search.bish = bish_options;
  out.masks.resize(queries.size());
  out.matches.resize(queries.size());
  std::vector<std::int16_t> plane(std::size_t(out.width) * out.height);
  for (std::size_t k = 0; k < queries.size(); ++k) {
    const int q = queries[k];
    expand_label_run_image(out.labels[q], plane);
    out.masks[k].resize(plane.size());
    for (std::size_t p = 0; p < plane.size(); ++p) out.masks[k][p] = plane[p] >= 0 ? 1 : 0;
    const int d = bank_ids[nearest_image(l.slabs[q], bank, search).index];
    out.matches[k] = bish_match(l.slabs[q], l.slabs[d], bish_options);
    out.jobs.push_back({MaskView{out.width, out.height, out.masks[k].data(), out.width},
                        &l.slabs[q], &l.slabs[d], &out.matches[k], std::int32_t(d)});
  }
  return out;
}

}  // namespace partgrasp::test
