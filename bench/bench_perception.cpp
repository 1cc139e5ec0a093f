// Perception stages on a simulated scan of a generated two-object scene (architecture.md §10:
// fusion + octree + clusters <= 0.5 s, viewpoint filter <= 10 ms on the 2-core machine).
// `build/bench/bench_perception`.
#include <benchmark/benchmark.h>

#include "partgrasp/pipeline/perception/perceive.hpp"
#include "partgrasp/pipeline/recognition/test_views.hpp"
#include "partgrasp/pipeline/scan/scan_simulator.hpp"
#include "partgrasp/pipeline/synth/scene_composer.hpp"

namespace {

using namespace partgrasp;

// The scene, its full default scan (32 frames, 640×480, default noise) and the surfel map
// fused from it, made once for the benchmarks that start from them.
struct Fixture {
  Scene scene;
  std::vector<DepthFrame> frames;
  SurfelMap map;
  Fixture() {
    ComposeOptions o;
    o.object_count = 2;
    o.seed = 1;
    scene = compose_scene(o);
    frames = simulate_scene_scan(scene, ".");
    map = fuse(frames);
  }
};
const Fixture& fixture() {
  static const Fixture f;
  return f;
}

void BM_SimulateScan(benchmark::State& state) {
  const Scene& scene = fixture().scene;
  for (auto _ : state) benchmark::DoNotOptimize(simulate_scene_scan(scene, ".").data());
}
BENCHMARK(BM_SimulateScan)->Unit(benchmark::kMillisecond);

void BM_Fusion(benchmark::State& state) {
  const std::vector<DepthFrame>& frames = fixture().frames;  // made outside the timing
  for (auto _ : state) {
    const SurfelMap map = fuse(frames);
    state.counters["surfels"] = double(map.size());
  }
}
BENCHMARK(BM_Fusion)->Unit(benchmark::kMillisecond);

void BM_Octree(benchmark::State& state) {
  const PerceptionOptions o;
  const std::vector<DepthFrame>& frames = fixture().frames;
  for (auto _ : state) {
    OccupancyMap map(o.octree);
    map.insert(frames, o.octree_insert);
    benchmark::DoNotOptimize(map.counts());
  }
}
BENCHMARK(BM_Octree)->Unit(benchmark::kMillisecond);

void BM_TableAndClusters(benchmark::State& state) {
  const SurfelMap& map = fixture().map;
  for (auto _ : state) {
    const ObjectClusters c = extract_objects(map.cloud);
    state.counters["clusters"] = double(c.clusters.size());
  }
  state.counters["surfels"] = double(map.size());
}
BENCHMARK(BM_TableAndClusters)->Unit(benchmark::kMillisecond);

// The filter for one cluster: 40 views of A against the 32 scan poses, occlusion against Σ.
void BM_ViewpointFilter(benchmark::State& state) {
  const SurfelMap& map = fixture().map;
  const ObjectClusters c = extract_objects(map.cloud);
  const RayScene occluders = make_occluder_scene(map.cloud);
  const std::vector<Camera> views = make_param_views(c.clusters[0], bish_pa_params("P1"));
  std::vector<Eigen::Isometry3f> poses;
  for (const DepthFrame& f : fixture().frames) poses.push_back(f.camera.X_WC);
  const ObjectSphere sphere = object_sphere(c.clusters[0]);
  for (auto _ : state) {
    const ViewpointFilterResult r = filter_viewpoints(views, sphere, poses, &occluders);
    state.counters["accepted"] = double(r.accepted.size());
  }
}
BENCHMARK(BM_ViewpointFilter)->Unit(benchmark::kMicrosecond);

void BM_OccluderScene(benchmark::State& state) {
  const SurfelMap& map = fixture().map;
  for (auto _ : state) benchmark::DoNotOptimize(make_occluder_scene(map.cloud).committed());
}
BENCHMARK(BM_OccluderScene)->Unit(benchmark::kMillisecond);

// Everything perceive() does: fusion, octree, table and clusters, the filter for each cluster.
void BM_Perceive(benchmark::State& state) {
  const BishPaParams params = bish_pa_params("P1");
  const std::vector<DepthFrame>& frames = fixture().frames;
  for (auto _ : state) {
    const Perception p = perceive(frames, params);
    state.counters["objects"] = double(p.objects.size());
  }
}
BENCHMARK(BM_Perceive)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
