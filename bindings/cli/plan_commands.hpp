// The end-to-end commands of the CLI: plan (scan or read data, recognise, grasp, plan, execute),
// demo (plan on a generated scene, the README's main job) and eval grasps (the paper's trials).
#pragma once

#include <memory>

#include <CLI/CLI.hpp>

namespace partgrasp::cli {

class PlanCommands {
 public:
  PlanCommands();
  ~PlanCommands();
  // Call after RecognitionCommands::add_to (it adds `eval grasps` to its `eval`).
  void add_to(CLI::App& app);
  // Runs whichever of them was parsed and returns its exit code; -1 when none was.
  int run();

  struct State;  // defined in the .cpp

 private:
  std::unique_ptr<State> state_;
};

}  // namespace partgrasp::cli
