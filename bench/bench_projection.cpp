// Projection throughput: 40 views (the reference grid) at 256 x 256, per backend, for clouds of
// 10k and 50k surfels on 1 and 2 threads (architecture.md §10 budget for "cpu": <= 10 ms /
// <= 30 ms on 2 cores). Two clouds: "psb", the paper's setting (an object about 1 m across,
// r = 1 cm: splats of about 3-4 px); "sphere", dense discs of a 0.5 m sphere overlapping 1.7x
// their spacing (splats of 6-9 px), a harder case.
//
//   build/bench/bench_projection --benchmark_min_time=2
//   build/bench/bench_projection --benchmark_format=json > projection.json
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include <benchmark/benchmark.h>

#include "partgrasp/engine/builtin_shapes.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/mesh_to_surfels.hpp"
#include "partgrasp/engine/projector.hpp"
#include "partgrasp/engine/threads.hpp"
#include "partgrasp/engine/view_set.hpp"

namespace {

using namespace partgrasp;

// n surfels on a sphere of radius 0.5 m (Fibonacci points) with radii that make the discs
// overlap (1.5 x the mean spacing), like a densely sampled object surface.
SurfelCloud make_sphere(int n) {
  SurfelCloud c;
  c.reserve(n);
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  const float radius = 3.f * 0.5f / std::sqrt(float(n));
  for (int k = 0; k < n; ++k) {
    const double z = 1.0 - (2.0 * k + 1.0) / n, s = std::sqrt(1.0 - z * z), phi = k * golden;
    const Eigen::Vector3f d(float(s * std::cos(phi)), float(s * std::sin(phi)), float(z));
    c.push_back(0.5f * d, d, radius);
  }
  return c;
}

// The paper's setting on an object the size of a PSB model (about 1 unit across, r = 1 cm,
// paper.md §IV): the built-in mug scaled to 1 m, sampled uniformly by area with N surfels.
SurfelCloud make_psb_like(int n) {
  TriMesh mug = make_builtin_shape("mug");
  for (auto& v : mug.vertices) v *= 10.f;
  SurfelCloud c = sample_surfels(mug, std::size_t(n), /*seed=*/1);
  std::fill(c.radii.begin(), c.radii.end(), 0.01f);
  return c;
}

// Clouds by name: "sphere" (dense discs, 1.7x overlap), "psb" (paper-like radius).
SurfelCloud make_cloud(const std::string& kind, int n) {
  return kind == "psb" ? make_psb_like(n) : make_sphere(n);
}

void BM_Project40Views(benchmark::State& state, const char* backend, const char* cloud_kind) {
  std::unique_ptr<Projector> projector;
  try {
    projector = make_projector(backend);
  } catch (const Unavailable& e) {
    state.SkipWithError(e.what());
    return;
  }
  set_thread_count(int(state.range(1)));
  const SurfelCloud cloud = make_cloud(cloud_kind, int(state.range(0)));
  const Intrinsics K = Intrinsics::square(256);
  const auto views = make_views("grid", K, frame_cloud(cloud, K, CentreMode::paper));
  std::int64_t covered = 0;
  ImageBatch batch;
  for (auto _ : state) {
    projector->project_into(cloud, views, {}, batch);
    covered = count_foreground(batch.mask_view(0));
    benchmark::DoNotOptimize(batch.index.data());
  }
  state.counters["surfels"] = double(cloud.size());
  state.counters["views"] = double(views.size());
  state.counters["threads"] = thread_count();
  state.counters["view0_pixels"] = double(covered);
}

BENCHMARK_CAPTURE(BM_Project40Views, cpu_psb, "cpu", "psb")
    ->ArgsProduct({{10000, 50000}, {1, 2}})
    ->ArgNames({"surfels", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Project40Views, cpu_sphere, "cpu", "sphere")
    ->ArgsProduct({{10000, 50000}, {1, 2}})
    ->ArgNames({"surfels", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Project40Views, embree_psb, "embree", "psb")
    ->ArgsProduct({{10000, 50000}, {1, 2}})
    ->ArgNames({"surfels", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Project40Views, embree_sphere, "embree", "sphere")
    ->ArgsProduct({{10000, 50000}, {1, 2}})
    ->ArgNames({"surfels", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Project40Views, egl_psb, "egl", "psb")
    ->ArgsProduct({{10000, 50000}, {1, 2}})
    ->ArgNames({"surfels", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Project40Views, egl_sphere, "egl", "sphere")
    ->ArgsProduct({{10000, 50000}, {1, 2}})
    ->ArgNames({"surfels", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
