// Grasp generation (docs/grasping.md) on a generated cup (synth_cloud("cup", 3)) standing on a
// table, grasped by its handle with the default options: the time to the ranked list and the
// hands evaluated per second. `build/bench/bench_grasp` (links partgrasp::pipeline,
// benchmark::benchmark).
#include <benchmark/benchmark.h>

#include <cmath>

#include "partgrasp/engine/threads.hpp"
#include "partgrasp/pipeline/grasp/grasp_candidates.hpp"
#include "partgrasp/pipeline/synth/synth_dataset.hpp"

namespace {

using namespace partgrasp;

// The cup (target) and Σ = the cup plus a 30 × 30 cm table top 4 mm below it (5 mm grid).
struct Fixture {
  SurfelCloud target;
  SurfelCloud scene;
  int handle = -1;
  Fixture() {
    target = synth_cloud("cup", 3).cloud;
    handle = target.label_set.find("handle");
    const Aabb box = bounds(target);
    for (std::size_t i = 0; i < target.size(); ++i)
      scene.push_back(target.position(i), target.normal(i), target.radii[i]);
    constexpr float spacing = 0.005f, half = 0.15f;
    const int n = static_cast<int>(std::round(2.f * half / spacing));
    for (int i = 0; i <= n; ++i)
      for (int j = 0; j <= n; ++j)
        scene.push_back({box.centre().x() - half + spacing * float(i),
                         box.centre().y() - half + spacing * float(j), box.min.z() - 0.004f},
                        Eigen::Vector3f::UnitZ(), 0.004f);
  }
};
const Fixture& fixture() {
  static const Fixture f;
  return f;
}

// Arg: thread count (0 = all cores).
void BM_CupHandleGrasps(benchmark::State& state) {
  const Fixture& f = fixture();
  set_thread_count(static_cast<int>(state.range(0)));
  const GraspOptions options;
  GraspStats stats;
  std::int64_t candidates = 0;
  std::size_t grasps = 0;
  for (auto _ : state) {
    const auto ranked = generate_grasps(f.target, f.handle, f.scene, nullptr, options, &stats);
    grasps = ranked.size();
    candidates += stats.candidates;
    benchmark::DoNotOptimize(ranked.data());
  }
  set_thread_count(0);
  state.counters["candidates/s"] =
      benchmark::Counter(double(candidates), benchmark::Counter::kIsRate);
  state.counters["candidates"] = double(stats.candidates);
  state.counters["accepted"] = double(stats.accepted);
  state.counters["grasps"] = double(grasps);
  state.counters["target_surfels"] = double(f.target.size());
  state.counters["scene_surfels"] = double(f.scene.size());
  state.counters["seeds"] = double(options.seeds);
}
BENCHMARK(BM_CupHandleGrasps)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
