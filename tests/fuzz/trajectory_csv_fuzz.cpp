// libFuzzer harness: the trajectory CSV reader (parse_trajectory_csv, which
// read_trajectory_csv runs on the file's bytes; pipeline/motion/trajectory.hpp).
#include "fuzz_support.hpp"
#include "partgrasp/pipeline/motion/trajectory.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  partgrasp::fuzz::expect_result_or_typed_error(
      [&] { partgrasp::parse_trajectory_csv(partgrasp::fuzz::as_text(data, size), "t.csv"); });
  return 0;
}
