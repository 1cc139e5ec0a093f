#include "partgrasp/pipeline/plan/plan_report.hpp"

#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "partgrasp/engine/atomic_file.hpp"
#include "partgrasp/engine/file_bytes.hpp"
#include "partgrasp/engine/preview.hpp"
#include "partgrasp/pipeline/motion/kinematics.hpp"
#include "partgrasp/pipeline/plan/viewer_page.hpp"
#include "partgrasp/pipeline/version.hpp"

namespace partgrasp {

namespace {

nlohmann::json matrix_row_major(const Eigen::Isometry3d& X) {
  nlohmann::json m = nlohmann::json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m.push_back(X.matrix()(r, c));
  return m;
}

nlohmann::json times_json(const PipelineTimes& t) {
  nlohmann::json j = nlohmann::json::object();
  for (const PipelineTimeRow& row : pipeline_time_rows()) j[row.key] = t.*row.seconds;
  return j;
}

// The surfels of the hand's boxes (fingers and palm) at X_WG, for pictures: a grid on each face
// with outward normals, `spacing` apart.
SurfelCloud gripper_surfels(const ParallelJawGripper& gripper, double opening,
                            const Eigen::Isometry3d& X_WG, double spacing, int label) {
  SurfelCloud out;
  const HandBoxes hand = gripper.boxes(std::clamp(opening, 1e-3, gripper.max_aperture));
  for (const GripperBox* box : {&hand.fingers[0], &hand.fingers[1], &hand.palm}) {
    const Eigen::Vector3d lo = box->min_G, hi = box->max_G;
    for (int axis = 0; axis < 3; ++axis) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      const int nu = std::max(1, int(std::ceil((hi[u] - lo[u]) / spacing)));
      const int nv = std::max(1, int(std::ceil((hi[v] - lo[v]) / spacing)));
      for (int side = 0; side < 2; ++side) {
        for (int i = 0; i <= nu; ++i) {
          for (int j = 0; j <= nv; ++j) {
            Eigen::Vector3d p_G;
            p_G[axis] = side == 0 ? lo[axis] : hi[axis];
            p_G[u] = lo[u] + (hi[u] - lo[u]) * i / nu;
            p_G[v] = lo[v] + (hi[v] - lo[v]) * j / nv;
            Eigen::Vector3d n_G = Eigen::Vector3d::Zero();
            n_G[axis] = side == 0 ? -1 : 1;
            const Eigen::Vector3f p_W = (X_WG * p_G).cast<float>();
            const Eigen::Vector3f n_W = (X_WG.linear() * n_G).cast<float>();
            out.positions.insert(out.positions.end(), {p_W.x(), p_W.y(), p_W.z()});
            out.normals.insert(out.normals.end(), {n_W.x(), n_W.y(), n_W.z()});
            out.radii.push_back(float(0.75 * spacing));
            out.labels.push_back(label);
          }
        }
      }
    }
  }
  return out;
}

void append(SurfelCloud& to, const SurfelCloud& from) {
  to.positions.insert(to.positions.end(), from.positions.begin(), from.positions.end());
  to.normals.insert(to.normals.end(), from.normals.begin(), from.normals.end());
  to.radii.insert(to.radii.end(), from.radii.begin(), from.radii.end());
  to.labels.insert(to.labels.end(), from.labels.begin(), from.labels.end());
}

const GraspCandidate* shown_grasp(const PipelineResult& r) {
  if (r.motion.found()) return &r.grasps[r.motion.grasp];
  return r.grasps.empty() ? nullptr : &r.grasps.front();
}

std::array<std::uint8_t, 3> rgb_of(const LabelSet& set, int label) {
  if (label >= 0 && label < set.size())
    return {set.entries[label].rgb[0], set.entries[label].rgb[1], set.entries[label].rgb[2]};
  return {150, 150, 150};
}

ViewerScene make_viewer_scene(const PipelineResult& r) {
  ViewerScene v;
  v.title = "partgrasp plan: " + r.task.category + " by its " + r.task.part +
            (r.success() ? " (success)" : " (" + r.failure_cause + ")");
  // Σ in grey, the clusters in their part colours (the target's segmentation), the rest of the
  // clusters by category colour.
  ViewerPoints map{"surfel map", {}, {}, 0.004f, true};
  const SurfelCloud& sigma = r.perception.map.cloud;
  std::vector<bool> in_cluster(sigma.size(), false);
  for (const PerceivedObject& o : r.perception.objects)
    for (std::int32_t i : o.indices) in_cluster[i] = true;
  for (std::size_t i = 0; i < sigma.size(); ++i) {
    if (in_cluster[i]) continue;
    map.p_W.push_back(sigma.position(i));
    map.rgb.push_back({185, 185, 185});
  }
  v.clouds.push_back(std::move(map));
  for (const RecognizedCluster& c : r.clusters) {
    ViewerPoints layer{
        "cluster_" + std::to_string(c.cluster) + " (" + c.category + ")", {}, {}, 0.004f, true};
    for (std::size_t i = 0; i < c.cloud.size(); ++i) {
      layer.p_W.push_back(c.cloud.position(i));
      layer.rgb.push_back(c.segmented ? rgb_of(c.cloud.label_set, c.cloud.labels[i])
                                      : std::array<std::uint8_t, 3>{120, 140, 170});
    }
    v.clouds.push_back(std::move(layer));
  }
  if (r.target >= 0) {
    const LabelSet& set = r.clusters[r.target].cloud.label_set;
    for (int l = 0; l < set.size(); ++l) v.legend.push_back({set.entries[l].name, rgb_of(set, l)});
  }
  // The best 30 candidates, and the chosen one when it ranks lower.
  v.gripper = r.gripper;
  const auto add_grasp = [&](std::size_t g) {
    ViewerGrasp vg;
    vg.X_WG = r.grasps[g].X_WG;
    vg.opening = std::clamp(r.grasps[g].diagnostics.opening, 1e-3, r.gripper.max_aperture);
    vg.score = r.grasps[g].score;
    vg.chosen = r.motion.found() && int(g) == r.motion.grasp;
    v.grasps.push_back(vg);
  };
  for (std::size_t g = 0; g < r.grasps.size() && g < 30; ++g) add_grasp(g);
  if (r.motion.found() && r.motion.grasp >= 30) add_grasp(std::size_t(r.motion.grasp));
  if (!r.robot.joints.empty()) {
    v.robot = &r.robot;
    const TimedTrajectory& t = r.motion.trajectory;
    if (r.motion.found() && !t.times.empty()) {
      // About 60 frames along the timed trajectory.
      const std::size_t step = std::max<std::size_t>(1, t.size() / 60);
      for (std::size_t k = 0; k < t.size(); k += step)
        v.path.push_back({t.times[k], link_poses(r.robot, t.positions[k], r.X_WB)});
      if ((t.size() - 1) % step != 0)
        v.path.push_back({t.times.back(), link_poses(r.robot, t.positions.back(), r.X_WB)});
    } else if (!r.start.empty()) {
      v.path.push_back({0.0, link_poses(r.robot, r.start, r.X_WB)});
    }
  }
  return v;
}

}  // namespace

