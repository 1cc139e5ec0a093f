// Generated data: making family members, their clouds (with the buried-vertex removal), and
// scenes. `build/bench/bench_synth`; the budget is "a dataset of 60 objects in seconds".
#include <cstdint>
#include <string>

#include <benchmark/benchmark.h>

#include "partgrasp/pipeline/synth/object_families.hpp"
#include "partgrasp/pipeline/synth/scene.hpp"
#include "partgrasp/pipeline/synth/scene_composer.hpp"
#include "partgrasp/pipeline/synth/synth_dataset.hpp"

namespace {

using namespace partgrasp;

// One member of one family (args: category index), seeds cycling so no run repeats a mesh.
void BM_MakeObject(benchmark::State& state) {
  const std::string category = synth_categories()[state.range(0)];
  std::uint64_t seed = 0;
  std::size_t vertices = 0;
  for (auto _ : state) {
    const TriMesh mesh = make_synth_object(category, seed++ % 64);
    vertices += mesh.num_vertices();
    benchmark::DoNotOptimize(mesh.vertices.data());
  }
  state.SetLabel(category);
  state.counters["vertices"] = benchmark::Counter(double(vertices) / double(state.iterations()));
}
BENCHMARK(BM_MakeObject)->DenseRange(0, 5)->Unit(benchmark::kMicrosecond);

// The 60 training clouds of `eval synth` (10 per family): meshes, surfels, buried vertices
// removed, parallel over objects.
void BM_SixtyClouds(benchmark::State& state) {
  for (auto _ : state) {
    const auto clouds = synth_clouds({}, 0, 10);
    benchmark::DoNotOptimize(clouds.data());
  }
}
BENCHMARK(BM_SixtyClouds)->Unit(benchmark::kMillisecond);

// A four-object scene (the demo's): composing (meshes, hulls, placement); then a six-object
// scene's merged world mesh.
void BM_ComposeScene4(benchmark::State& state) {
  ComposeOptions o;
  o.object_count = 4;
  for (auto _ : state) {
    o.seed++;
    const Scene scene = compose_scene(o);
    benchmark::DoNotOptimize(scene.objects.data());
  }
}
BENCHMARK(BM_ComposeScene4)->Unit(benchmark::kMillisecond);

void BM_SceneWorldMesh6(benchmark::State& state) {
  ComposeOptions o;
  o.object_count = 6;
  o.seed = 7;
  const Scene scene = compose_scene(o);
  for (auto _ : state) {
    const WorldMesh world = scene_world_mesh(scene, ".");
    benchmark::DoNotOptimize(world.mesh.faces.data());
  }
}
BENCHMARK(BM_SceneWorldMesh6)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
