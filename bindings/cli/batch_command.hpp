// `partgrasp batch categorize|segment|plan`: one task over many inputs, sharded and resumable
// (pipeline/batch/batch_run.hpp).
#pragma once

#include <memory>

#include <CLI/CLI.hpp>

namespace partgrasp::cli {

class BatchCommand {
 public:
  BatchCommand();
  ~BatchCommand();
  void add_to(CLI::App& app);
  // Runs when parsed and returns its exit code; -1 when not parsed.
  int run();
  struct State;  // defined in the .cpp

 private:
  std::unique_ptr<State> state_;
};

}  // namespace partgrasp::cli
