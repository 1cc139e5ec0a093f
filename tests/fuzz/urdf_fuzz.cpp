// libFuzzer harness: the URDF robot loader (parse_robot_urdf, pipeline/motion/urdf_robot.hpp):
// urdfdom's parser (as Debian built it, not instrumented) and partgrasp's checks and conversion
// of what it returns (instrumented).
#include "fuzz_support.hpp"
#include "partgrasp/pipeline/motion/urdf_robot.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  partgrasp::fuzz::expect_result_or_typed_error(
      [&] { partgrasp::parse_robot_urdf(partgrasp::fuzz::as_text(data, size), "robot.urdf"); });
  return 0;
}
