#include "partgrasp/pipeline/batch/batch_run.hpp"

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>

#include <fcntl.h>
#include <unistd.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <nlohmann/json.hpp>

#include "partgrasp/engine/atomic_file.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"
#include "partgrasp/engine/projector.hpp"
#include "partgrasp/engine/stopwatch.hpp"
#include "partgrasp/pipeline/plan/plan_report.hpp"
#include "partgrasp/pipeline/synth/object_families.hpp"
#include "partgrasp/pipeline/synth/scene.hpp"
#include "partgrasp/pipeline/synth/synth_dataset.hpp"

namespace fs = std::filesystem;

namespace partgrasp {

namespace {

// The most specific partgrasp error type, as users read it in the summary.
std::string error_type_name(const std::exception& e) {
  if (dynamic_cast<const ParseError*>(&e)) return "ParseError";
  if (dynamic_cast<const InvalidInput*>(&e)) return "InvalidInput";
  if (dynamic_cast<const Unavailable*>(&e)) return "Unavailable";
  if (dynamic_cast<const NoSolution*>(&e)) return "NoSolution";
  if (dynamic_cast<const Error*>(&e)) return "Error";
  if (dynamic_cast<const std::bad_alloc*>(&e)) return "OutOfMemory";
  return "InternalError";
}

// Test hook: PARTGRASP_TEST_ABORT_AFTER_RESULTS=N aborts the process right after its N-th result
// is in place, as a kill would (tests/cli/batch.cmake, the Dask test); with
// PARTGRASP_TEST_ABORT_ONCE=FILE only the process that first creates FILE does, so a retried
// shard runs through.
class AbortHook {
 public:
  AbortHook() {
    if (const char* n = std::getenv("PARTGRASP_TEST_ABORT_AFTER_RESULTS")) after_ = std::atoi(n);
    if (const char* f = std::getenv("PARTGRASP_TEST_ABORT_ONCE")) once_file_ = f;
  }
  void result_written() {
    if (after_ <= 0 || ++written_ != after_) return;
    if (!once_file_.empty()) {
      const int fd = ::open(once_file_.c_str(), O_CREAT | O_EXCL | O_WRONLY, 0644);
      if (fd < 0) return;  // another process took the abort already
      ::close(fd);
    }
    std::abort();
  }

 private:
  int after_ = 0;
  std::atomic<int> written_{0};
  std::string once_file_;
};

std::string summary_name(const BatchOptions& o) {
  if (o.shards == 1) return "summary.jsonl";
  return "summary-" + std::to_string(o.shard) + "-of-" + std::to_string(o.shards) + ".jsonl";
}

// What the summary needs from a result: read back from a result file on resume. Only the
// top-level fields named here are kept while parsing; a segment result's per-point arrays are
// skipped, not built.
void take_result_fields(const std::string& text, BatchTask task, BatchItem& item) {
  const auto keep_summary_fields = [](int depth, nlohmann::json::parse_event_t event,
                                      nlohmann::json& parsed) {
    if (depth != 1 || event != nlohmann::json::parse_event_t::key) return true;
    const std::string& key = parsed.get_ref<const std::string&>();
    return key == "category" || key == "task" || key == "success" || key == "failure_cause";
  };
  const nlohmann::json j = nlohmann::json::parse(text, keep_summary_fields);
  if (task == BatchTask::plan) {
    item.category = j.at("task").at("category").get<std::string>();
    item.plan_success = j.at("success").get<bool>();
    item.failure_cause =
        j.at("failure_cause").is_null() ? "" : j.at("failure_cause").get<std::string>();
  } else {
    item.category = j.at("category").get<std::string>();
  }
}

struct Runner {
  const BatchOptions& o;
  const PartDataset& ds;
  AbortHook& hook;

  // The result JSON of one input, with the summary's fields set in `item`; throws its error.
  std::string run_one(const std::string& input, BatchItem& item) const {
    if (o.task == BatchTask::plan) {
      PipelineOptions po = o.pipeline;
      po.progress = {};
      const PipelineResult r =
          Pipeline(ds, po).run(read_scene_file(input), fs::path(input).parent_path(), o.plan_task);
      item.category = o.plan_task.category;
      item.plan_success = r.success();
      item.failure_cause = r.failure_cause;
      return pipeline_result_json(r, po, input);
    }
    const QueryRun run = o.task == BatchTask::segment ? segment_query(ds, input, o.query)
                                                      : categorize_query(ds, input, o.query);
    item.category = ds.categories[run.category].name;
    return query_report_json(ds, run, input, o.dataset, o.query);
  }

