// Part segmentation (spec §5-6): every test view is matched to its nearest image of the
// category, labels are transferred through the pixel map, back-projected to the points as
// weighted votes, and the point labels optimised.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include "partgrasp/engine/surfel_cloud.hpp"
#include "partgrasp/kernels/label_transfer.hpp"
#include "partgrasp/pipeline/recognition/label_optimization.hpp"
#include "partgrasp/pipeline/recognition/part_dataset.hpp"
#include "partgrasp/pipeline/recognition/search_device.hpp"
#include "partgrasp/pipeline/recognition/test_views.hpp"

namespace partgrasp {

// Option names as the CLI and Python take them; from_string throws InvalidInput listing the
// accepted names.
std::string_view to_string(Refinement refinement);  // "graphcut", "icm", "none"
Refinement refinement_from_string(std::string_view name);
std::string_view to_string(WeightMode mode);  // "ref-clean", "ref", "uniform"
WeightMode weight_mode_from_string(std::string_view name);

struct SegmentOptions {
  WeightMode weights = WeightMode::ref_clean;  // Q14
  float sigma = 150.f;                         // the reference's σ
  TransferOptions transfer{.compat = false};   // Q13
  Refinement refine = Refinement::graphcut;    // Q16
  IcmOptions icm;
  GraphCutOptions graphcut;
  bool prune = true;
  // A prior for one part (docs/recognition.md, "A prior for one part"): the votes for
  // label `favoured_label` are multiplied by `favoured_weight` before the provisional argmax and
  // the refinement, so a point takes that label once more than 1 / (1 + weight) of its vote mass
  // says so. -1 (the default) is the paper's rule, every label alike. The planning pipeline
  // favours the task's part l* (PipelineOptions::part_vote_weight).
  int favoured_label = -1;
  double favoured_weight = 1.0;
  // Where step 1's searches and step 2's label transfers run; the same matches and labels.
  SearchDevice device = SearchDevice::cpu;
};

struct Segmentation {
  std::vector<int> labels;                   // per point, the category's label indices
  std::vector<int> provisional;              // l⁰ after the 1-NN fill
  std::vector<std::int32_t> matched_images;  // per test view: the dataset image it matched
  std::vector<std::int32_t> matched_values;  // and its BiSH
  PointVotes votes;                          // V_j[l] as the labels were chosen from them
  std::int64_t voted_points = 0;
  double match_s = 0, transfer_s = 0, refine_s = 0;
};

// Gives `cloud` (the cloud that was segmented) the segmentation's labels and, as its label set,
// the category's part names in label order (replacing any labels it had).
void apply_segmentation(SurfelCloud& cloud, const Segmentation& segmentation,
                        const DatasetCategory& category);

// Throws InvalidInput for a category index out of range, a favoured label out of the category's
// labels or a favoured weight that is not finite and > 0; NoSolution when no point gets a vote;
// Unavailable for SearchDevice::cuda where the GPU path cannot run.
Segmentation segment(const PartDataset& dataset, int category, const SurfelCloud& cloud,
                     const TestViews& test, const SegmentOptions& options = {});

}  // namespace partgrasp
