// The physics check (docs/physics.md): MuJoCo playing a planned grasp, closing, lifting 10 cm
// and holding 2 s. The trial is the demo's: the mug and a hammer of `partgrasp demo`'s scene,
// planned once by the pipeline (setup, not timed), then judged by physics_check per iteration.
// Counters: seconds per trial (wall), simulated seconds, and the real-time factor (simulated /
// wall). `build/bench/bench_physics` (links partgrasp::pipeline, benchmark::benchmark).
#include <benchmark/benchmark.h>

#include <cstdio>

#include "partgrasp/pipeline/plan/physics_check.hpp"
#include "partgrasp/pipeline/synth/scene_composer.hpp"
#include "partgrasp/pipeline/synth/synth_dataset.hpp"

namespace {

using namespace partgrasp;

struct Fixture {
  Scene scene;
  PipelineResult planned;
  Fixture() {
    ComposeOptions co;
    co.object_count = 2;
    co.categories = {"cup", "hammer"};
    co.seed = 18292172199342682312ull;  // `partgrasp demo`'s scene
    scene = compose_scene(co);
    const PartDataset dataset = default_synth_dataset();
    planned = Pipeline(dataset).run(scene, ".", {"cup", "handle"});
    if (!planned.motion.found()) std::fprintf(stderr, "bench_physics: the demo found no plan\n");
  }
};
const Fixture& fixture() {
  static const Fixture f;
  return f;
}

void BM_PhysicsCheckDemoTrial(benchmark::State& state) {
  const Fixture& f = fixture();
  if (!f.planned.motion.found()) {
    state.SkipWithError("no motion plan to play");
    return;
  }
  double simulated = 0, wall = 0;
  std::string outcome;
  for (auto _ : state) {
    const std::optional<PhysicsOutcome> p = physics_check(f.planned, f.scene, ".");
    simulated += p->simulated_s;
    wall += p->wall_s;
    outcome = p->outcome;
  }
  const double n = double(state.iterations());
  state.counters["s_per_trial"] = wall / n;
  state.counters["simulated_s"] = simulated / n;
  state.counters["real_time_factor"] = wall > 0 ? simulated / wall : 0;
  state.SetLabel(outcome);
}
BENCHMARK(BM_PhysicsCheckDemoTrial)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
