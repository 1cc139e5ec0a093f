// MuJoCo errors as exceptions. MuJoCo reports errors through mju_error, which by default prints,
// waits for Enter and exits the process. throw_on_mujoco_errors() installs, once per process,
// a handler that throws partgrasp::Error("MuJoCo: <message>") instead (libmujoco has unwind
// tables, so the exception crosses its C frames). A handler the program set itself is kept.
#pragma once

#include <mutex>
#include <string>

#include <mujoco/mujoco.h>

#include "partgrasp/engine/error.hpp"

namespace partgrasp {

inline void throw_on_mujoco_errors() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (mju_user_error == nullptr)
      mju_user_error = [](const char* message) { throw Error(std::string("MuJoCo: ") + message); };
  });
}

}  // namespace partgrasp
