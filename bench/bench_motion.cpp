// Motion planning on a perceived tabletop (paper.md §III step 6): the built-in UR5 beside the
// table of a generated two-object scene, the world made as the pipeline makes it (table box, the
// octree Ω with occupied and unknown voxels over the table, cleared near the objects, each
// cluster T_i as surfel hexagons). Measures collision checks per second at random joint values
// and RRTConnect planning time from a home pose to pre-grasp poses above the objects.
// `build/bench/bench_motion` (seed, robot and counts are printed as counters).
#include <algorithm>

#include <benchmark/benchmark.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/random.hpp"
#include "partgrasp/pipeline/motion/collision_world.hpp"
#include "partgrasp/pipeline/motion/kinematics.hpp"
#include "partgrasp/pipeline/motion/motion_planner.hpp"
#include "partgrasp/pipeline/motion/trajectory.hpp"
#include "partgrasp/pipeline/motion/urdf_robot.hpp"
#include "partgrasp/pipeline/perception/perceive.hpp"
#include "partgrasp/pipeline/plan/pipeline.hpp"
#include "partgrasp/pipeline/recognition/bish_pa_params.hpp"
#include "partgrasp/pipeline/scan/scan_simulator.hpp"
#include "partgrasp/pipeline/synth/scene_composer.hpp"

namespace {

using namespace partgrasp;

constexpr std::uint64_t kSceneSeed = 1;

struct Fixture {
  Scene scene;
  CollisionWorld world;
  RobotModel robot;
  Eigen::Isometry3d X_WB;
  std::vector<double> home;
  std::vector<std::vector<std::vector<double>>> goal_sets;  // per pre-grasp pose: its IK solutions
  std::size_t octree_voxels = 0, surfels = 0;

