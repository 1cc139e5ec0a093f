// libFuzzer harness: the PLY cloud reader (parse_cloud, engine/cloud_io.hpp) on arbitrary bytes,
// with the options that reach the most code: missing normals allowed, invalid points skipped.
#include "fuzz_support.hpp"
#include "partgrasp/engine/cloud_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  partgrasp::CloudReadOptions options;
  options.allow_missing_normals = (size % 2) == 0;
  options.skip_invalid_points = (size % 3) == 0;
  partgrasp::fuzz::expect_result_or_typed_error([&] {
    partgrasp::parse_cloud(partgrasp::fuzz::as_text(data, size), ".ply", "fuzz.ply", options);
  });
  return 0;
}