std::string pipeline_time_table(const PipelineTimes& t) {
  std::string out;
  char line[96];
  for (const PipelineTimeRow& row : pipeline_time_rows()) {
    const bool planning = row.seconds == &PipelineTimes::planning;
    std::snprintf(line, sizeof line, "  %-18s %8.3f s%s\n", row.label, t.*row.seconds,
                  planning ? "   (clusters -> motion plan)" : "");
    out += line;
  }
  return out;
}

std::string pipeline_result_json(const PipelineResult& r, const PipelineOptions& o,
                                 const std::string& input) {
  nlohmann::json clusters = nlohmann::json::array();
  for (const RecognizedCluster& c : r.clusters) {
    nlohmann::json j = {{"name", "cluster_" + std::to_string(c.cluster)},
                        {"surfels", c.cloud.size()},
                        {"category", c.category},
                        {"task_score_ratio", c.task_score_ratio},
                        {"segmented", c.segmented}};
    if (c.segmented) j["part_points"] = c.part_points;
    if (c.truth_object >= 0) j["truth_object"] = c.truth_object;
    clusters.push_back(j);
  }
  nlohmann::json grasps = nlohmann::json::array();
  for (const GraspCandidate& g : r.grasps)
    grasps.push_back({{"X_WG", matrix_row_major(g.X_WG)},
                      {"width", g.width},
                      {"score", g.score},
                      {"opening", g.diagnostics.opening}});
  nlohmann::json attempts = nlohmann::json::array();
  for (const GraspAttempt& a : r.motion.attempts) {
    nlohmann::json attempt = {{"grasp", a.grasp}, {"outcome", a.outcome}};
    if (!a.detail.empty()) attempt["detail"] = a.detail;
    attempts.push_back(std::move(attempt));
  }
  nlohmann::json chosen = nullptr;
  if (r.target >= 0) {
    const RecognizedCluster& c = r.clusters[r.target];
    nlohmann::json parts = nlohmann::json::object();
    for (int l = 0; l < c.cloud.label_set.size(); ++l) {
      int n = 0;
      for (int x : c.cloud.labels) n += x == l;
      parts[c.cloud.label_set.entries[l].name] = n;
    }
    chosen = {{"cluster", "cluster_" + std::to_string(c.cluster)},
              {"category", c.category},
              {"parts", parts}};
    if (c.truth_object >= 0) chosen["truth_object"] = c.truth_object;
  }
  nlohmann::json motion = {{"found", r.motion.found()},
                           {"grasp", r.motion.grasp},
                           {"attempts", attempts},
                           {"waypoints", r.motion.waypoints},
                           {"duration_s", r.motion.trajectory.duration()}};
  nlohmann::json execution = nullptr;
  if (r.execution) {
    const ExecutionResult& e = *r.execution;
    execution = {
        {"success", e.success},
        {"failure_cause", e.success ? nlohmann::json(nullptr) : nlohmann::json(e.failure_cause)},
        {"detail", e.detail},
        {"grasped_object", e.grasped_object},
        {"part_points_touched", e.part_points_touched},
        {"object_points_touched", e.object_points_touched}};
  }
  nlohmann::json physics = nullptr;
  if (r.physics) {
    const PhysicsOutcome& p = *r.physics;
    nlohmann::json contacts = nlohmann::json::array();
    for (const ContactEvent& c : p.contacts)
      contacts.push_back({{"time_s", c.time_s}, {"phase", c.phase}, {"a", c.a}, {"b", c.b}});
    nlohmann::json frames = nlohmann::json::array();
    for (const std::filesystem::path& f : p.frames) frames.push_back(f.filename().string());
    physics = {{"engine", "mujoco"},
               {"success", p.success()},
               {"outcome", p.outcome},
               {"detail", p.detail},
               {"grasped_object", p.grasped_object},
               {"touched_parts", p.touched_parts},
               {"object_rise_m", p.object_rise_m},
               {"hand_rise_m", p.hand_rise_m},
               {"X_WO_final", matrix_row_major(p.X_WO_final)},
               {"collision_time_s", p.collision_time_s < 0 ? nlohmann::json(nullptr)
                                                           : nlohmann::json(p.collision_time_s)},
               {"simulated_s", p.simulated_s},
               {"wall_s", p.wall_s},
               {"real_time_factor", p.wall_s > 0 ? p.simulated_s / p.wall_s : 0.0},
               {"warnings", p.warnings},
               {"contacts", contacts},
               {"frames", frames}};
  }
  const nlohmann::json j = {
      {"partgrasp_version", std::string(version())},
      {"command", "plan"},
      {"input", input},
      {"task", {{"category", r.task.category}, {"part", r.task.part}}},
      {"success", r.success()},
      {"failure_cause", r.success() ? nlohmann::json(nullptr) : nlohmann::json(r.failure_cause)},
      {"detail", r.detail},
      {"parameters",
       {{"completeness", o.completeness},
        {"viewpoint_filter", o.perception.viewpoint_filter},
        {"known_category", o.known_category},
        {"part_vote_weight", o.part_vote_weight},
        {"search_device", std::string(to_string(o.categorize.device))},
        {"robot", o.robot},
        {"backend", o.backend}}},
      {"map_surfels", r.perception.map.cloud.size()},
      {"clusters", clusters},
      {"chosen_object", chosen},
      {"grasps", grasps},
      {"motion", motion},
      {"robot", {{"name", r.robot.name}, {"X_WB", matrix_row_major(r.X_WB)}, {"start", r.start}}},
      {"execution", execution},
      {"physics_success",
       r.physics ? nlohmann::json(r.physics->success()) : nlohmann::json(nullptr)},
      {"physics", physics},
      {"times_s", times_json(r.times)}};
  return j.dump(2) + "\n";
}

