#include "partgrasp/pipeline/eval/grasp_eval.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/random.hpp"
#include "partgrasp/engine/stopwatch.hpp"
#include "partgrasp/pipeline/eval/recognition_eval.hpp"
#include "partgrasp/pipeline/plan/physics_check.hpp"
#include "partgrasp/pipeline/recognition/bish_pa_params.hpp"
#include "partgrasp/pipeline/scan/scan_path.hpp"
#include "partgrasp/pipeline/scan/scan_simulator.hpp"
#include "partgrasp/pipeline/synth/object_families.hpp"
#include "partgrasp/pipeline/synth/scene_composer.hpp"
#include "partgrasp/pipeline/synth/synth_dataset.hpp"
#include "partgrasp/pipeline/version.hpp"

namespace partgrasp {

namespace {

void check_options(const GraspEvalOptions& o) {
  if (o.tasks.empty() || o.completeness.empty() || o.viewpoint_filter.empty())
    throw InvalidInput(
        "eval grasps: tasks, completeness levels and filter settings must not be empty");
  if (o.scenes_per_task < 1 || o.train_per_category < 1)
    throw InvalidInput("eval grasps: scenes_per_task and train_per_category must be >= 1");
  const std::vector<std::string> families = synth_categories();
  for (const GraspTask& t : o.tasks) {
    if (std::find(families.begin(), families.end(), t.category) == families.end())
      throw InvalidInput("eval grasps: task '" + t.category + ":" + t.part +
                         "': not a generated family");
    const std::vector<std::string> parts = synth_parts(t.category);
    if (std::find(parts.begin(), parts.end(), t.part) == parts.end())
      throw InvalidInput("eval grasps: task '" + t.category + ":" + t.part + "': family '" +
                         t.category + "' has no part '" + t.part + "'");
  }
  for (double c : o.completeness)
    if (!(c > 0 && c <= 1)) throw InvalidInput("eval grasps: completeness must be in (0, 1]");
}

// The trials' groups in a fixed order: (completeness, filter) as given.
struct Group {
  double completeness;
  bool filter;
  std::vector<const GraspTrial*> members;
  int successes = 0;
  std::map<std::string, int> failures;
  int physics_trials = 0, physics_successes = 0;  // trials the physics check ran on
  std::map<std::string, int> physics_outcomes;
};
std::vector<Group> groups(const GraspEvalOptions& o, const GraspEvalResult& r) {
  std::vector<Group> out;
  for (bool f : o.viewpoint_filter)
    for (double c : o.completeness) out.push_back({c, f, {}, 0, {}, 0, 0, {}});
  for (const GraspTrial& t : r.trials)
    for (Group& g : out)
      if (g.completeness == t.completeness && g.filter == t.viewpoint_filter) {
        g.members.push_back(&t);
        if (t.success)
          ++g.successes;
        else
          ++g.failures[t.failure_cause];
        if (t.physics) {
          ++g.physics_trials;
          g.physics_successes += t.physics->success();
          ++g.physics_outcomes[t.physics->outcome];
        }
      }
  return out;
}

// The physics options of one trial: frames (when asked for) in a folder of their own,
// "<category>_scene<k>_<completeness %>_filter-on|off".
MujocoOptions trial_physics_options(const GraspEvalOptions& o, const GraspTrial& t) {
  MujocoOptions mo = o.physics_options;
  if (!mo.frames_dir.empty())
    mo.frames_dir /= t.category + "_scene" + std::to_string(t.scene) + "_" +
                     std::to_string(int(std::lround(100 * t.completeness))) + "_filter-" +
                     (t.viewpoint_filter ? "on" : "off");
  return mo;
}

std::vector<std::string> causes(const GraspEvalResult& r) {
  std::vector<std::string> out;
  for (const GraspTrial& t : r.trials)
    if (!t.success && std::find(out.begin(), out.end(), t.failure_cause) == out.end())
      out.push_back(t.failure_cause);
  std::sort(out.begin(), out.end());
  return out;
}

nlohmann::json stage_medians(const std::vector<const GraspTrial*>& trials) {
  nlohmann::json j = nlohmann::json::object();
  for (const PipelineTimeRow& row : pipeline_time_rows()) {
    std::vector<double> v;
    for (const GraspTrial* t : trials) v.push_back(t->times.*row.seconds);
    j[row.key] = v.empty() ? 0.0 : percentile(v, 0.5);
  }
  return j;
}

std::string percent_label(double c) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%g%%", c * 100);
  return buf;
}

}  // namespace

