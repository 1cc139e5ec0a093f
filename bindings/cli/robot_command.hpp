// `partgrasp robot`: inspect a robot (built-in or URDF), export the built-in URDF, and run its
// forward and inverse kinematics from the command line.
#pragma once

#include <memory>

#include <CLI/CLI.hpp>

namespace partgrasp::cli {

class RobotCommand {
 public:
  RobotCommand();
  ~RobotCommand();
  void add_to(CLI::App& app);
  // Runs when parsed and returns its exit code; -1 when not parsed.
  int run();

  struct State;  // defined in the .cpp

 private:
  std::unique_ptr<State> state_;
};

}  // namespace partgrasp::cli
