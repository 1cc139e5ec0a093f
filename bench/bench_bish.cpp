// BiSH-PA kernels and recognition stages (issue: row distance in ns, one BiSH image pair in µs,
// nearest-image search throughput in pairs/s, segmentation stages in ms).
//
// The images are real renders: the PSB models of ../shared/data/psb when present (Cup, Chair,
// Airplane, FourLeg, Hand), else the built-in shapes; the source is printed as a context line.
//
//   build/bench/bench_bish
//   build/bench/bench_bish --benchmark_format=json > bish.json
#include <algorithm>
#include <filesystem>
#include <random>

#include <benchmark/benchmark.h>

#include "partgrasp/engine/psb.hpp"
#include "partgrasp/engine/threads.hpp"
#include "partgrasp/kernels/cuda_search.hpp"
#include "partgrasp/kernels/image_search.hpp"
#include "partgrasp/kernels/row_distance.hpp"
#include "partgrasp/pipeline/recognition/builtin_dataset.hpp"
#include "partgrasp/pipeline/recognition/categorizer.hpp"
#include "partgrasp/pipeline/recognition/part_dataset.hpp"
#include "partgrasp/pipeline/recognition/segmenter.hpp"
#include "partgrasp/pipeline/recognition/test_views.hpp"

namespace {

using namespace partgrasp;
namespace fs = std::filesystem;

fs::path psb_dir() {
  if (const char* env = std::getenv("PARTGRASP_SHARED_DIR")) return fs::path(env) / "data/psb";
  return fs::path(PARTGRASP_SOURCE_DIR) / "../shared/data/psb";
}

// Labelled training clouds: 5 PSB categories x 4 models, or the built-in shapes in variants.
const std::vector<LabelledCloud>& clouds() {
  static const std::vector<LabelledCloud> c = [] {
    const BishPaParams p = bish_pa_params("P1");
    if (fs::exists(psb_dir() / "folds.tsv"))
      return load_psb_clouds(psb_dir(), {"Airplane", "Chair", "Cup", "FourLeg", "Hand"},
                             {61, 62, 63,  64,  65,  101, 102, 103, 104, 105, 21,  22, 23,
                              24, 25, 381, 382, 383, 384, 385, 181, 182, 183, 184, 185},
                             p);
    return builtin_clouds({"mug", "torus", "box", "sphere"}, 0, 5, p);
  }();
  return c;
}

const char* source() {
  return fs::exists(psb_dir() / "folds.tsv") ? "psb" : "builtin";
}

// Every category's first model is the query; the rest form the dataset.
struct Fixture {
  PartDataset dataset;
  std::vector<SurfelCloud> queries;
  std::vector<std::string> query_categories;
  std::vector<TestViews> views;
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture out;
    std::vector<LabelledCloud> train;
    std::string last;
    for (const LabelledCloud& c : clouds()) {
      if (c.category != last) {
        SurfelCloud q = c.cloud;
        q.labels.clear();
        q.label_set = {};
        out.queries.push_back(std::move(q));
        out.query_categories.push_back(c.category);
        last = c.category;
      } else {
        train.push_back(c);
      }
    }
    out.dataset = build_part_dataset(std::move(train), bish_pa_params("P1"));
    for (const SurfelCloud& q : out.queries)
      out.views.push_back(make_test_views(q, out.dataset.params));
    return out;
  }();
  return f;
}

void BM_RowDistance(benchmark::State& state) {
  // Pairs of real lines: the representative lines of the dataset's slabs.
  const Fixture& f = fixture();
  std::vector<std::pair<std::span<const Run>, std::span<const Run>>> lines;
  for (const DatasetImage& im : f.dataset.images)
    for (int k = 0; k < im.slabs.rows.count(); ++k)
      lines.push_back({im.slabs.rows.line(k), im.slabs.rows.holes(k)});
  std::mt19937 rng(1);
  std::vector<std::pair<int, int>> pairs(4096);
  for (auto& p : pairs) p = {int(rng() % lines.size()), int(rng() % lines.size())};
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& [a, b] = pairs[i++ & 4095];
    benchmark::DoNotOptimize(
        bish_row_distance(lines[a].first, lines[a].second, lines[b].first, lines[b].second, 256));
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(source());
}
BENCHMARK(BM_RowDistance);

