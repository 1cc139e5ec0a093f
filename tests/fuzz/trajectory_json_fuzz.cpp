// libFuzzer harness: the trajectory JSON reader (parse_trajectory_json, which
// read_trajectory_json runs on the file's bytes; pipeline/motion/trajectory.hpp).
#include "fuzz_support.hpp"
#include "partgrasp/pipeline/motion/trajectory.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  partgrasp::fuzz::expect_result_or_typed_error(
      [&] { partgrasp::parse_trajectory_json(partgrasp::fuzz::as_text(data, size), "t.json"); });
  return 0;
}
