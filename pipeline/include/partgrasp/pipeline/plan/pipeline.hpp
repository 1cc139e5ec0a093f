// The whole pipeline (paper.md §III, Fig. 2): scan → surfel fusion → table and clusters →
// viewpoint-aware filter → categorise → segment → grasps on the target part → arm motion →
// execution, for a task "grasp an object of category c* by its part l*".
//
// A caller enters where its data starts: a scene file (the scan is simulated, and the scene's
// ground truth judges the grasp), recorded depth frames, a ready scene cloud, or a Perception it
// computed itself. It may fix the target's category (no categorisation) or bring its own grasps.
// Every stage reports through `progress`, and the result carries a per-stage time table like the
// paper's Table IV.
//
// Frames: W (world, z up, the table top at z = table height), B (the robot's base), G (gripper,
// grasp/gripper.hpp). The robot stands beside the table's near (−y) edge unless placed.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "partgrasp/pipeline/execution/executor.hpp"
#include "partgrasp/pipeline/execution/mujoco_executor.hpp"
#include "partgrasp/pipeline/grasp/grasp_candidates.hpp"
#include "partgrasp/pipeline/motion/grasp_motion.hpp"
#include "partgrasp/pipeline/motion/robot_model.hpp"
#include "partgrasp/pipeline/perception/perceive.hpp"
#include "partgrasp/pipeline/recognition/categorizer.hpp"
#include "partgrasp/pipeline/recognition/part_dataset.hpp"
#include "partgrasp/pipeline/recognition/segmenter.hpp"
#include "partgrasp/pipeline/scan/depth_sensor.hpp"
#include "partgrasp/pipeline/synth/scene.hpp"

namespace partgrasp {

// The stages, in order; names as they appear in progress reports and the time table.
enum class PipelineStage {
  scan,              // simulated scan of a scene (or reading the frames)
  fusion,            // surfel map Σ
  octree,            // occupancy octree Ω
  clusters,          // table and object clusters T_i
  viewpoint_filter,  // B ⊂ A per cluster
  categorize,        // every cluster
  segment,           // the clusters of the task's category
  grasps,            // candidates on part l* of the target
  motion,            // IK, OMPL, time parameterisation (grasps in score order)
  execute,           // the executor's run
};
std::string_view to_string(PipelineStage stage);

struct PipelineProgress {
  PipelineStage stage;
  std::string message;  // "3 clusters", "target cluster_1 (cup, 412 handle points)", ...
};

struct PipelineOptions {
  // Scan (scene entry): the sensor model and the fraction of the scan path used.
  DepthSensor sensor;
  double completeness = 1.0;     // (0, 1]
  PerceptionOptions perception;  // perception.viewpoint_filter switches the filter
  // Recognition.
  std::string backend = "cpu";  // projection backend of the test views
  CategorizeOptions categorize;
  SegmentOptions segment;
  // The target's category is known: every cluster is taken to be of the task's category and
  // categorisation is skipped.
  bool known_category = false;
  // The task names the category, so a cluster whose categorisation score (eq. (5)) for it is
  // within this fraction of the cluster's best score is taken as a candidate too, after the
  // clusters that categorise as it outright (docs/plan.md, "Choosing the target"). 0 is
  // the paper's rule: only a cluster whose argmin is the task's category.
  double category_tolerance = 0.05;
  // The task names the part, so its votes weigh this much more when the target is segmented
  // (SegmentOptions::favoured_label): a point is labelled l* once more than 1 / (1 + weight) of
  // its votes say l*, a third at the default. BiSH compares silhouettes, so a view with the handle
  // in front of or behind the body matches images whose label there is the body; those views
  // vote "body" on handle points, while the converse error is rare (docs/plan.md, "Favouring
  // the task's part"). 1 is the paper's rule.
  double part_vote_weight = 2.0;
  // Grasps and motion. `grasps.max_grasps` = 0 keeps every candidate.
  GraspOptions grasps;
  GraspMotionOptions motion;
  // Own grasps: called with the target cluster (labelled) and Σ instead of generate_grasps.
  std::function<std::vector<GraspCandidate>(const SurfelCloud& target, int part_label,
                                            const SurfelCloud& scene)>
      grasp_source;
  // The robot: a built-in name or a URDF file, its base pose (default: beside the table's near
  // edge, 15 cm off it, at table height) and its start configuration (default "home": the tool
  // 45 cm above the table centre pointing down, the first collision-free IK solution).
  std::string robot = "ur5";
  std::optional<Eigen::Isometry3d> X_WB;
  std::vector<double> start;
  // The octree's obstacle box reaches this far above the table top (m): the space a grasp
  // approach sweeps through; above it (where the home pose is) the octree is no obstacle.
  double obstacle_height = 0.4;
  // Execution: the executor to run the trajectory; null = the simulated executor when the scene
  // is known (its ground truth judges success), else no execution.
  Executor* executor = nullptr;
  std::function<void(const PipelineProgress&)> progress;
};

// One cluster as recognition saw it.
struct RecognizedCluster {
  int cluster = -1;      // index into Perception::objects
  std::string category;  // "" when not categorised (known_category: the task's)
  // The cluster's score for the task's category over its best score (1: it categorises as
  // the task's category; infinite when its best score is 0 and that one is not; 0 when not
  // categorised). plan.json writes an infinite ratio as null.
  double task_score_ratio = 0;
  SurfelCloud cloud;  // T_i with the segmentation's labels when segmented
  bool segmented = false;
  int part_points = 0;    // points labelled l* (when segmented)
  int truth_object = -1;  // the scene object it mostly came from (-1 unknown)
};

// Seconds per stage (Table IV); `planning` is clusters → motion plan: the viewpoint filter,
// recognition, grasps and motion, the figure the paper's ≈ 36 s (and our ≤ 2 s budget) is.
struct PipelineTimes {
  double scan = 0, fusion = 0, octree = 0, clusters = 0, viewpoint_filter = 0, categorize = 0,
         segment = 0, grasps = 0, motion = 0, execute = 0;
  double planning = 0, total = 0;
};

// One row of the time table: its key (JSON, to_string of the stage), a label for people, and
// the field of PipelineTimes.
struct PipelineTimeRow {
  const char* key;
  const char* label;
  double PipelineTimes::*seconds;
};
// Every stage in PipelineStage order, then "planning" and "total".
std::span<const PipelineTimeRow> pipeline_time_rows();

struct PipelineResult {
  GraspTask task;
  Perception perception;
  std::vector<RecognizedCluster> clusters;  // one per perceived object
  int target = -1;                          // index into clusters, -1 when none
  std::vector<GraspCandidate> grasps;       // ranked, on the target's part l*
  ParallelJawGripper gripper;               // the hand they were made for (options.grasps)
  GraspStats grasp_stats;
  GraspMotion motion;  // motion.grasp indexes `grasps`
  RobotModel robot;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  std::vector<double> start;
  std::optional<ExecutionResult> execution;  // absent when nothing executed the plan
  // The physics check (plan/physics_check.hpp), when the caller ran it; it does not change
  // success() (the paper's criterion), it stands beside it.
  std::optional<PhysicsOutcome> physics;
  // "" on success; else "no object of the category", "no grasp", "no motion plan", or the
  // executor's failure cause ("collision", "empty grasp", "wrong object", "wrong part").
  std::string failure_cause;
  std::string detail;  // a sentence for people
  PipelineTimes times;