  Fixture() {
    ComposeOptions o;
    o.object_count = 2;
    o.seed = kSceneSeed;
    scene = compose_scene(o);
    const std::vector<DepthFrame> frames = simulate_scene_scan(scene, ".");
    PerceptionOptions po;
    po.viewpoint_filter = false;
    Perception p = perceive(frames, bish_pa_params("P1"), po);

    // The world as the pipeline plans in it (plan/pipeline.hpp): table, Ω over the table top up
    // to 40 cm cleared near the clusters, their surfels, the UR5 beside the near edge, home.
    try {
      PlanningWorld pw = make_planning_world(p, scene.table, PipelineOptions{});
      world = std::move(pw.world);
      robot = std::move(pw.robot);
      X_WB = pw.X_WB;
      home = std::move(pw.start);
    } catch (const NoSolution&) {
      return;  // no collision-free home: the benchmarks that need it say so
    }
    octree_voxels = world.octree_voxel_count();
    surfels = world.surfel_count();
    // Pre-grasp poses: 12 cm above each object's centroid and ±5 cm beside it.
    for (const PerceivedObject& object : p.objects) {
      const Eigen::Vector3d c = centroid(object.cloud).cast<double>();
      const double top = bounds(object.cloud).max.z();
      for (const double dx : {-0.05, 0.0, 0.05}) {
        std::vector<std::vector<double>> goals;
        for (const auto& q :
             solve_ik(robot, top_down_tool_pose({c.x() + dx, c.y(), top + 0.12}), X_WB))
          if (!world.in_collision(q)) goals.push_back(q);
        if (!goals.empty()) goal_sets.push_back(std::move(goals));
      }
    }
  }
};
const Fixture& fixture() {
  static const Fixture f;
  return f;
}

// `count` joint vectors uniform within the robot's limits.
std::vector<std::vector<double>> random_configurations(const RobotModel& robot, int count,
                                                       std::uint64_t seed) {
  SplitMix64 rng(seed);
  std::vector<std::vector<double>> qs(std::size_t(count), std::vector<double>(robot.dof()));
  for (auto& q : qs)
    for (int j = 0; j < robot.dof(); ++j)
      q[j] = rng.uniform(robot.joints[j].lower, robot.joints[j].upper);
  return qs;
}

// Times in_collision over `qs`, cycled, and reports the rate and the colliding fraction.
void time_collision_checks(benchmark::State& state, const Fixture& f,
                           const std::vector<std::vector<double>>& qs) {
  std::size_t i = 0, colliding = 0, checks = 0;
  for (auto _ : state) {
    colliding += f.world.in_collision(qs[i++ % qs.size()]);
    ++checks;
  }
  state.counters["checks_per_s"] = benchmark::Counter(double(checks), benchmark::Counter::kIsRate);
  state.counters["colliding_fraction"] = double(colliding) / double(checks);
}

void BM_CollisionCheck(benchmark::State& state) {
  const Fixture& f = fixture();
  time_collision_checks(state, f, random_configurations(f.robot, 1024, 7));
  state.counters["octree_voxels"] = double(f.octree_voxels);
  state.counters["surfels"] = double(f.surfels);
}
BENCHMARK(BM_CollisionCheck)->Unit(benchmark::kMicrosecond);

// Checks along a planned-like motion (small steps from home): the planner's typical query.
void BM_CollisionCheckNearHome(benchmark::State& state) {
  const Fixture& f = fixture();
  if (f.home.empty()) {
    state.SkipWithError("no collision-free home configuration");
    return;
  }
  SplitMix64 rng(9);
  std::vector<std::vector<double>> qs(1024, f.home);
  for (auto& q : qs)
    for (double& v : q) v += rng.uniform(-0.3, 0.3);
  time_collision_checks(state, f, qs);
}
BENCHMARK(BM_CollisionCheckNearHome)->Unit(benchmark::kMicrosecond);

// Home to each pre-grasp pose (all its IK solutions as goals), seeds 1..; median and failures.
void BM_PlanToPreGrasp(benchmark::State& state) {
  const Fixture& f = fixture();
  if (f.home.empty() || f.goal_sets.empty()) {
    state.SkipWithError("no home or no reachable pre-grasp pose");
    return;
  }
  std::vector<double> seconds;
  std::size_t failures = 0, waypoints = 0, checks = 0, call = 0;
  for (auto _ : state) {
    PlannerOptions o;
    o.seed = std::uint32_t(1 + call);
    const PlanResult r = plan_motion(f.world, f.home, f.goal_sets[call % f.goal_sets.size()], o);
    ++call;
    seconds.push_back(r.planning_seconds);
    checks += r.collision_checks;
    if (r.solved())
      waypoints += r.path.waypoints.size();
    else
      ++failures;
  }
  std::sort(seconds.begin(), seconds.end());
  state.counters["median_ms"] = 1e3 * seconds[seconds.size() / 2];
  state.counters["max_ms"] = 1e3 * seconds.back();
  state.counters["failures"] = double(failures);
  state.counters["plans"] = double(call);
  state.counters["goal_poses"] = double(f.goal_sets.size());
  state.counters["mean_waypoints"] =
      double(waypoints) / double(std::max<std::size_t>(1, call - failures));
  state.counters["mean_checks"] = double(checks) / double(call);
}
BENCHMARK(BM_PlanToPreGrasp)->Unit(benchmark::kMillisecond)->Iterations(30);

// All IK solutions of one random reachable tool pose: the closed form (arg 0) and the numeric
// solver (arg 1) on the same 64 goals, cycled.
void BM_SolveIk(benchmark::State& state) {
  const RobotModel robot = load_builtin_robot("ur5");
  IkOptions options;
  options.method = state.range(0) == 0 ? IkMethod::analytic : IkMethod::numeric;
  std::vector<Eigen::Isometry3d> goals;
  for (const auto& q : random_configurations(robot, 64, 11)) goals.push_back(tool_pose(robot, q));
  std::size_t k = 0, solutions = 0;
  for (auto _ : state) {
    solutions +=
        solve_ik(robot, goals[k++ % goals.size()], Eigen::Isometry3d::Identity(), options).size();
  }
  state.SetLabel(state.range(0) == 0 ? "closed form" : "numeric");
  state.counters["solutions_per_goal"] = double(solutions) / double(state.iterations());
  state.counters["goals_per_s"] =
      benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SolveIk)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_TimeParameterize(benchmark::State& state) {
  const Fixture& f = fixture();
  if (f.home.empty() || f.goal_sets.empty()) {
    state.SkipWithError("no home or no reachable pre-grasp pose");
    return;
  }
  const PlanResult r = plan_motion(f.world, f.home, f.goal_sets.front());
  if (!r.solved()) {
    state.SkipWithError(r.reason.c_str());
    return;
  }
  const JointLimits limits = joint_limits(f.robot);
  for (auto _ : state) {
    const TimedTrajectory t = time_parameterize(r.path.waypoints, limits);
    state.counters["duration_s"] = t.duration();
    state.counters["samples"] = double(t.size());
  }
}
BENCHMARK(BM_TimeParameterize)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
