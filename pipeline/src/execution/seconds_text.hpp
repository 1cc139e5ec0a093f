// "1.25": a time in seconds to two decimals, for the executors' verdict sentences.
#pragma once

#include <cstdio>
#include <string>

namespace partgrasp {

inline std::string seconds_text(double t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", t);
  return buf;
}

}  // namespace partgrasp