  BatchItem item(const std::string& input) const {
    BatchItem item;
    item.input = input;
    const std::string name = batch_result_name(input);
    const std::string result = "results/" + name + ".json";
    const fs::path result_path = o.out / result,
                   error_path = o.out / ("results/" + name + ".error.json");
    const auto t0 = std::chrono::steady_clock::now();
    if (o.resume && fs::exists(result_path)) {
      try {
        take_result_fields(read_file_bytes(result_path), o.task, item);
        item.ok = item.resumed = true;
        item.result = result;
        return item;
      } catch (const std::exception&) {
        // Not a result this build wrote (results are renamed into place whole): run it again.
      }
    }
    try {
      const std::string json = run_one(input, item);
      write_atomically(result_path, [&](std::ostream& out) { out << json << "\n"; });
      std::error_code ignored;
      fs::remove(error_path, ignored);  // an earlier attempt's error
      item.ok = true;
      item.result = result;
    } catch (const std::exception& e) {
      item.ok = false;
      item.error_type = error_type_name(e);
      item.error_message = e.what();
      const nlohmann::json error = {{"input", input},
                                    {"error", {{"type", item.error_type}, {"message", e.what()}}}};
      try {
        write_atomically(error_path, [&](std::ostream& out) { out << error.dump(2) << "\n"; });
      } catch (const std::exception&) {
        // The summary still records it.
      }
    }
    item.seconds = seconds_since(t0);
    if (item.ok) hook.result_written();
    return item;
  }
};

}  // namespace

std::string_view to_string(BatchTask task) {
  switch (task) {
    case BatchTask::categorize:
      return "categorize";
    case BatchTask::segment:
      return "segment";
    case BatchTask::plan:
      return "plan";
  }
  return "?";
}

BatchTask batch_task_from_string(std::string_view name) {
  if (name == "categorize") return BatchTask::categorize;
  if (name == "segment") return BatchTask::segment;
  if (name == "plan") return BatchTask::plan;
  throw InvalidInput("batch task '" + std::string(name) +
                     "': expected categorize, segment or plan");
}

std::string batch_item_json(const BatchItem& item, BatchTask task) {
  nlohmann::json j = {{"input", item.input},
                      {"status", item.ok ? "ok" : "failed"},
                      {"resumed", item.resumed},
                      {"result", item.ok ? nlohmann::json(item.result) : nlohmann::json(nullptr)},
                      {"seconds", item.seconds}};
  j["error"] = item.ok ? nlohmann::json(nullptr)
                       : nlohmann::json{{"type", item.error_type}, {"message", item.error_message}};
  if (item.ok) {
    j["category"] = item.category;
    if (task == BatchTask::plan) {
      j["success"] = item.plan_success;
      j["failure_cause"] =
          item.plan_success ? nlohmann::json(nullptr) : nlohmann::json(item.failure_cause);
    }
  }
  return j.dump();
}

BatchSummary run_batch(const BatchOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  // The shard first: a bad --shard is refused before the dataset is opened.
  const std::vector<std::string> inputs = shard_inputs(o.inputs, o.shard, o.shards);
  if (o.dataset.empty() && o.task != BatchTask::plan)
    throw InvalidInput(std::string("batch ") + std::string(to_string(o.task)) +
                       ": a part dataset file is required (--dataset)");
  const std::string backend = o.task == BatchTask::plan ? o.pipeline.backend : o.query.backend;
  make_projector(backend);  // Unavailable now, not once per input

  BatchSummary summary;
  const auto t_open = std::chrono::steady_clock::now();
  std::optional<PartDataset> ds;
  if (!o.dataset.empty()) {
    ds = load_part_dataset(o.dataset);
  } else {
    ds = default_synth_dataset();
  }
  summary.dataset_open_s = seconds_since(t_open);
  if (o.task == BatchTask::plan) Pipeline(*ds, o.pipeline).check(o.plan_task);

  make_output_folder(o.out / "results");
  AbortHook hook;
  const Runner runner{o, *ds, hook};
  summary.items.resize(inputs.size());
  std::mutex progress_mutex;
  BatchProgress progress;
  progress.total = int(inputs.size());
  auto run_item = [&](std::size_t i) {
    summary.items[i] = runner.item(inputs[i]);
    const std::lock_guard lock(progress_mutex);
    ++progress.done;
    progress.failed += !summary.items[i].ok;
    progress.resumed += summary.items[i].resumed;
    progress.elapsed_s = seconds_since(t0);
    if (o.progress) o.progress(progress);
  };
  if (backend == "egl") {
    for (std::size_t i = 0; i < inputs.size(); ++i) run_item(i);
  } else {
    // One input per task: inputs take seconds each and differ widely, so no chunking.
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, inputs.size(), 1),
        [&](const tbb::blocked_range<std::size_t>& r) {
          for (std::size_t i = r.begin(); i != r.end(); ++i) run_item(i);
        },
        tbb::simple_partitioner());
  }

  if (!o.dataset.empty()) summary.dataset_memory = file_mapping_memory(o.dataset);
  std::string lines;
  for (const BatchItem& item : summary.items) {
    summary.ok += item.ok;
    summary.failed += !item.ok;
    summary.resumed += item.resumed;
    lines += batch_item_json(item, o.task) + "\n";
  }
  summary.summary_file = o.out / summary_name(o);
  write_atomically(summary.summary_file, [&](std::ostream& out) { out << lines; });
  summary.seconds = seconds_since(t0);
  return summary;
}

}  // namespace partgrasp
