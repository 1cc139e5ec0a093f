// The generated-data commands of the CLI: synth objects (labelled object families) and
// synth scene (tabletop scenes).
#pragma once

#include <memory>

#include <CLI/CLI.hpp>

namespace partgrasp::cli {

// Owns the commands' argument storage; main() keeps one alive while parsing and running.
class SynthCommands {
 public:
  SynthCommands();
  ~SynthCommands();
  void add_to(CLI::App& app);
  // Runs whichever of them was parsed and returns its exit code; -1 when none was.
  int run();

  struct State;  // defined in the .cpp

 private:
  std::unique_ptr<State> state_;
};

}  // namespace partgrasp::cli
