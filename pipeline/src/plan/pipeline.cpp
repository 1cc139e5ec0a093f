#include "partgrasp/pipeline/plan/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"
#include "partgrasp/engine/stopwatch.hpp"
#include "partgrasp/pipeline/motion/kinematics.hpp"
#include "partgrasp/pipeline/motion/urdf_robot.hpp"
#include "partgrasp/pipeline/recognition/test_views.hpp"
#include "partgrasp/pipeline/scan/scan_path.hpp"
#include "partgrasp/pipeline/scan/scan_simulator.hpp"
#include "partgrasp/pipeline/synth/synth_dataset.hpp"

namespace partgrasp {

std::span<const PipelineTimeRow> pipeline_time_rows() {
  // The stages in PipelineStage order, then the two sums.
  static constexpr PipelineTimeRow rows[] = {
      {"scan", "scan (simulated)", &PipelineTimes::scan},
      {"fusion", "fusion", &PipelineTimes::fusion},
      {"octree", "octree", &PipelineTimes::octree},
      {"clusters", "clusters", &PipelineTimes::clusters},
      {"viewpoint_filter", "viewpoint filter", &PipelineTimes::viewpoint_filter},
      {"categorize", "categorize", &PipelineTimes::categorize},
      {"segment", "segment", &PipelineTimes::segment},
      {"grasps", "grasps", &PipelineTimes::grasps},
      {"motion", "motion", &PipelineTimes::motion},
      {"execute", "execute", &PipelineTimes::execute},
      {"planning", "planning", &PipelineTimes::planning},
      {"total", "total", &PipelineTimes::total}};
  return rows;
}

std::string_view to_string(PipelineStage stage) {
  return pipeline_time_rows()[std::size_t(stage)].key;
}

namespace {

using Clock = std::chrono::steady_clock;

// The table top as a rectangle in W: from the scene when known, else the bounding box of the
// table fit's inliers (the plane's height at their centre).
struct TableTop {
  Eigen::Vector2d min_xy, max_xy;
  double height = 0, thickness = 0.02;
};

TableTop table_top(const Perception& p, const std::optional<Table>& table) {
  TableTop t;
  if (table) {
    t.min_xy = -0.5 * table->size;
    t.max_xy = 0.5 * table->size;
    t.height = table->height;
    t.thickness = table->thickness;
    return t;
  }
  const SurfelCloud& map = p.map.cloud;
  if (p.table.inliers.empty()) throw NoSolution("no table found in the surfel map");
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e30), hi = -lo, sum = Eigen::Vector3d::Zero();
  for (std::int32_t i : p.table.inliers) {
    const Eigen::Vector3d x = map.position(i).cast<double>();
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
    sum += x;
  }
  t.min_xy = lo.head<2>();
  t.max_xy = hi.head<2>();
  t.height = sum.z() / double(p.table.inliers.size());
  return t;
}

// "4896 hands: 3000 in unknown or occupied space, 1200 too few points, ..." (largest first).
std::string rejection_summary(const GraspStats& s) {
  std::vector<std::pair<std::int64_t, std::string>> reasons = {
      {s.start_in_collision, "start in collision"},
      {s.no_room, "no room to approach"},
      {s.too_few_points, "too few points between the fingers"},
      {s.off_part, "off the part"},
      {s.too_wide, "too wide"},
      {s.foreign_points, "another object between the fingers"},
      {s.not_antipodal, "not antipodal"},
      {s.octree_blocked, "a finger in unknown or occupied space"}};
  std::stable_sort(reasons.begin(), reasons.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  std::string out = std::to_string(s.candidates) + " hands";
  for (const auto& [count, why] : reasons)
    if (count > 0) out += ", " + std::to_string(count) + " " + why;
  return out;
}

// Joins the failure of a stage into the result, for people and for the trial tables.
void fail(PipelineResult& r, std::string cause, std::string detail) {
  r.failure_cause = std::move(cause);
  r.detail = std::move(detail);
}

}  // namespace

namespace {
std::string attempt_text(const GraspAttempt& a) {
  return a.detail.empty() ? a.outcome : a.outcome + ", " + a.detail;
}
}  // namespace

PlanningWorld make_planning_world(const Perception& p, const std::optional<Table>& table,
                                  const PipelineOptions& o) {
  PlanningWorld pw;
  const TableTop tt = table_top(p, table);
  Eigen::Isometry3d X_table = Eigen::Isometry3d::Identity();
  X_table.translation() << 0.5 * (tt.min_xy + tt.max_xy), tt.height - 0.5 * tt.thickness;
  pw.world.add_box(
      X_table,
      Eigen::Vector3d(tt.max_xy.x() - tt.min_xy.x(), tt.max_xy.y() - tt.min_xy.y(), tt.thickness),
      "table");
  if (p.octree) {
    pw.octree = *p.octree;
    for (const PerceivedObject& object : p.objects) pw.octree->clear_near(object.cloud);
    const WorldBox box{
        Eigen::Vector3f(float(tt.min_xy.x()), float(tt.min_xy.y()), float(tt.height) + 0.005f),
        Eigen::Vector3f(float(tt.max_xy.x()), float(tt.max_xy.y()),
                        float(tt.height + o.obstacle_height))};
    pw.world.add_octree(*pw.octree, box);
  }
  for (std::size_t i = 0; i < p.objects.size(); ++i)
    pw.world.add_surfels(p.objects[i].cloud, int(i));
  pw.robot = load_robot(o.robot);
  const Eigen::Vector2d centre = 0.5 * (tt.min_xy + tt.max_xy);
  if (o.X_WB) {
    pw.X_WB = *o.X_WB;
  } else {
    pw.X_WB = Eigen::Isometry3d::Identity();
    pw.X_WB.translation() = Eigen::Vector3d(centre.x(), tt.min_xy.y() - 0.15, tt.height);
  }
  pw.world.set_robot(pw.robot, pw.X_WB);
  pw.start = o.start;
  if (pw.start.empty()) {
    for (const auto& q : solve_ik(
             pw.robot, top_down_tool_pose({centre.x(), centre.y(), tt.height + 0.45}), pw.X_WB))
      if (!pw.world.in_collision(q)) {
        pw.start = q;
        break;
      }
    if (pw.start.empty())
      throw NoSolution("robot '" + pw.robot.name +
                       "': no collision-free home configuration 45 cm above the table centre; "
                       "give a start configuration");
  }
  return pw;
}

Pipeline::Pipeline(const PartDataset& dataset) : Pipeline(dataset, PipelineOptions()) {}

Pipeline::Pipeline(const PartDataset& dataset, PipelineOptions options)
    : dataset_(dataset), options_(std::move(options)) {
  if (!(options_.completeness > 0 && options_.completeness <= 1))
    throw InvalidInput("pipeline: completeness must be in (0, 1]");
  if (!(options_.category_tolerance >= 0 && options_.category_tolerance <= 1))
    throw InvalidInput("pipeline: category_tolerance must be in [0, 1]");
  if (!(std::isfinite(options_.part_vote_weight) && options_.part_vote_weight > 0))
    throw InvalidInput("pipeline: part_vote_weight must be a finite number > 0");
  if (!(options_.obstacle_height > 0)) throw InvalidInput("pipeline: obstacle_height must be > 0");
}

Pipeline::TaskLabels Pipeline::check_task(const GraspTask& task) const {
  std::vector<std::string> categories;
  for (const DatasetCategory& c : dataset_.categories) categories.push_back(c.name);
  const int c = dataset_.find_category(task.category);
  if (c < 0) {
    throw InvalidInput("task '" + task.category + ":" + task.part + "': unknown category '" +
                       task.category + "' (the dataset has " + join_names(categories) + ")");
  }
  const std::vector<std::string>& parts = dataset_.categories[c].labels;
  const auto it = std::find(parts.begin(), parts.end(), task.part);
  if (it == parts.end()) {
    throw InvalidInput("task '" + task.category + ":" + task.part + "': category '" +
                       task.category + "' has no part '" + task.part +
                       "' (its parts: " + join_names(parts) + ")");
  }
  return {c, int(it - parts.begin())};
}

std::vector<TruthObject> scene_truth_objects(const Scene& scene,
                                             const std::filesystem::path& scene_dir) {
  std::vector<TruthObject> truth;
  for (const LabelledCloud& c : scene_object_clouds(scene, scene_dir)) {
    TruthObject t{c.category, c.cloud};
    t.cloud.label_set = {};
    for (const std::string& name : c.label_names) t.cloud.label_set.add(name);
    truth.push_back(std::move(t));
  }
  return truth;
}

PipelineResult Pipeline::run(const Scene& scene, const std::filesystem::path& scene_dir,
                             const GraspTask& task) const {
  const TaskLabels labels = check_task(task);
  const auto t0 = Clock::now();
  if (options_.progress) options_.progress({PipelineStage::scan, "simulating the scan"});
  const std::vector<DepthFrame> frames =
      simulate_scene_scan(scene, scene_dir, options_.sensor, options_.completeness);
  const double scan_s = seconds_since(t0);
  PipelineResult r =
      perceive_and_plan(frames, task, labels, scene_truth_objects(scene, scene_dir), scene.table);
  r.times.scan = scan_s;
  r.times.total = seconds_since(t0);
  return r;
}

PipelineResult Pipeline::run(std::span<const DepthFrame> frames, const GraspTask& task,
                             std::vector<TruthObject> truth, std::optional<Table> table) const {
  const TaskLabels labels = check_task(task);
  const auto t0 = Clock::now();
  PipelineResult r =
      perceive_and_plan(frames.first(truncated_count(frames.size(), options_.completeness)), task,
                        labels, std::move(truth), table);
  r.times.total = seconds_since(t0);
  return r;
}

PipelineResult Pipeline::run(SurfelCloud scene_cloud, std::span<const Eigen::Isometry3f> scan_poses,
                             const GraspTask& task) const {
  const TaskLabels labels = check_task(task);
  const auto t0 = Clock::now();
  if (options_.progress) options_.progress({PipelineStage::clusters, "a ready scene cloud"});
  Perception p =
      perceive_cloud(std::move(scene_cloud), scan_poses, dataset_.params, options_.perception);
  PipelineResult r = plan(std::move(p), task, labels, {}, std::nullopt);
  r.times.total = seconds_since(t0);
  return r;
}

PipelineResult Pipeline::run(Perception perception, const GraspTask& task,
                             std::vector<TruthObject> truth, std::optional<Table> table) const {
  return plan(std::move(perception), task, check_task(task), std::move(truth), table);
}

PipelineResult Pipeline::perceive_and_plan(std::span<const DepthFrame> frames,
                                           const GraspTask& task, TaskLabels labels,
                                           std::vector<TruthObject> truth,
                                           std::optional<Table> table) const {
  PerceptionOptions po = options_.perception;
  if (table) po.octree.workspace_W = table_workspace(*table);
  if (options_.progress)
    options_.progress({PipelineStage::fusion, std::to_string(frames.size()) + " frames"});
  return plan(perceive(frames, dataset_.params, po), task, labels, std::move(truth), table);
}

PipelineResult Pipeline::plan(Perception perception, const GraspTask& task, TaskLabels labels,
                              std::vector<TruthObject> truth, std::optional<Table> table) const {
  const auto t0 = Clock::now();
  const PipelineOptions& o = options_;
  auto report = [&](PipelineStage stage, std::string message) {
    if (o.progress) o.progress({stage, std::move(message)});
  };
  PipelineResult r;
  r.task = task;
  r.gripper = o.grasps.gripper;
  r.perception = std::move(perception);
  const Perception& p = r.perception;
  r.times.fusion = p.times.fusion;
  r.times.octree = p.times.octree;
  r.times.clusters = p.times.clusters;
  // The filter's own cost includes building the occluder scene it casts against.
  r.times.viewpoint_filter = p.times.viewpoint_filter + p.times.occluders;
  report(PipelineStage::clusters, std::to_string(p.objects.size()) + " clusters");

  // Recognition: every cluster categorised; those of the task's category segmented.
  const int category = labels.category, part = labels.part;
  const DatasetCategory& dc = dataset_.categories[category];
  for (std::size_t i = 0; i < p.objects.size(); ++i) {
    const PerceivedObject& object = p.objects[i];
    RecognizedCluster rc;
    rc.cluster = int(i);
    rc.cloud = object.cloud;
    rc.truth_object = object.truth_object;
    auto t = Clock::now();
    const TestViews views = make_partial_test_views(rc.cloud, dataset_.params,
                                                    object.views.recognition_views(), o.backend);
    // c: the category the cluster is segmented as, or -1 when it is not a candidate.
    int c = category;
    if (!o.known_category) {
      const Categorization cz = categorize(dataset_, views, o.categorize);
      rc.category = dataset_.categories[cz.category].name;
      const std::int64_t best = cz.scores[cz.category], own = cz.scores[category];
      // A best score of 0 (an exact match of another category's image set) leaves no room.
      rc.task_score_ratio = best > 0   ? double(own) / double(best)
                            : own == 0 ? 1.0
                                       : std::numeric_limits<double>::infinity();
      if (cz.category != category && !(rc.task_score_ratio <= 1 + o.category_tolerance)) c = -1;
      report(PipelineStage::categorize, "cluster_" + std::to_string(i) + ": " + rc.category +
                                            (c == category && cz.category != category
                                                 ? " (" + task.category + " within the tolerance)"
                                                 : ""));
    } else {
      rc.category = dc.name;
      rc.task_score_ratio = 1;
    }
    r.times.categorize += seconds_since(t);
    if (c == category) {
      t = Clock::now();
      try {
        SegmentOptions so = o.segment;
        so.favoured_label = part;
        so.favoured_weight = o.part_vote_weight;
        const Segmentation seg = segment(dataset_, c, rc.cloud, views, so);
        apply_segmentation(rc.cloud, seg, dc);
        rc.segmented = true;
        rc.part_points = int(std::count(seg.labels.begin(), seg.labels.end(), part));
      } catch (const NoSolution&) {
        // no point got a vote: the cluster stays unsegmented and cannot be the target
      }
      r.times.segment += seconds_since(t);
      report(PipelineStage::segment, "cluster_" + std::to_string(i) + ": " +
                                         std::to_string(rc.part_points) + " " + task.part +
                                         " points");
    }
    r.clusters.push_back(std::move(rc));
  }

  // Targets: the segmented clusters with points of l*. Those that categorise as the task's
  // category first, then those within the tolerance, closest first; within each, most l*
  // points first (ties: lower index).
  std::vector<int> targets;
  for (int i = 0; i < int(r.clusters.size()); ++i)
    if (r.clusters[i].segmented && r.clusters[i].part_points > 0) targets.push_back(i);
  std::stable_sort(targets.begin(), targets.end(), [&](int a, int b) {
    const RecognizedCluster &ca = r.clusters[a], &cb = r.clusters[b];
    const bool exact_a = ca.category == task.category, exact_b = cb.category == task.category;
    if (exact_a != exact_b) return exact_a;
    if (!exact_a && ca.task_score_ratio != cb.task_score_ratio)
      return ca.task_score_ratio < cb.task_score_ratio;
    return ca.part_points > cb.part_points;
  });
  const auto finish = [&] {
    r.times.planning = r.times.viewpoint_filter + r.times.categorize + r.times.segment +
                       r.times.grasps + r.times.motion;
    r.times.total = seconds_since(t0) + r.times.fusion + r.times.octree + r.times.clusters +
                    r.times.viewpoint_filter;
  };
  if (targets.empty()) {
    std::vector<std::string> found;
    for (const RecognizedCluster& rc : r.clusters) found.push_back(rc.category);
    const bool of_category = std::any_of(r.clusters.begin(), r.clusters.end(),
                                         [](const RecognizedCluster& rc) { return rc.segmented; });
    fail(r, "no object of the category",
         of_category ? "the clusters of category '" + task.category + "' have no point of part '" +
                           task.part + "'"
                     : "none of the " + std::to_string(r.clusters.size()) + " clusters is a '" +
                           task.category + "' (found: " +
                           (found.empty() ? std::string("nothing") : join_names(found)) + ")");
    finish();
    return r;
  }

  PlanningWorld pw = make_planning_world(p, table, o);
  const CollisionWorld& world = pw.world;
  const std::optional<OccupancyMap>& octree = pw.octree;
  r.robot = std::move(pw.robot);
  r.X_WB = pw.X_WB;
  r.start = std::move(pw.start);

  // Grasps and motion per target, best target first; the first that plans wins.
  std::string last_cause = "no grasp", last_detail;
  for (int target : targets) {
    const RecognizedCluster& rc = r.clusters[target];
    auto t = Clock::now();
    std::vector<GraspCandidate> grasps;
    GraspStats stats;
    if (o.grasp_source) {
      grasps = o.grasp_source(rc.cloud, part, p.map.cloud);
    } else {
      grasps = generate_grasps(rc.cloud, part, p.map.cloud, octree ? &*octree : nullptr, o.grasps,
                               &stats);
    }
    r.times.grasps += seconds_since(t);
    report(PipelineStage::grasps,
           "cluster_" + std::to_string(target) + ": " + std::to_string(grasps.size()) + " grasps");
    if (grasps.empty()) {
      last_cause = "no grasp";
      last_detail = "no collision-free antipodal grasp on part '" + task.part + "' of cluster_" +
                    std::to_string(target) + " (" + rejection_summary(stats) + ")";
      if (r.target < 0) {
        r.target = target;
        r.grasp_stats = stats;
      }
      continue;
    }
    t = Clock::now();
    GraspMotion motion = plan_grasp_motion(world, r.start, grasps, target, o.motion);
    r.times.motion += seconds_since(t);
    r.target = target;
    r.grasps = std::move(grasps);
    r.grasp_stats = stats;
    r.motion = std::move(motion);
    report(PipelineStage::motion, r.motion.found()
                                      ? "grasp " + std::to_string(r.motion.grasp) + " planned"
                                      : "no grasp could be planned");
    if (r.motion.found()) break;
    last_cause = "no motion plan";
    last_detail =
        "none of the " + std::to_string(r.motion.attempts.size()) + " grasps tried on cluster_" +
        std::to_string(target) + " could be planned" +
        (r.motion.attempts.empty() ? ""
                                   : " (last: " + attempt_text(r.motion.attempts.back()) + ")");
  }
  if (!r.motion.found()) {
    fail(r, last_cause, last_detail);
    finish();
    return r;
  }

  // Execution: the caller's executor, else the simulated one against the ground truth.
  std::optional<SimulatedExecutor> simulated;
  Executor* executor = o.executor;
  if (executor == nullptr && !truth.empty()) {
    SimulatedExecutorOptions so;
    so.X_TG = o.motion.X_TG;
    simulated.emplace(world, std::move(truth), o.grasps.gripper, so);
    executor = &*simulated;
  }
  if (executor != nullptr) {
    report(PipelineStage::execute, "playing the trajectory");
    const auto t = Clock::now();
    r.execution = executor->execute(r.motion.trajectory, task, r.target);
    r.times.execute = seconds_since(t);
    if (!r.execution->success) fail(r, r.execution->failure_cause, r.execution->detail);
    report(PipelineStage::execute,
           r.execution->success ? "success" : "failed: " + r.execution->failure_cause);
  }
  finish();
  return r;
}

}  // namespace partgrasp
