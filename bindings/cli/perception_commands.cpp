#include "perception_commands.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "partgrasp/engine/atomic_file.hpp"
#include "partgrasp/engine/cloud_io.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/image_io.hpp"
#include "partgrasp/engine/projector.hpp"
#include "partgrasp/engine/stopwatch.hpp"
#include "partgrasp/pipeline/eval/scan_eval.hpp"
#include "partgrasp/pipeline/perception/perceive.hpp"
#include "partgrasp/pipeline/recognition/categorizer.hpp"
#include "partgrasp/pipeline/recognition/part_dataset.hpp"
#include "partgrasp/pipeline/recognition/segmenter.hpp"
#include "partgrasp/pipeline/recognition/test_views.hpp"
#include "partgrasp/pipeline/scan/depth_folder.hpp"
#include "partgrasp/pipeline/scan/scan_path.hpp"
#include "partgrasp/pipeline/scan/scan_simulator.hpp"
#include "partgrasp/pipeline/synth/scene.hpp"
#include "partgrasp/pipeline/version.hpp"
#include "recognition_args.hpp"

namespace fs = std::filesystem;

namespace partgrasp::cli {

struct PerceptionCommands::State {
  CLI::App* perceive = nullptr;
  CLI::App* eval_scans = nullptr;
  CLI::App* eval = nullptr;

  // perceive
  std::string scene, frames, cloud, poses, out, dataset;
  double completeness = 1.0;
  bool no_filter = false, ideal = false, save_frames = false;
  std::uint64_t sensor_seed = 0;
  QueryArgs query;