RgbImage render_target(const PipelineResult& r, int size) {
  if (r.target < 0) return RgbImage(size, size);
  PreviewOptions po;
  po.size = size;
  return render_preview(r.clusters[r.target].cloud, po);
}

RgbImage render_grasp(const PipelineResult& r, int size) {
  if (r.target < 0) return RgbImage(size, size);
  SurfelCloud scene = r.clusters[r.target].cloud;
  const GraspCandidate* g = shown_grasp(r);
  if (g != nullptr) {
    const int label = scene.label_set.add("gripper", 60, 60, 60);
    if (scene.labels.empty()) scene.labels.assign(scene.size(), -1);
    append(scene, gripper_surfels(r.gripper, g->diagnostics.opening, g->X_WG, 0.003, label));
  }
  PreviewOptions po;
  po.size = size;
  return render_preview(scene, po);
}

std::vector<std::filesystem::path> write_plan_outputs(const std::filesystem::path& dir,
                                                      const PipelineResult& r,
                                                      const PipelineOptions& o,
                                                      const std::string& input) {
  make_output_folder(dir);
  std::vector<std::filesystem::path> written;
  const std::string json = pipeline_result_json(r, o, input);
  write_atomically(dir / "plan.json", [&](std::ostream& f) { f << json; });
  written.push_back(dir / "plan.json");
  write_png(dir / "target.png", render_target(r));
  written.push_back(dir / "target.png");
  write_png(dir / "grasp.png", render_grasp(r));
  written.push_back(dir / "grasp.png");
  if (r.motion.found()) {
    write_trajectory_json(r.motion.trajectory, dir / "trajectory.json");
    write_trajectory_csv(r.motion.trajectory, dir / "trajectory.csv");
    written.push_back(dir / "trajectory.json");
    written.push_back(dir / "trajectory.csv");
  }
  if (r.physics && !r.physics->frames.empty()) {
    // Eight frames spread over the run, from the approach to the end of the hold.
    const std::vector<std::filesystem::path>& f = r.physics->frames;
    std::vector<RgbImage> strip;
    const std::size_t n = std::min<std::size_t>(8, f.size());
    for (std::size_t i = 0; i < n; ++i)
      strip.push_back(read_png(f[n == 1 ? 0 : i * (f.size() - 1) / (n - 1)]));
    write_png(dir / "physics.png", contact_sheet(strip, 4));
    written.push_back(dir / "physics.png");
  }
  if (viewer_available()) {
    ViewerScene scene = make_viewer_scene(r);
    if (r.physics && !r.physics->frames.empty())
      scene.images.push_back({"MuJoCo: " + r.physics->outcome + " - " + r.physics->detail,
                              read_file_bytes(dir / "physics.png")});
    write_viewer_page(dir / "plan.html", scene);
    written.push_back(dir / "plan.html");
  }
  return written;
}

}  // namespace partgrasp
