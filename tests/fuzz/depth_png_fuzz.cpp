// libFuzzer harness: the 16-bit depth PNG reader (read_depth_png, engine/depth_png.hpp), through
// a scratch file. OpenCV's decoder is not instrumented; what is fuzzed is our checking of what it
// returns.
#include "fuzz_support.hpp"
#include "partgrasp/engine/depth_png.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = partgrasp::fuzz::write_scratch("d.png", partgrasp::fuzz::as_text(data, size));
  partgrasp::fuzz::expect_result_or_typed_error([&] { partgrasp::read_depth_png(path); });
  return 0;
}