  // eval scans
  int scenes = 5, objects = 2, train_per_category = 10;
  std::uint64_t seed = 0;
  std::vector<std::string> categories;
  std::string json, markdown;
  ParamArgs params;
  QueryArgs eval_query;
};

namespace {

// A contact sheet of the cluster seen from every view of A: accepted views (B) black on white,
// rejected ones light grey.
RgbImage view_sheet(const PerceivedObject& object, const BishPaParams& params) {
  const std::vector<Camera> cameras = make_param_views(object.cloud, params);
  ProjectOptions po;
  po.back_face_culling = true;
  const ImageBatch batch = make_projector("cpu")->project(object.cloud, cameras, po);
  std::vector<RgbImage> images;
  for (int v = 0; v < batch.views; ++v) {
    RgbImage img = color_view(batch, v, ViewColoring::mask);
    if (object.views.reason[v] != ViewRejection::accepted)
      for (std::uint8_t& b : img.rgb) b = b == 0 ? 200 : b;
    images.push_back(std::move(img));
  }
  return contact_sheet(images, 8);
}

int run_perceive(const PerceptionCommands::State& s) {
  const auto t_start = std::chrono::steady_clock::now();
  const int inputs = !s.scene.empty() + !s.frames.empty() + !s.cloud.empty();
  if (inputs != 1)
    throw InvalidInput("perceive: give exactly one of --scene, --frames and --cloud");
  std::optional<PartDataset> dataset;
  if (!s.dataset.empty()) dataset = load_part_dataset(s.dataset);
  const BishPaParams params = dataset ? dataset->params : bish_pa_params("P1");
  PerceptionOptions options;
  options.viewpoint_filter = !s.no_filter;

  std::vector<DepthFrame> frames;
  std::optional<Scene> scene;
  double scan_s = 0;
  if (!s.scene.empty()) {
    scene = read_scene_file(s.scene);
    DepthSensor sensor;
    sensor.ideal = s.ideal;
    sensor.seed = s.sensor_seed;
    const auto t0 = std::chrono::steady_clock::now();
    frames = simulate_scene_scan(*scene, fs::path(s.scene).parent_path(), sensor, s.completeness);
    scan_s = seconds_since(t0);
    options.octree.workspace_W = table_workspace(scene->table);
  } else if (!s.frames.empty()) {
    frames = read_depth_folder(s.frames);
    frames.resize(truncated_count(frames.size(), s.completeness));
  }

  Perception p;
  if (!s.cloud.empty()) {
    const std::vector<Eigen::Isometry3f> poses = s.poses.empty()
                                                     ? std::vector<Eigen::Isometry3f>{}
                                                     : read_scan_poses(s.poses, s.completeness);
    p = perceive_cloud(read_cloud(s.cloud), poses, params, options);
  } else {
    p = perceive(frames, params, options);
  }

  const fs::path out(s.out);
  make_output_folder(out);
  write_cloud(p.map.cloud, out / "map.ply");
  write_cloud(p.map.cloud, out / "map.pcd");
  if (p.octree) p.octree->write_bt(out / "octree.bt");
  if (s.save_frames && !frames.empty()) write_depth_folder(out / "frames", frames);

  nlohmann::json objects = nlohmann::json::array();
  std::printf("%-8s %8s %10s %10s %-12s %-10s\n", "cluster", "surfels", "views B/A", "truth",
              "category", "parts");
  for (std::size_t c = 0; c < p.objects.size(); ++c) {
    const PerceivedObject& object = p.objects[c];
    const std::string name = "cluster_" + std::to_string(c);
    nlohmann::json j = {{"name", name},
                        {"surfels", object.cloud.size()},
                        {"accepted_views", object.views.accepted},
                        {"rejected_views", object.views.rejected}};
    std::vector<std::string> reasons;
    for (ViewRejection r : object.views.reason) reasons.emplace_back(to_string(r));
    j["view_reasons"] = reasons;
    std::string truth = "-";
    if (scene && object.truth_object >= 0) {
      truth = scene->objects[object.truth_object].name;
      j["truth"] = {{"object", truth}, {"fraction", object.truth_fraction}};
    }
    SurfelCloud cloud = object.cloud;
    std::string category = "-", parts;
    if (dataset) {
      const std::vector<int> keep = object.views.recognition_views();
      j["recognized_with_all_views"] = object.views.accepted.empty();
      const TestViews views =
          make_partial_test_views(cloud, dataset->params, keep, s.query.backend);
      const Categorization cat = categorize(*dataset, views, s.query.categorize());
      const Segmentation seg = segment(*dataset, cat.category, cloud, views, s.query.segment());
      const DatasetCategory& dc = dataset->categories[cat.category];
      category = dc.name;
      apply_segmentation(cloud, seg, dc);
      std::vector<std::int64_t> counts(dc.labels.size(), 0);
      for (int l : seg.labels)
        if (l >= 0) ++counts[l];
      nlohmann::json part_counts = nlohmann::json::object();
      for (std::size_t l = 0; l < counts.size(); ++l) {
        part_counts[dc.labels[l]] = counts[l];
        parts += (parts.empty() ? "" : " ") + dc.labels[l] + ":" + std::to_string(counts[l]);
      }
      j["category"] = category;
      j["part_points"] = part_counts;
    }
    write_cloud(cloud, out / (name + ".ply"));
    write_cloud(cloud, out / (name + ".pcd"));
    write_png(out / (name + "_views.png"), view_sheet(object, params));
    std::printf("%-8s %8zu %6zu/%-3zu %10s %-12s %s\n", name.c_str(), object.cloud.size(),
                object.views.accepted.size(), object.views.reason.size(), truth.c_str(),
                category.c_str(), parts.c_str());
    objects.push_back(j);
  }
  const double total_s = seconds_since(t_start);
  nlohmann::json report = {
      {"partgrasp_version", std::string(version())},
      {"command", "perceive"},
      {"input", !s.scene.empty()    ? s.scene
                : !s.frames.empty() ? s.frames
                                    : s.cloud},
      {"completeness", s.completeness},
      {"viewpoint_filter", !s.no_filter},
      {"frames", frames.size()},
      {"map_surfels", p.map.cloud.size()},
      {"table",
       {{"normal",
         {p.table.plane.normal_W.x(), p.table.plane.normal_W.y(), p.table.plane.normal_W.z()}},
        {"offset", p.table.plane.offset},
        {"inliers", p.table.inliers.size()},
        {"sigma", p.table_sigma},
        {"objects_min_height", p.objects_min_height}}},
      {"objects", objects},
      {"times_s",
       {{"scan_simulation", scan_s},
        {"fusion", p.times.fusion},
        {"octree", p.times.octree},
        {"clusters", p.times.clusters},
        {"viewpoint_filter", p.times.viewpoint_filter},
        {"occluder_scene", p.times.occluders},
        {"total", total_s}}}};
  if (p.octree) {
    const OccupancyCounts counts = p.octree->counts();
    report["octree"] = {{"resolution", p.octree->resolution()},
                        {"occupied_voxels", counts.occupied},
                        {"free_voxels", counts.free}};
  }
  write_atomically(out / "perceive.json", [&](std::ostream& f) { f << report.dump(2) << "\n"; });
  std::printf(
      "%zu frames -> %zu surfels, %zu clusters; fusion %.3f s, octree %.3f s, clusters "
      "%.3f s, viewpoint filter %.4f s; wrote %s\n",
      frames.size(), p.map.cloud.size(), p.objects.size(), p.times.fusion, p.times.octree,
      p.times.clusters, p.times.viewpoint_filter, out.string().c_str());
  return 0;
}

int run_eval_scans(const PerceptionCommands::State& s) {
  ScanEvalOptions o;
  set_recognition_options(s.params.params(), s.eval_query, o);
  o.scenes = s.scenes;
  o.seed = s.seed;
  o.objects_per_scene = s.objects;
  o.categories = s.categories;
  o.train_per_category = s.train_per_category;
  o.progress = progress_line("scenes");
  const ScanEvalResult r = evaluate_scans(o);
  write_eval_outputs(s.json, s.markdown, scan_eval_json(o, r), scan_eval_markdown(o, r));
  return 0;
}

}  // namespace

PerceptionCommands::PerceptionCommands() : state_(std::make_unique<State>()) {}
PerceptionCommands::~PerceptionCommands() = default;

void PerceptionCommands::add_to(CLI::App& app) {
  State& s = *state_;
  s.perceive = app.add_subcommand(
      "perceive",
      "Scan a scene (or read recorded depth or a cloud), fuse a surfel map and an octree, find "
      "the table and the objects, and filter each object's views by the scan path");
  s.perceive->add_option("--scene", s.scene, "A scene file: its scan is simulated");
  s.perceive->add_option(
      "--frames", s.frames,
      "A recorded depth folder (TUM layout: depth/, depth.txt, groundtruth.txt)");
  s.perceive->add_option("--cloud", s.cloud,
                         "A ready scene cloud (.pcd, .ply): no fusion, no octree");
  s.perceive->add_option("--poses", s.poses,
                         "With --cloud: the scan path (pose file) for the filter");
  s.perceive
      ->add_option("--completeness", s.completeness, "Use the first fraction of the scan path")
      ->check(CLI::Range(1e-6, 1.0))
      ->capture_default_str();
  s.perceive->add_flag("--no-filter", s.no_filter, "Keep every virtual view (no viewpoint filter)");
  s.perceive->add_flag("--ideal", s.ideal,
                       "Simulated sensor without noise, dropout or quantisation");
  s.perceive->add_option("--sensor-seed", s.sensor_seed, "Seed of the simulated sensor's noise")
      ->capture_default_str();
  s.perceive->add_flag("--save-frames", s.save_frames,
                       "Also write the depth frames (TUM layout) to OUT/frames");
  s.perceive->add_option("--dataset", s.dataset, "Also categorise and segment every cluster");
  s.perceive->add_option("--out", s.out, "Output folder")->required();
  s.query.add_to(s.perceive);

  // `eval` belongs to the recognition commands; add `eval scans` to it.
  s.eval = app.get_subcommand("eval");
  s.eval_scans = s.eval->add_subcommand(
      "scans", "Simulated scans of generated scenes at 25/50/75/100 % completeness, filter on/off");
  s.eval_scans->add_option("--scenes", s.scenes)->check(CLI::PositiveNumber)->capture_default_str();
  s.eval_scans->add_option("--seed", s.seed, "Scene i is composed with seed + i")
      ->capture_default_str();
  s.eval_scans->add_option("--objects", s.objects, "Objects per scene")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  s.eval_scans->add_option("--categories", s.categories, "Families (default all)")->delimiter(',');
  s.eval_scans->add_option("--train-per-category", s.train_per_category)
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  s.eval_scans->add_option("--json", s.json, "Write the result as JSON");
  s.eval_scans->add_option("--markdown", s.markdown, "Write the Markdown table to this file too");
  s.params.add_to(s.eval_scans);
  s.eval_query.add_to(s.eval_scans);
}

int PerceptionCommands::run() {
  const State& s = *state_;
  if (s.perceive->parsed()) return run_perceive(s);
  if (s.eval_scans->parsed()) return run_eval_scans(s);
  return -1;
}

}  // namespace partgrasp::cli
