// Batch runs: one task (categorize, segment, plan) over many inputs, robustly and resumably, on
// one machine — and, through the Python module, as the unit of work a distributed engine (Dask)
// maps over shards (architecture.md §11). partgrasp grows no scheduler of its own.
//
// Layout of the output folder DIR:
//   DIR/results/<name>.json        one result per input (what `partgrasp categorize|segment
//                                  --json` or `partgrasp plan` writes), written atomically;
//   DIR/results/<name>.error.json  the error of an input that failed (type and message);
//   DIR/summary.jsonl              one line per input of the run, in input order; a shard writes
//                                  DIR/summary-<I>-of-<N>.jsonl instead, so that shards can share
//                                  DIR. <name> is batch_result_name(input).
// A failed input is recorded and the batch goes on. With `resume`, an input whose result exists
// is not run again (its summary line says "resumed"); failed ones are retried. Results are
// renamed into place complete, so a killed batch resumes cleanly.
#pragma once

#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "partgrasp/engine/process_memory.hpp"
#include "partgrasp/pipeline/execution/executor.hpp"
#include "partgrasp/pipeline/plan/pipeline.hpp"
#include "partgrasp/pipeline/recognition/query_report.hpp"

namespace partgrasp {

enum class BatchTask { categorize, segment, plan };
std::string_view to_string(BatchTask task);
BatchTask batch_task_from_string(std::string_view name);  // InvalidInput naming the three

struct BatchProgress {
  int done = 0, failed = 0, resumed = 0, total = 0;  // done counts failed and resumed too
  double elapsed_s = 0;
};

struct BatchOptions {
  BatchTask task = BatchTask::segment;
  // The part dataset file (memory-mapped, shared by all threads and processes). Empty: plan only,
  // a dataset of generated objects built in memory (as `partgrasp plan` without --dataset).
  std::string dataset;
  std::vector<std::string> inputs;  // expanded (expand_batch_inputs), before sharding
  std::filesystem::path out;
  int shard = 0, shards = 1;  // this run takes inputs i with i % shards == shard
  bool resume = false;
  QueryOptions query;        // categorize, segment
  GraspTask plan_task;       // plan: "grasp the <category> by its <part>"
  PipelineOptions pipeline;  // plan (its progress callback is not used)
  // Called after every input, from whichever thread finished it (serialised).
  std::function<void(const BatchProgress&)> progress;
};

struct BatchItem {
  std::string input;
  std::string result;  // the result file, relative to the output folder ("" when it failed)
  bool ok = false;
  bool resumed = false;  // the result existed already (resume)
  std::string error_type, error_message;
  std::string category;  // categorize, segment: the category; plan: the task's
  bool plan_success = false;
  std::string failure_cause;  // plan: why the task failed ("" on success)
  double seconds = 0;
};

struct BatchSummary {
  std::vector<BatchItem> items;  // this shard's inputs, in input order
  int ok = 0, failed = 0, resumed = 0;
  double seconds = 0;            // the whole run
  double dataset_open_s = 0;     // mapping and checking the dataset file
  ProcessMemory dataset_memory;  // the dataset file's mapping at the end of the run
  std::filesystem::path summary_file;
};

// Runs the shard's inputs, in parallel over inputs (thread_count() threads; one input at a time
// with the EGL backend, whose contexts are per thread), and writes the results and the summary.
// The results do not depend on the thread count. Throws, before running anything, for a missing
// or damaged dataset (ParseError), a projection backend that is not available (Unavailable), a
// shard outside 0..shards-1, or a plan task the dataset cannot do (InvalidInput); the inputs' own
// errors are recorded instead.
BatchSummary run_batch(const BatchOptions& options);

// The inputs named by `patterns`, in order, each pattern being: "builtin:NAME" or
// "synth:CATEGORY:SEED" (as is); a glob with * ? or [ (its matches, sorted; InvalidInput when
// none); a list file ending in .txt or .list (one input per line, # comments; relative paths are
// taken from the working directory, as `find` writes them); or else one input path. InvalidInput
// when an input is listed twice.
std::vector<std::string> expand_batch_inputs(std::span<const std::string> patterns);

// The inputs of shard `shard` of `shards`: every shards-th, starting at `shard`.
std::vector<std::string> shard_inputs(std::span<const std::string> inputs, int shard, int shards);

// "<file name without format and .gz extensions, other characters than [A-Za-z0-9._-] as _>-
// <8 hex digits of a hash of the whole input>": stable, so a resumed or retried run finds it.
std::string batch_result_name(const std::string& input);

// One line of summary.jsonl (without the newline).
std::string batch_item_json(const BatchItem& item, BatchTask task);

}  // namespace partgrasp
