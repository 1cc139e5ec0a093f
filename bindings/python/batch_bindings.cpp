// batch() and expand_inputs(): the batch runs of pipeline/batch/batch_run.hpp, with the same
// semantics as `partgrasp batch` — the unit of work that bindings/python/examples/dask_batch.py
// maps over shards on a Dask cluster.

#include <optional>
#include <string>
#include <vector>

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "bindings.hpp"
#include "partgrasp/engine/threads.hpp"
#include "partgrasp/pipeline/batch/batch_run.hpp"
#include "partgrasp/pipeline/recognition/categorizer.hpp"
#include "partgrasp/pipeline/recognition/segmenter.hpp"

namespace py = pybind11;
namespace fs = std::filesystem;
using namespace py::literals;

namespace partgrasp::python {

namespace {

py::dict item_dict(const BatchItem& item, BatchTask task) {
  py::dict d("input"_a = item.input, "status"_a = item.ok ? "ok" : "failed",
             "resumed"_a = item.resumed, "seconds"_a = item.seconds);
  d["result"] = item.ok ? py::object(py::str(item.result)) : py::object(py::none());
  if (item.ok) {
    d["error"] = py::none();
    d["category"] = item.category;
    if (task == BatchTask::plan) {
      d["success"] = item.plan_success;
      d["failure_cause"] =
          item.plan_success ? py::object(py::none()) : py::object(py::str(item.failure_cause));
    }
  } else {
    d["error"] = py::dict("type"_a = item.error_type, "message"_a = item.error_message);
  }
  return d;
}

py::dict batch(const std::string& task_name, const std::vector<std::string>& inputs,
               const fs::path& out, const std::optional<fs::path>& dataset, int shard, int shards,
               bool resume, std::optional<int> threads, const std::optional<std::string>& category,
               const std::optional<std::string>& plan_task, const std::string& backend,
               bool symmetric, const std::string& refine, double completeness,
               bool viewpoint_filter) {
  BatchOptions o;
  o.task = batch_task_from_string(task_name);
  o.dataset = dataset ? dataset->string() : "";
  o.out = out;
  o.shard = shard;
  o.shards = shards;
  o.resume = resume;
  o.query.categorize.distance = symmetric ? SetDistance::symmetric : SetDistance::oneway;
  o.query.segment.refine = refinement_from_string(refine);
  o.query.backend = backend;
  o.query.category = category.value_or("");
  if (o.task == BatchTask::plan) {
    if (!plan_task) raise_value_error("batch('plan', ...) needs plan_task='CATEGORY:PART'");
    o.plan_task = parse_grasp_task(*plan_task, "plan_task");
    o.pipeline.completeness = completeness;
    o.pipeline.perception.viewpoint_filter = viewpoint_filter;
    o.pipeline.categorize = o.query.categorize;
    o.pipeline.segment = o.query.segment;
    o.pipeline.backend = backend;
  }
  BatchSummary r;
  {
    py::gil_scoped_release release;
    if (threads) set_thread_count(*threads);
    o.inputs = expand_batch_inputs(inputs);
    r = run_batch(o);
  }
  py::list items;
  for (const BatchItem& item : r.items) items.append(item_dict(item, o.task));
  return py::dict("items"_a = items, "ok"_a = r.ok, "failed"_a = r.failed, "resumed"_a = r.resumed,
                  "seconds"_a = r.seconds, "dataset_open_s"_a = r.dataset_open_s,
                  "dataset_resident_mb"_a = r.dataset_memory.rss_mb,
                  "summary_file"_a = r.summary_file.string());
}

}  // namespace

void bind_batch(py::module_& m) {
  m.def("batch", &batch, "task"_a, "inputs"_a, "out"_a, "dataset"_a = py::none(), "shard"_a = 0,
        "shards"_a = 1, "resume"_a = false, "threads"_a = py::none(), "category"_a = py::none(),
        "plan_task"_a = py::none(), "backend"_a = "cpu", "symmetric"_a = false,
        "refine"_a = "graphcut", "completeness"_a = 1.0, "viewpoint_filter"_a = true,
        "Runs `partgrasp batch TASK` ('categorize', 'segment' or 'plan') in this process, with the "
        "same semantics: inputs are files, globs, list files (.txt, .list) or builtin:/synth: "
        "names; out/results/<name>.json per input, out/summary.jsonl (a shard: "
        "summary-<I>-of-<N>.jsonl); shard I of N takes every N-th input from I; resume skips "
        "inputs whose result exists. A failed input is recorded, not raised. Returns a dict: "
        "'items' (one per input of the shard, in order, as the summary lines: 'input', "
        "'status' ('ok'/'failed'), 'resumed', 'result' (relative path or None), 'error' "
        "({'type', 'message'} or None), 'category', and for plan 'success', 'failure_cause'), "
        "'ok', 'failed', 'resumed', 'seconds', 'dataset_open_s', 'dataset_resident_mb', "
        "'summary_file'. threads: set the process's thread count first (None: leave it). "
        "plan_task: 'CATEGORY:PART' for task 'plan'; dataset None builds the generated one.");
  m.def(
      "expand_inputs",
      [](const std::vector<std::string>& patterns) { return expand_batch_inputs(patterns); },
      "patterns"_a,
      "The inputs batch() runs for `patterns`, in order (globs sorted, list files read). Raises "
      "InvalidInput when a glob matches nothing or an input is listed twice.");
  m.def("batch_result_name", &batch_result_name, "input"_a,
        "The stem of an input's result file: results/<name>.json.");
}

}  // namespace partgrasp::python
