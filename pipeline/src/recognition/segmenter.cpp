#include "partgrasp/pipeline/recognition/segmenter.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/stopwatch.hpp"
#include "partgrasp/kernels/image_search.hpp"

namespace partgrasp {

namespace {

struct Vote {
  std::int32_t point;
  std::int16_t label;
  float weight;
};

}  // namespace

std::string_view to_string(Refinement refinement) {
  switch (refinement) {
    case Refinement::none:
      return "none";
    case Refinement::icm:
      return "icm";
    case Refinement::graphcut:
      return "graphcut";
  }
  return "?";
}

Refinement refinement_from_string(std::string_view name) {
  if (name == "graphcut") return Refinement::graphcut;
  if (name == "icm") return Refinement::icm;
  if (name == "none") return Refinement::none;
  throw InvalidInput("unknown refinement '" + std::string(name) +
                     "' (expected graphcut, icm or none)");
}

std::string_view to_string(WeightMode mode) {
  switch (mode) {
    case WeightMode::uniform:
      return "uniform";
    case WeightMode::ref:
      return "ref";
    case WeightMode::ref_clean:
      return "ref-clean";
  }
  return "?";
}

WeightMode weight_mode_from_string(std::string_view name) {
  if (name == "ref-clean") return WeightMode::ref_clean;
  if (name == "ref") return WeightMode::ref;
  if (name == "uniform") return WeightMode::uniform;
  throw InvalidInput("unknown vote weights '" + std::string(name) +
                     "' (expected ref-clean, ref or uniform)");
}

void apply_segmentation(SurfelCloud& cloud, const Segmentation& segmentation,
                        const DatasetCategory& category) {
  cloud.labels.assign(segmentation.labels.begin(), segmentation.labels.end());
  cloud.label_set = {};
  for (const std::string& name : category.labels) cloud.label_set.add(name);
}

Segmentation segment(const PartDataset& ds, int category, const SurfelCloud& cloud,
                     const TestViews& test, const SegmentOptions& options) {
  if (category < 0 || category >= int(ds.categories.size()))
    throw InvalidInput("segment: category index " + std::to_string(category) + " out of range");
  const int views = int(test.slabs.size());
  const int labels = int(ds.categories[category].labels.size());
  if (labels == 0)
    throw InvalidInput("segment: category " + ds.categories[category].name + " has no part labels");
  if (options.favoured_label < -1 || options.favoured_label >= labels)
    throw InvalidInput("segment: favoured label " + std::to_string(options.favoured_label) +
                       ", expected -1 (none) or 0.." + std::to_string(labels - 1) +
                       " (the labels of " + ds.categories[category].name + ")");
  if (!std::isfinite(options.favoured_weight) || !(options.favoured_weight > 0))
    throw InvalidInput("segment: favoured weight " + std::to_string(options.favoured_weight) +
                       ", expected a finite number > 0");
  const std::vector<std::int32_t> ids = ds.category_image_ids(category);
  const std::vector<const SlabImage*> bank = ds.bank(ids);
  if (bank.empty())
    throw InvalidInput("segment: category " + ds.categories[category].name + " has no images");

  Segmentation out;
  out.matched_images.assign(views, -1);
  out.matched_values.assign(views, 0);
  auto t0 = std::chrono::steady_clock::now();
  // spec §5 step 1: the nearest image of the category for each test view.
  SearchOptions search;
  search.bish = ds.params.bish_options();
  search.prune = options.prune;
  search.parallel = false;
  if (options.device == SearchDevice::cuda) {
    const std::vector<NearestImage> hits =
        nearest_on_gpu(ds, test.slabs, ids, search, nullptr, "segment");
    for (int k = 0; k < views; ++k) {
      out.matched_images[k] = ids[hits[k].index];
      out.matched_values[k] = hits[k].value;
    }
  } else {
    tbb::parallel_for(0, views, [&](int k) {
      const NearestImage hit = nearest_image(test.slabs[k], bank, search);
      out.matched_images[k] = ids[hit.index];
      out.matched_values[k] = hit.value;
    });
  }
  out.match_s = seconds_since(t0);

  // Steps 2-3: transfer and back-project, per view in parallel; votes summed in view order so
  // the sums do not depend on the thread count. On the GPU the transfers of all views are one
  // call, between the matches and the weights, with the CPU's labels.
  t0 = std::chrono::steady_clock::now();
  const int W = test.images.width, H = test.images.height;
  const std::size_t pixels = std::size_t(W) * H;
  std::vector<BishMatch> matches(views);
  tbb::parallel_for(0, views, [&](int k) {
    matches[k] = bish_match(test.slabs[k], ds.images[out.matched_images[k]].slabs, search.bish);
  });
  std::vector<std::int16_t> gpu_transferred;
  if (options.device == SearchDevice::cuda) {
    std::vector<LabelTransferJob> jobs(views);
    for (int k = 0; k < views; ++k)
      jobs[k] = {test.images.mask_view(k), &test.slabs[k], &ds.images[out.matched_images[k]].slabs,
                 &matches[k], out.matched_images[k]};
    gpu_transferred.resize(std::size_t(views) * pixels);
    transfer_labels_on_gpu(ds, jobs, options.transfer, gpu_transferred, "segment");
  }
  std::vector<std::vector<Vote>> view_votes(views);
  // Per-thread planes, reused across views: fresh ones would cost a page fault per 4 kB, which
  // was most of this stage's time. Both kernels write every pixel, so reuse changes nothing.
  struct Planes {
    std::vector<std::int16_t> transferred, scratch;
    std::vector<float> weights;
  };
  tbb::enumerable_thread_specific<Planes> thread_planes;
  tbb::parallel_for(0, views, [&](int k) {
    const DatasetImage& data = ds.images[out.matched_images[k]];
    const BishMatch& match = matches[k];
    Planes& planes = thread_planes.local();
    const MaskView mask = test.images.mask_view(k);
    std::span<const std::int16_t> transferred;
    if (gpu_transferred.empty()) {
      planes.transferred.resize(pixels);
      planes.scratch.resize(std::size_t(W) + H);
      transfer_labels(mask, test.slabs[k], data.slabs, match, data.labels, options.transfer,
                      planes.scratch, planes.transferred);
      transferred = planes.transferred;
    } else {
      transferred = std::span(gpu_transferred).subspan(std::size_t(k) * pixels, pixels);
    }
    std::vector<float>& weights = planes.weights;
    weights.resize(pixels);
    vote_weights(mask, test.slabs[k], data.slabs, match, options.weights, options.sigma, weights);
    const std::span<const std::int32_t> index = test.images.index_view(k);
    std::vector<Vote>& votes = view_votes[k];
    votes.reserve(std::size_t(
        std::count_if(index.begin(), index.end(), [](std::int32_t j) { return j >= 0; })));
    for (std::size_t p = 0; p < index.size(); ++p)
      if (index[p] >= 0 && transferred[p] >= 0 && transferred[p] < labels)
        votes.push_back({index[p], transferred[p], weights[p]});
  });
  PointVotes votes(int(cloud.size()), labels);
  for (const auto& list : view_votes)
    for (const Vote& v : list) votes.at(v.point, v.label) += v.weight;
  // The part prior, applied to the sums so that it does not depend on the view order.
  if (options.favoured_label >= 0)
    for (int j = 0; j < votes.points; ++j)
      votes.at(j, options.favoured_label) *= options.favoured_weight;
  out.transfer_s = seconds_since(t0);

  // Step 4 and spec §6.
  t0 = std::chrono::steady_clock::now();
  std::vector<int> provisional = provisional_labels(votes);
  for (int l : provisional) out.voted_points += l >= 0;
  if (out.voted_points == 0)
    throw NoSolution("segment: no point of the cloud received a label vote");
  fill_unlabelled_nearest(cloud.positions, provisional);
  out.provisional = provisional;
  switch (options.refine) {
    case Refinement::none:
      out.labels = provisional;
      break;
    case Refinement::icm:
      out.labels = refine_icm(cloud.positions, votes, provisional, options.icm);
      break;
    case Refinement::graphcut:
      out.labels = refine_graphcut(cloud.positions, votes, provisional, options.graphcut);
      break;
  }
  out.refine_s = seconds_since(t0);
  out.votes = std::move(votes);
  return out;
}

}  // namespace partgrasp