  // Planned, and (when executed) the executor said success.
  bool success() const { return failure_cause.empty(); }
};

// The collision world of step 6 (paper.md Fig. 5) built from a perception, as the pipeline plans
// in it: the table (the scene's when given, else the box of the table fit's inliers), Ω over the
// table top up to options.obstacle_height (occupied and unknown voxels; cleared within 2 R_octree
// of every cluster, each of which is a surfel mesh, object id = cluster index), and the robot
// (options.robot at options.X_WB, default beside the table's near edge) with its start
// (options.start, default "home": the tool 45 cm above the table centre pointing down, the first
// collision-free IK solution). Throws NoSolution when no home is collision free, InvalidInput for
// a bad robot.
struct PlanningWorld {
  CollisionWorld world;
  std::optional<OccupancyMap> octree;  // the cleared Ω, which grasp generation checks too
  RobotModel robot;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  std::vector<double> start;
};
PlanningWorld make_planning_world(const Perception& perception, const std::optional<Table>& table,
                                  const PipelineOptions& options);

// A scene's objects as the simulated executor judges them: category and labelled surfels in W,
// the label set named by the object's parts.
std::vector<TruthObject> scene_truth_objects(const Scene& scene,
                                             const std::filesystem::path& scene_dir);

// Runs the stages. The dataset must outlive the pipeline. Task errors are thrown at once, before
// any stage runs: InvalidInput for a category the dataset lacks or a part the category lacks
// (naming those it has). Failures of the task itself (nothing of the category found, no grasp, no
// path, a failed execution) are results, not exceptions, so that evaluations go on.
class Pipeline {
 public:
  explicit Pipeline(const PartDataset& dataset);
  Pipeline(const PartDataset& dataset, PipelineOptions options);

  // From a scene file's scene: simulated scan; ground truth for the simulated executor.
  PipelineResult run(const Scene& scene, const std::filesystem::path& scene_dir,
                     const GraspTask& task) const;
  // From depth frames: recorded (TUM layout, scan/depth_folder.hpp), or a scene's full simulated
  // scan; the first truncated_count(frames, completeness) are used (scan/scan_path.hpp), as a
  // scene's scan is truncated. `truth` and `table` as for a Perception below; with the table the
  // octree is cropped to table_workspace(table), as for a scene.
  PipelineResult run(std::span<const DepthFrame> frames, const GraspTask& task,
                     std::vector<TruthObject> truth = {},
                     std::optional<Table> table = std::nullopt) const;
  // From a ready scene cloud Σ; `scan_poses` (may be empty) feed the viewpoint filter.
  PipelineResult run(SurfelCloud scene_cloud, std::span<const Eigen::Isometry3f> scan_poses,
                     const GraspTask& task) const;
  // From a perception (clusters onward). `truth`, when given, is the scene's objects for the
  // simulated executor; `table` the known table (else estimated from the table fit's inliers).
  PipelineResult run(Perception perception, const GraspTask& task,
                     std::vector<TruthObject> truth = {},
                     std::optional<Table> table = std::nullopt) const;

  // Throws the task errors run() would throw first (InvalidInput), without running anything.
  void check(const GraspTask& task) const { check_task(task); }

  const PipelineOptions& options() const { return options_; }

 private:
  struct TaskLabels {
    int category = -1, part = -1;  // indices into the dataset's categories and their labels
  };
  TaskLabels check_task(const GraspTask& task) const;
  PipelineResult perceive_and_plan(std::span<const DepthFrame> frames, const GraspTask& task,
                                   TaskLabels labels, std::vector<TruthObject> truth,
                                   std::optional<Table> table) const;
  PipelineResult plan(Perception perception, const GraspTask& task, TaskLabels labels,
                      std::vector<TruthObject> truth, std::optional<Table> table) const;
  const PartDataset& dataset_;
  PipelineOptions options_;
};

}  // namespace partgrasp