void BM_BishPair(benchmark::State& state) {
  // One test image (K_T = 10) against one dataset image (K_S = 5), both directions.
  const Fixture& f = fixture();
  const BishOptions o = f.dataset.params.bish_options();
  std::size_t i = 0;
  const std::size_t n = f.dataset.images.size();
  for (auto _ : state) {
    const SlabImage& t = f.views[i % f.views.size()].slabs[i % 40];
    benchmark::DoNotOptimize(bish(t, f.dataset.images[(i * 7919) % n].slabs, o));
    ++i;
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(source());
}
BENCHMARK(BM_BishPair)->Unit(benchmark::kMicrosecond);

void BM_NearestImage(benchmark::State& state) {
  // One query view against the whole dataset bank; items = bank pairs per second.
  const Fixture& f = fixture();
  const std::vector<const SlabImage*> bank = f.dataset.bank();
  SearchOptions o;
  o.bish = f.dataset.params.bish_options();
  o.prune = state.range(0) != 0;
  o.parallel = state.range(1) != 0;
  std::size_t i = 0;
  SearchStats stats;
  for (auto _ : state) {
    const SlabImage& q = f.views[i % f.views.size()].slabs[(i / f.views.size()) % 40];
    benchmark::DoNotOptimize(nearest_image(q, bank, o, &stats));
    ++i;
  }
  state.SetItemsProcessed(state.iterations() * std::int64_t(bank.size()));
  state.counters["evaluated_fraction"] =
      double(stats.evaluated) / double(std::max<std::int64_t>(1, stats.candidates));
  state.SetLabel(std::string(source()) + (o.prune ? " pruned" : " exhaustive") +
                 (o.parallel ? " parallel" : " sequential"));
}
BENCHMARK(BM_NearestImage)->ArgsProduct({{0, 1}, {0, 1}})->Unit(benchmark::kMillisecond);

void BM_NearestImageCuda(benchmark::State& state) {
  // The 40 views of one test cloud against the whole dataset bank on the GPU in one call (the
  // bank uploaded once, outside the loop); items = bank pairs per second. Skips without a GPU.
  const CudaDeviceInfo info = cuda_device_info();
  if (!info.available) {
    state.SkipWithError(("no GPU: " + info.reason).c_str());
    return;
  }
  const Fixture& f = fixture();
  const std::vector<const SlabImage*> bank = f.dataset.bank();
  const CudaImageBank device_bank(bank);
  SearchOptions o;
  o.bish = f.dataset.params.bish_options();
  o.prune = state.range(0) != 0;
  std::vector<const SlabImage*> queries;
  for (const SlabImage& s : f.views[0].slabs) queries.push_back(&s);
  SearchStats stats;
  for (auto _ : state) benchmark::DoNotOptimize(device_bank.nearest(queries, o, &stats));
  state.SetItemsProcessed(state.iterations() * std::int64_t(bank.size() * queries.size()));
  state.counters["evaluated_fraction"] =
      double(stats.evaluated) / double(std::max<std::int64_t>(1, stats.candidates));
  state.SetLabel(std::string(source()) + " " + info.name + (o.prune ? " pruned" : " exhaustive"));
}
BENCHMARK(BM_NearestImageCuda)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_MakeSlabImage(benchmark::State& state) {
  const Fixture& f = fixture();
  const TestViews& v = f.views[0];
  int k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(make_slab_image(v.images.mask_view(k % 40), 10, true));
    ++k;
  }
  state.SetLabel(source());
}
BENCHMARK(BM_MakeSlabImage)->Unit(benchmark::kMicrosecond);

// The stages of one query: project + slabs, categorise, segment (match, transfer, refine).
void BM_Stage(benchmark::State& state) {
  const Fixture& f = fixture();
  const int stage = int(state.range(0));
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t q = i++ % f.queries.size();
    if (stage == 0) {
      benchmark::DoNotOptimize(make_test_views(f.queries[q], f.dataset.params));
    } else if (stage == 1) {
      benchmark::DoNotOptimize(categorize(f.dataset, f.views[q]));
    } else {
      SegmentOptions o;
      o.refine = stage == 2 ? Refinement::graphcut : Refinement::icm;
      benchmark::DoNotOptimize(segment(f.dataset, f.dataset.find_category(f.query_categories[q]),
                                       f.queries[q], f.views[q], o));
    }
  }
  static const char* names[] = {"project+slabs", "categorize", "segment graphcut", "segment icm"};
  state.SetLabel(std::string(source()) + " " + names[stage]);
}
BENCHMARK(BM_Stage)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
