#include "recognize_command.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include <nlohmann/json.hpp>

#include "partgrasp/engine/atomic_file.hpp"
#include "partgrasp/engine/cloud_io.hpp"
#include "partgrasp/engine/image_io.hpp"
#include "partgrasp/engine/preview.hpp"
#include "partgrasp/engine/stopwatch.hpp"
#include "partgrasp/pipeline/eval/recognition_eval.hpp"
#include "partgrasp/pipeline/recognition/part_dataset.hpp"
#include "partgrasp/pipeline/synth/scene.hpp"
#include "partgrasp/pipeline/synth/synth_dataset.hpp"
#include "partgrasp/pipeline/version.hpp"
#include "recognition_args.hpp"

namespace fs = std::filesystem;

namespace partgrasp::cli {

struct RecognizeCommand::State {
  CLI::App* app = nullptr;
  std::string scene, dataset, out;
  QueryArgs query;
};

namespace {

// Appends `part`'s surfels to `scene`, labelled label_of(j): an index into the scene's part
// names, or -1.
template <typename LabelOf>
void append(SurfelCloud& scene, const SurfelCloud& part, LabelOf label_of) {
  scene.positions.insert(scene.positions.end(), part.positions.begin(), part.positions.end());
  scene.normals.insert(scene.normals.end(), part.normals.begin(), part.normals.end());
  scene.radii.insert(scene.radii.end(), part.radii.begin(), part.radii.end());
  for (std::size_t j = 0; j < part.size(); ++j) scene.labels.push_back(label_of(j));
}

int run_recognize(const RecognizeCommand::State& s) {
  const auto t0 = std::chrono::steady_clock::now();
  const PartDataset dataset = load_part_dataset(s.dataset);
  const Scene scene = read_scene_file(s.scene);
  const std::vector<LabelledCloud> objects =
      scene_object_clouds(scene, fs::path(s.scene).parent_path(), dataset.params);
  RecognitionEvalOptions o;
  set_recognition_options(dataset.params, s.query, o);

  // One label set by part name across all objects, so "handle" has one colour in the pictures.
  SurfelCloud truth, predicted;
  LabelSet parts;
  auto part_index = [&](const std::string& name) {
    const int i = parts.find(name);
    return i >= 0 ? i : parts.add(name);
  };
  nlohmann::json results = nlohmann::json::array();
  std::int64_t points = 0, correct_points = 0;
  int correct = 0;
  std::printf("%-12s %-10s %-10s %8s %8s %8s\n", "object", "category", "predicted", "points",
              "segm. %", "time s");
  for (const LabelledCloud& object : objects) {
    std::vector<int> labels;
    const EvalCloudResult r = recognize_and_score(dataset, object, o, &labels);
    const auto& predicted_parts = dataset.categories[dataset.find_category(r.predicted)].labels;
    append(truth, object.cloud,
           [&](std::size_t j) { return part_index(object.label_names[object.cloud.labels[j]]); });
    append(predicted, object.cloud, [&](std::size_t j) {
      return labels[j] < 0 ? -1 : part_index(predicted_parts[labels[j]]);
    });
    const bool right = r.predicted == r.category;
    correct += right;
    points += r.points;
    correct_points += r.correct_points;
    const double accuracy =
        100.0 * double(r.correct_points) / double(std::max<std::int64_t>(1, r.points));
    std::printf("%-12s %-10s %-10s %8lld %8.1f %8.3f\n", r.name.c_str(), r.category.c_str(),
                r.predicted.c_str(), static_cast<long long>(r.points), accuracy, r.total_s);
    results.push_back({{"object", r.name},
                       {"category", r.category},
                       {"predicted", r.predicted},
                       {"points", r.points},
                       {"correct_points", r.correct_points},
                       {"segmentation_accuracy", accuracy},
                       {"times_s",
                        {{"project", r.project_s},
                         {"categorize", r.categorize_s},
                         {"segment", r.segment_s},
                         {"total", r.total_s}}}});
  }
  truth.label_set = predicted.label_set = parts;
  const double total_s = seconds_since(t0);
  std::printf(
      "%d of %zu objects categorised right; %.2f %% of their points labelled right; %.2f s\n",
      correct, objects.size(),
      100.0 * double(correct_points) / double(std::max<std::int64_t>(1, points)), total_s);

  if (!s.out.empty() && !objects.empty()) {
    const fs::path out(s.out);
    make_output_folder(out);
    write_cloud(predicted, out / "recognized.ply");
    write_cloud(predicted, out / "recognized.pcd");
    // Truth beside prediction, from the same camera.
    PreviewOptions po;
    po.size = 512;
    const Camera camera = preview_camera(truth, po);
    const RgbImage pictures[] = {render_preview(truth, camera), render_preview(predicted, camera)};
    write_png(out / "truth_vs_recognized.png", contact_sheet(pictures, 2));
    nlohmann::json j = {{"partgrasp_version", std::string(version())},
                        {"command", "recognize"},
                        {"scene", s.scene},
                        {"dataset", s.dataset},
                        {"parameters", nlohmann::json::parse(to_json(dataset.params))},
                        {"objects", results},
                        {"categorization_accuracy", 100.0 * correct / double(objects.size())},
                        {"segmentation_accuracy", 100.0 * double(correct_points) /
                                                      double(std::max<std::int64_t>(1, points))},
                        {"total_s", total_s}};
    write_atomically(out / "recognize.json", [&](std::ostream& f) { f << j.dump(2) << "\n"; });
    std::cout << "wrote recognized.ply, recognized.pcd, truth_vs_recognized.png and "
                 "recognize.json to "
              << out.string() << "\n";
  }
  return 0;
}

}  // namespace

RecognizeCommand::RecognizeCommand() : state_(std::make_unique<State>()) {}
RecognizeCommand::~RecognizeCommand() = default;

void RecognizeCommand::add_to(CLI::App& app) {
  State& s = *state_;
  s.app = app.add_subcommand(
      "recognize",
      "Categorise and segment every object of a scene file (each object's complete cloud, "
      "as a full scan would give it), against its ground truth");
  s.app->add_option("scene", s.scene, "The scene file (partgrasp synth scene)")->required();
  s.app->add_option("--dataset", s.dataset, "The part dataset file")->required();
  s.app->add_option("--out", s.out,
                    "Write the labelled scene cloud (PLY, PCD), a truth-vs-recognised PNG and "
                    "JSON here");
  s.query.add_to(s.app);
}

int RecognizeCommand::run() {
  if (!state_->app->parsed()) return -1;
  return run_recognize(*state_);
}

}  // namespace partgrasp::cli