GraspEvalResult evaluate_grasps(const GraspEvalOptions& options) {
  check_options(options);
  GraspEvalResult result;
  const auto t0 = std::chrono::steady_clock::now();
  const BishPaParams params = bish_pa_params(options.params);
  const std::vector<std::string> families = synth_categories();
  const PartDataset dataset =
      build_part_dataset(synth_clouds(families, 0, options.train_per_category, params), params);
  result.dataset_s = seconds_since(t0);

  const int total = int(options.tasks.size()) * options.scenes_per_task *
                    int(options.completeness.size() * options.viewpoint_filter.size());
  int done = 0;
  for (std::size_t ti = 0; ti < options.tasks.size(); ++ti) {
    const GraspTask& task = options.tasks[ti];
    std::vector<std::string> others;
    for (const std::string& f : families)
      if (f != task.category) others.push_back(f);
    for (int s = 0; s < options.scenes_per_task; ++s) {
      // The scene: the task's family and another one, both at unseen seeds.
      SplitMix64 rng(options.seed, 0x6A5000 + ti * 1000 + s);
      ComposeOptions co;
      co.object_count = 2;
      co.seed = rng.next();
      const std::string other = others[rng.next() % others.size()];
      co.categories = {task.category, other};
      const Scene scene = compose_scene(co);
      // One scan and one ground truth per scene: a shorter scan is the full one's first frames
      // (each frame's noise depends only on its index), so every level plans on a prefix.
      const auto t_scan = std::chrono::steady_clock::now();
      const std::vector<DepthFrame> frames =
          simulate_scene_scan(scene, ".", options.pipeline.sensor, 1.0);
      const double scan_s = seconds_since(t_scan);
      const std::vector<TruthObject> truth = scene_truth_objects(scene, ".");
      for (bool filter : options.viewpoint_filter) {
        for (double completeness : options.completeness) {
          PipelineOptions po = options.pipeline;
          po.completeness = completeness;
          po.perception.viewpoint_filter = filter;
          po.progress = nullptr;
          PipelineResult r = Pipeline(dataset, po).run(frames, task, truth, scene.table);
          // The scan's time, for the frames this trial used.
          r.times.scan =
              scan_s * double(truncated_count(frames.size(), completeness)) / double(frames.size());
          r.times.total += r.times.scan;
          GraspTrial t;
          t.category = task.category;
          t.part = task.part;
          t.scene = s;
          t.scene_seed = co.seed;
          t.other_category = other;
          t.completeness = completeness;
          t.viewpoint_filter = filter;
          t.success = r.success();
          t.failure_cause = r.failure_cause;
          t.detail = r.detail;
          t.times = r.times;
          if (options.physics)
            t.physics = physics_check(r, scene, ".", trial_physics_options(options, t));
          result.trials.push_back(std::move(t));
          if (options.progress) options.progress(++done, total);
        }
      }
    }
  }
  result.seconds = seconds_since(t0);
  return result;
}

