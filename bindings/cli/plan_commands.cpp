#include "plan_commands.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>

#include <unistd.h>

#include "partgrasp/engine/atomic_file.hpp"
#include "partgrasp/engine/cloud_io.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/image_io.hpp"
#include "partgrasp/engine/stopwatch.hpp"
#include "partgrasp/pipeline/eval/grasp_eval.hpp"
#include "partgrasp/pipeline/plan/physics_check.hpp"
#include "partgrasp/pipeline/plan/plan_report.hpp"
#include "partgrasp/pipeline/recognition/bish_pa_params.hpp"
#include "partgrasp/pipeline/scan/depth_folder.hpp"
#include "partgrasp/pipeline/scan/scan_path.hpp"
#include "partgrasp/pipeline/synth/object_families.hpp"
#include "partgrasp/pipeline/synth/scene_composer.hpp"
#include "partgrasp/pipeline/synth/synth_dataset.hpp"
#include "recognition_args.hpp"

namespace partgrasp::cli {

namespace fs = std::filesystem;

struct PlanCommands::State {
  CLI::App* plan = nullptr;
  CLI::App* demo = nullptr;
  CLI::App* eval_grasps = nullptr;
  // plan
  std::string scene, frames, cloud, poses, task = "cup:handle", dataset, out, robot = "ur5";
  double completeness = 1.0, category_tolerance = PipelineOptions().category_tolerance;
  double part_weight = PipelineOptions().part_vote_weight;
  bool no_filter = false, known_category = false;
  // paper: the simulated executor judges (the paper's criterion); mujoco: the MuJoCo physics
  // check judges too, beside it.
  std::string executor = "paper";
  QueryArgs query;
  // demo
  std::string demo_out = "out/demo";
  std::uint64_t demo_seed = 18292172199342682312ull;  // eval grasps' third cup scene
  std::string demo_other = "hammer";
  // eval grasps
  std::vector<std::string> tasks;
  int scenes = 6, train_per_category = 10;
  std::vector<double> levels = {0.25, 0.5, 0.75, 1.0};
  std::uint64_t seed = 0;
  std::string json, markdown, plot, physics_frames;
};

namespace {

// The dataset to recognise with: a file, or generated objects of every family (10 each, seeds
// 0..9; a scene's objects have other seeds), built in memory.
PartDataset dataset_for(const std::string& path) {
  if (!path.empty()) return load_part_dataset(path);
  const auto t0 = std::chrono::steady_clock::now();
  PartDataset ds = default_synth_dataset();
  std::printf("built the part dataset from 10 generated objects per family in %.1f s\n",
              seconds_since(t0));
  return ds;
}

// Progress on a terminal: one line per stage, overwritten in place.
std::function<void(const PipelineProgress&)> stage_progress() {
  if (!isatty(STDERR_FILENO)) return {};
  return [](const PipelineProgress& p) {
    std::cerr << "\r\033[K" << to_string(p.stage) << ": " << p.message << std::flush;
    if (p.stage == PipelineStage::execute && p.message != "playing the trajectory")
      std::cerr << "\n";
  };
}

PipelineOptions pipeline_options(const PlanCommands::State& s) {
  PipelineOptions o;
  o.completeness = s.completeness;
  o.perception.viewpoint_filter = !s.no_filter;
  o.known_category = s.known_category;
  o.category_tolerance = s.category_tolerance;
  o.part_vote_weight = s.part_weight;
  o.categorize = s.query.categorize();
  o.segment = s.query.segment();
  o.backend = s.query.backend;
  o.robot = s.robot;
  o.progress = stage_progress();
  return o;
}

// The report on stdout, the files in `out`; exit 0 on success, 1 when the task failed.
int report(const PipelineResult& r, const PipelineOptions& o, const std::string& input,
           const fs::path& out) {
  if (isatty(STDERR_FILENO)) std::cerr << "\r\033[K";
  std::printf("task: %s by its %s\n", r.task.category.c_str(), r.task.part.c_str());
  std::printf("%zu surfels, %zu clusters:", r.perception.map.cloud.size(), r.clusters.size());
  for (const RecognizedCluster& c : r.clusters)
    std::printf(" cluster_%d=%s", c.cluster, c.category.empty() ? "?" : c.category.c_str());
  std::printf("\n");
  if (r.target >= 0)
    std::printf("target: cluster_%d (%d %s points), %zu grasps\n", r.target,
                r.clusters[r.target].part_points, r.task.part.c_str(), r.grasps.size());
  if (r.motion.found())
    std::printf("motion: grasp %d of %zu tried, trajectory %.2f s\n", r.motion.grasp,
                r.motion.attempts.size(), r.motion.trajectory.duration());
  std::printf("time table:\n%s", pipeline_time_table(r.times).c_str());
  const auto files = write_plan_outputs(out, r, o, input);
  std::printf("wrote");
  for (const fs::path& f : files) std::printf(" %s", f.filename().string().c_str());
  std::printf(" to %s\n", out.string().c_str());
  if (r.physics) {
    const PhysicsOutcome& p = *r.physics;
    std::printf("physics (MuJoCo, %.1f s simulated in %.1f s): %s: %s\n", p.simulated_s, p.wall_s,
                p.outcome.c_str(), p.detail.c_str());
    if (!p.warnings.empty()) std::printf("physics warning: %s\n", p.warnings.c_str());
    std::printf("paper's criterion: %s\n", r.success() ? "success" : r.failure_cause.c_str());
    if (p.success()) return 0;
    std::fprintf(stderr, "partgrasp: the physics check failed: %s: %s\n", p.outcome.c_str(),
                 p.detail.c_str());
    return 1;
  }
  if (r.success()) {
    std::printf("success%s\n",
                r.execution ? " (the simulated executor's verdict)" : " (planned; not executed)");
    return 0;
  }
  std::fprintf(stderr, "partgrasp: no solution: %s: %s\n", r.failure_cause.c_str(),
               r.detail.c_str());
  return 1;
}

// The frames the CLI writes of a physics run: 400x300 every 0.25 s, into `dir`.
void set_report_frames(MujocoOptions& mo, const fs::path& dir) {
  mo.frames_dir = dir;
  mo.frame_width = 400;
  mo.frame_height = 300;
  mo.frame_period = 0.25;
}

// The MuJoCo check of a planned result, its frames in OUT/physics (nullopt: nothing planned).
std::optional<PhysicsOutcome> run_physics(const PipelineResult& r, const Scene& scene,
                                          const fs::path& scene_dir, const fs::path& out) {
  if (isatty(STDERR_FILENO))
    std::cerr << "\r\033[Kphysics: MuJoCo plays the trajectory" << std::flush;
  MujocoOptions mo;
  set_report_frames(mo, out / "physics");
  return physics_check(r, scene, scene_dir, mo);
}

// --executor, for plan, demo and eval grasps.
void add_executor(CLI::App* app, std::string& executor) {
  app->add_option("--executor", executor,
                  "paper: the simulated executor judges as the paper does; mujoco: MuJoCo also "
                  "plays the trajectory, closes, lifts 10 cm and holds 2 s, and judges by physics")
      ->check(CLI::IsMember({"paper", "mujoco"}))
      ->capture_default_str();
}

int run_plan(const PlanCommands::State& s) {
  const int inputs = !s.scene.empty() + !s.frames.empty() + !s.cloud.empty();
  if (inputs != 1) throw InvalidInput("plan: give exactly one of --scene, --frames and --cloud");
  const GraspTask task = parse_grasp_task(s.task);
  const PartDataset dataset = dataset_for(s.dataset);
  const PipelineOptions o = pipeline_options(s);
  const Pipeline pipeline(dataset, o);
  std::optional<PipelineResult> r;
  std::string input;
  if (s.executor == "mujoco" && s.scene.empty())
    throw InvalidInput(
        "plan: --executor mujoco needs --scene (the physics check plays the "
        "trajectory against the scene's real objects)");
  if (!s.scene.empty()) {
    input = s.scene;
    const Scene scene = read_scene_file(s.scene);
    const fs::path dir = fs::path(s.scene).parent_path();
    r = pipeline.run(scene, dir, task);
    if (s.executor == "mujoco") r->physics = run_physics(*r, scene, dir, s.out);
  } else if (!s.frames.empty()) {
    input = s.frames;
    const std::vector<DepthFrame> frames = read_depth_folder(s.frames);
    r = pipeline.run(frames, task);
  } else {
    input = s.cloud;
    const std::vector<Eigen::Isometry3f> poses = s.poses.empty()
                                                     ? std::vector<Eigen::Isometry3f>{}
                                                     : read_scan_poses(s.poses, s.completeness);
    r = pipeline.run(read_cloud(s.cloud), poses, task);
  }
  return report(*r, o, input, s.out);
}

int run_demo(const PlanCommands::State& s) {
  const fs::path out(s.demo_out);
  make_output_folder(out);
  // A mug beside one other object on a table, scanned along the default arc.
  ComposeOptions co;
  co.object_count = 2;
  co.categories = {"cup", s.demo_other};
  co.seed = s.demo_seed;
  const Scene scene = compose_scene(co);
  write_scene_file(scene, out / "scene.json");
  std::printf("scene: %s and %s on a %.2f x %.2f m table (%s)\n", scene.objects[0].name.c_str(),
              scene.objects[1].name.c_str(), scene.table.size.x(), scene.table.size.y(),
              (out / "scene.json").string().c_str());
  const PartDataset dataset = dataset_for("");
  const PipelineOptions o = pipeline_options(s);  // `plan`'s options are not parsed: defaults
  PipelineResult r = Pipeline(dataset, o).run(scene, out, {"cup", "handle"});
  if (s.executor == "mujoco") r.physics = run_physics(r, scene, out, out);
  return report(r, o, (out / "scene.json").string(), out);
}

int run_eval_grasps(const PlanCommands::State& s) {
  GraspEvalOptions o;
  if (!s.tasks.empty()) {
    o.tasks.clear();
    for (const std::string& t : s.tasks) o.tasks.push_back(parse_grasp_task(t, "--tasks"));
  }
  o.scenes_per_task = s.scenes;
  o.completeness = s.levels;
  o.seed = s.seed;
  o.train_per_category = s.train_per_category;
  o.pipeline = pipeline_options(s);  // completeness and the filter are set per trial
  o.physics = s.executor == "mujoco";
  if (!s.physics_frames.empty()) {
    if (!o.physics) throw InvalidInput("eval grasps: --physics-frames needs --executor mujoco");
    set_report_frames(o.physics_options, s.physics_frames);
  }
  o.progress = progress_line("trials");
  const GraspEvalResult r = evaluate_grasps(o);
  if (!s.plot.empty()) write_png(s.plot, grasp_eval_plot(o, r));
  write_eval_outputs(s.json, s.markdown, grasp_eval_json(o, r), grasp_eval_markdown(o, r));
  return 0;
}

// --category-tolerance, for plan and eval grasps.
void add_category_tolerance(CLI::App* app, double& tolerance) {
  app->add_option("--category-tolerance", tolerance,
                  "Also take a cluster whose score for the task's category is within this "
                  "fraction of its best (0: its best category only)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
}

// --part-weight, for plan and eval grasps.
void add_part_weight(CLI::App* app, double& weight) {
  app->add_option("--part-weight", weight,
                  "Weight of the task part's votes when the target is segmented: a point takes "
                  "the part once more than 1/(1+weight) of its votes say so (1: the paper's rule)")
      ->check(CLI::Validator(
          [](const std::string& text) -> std::string {
            char* end = nullptr;
            const double w = std::strtod(text.c_str(), &end);
            if (end == text.c_str() || *end != '\0' || !std::isfinite(w) || !(w > 0))
              return "expected a finite number > 0 (1: the paper's rule), got '" + text + "'";
            return "";
          },
          "FLOAT > 0"))
      ->capture_default_str();
}

}  // namespace

PlanCommands::PlanCommands() : state_(std::make_unique<State>()) {}
PlanCommands::~PlanCommands() = default;

void PlanCommands::add_to(CLI::App& app) {
  State& s = *state_;
  s.plan = app.add_subcommand(
      "plan",
      "Grasp an object by its part: scan (or read data), fuse, find the objects, recognise "
      "them, plan grasps on the part and an arm motion, and execute it in simulation");
  s.plan->add_option("--scene", s.scene, "A scene file: its scan is simulated, its truth judges");
  s.plan->add_option("--frames", s.frames, "A recorded depth folder (TUM layout)");
  s.plan->add_option("--cloud", s.cloud, "A ready scene cloud (.pcd, .ply)");
  s.plan->add_option("--poses", s.poses, "With --cloud: the scan path for the viewpoint filter");
  s.plan->add_option("--task", s.task, "CATEGORY:PART, e.g. cup:handle")->capture_default_str();
  s.plan->add_option("--completeness", s.completeness, "Use the first fraction of the scan path")
      ->check(CLI::Range(1e-6, 1.0))
      ->capture_default_str();
  s.plan->add_flag("--no-viewpoint-filter", s.no_filter, "Keep every virtual view");
  s.plan->add_option("--dataset", s.dataset,
                     "Part dataset (.pgds); default: 10 generated objects per family");
  s.plan->add_option("--robot", s.robot, "A built-in robot (ur5) or a URDF file")
      ->capture_default_str();
  s.plan->add_flag("--known-category", s.known_category,
                   "Every cluster is of the task's category: skip categorisation");
  add_category_tolerance(s.plan, s.category_tolerance);
  add_part_weight(s.plan, s.part_weight);
  add_executor(s.plan, s.executor);
  s.plan->add_option("--out", s.out, "Output folder")->required();
  s.query.add_to(s.plan);

  s.demo = app.add_subcommand(
      "demo", "Plan \"grasp the mug by its handle\" on a generated scene and write the report");
  s.demo->add_option("--out", s.demo_out, "Output folder")->capture_default_str();
  s.demo->add_option("--seed", s.demo_seed, "Scene seed")->capture_default_str();
  s.demo->add_option("--other", s.demo_other, "The family of the second object on the table")
      ->capture_default_str();
  add_executor(s.demo, s.executor);

  CLI::App* eval = app.get_subcommand("eval");
  s.eval_grasps = eval->add_subcommand(
      "grasps", "The paper's grasp trials: tasks x scenes x completeness x filter on/off");
  s.eval_grasps
      ->add_option("--tasks", s.tasks,
                   "CATEGORY:PART list (default cup,jug,hammer,pan by their handles)")
      ->delimiter(',');
  s.eval_grasps->add_option("--scenes", s.scenes, "Scenes per task")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  s.eval_grasps->add_option("--completeness", s.levels, "Completeness levels")
      ->delimiter(',')
      ->capture_default_str();
  s.eval_grasps->add_option("--seed", s.seed, "Scene seed")->capture_default_str();
  s.eval_grasps
      ->add_option("--train-per-category", s.train_per_category, "Dataset objects per family")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  s.eval_grasps->add_option("--json", s.json, "Write the trials as JSON");
  s.eval_grasps->add_option("--markdown", s.markdown, "Write the summary table as Markdown");
  s.eval_grasps->add_option("--plot", s.plot, "Write the successes and failures as a PNG plot");
  add_category_tolerance(s.eval_grasps, s.category_tolerance);
  add_part_weight(s.eval_grasps, s.part_weight);
  add_executor(s.eval_grasps, s.executor);
  s.eval_grasps->add_option("--physics-frames", s.physics_frames,
                            "With --executor mujoco: write each trial's frames under this folder");
  s.query.add_to(s.eval_grasps);
}

int PlanCommands::run() {
  const State& s = *state_;
  if (s.plan->parsed()) return run_plan(s);
  if (s.demo->parsed()) return run_demo(s);
  if (s.eval_grasps->parsed()) return run_eval_grasps(s);
  return -1;
}

}  // namespace partgrasp::cli
