// `partgrasp recognize`: categorise and segment every object of a scene file.
#pragma once

#include <memory>

#include <CLI/CLI.hpp>

namespace partgrasp::cli {

class RecognizeCommand {
 public:
  RecognizeCommand();
  ~RecognizeCommand();
  void add_to(CLI::App& app);
  // Runs when parsed and returns its exit code; -1 when not parsed.
  int run();

  struct State;  // defined in the .cpp

 private:
  std::unique_ptr<State> state_;
};

}  // namespace partgrasp::cli