std::string grasp_eval_json(const GraspEvalOptions& o, const GraspEvalResult& r) {
  nlohmann::json trials = nlohmann::json::array();
  std::vector<const GraspTrial*> all;
  const nlohmann::json null = nullptr;
  for (const GraspTrial& t : r.trials) {
    all.push_back(&t);
    const PhysicsOutcome* p =
        t.physics ? &*t.physics : nullptr;  // null fields where it did not run
    trials.push_back({{"category", t.category},
                      {"part", t.part},
                      {"scene", t.scene},
                      {"scene_seed", t.scene_seed},
                      {"other_category", t.other_category},
                      {"completeness", t.completeness},
                      {"viewpoint_filter", t.viewpoint_filter},
                      {"success", t.success},
                      {"failure_cause", t.success ? null : nlohmann::json(t.failure_cause)},
                      {"detail", t.detail},
                      {"physics_success", p ? nlohmann::json(p->success()) : null},
                      {"physics_outcome", p ? nlohmann::json(p->outcome) : null},
                      {"physics_detail", p ? nlohmann::json(p->detail) : null},
                      {"physics_wall_s", p ? nlohmann::json(p->wall_s) : null},
                      {"physics_object_rise_m", p ? nlohmann::json(p->object_rise_m) : null},
                      {"planning_time_s", t.times.planning},
                      {"total_time_s", t.times.total}});
  }
  nlohmann::json summary = nlohmann::json::array();
  for (const Group& g : groups(o, r)) {
    nlohmann::json f = nlohmann::json::object();
    for (const auto& [cause, n] : g.failures) f[cause] = n;
    summary.push_back({{"completeness", g.completeness},
                       {"viewpoint_filter", g.filter},
                       {"trials", g.members.size()},
                       {"successes", g.successes},
                       {"failures", f},
                       {"physics_trials", g.physics_trials},
                       {"physics_successes", g.physics_successes},
                       {"physics_outcomes", g.physics_outcomes},
                       {"stage_medians_s", stage_medians(g.members)}});
  }
  nlohmann::json tasks = nlohmann::json::array();
  for (const GraspTask& t : o.tasks) tasks.push_back(t.category + ":" + t.part);
  const nlohmann::json j = {
      {"partgrasp_version", std::string(version())},
      {"command", "eval grasps"},
      {"parameters",
       {{"tasks", tasks},
        {"scenes_per_task", o.scenes_per_task},
        {"completeness", o.completeness},
        {"viewpoint_filter", o.viewpoint_filter},
        {"seed", o.seed},
        {"train_per_category", o.train_per_category},
        {"params", o.params},
        {"part_vote_weight", o.pipeline.part_vote_weight},
        {"search_device", std::string(to_string(o.pipeline.categorize.device))},
        {"executor", o.physics ? "mujoco" : "paper"}}},
      {"trials", trials},
      {"summary", summary},
      {"stage_medians_s", stage_medians(all)},
      {"times_s", {{"dataset", r.dataset_s}, {"total", r.seconds}}}};
  return j.dump(2) + "\n";
}

std::string grasp_eval_markdown(const GraspEvalOptions& o, const GraspEvalResult& r) {
  std::ostringstream md;
  const std::vector<std::string> cs = causes(r);
  md << "| filter | completeness | trials | successes |";
  for (const std::string& c : cs) md << " " << c << " |";
  if (o.physics) md << " physics successes | physics outcomes |";
  md << "\n|---|---|---|---|";
  for (std::size_t i = 0; i < cs.size() + (o.physics ? 2 : 0); ++i) md << "---|";
  md << "\n";
  for (const Group& g : groups(o, r)) {
    md << "| " << (g.filter ? "on" : "off") << " | " << percent_label(g.completeness) << " | "
       << g.members.size() << " | " << g.successes << " |";
    for (const std::string& c : cs) {
      const auto it = g.failures.find(c);
      md << " " << (it == g.failures.end() ? 0 : it->second) << " |";
    }
    if (o.physics) {
      md << " " << g.physics_successes << " of " << g.physics_trials << " |";
      std::string sep = " ";
      for (const auto& [outcome, n] : g.physics_outcomes)
        md << sep << outcome << " " << n, sep = ", ";
      md << " |";
    }
    md << "\n";
  }
  std::vector<double> planning;
  for (const GraspTrial& t : r.trials) planning.push_back(t.times.planning);
  char buf[128];
  std::snprintf(buf, sizeof buf,
                "\nPlanning (clusters to motion plan): median %.3f s over %zu trials.\n",
                planning.empty() ? 0.0 : percentile(planning, 0.5), planning.size());
  md << buf;
  return md.str();
}

