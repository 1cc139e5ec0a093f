// The perception commands of the CLI: perceive (scan, fuse, octree, clusters, viewpoint filter,
// optionally recognise) and eval scans.
#pragma once

#include <memory>

#include <CLI/CLI.hpp>

namespace partgrasp::cli {

class PerceptionCommands {
 public:
  PerceptionCommands();
  ~PerceptionCommands();
  void add_to(CLI::App& app);
  // Runs whichever of them was parsed and returns its exit code; -1 when none was.
  int run();

  struct State;  // defined in the .cpp

 private:
  std::unique_ptr<State> state_;
};

}  // namespace partgrasp::cli
