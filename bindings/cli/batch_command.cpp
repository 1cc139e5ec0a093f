#include "batch_command.hpp"

#include <cstdio>
#include <iostream>

#include <unistd.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/process_memory.hpp"
#include "partgrasp/engine/threads.hpp"
#include "partgrasp/pipeline/batch/batch_run.hpp"
#include "recognition_args.hpp"

namespace partgrasp::cli {

struct BatchCommand::State {
  CLI::App* batch = nullptr;
  CLI::App* categorize = nullptr;
  CLI::App* segment = nullptr;
  CLI::App* plan = nullptr;
  std::string dataset, out, shard, category, task;
  std::vector<std::string> inputs;
  bool resume = false, no_filter = false;
  int threads = -1;
  double completeness = 1.0;
  QueryArgs query;
};

namespace {

// "I/N" -> (I, N).
std::pair<int, int> parse_shard(const std::string& text) {
  int i = -1, n = -1;
  char slash = 0;
  std::size_t used = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%zn", &i, &slash, &n, &used) != 3 || slash != '/' ||
      used != text.size() || n < 1 || i < 0 || i >= n)
    throw InvalidInput("--shard '" + text + "': expected I/N with 0 <= I < N, e.g. 0/4");
  return {i, n};
}

// "\r12 / 100 inputs, 1 failed, 3.2 per s, ETA 28 s" on a terminal; nothing otherwise.
std::function<void(const BatchProgress&)> batch_progress() {
  if (!isatty(STDERR_FILENO)) return {};
  return [](const BatchProgress& p) {
    const int run = p.done - p.resumed;  // the rate counts the inputs that ran, not the skipped
    const double rate = p.elapsed_s > 0 ? run / p.elapsed_s : 0;
    const double eta = rate > 0 ? (p.total - p.done) / rate : 0;
    std::fprintf(stderr, "\r\033[K%d / %d inputs, %d failed, %.2f per s, ETA %.0f s", p.done,
                 p.total, p.failed, rate, eta);
    if (p.done == p.total) std::fprintf(stderr, "\n");
  };
}

int run_batch_command(const BatchCommand::State& s, BatchTask task) {
  if (s.threads >= 0) set_thread_count(s.threads);
  BatchOptions o;
  o.task = task;
  o.dataset = s.dataset;
  o.out = s.out;
  o.inputs = expand_batch_inputs(s.inputs);
  if (!s.shard.empty()) std::tie(o.shard, o.shards) = parse_shard(s.shard);
  o.resume = s.resume;
  o.query.categorize = s.query.categorize();
  o.query.segment = s.query.segment();
  o.query.backend = s.query.backend;
  o.query.category = s.category;
  if (task == BatchTask::plan) {
    o.plan_task = parse_grasp_task(s.task);
    o.pipeline.completeness = s.completeness;
    o.pipeline.perception.viewpoint_filter = !s.no_filter;
    o.pipeline.categorize = o.query.categorize;
    o.pipeline.segment = o.query.segment;
    o.pipeline.backend = o.query.backend;
  }
  o.progress = batch_progress();
  const BatchSummary r = run_batch(o);
  const ProcessMemory m = process_memory();
  const int ran = int(r.items.size()) - r.resumed;
  std::printf(
      "batch %s: %zu inputs (shard %d/%d of %zu) on %d threads: %d ok (%d resumed), "
      "%d failed; %.2f s, %.2f inputs/s\n",
      std::string(to_string(task)).c_str(), r.items.size(), o.shard, o.shards, o.inputs.size(),
      thread_count(), r.ok, r.resumed, r.failed, r.seconds, r.seconds > 0 ? ran / r.seconds : 0.0);
  if (!o.dataset.empty())
    std::printf(
        "dataset %s: mapped and checked in %.3f s; %.1f MB of it resident here, %.1f MB "
        "counted to this process (the rest shared with other processes mapping it)\n",
        o.dataset.c_str(), r.dataset_open_s, r.dataset_memory.rss_mb, r.dataset_memory.pss_mb);
  std::printf("process memory: %.1f MB resident, peak %.1f MB\n", m.rss_mb, m.peak_rss_mb);
  int shown = 0;
  for (const BatchItem& item : r.items) {
    if (item.ok || ++shown > 5) continue;
    std::fprintf(stderr, "partgrasp: %s: %s: %s\n", item.input.c_str(), item.error_type.c_str(),
                 item.error_message.c_str());
  }
  if (r.failed > 5) std::fprintf(stderr, "partgrasp: ... %d more failed\n", r.failed - 5);
  std::printf("wrote %s and the results in %s\n", r.summary_file.string().c_str(),
              (o.out / "results").string().c_str());
  // 3 (bad input) when any input failed; summary.jsonl says which and why.
  return r.failed > 0 ? 3 : 0;
}

void add_common(CLI::App* c, BatchCommand::State& s, bool dataset_required) {
  auto* ds = c->add_option("--dataset", s.dataset, "The part dataset file");
  if (dataset_required) ds->required();
  c->add_option("--inputs", s.inputs,
                "Inputs: files, globs ('data/*.off.gz', quoted), list files (.txt, .list: one "
                "input per line) or builtin:/synth: names; several may be given")
      ->required()
      ->expected(1, -1);
  c->add_option("--out", s.out, "Output folder: results/*.json and summary.jsonl")->required();
  c->add_option("--shard", s.shard, "Run only shard I of N (I/N, 0-based): every N-th input");
  c->add_flag("--resume", s.resume, "Skip inputs whose result exists (retry failed ones)");
  c->add_option("--threads", s.threads, "Worker threads (0 = all cores; default: --threads)")
      ->check(CLI::NonNegativeNumber);
  s.query.add_to(c);
}

}  // namespace

BatchCommand::BatchCommand() : state_(std::make_unique<State>()) {}
BatchCommand::~BatchCommand() = default;

void BatchCommand::add_to(CLI::App& app) {
  State& s = *state_;
  s.batch = app.add_subcommand(
      "batch", "Run categorize, segment or plan over many inputs (sharded, resumable)");
  s.batch->require_subcommand(1);
  s.categorize = s.batch->add_subcommand("categorize", "Categorise every input cloud or mesh");
  add_common(s.categorize, s, true);
  s.segment = s.batch->add_subcommand("segment", "Segment every input cloud or mesh into parts");
  add_common(s.segment, s, true);
  s.segment->add_option("--category", s.category, "The category (default: categorise first)");
  s.plan = s.batch->add_subcommand("plan", "Plan a part grasp in every input scene file");
  add_common(s.plan, s, false);
  s.plan->add_option("--task", s.task, "CATEGORY:PART, e.g. cup:handle")->required();
  s.plan->add_option("--completeness", s.completeness, "Fraction of the scan path used")
      ->check(CLI::Range(0.01, 1.0))
      ->capture_default_str();
  s.plan->add_flag("--no-viewpoint-filter", s.no_filter, "Use every view of the test cloud");
}

int BatchCommand::run() {
  const State& s = *state_;
  if (s.categorize->parsed()) return run_batch_command(s, BatchTask::categorize);
  if (s.segment->parsed()) return run_batch_command(s, BatchTask::segment);
  if (s.plan->parsed()) return run_batch_command(s, BatchTask::plan);
  return -1;
}

}  // namespace partgrasp::cli