RgbImage grasp_eval_plot(const GraspEvalOptions& o, const GraspEvalResult& r) {
  const std::vector<Group> gs = groups(o, r);
  const std::vector<std::string> cs = causes(r);
  int max_n = 1;
  for (const Group& g : gs) max_n = std::max(max_n, int(g.members.size()));
  const int width = 120 + 70 * int(gs.size()) + 220, height = 420;
  const int left = 60, bottom = 360, top = 40, bar = 40, step = 70;
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Scalar ink(40, 40, 40);
  // Colours (BGR): success green, then one per failure cause.
  const std::vector<cv::Scalar> palette = {{60, 160, 60},  {60, 60, 220},  {0, 160, 240},
                                           {200, 120, 40}, {160, 60, 160}, {120, 120, 120},
                                           {40, 200, 200}};
  auto y_of = [&](double n) { return int(bottom - (bottom - top) * n / max_n); };
  cv::line(img, {left, top}, {left, bottom}, ink, 1);
  cv::line(img, {left, bottom}, {left + step * int(gs.size()) + 20, bottom}, ink, 1);
  for (int k = 0; k <= max_n; k += std::max(1, max_n / 6)) {
    cv::putText(img, std::to_string(k), {left - 30, y_of(k) + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
                ink, 1, cv::LINE_AA);
    cv::line(img, {left - 4, y_of(k)}, {left, y_of(k)}, ink, 1);
  }
  for (std::size_t i = 0; i < gs.size(); ++i) {
    const int x = left + 20 + step * int(i);
    double base = 0;
    auto stack = [&](int n, const cv::Scalar& colour) {
      if (n <= 0) return;
      cv::rectangle(img, cv::Point(x, y_of(base + n)), cv::Point(x + bar, y_of(base)), colour,
                    cv::FILLED);
      base += n;
    };
    stack(gs[i].successes, palette[0]);
    for (std::size_t c = 0; c < cs.size(); ++c) {
      const auto it = gs[i].failures.find(cs[c]);
      stack(it == gs[i].failures.end() ? 0 : it->second, palette[1 + c % (palette.size() - 1)]);
    }
    cv::putText(img, percent_label(gs[i].completeness), {x, bottom + 16}, cv::FONT_HERSHEY_SIMPLEX,
                0.4, ink, 1, cv::LINE_AA);
    cv::putText(img, gs[i].filter ? "filter" : "no filter", {x - 6, bottom + 32},
                cv::FONT_HERSHEY_SIMPLEX, 0.35, ink, 1, cv::LINE_AA);
  }
  cv::putText(img, "grasp trials: successes and failures by cause", {left, 24},
              cv::FONT_HERSHEY_SIMPLEX, 0.55, ink, 1, cv::LINE_AA);
  const int lx = left + step * int(gs.size()) + 40;
  std::vector<std::string> legend = {"success"};
  legend.insert(legend.end(), cs.begin(), cs.end());
  for (std::size_t k = 0; k < legend.size(); ++k) {
    const int y = top + 20 + 22 * int(k);
    cv::rectangle(img, cv::Point(lx, y - 10), cv::Point(lx + 14, y + 4),
                  k == 0 ? palette[0] : palette[1 + (k - 1) % (palette.size() - 1)], cv::FILLED);
    cv::putText(img, legend[k], {lx + 20, y + 2}, cv::FONT_HERSHEY_SIMPLEX, 0.45, ink, 1,
                cv::LINE_AA);
  }
  RgbImage out(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const cv::Vec3b& p = img.at<cv::Vec3b>(y, x);
      std::uint8_t* q = out.at(y, x);
      q[0] = p[2];
      q[1] = p[1];
      q[2] = p[0];
    }
  return out;
}

}  // namespace partgrasp
