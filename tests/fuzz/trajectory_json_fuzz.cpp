// libFuzzer harness: the trajectory JSON reader (read_trajectory_json,
// pipeline/motion/trajectory.hpp), through a scratch file.
#include "fuzz_support.hpp"
#include "partgrasp/pipeline/motion/trajectory.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = partgrasp::fuzz::write_scratch("t.json", partgrasp::fuzz::as_text(data, size));
  partgrasp::fuzz::expect_result_or_typed_error([&] { partgrasp::read_trajectory_json(path); });
  return 0;
}
