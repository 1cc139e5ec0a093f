// libFuzzer harness: the part dataset reader (parse_part_dataset,
// pipeline/recognition/part_dataset.hpp). This build defines
// FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION, so the reader skips the CRC-32 comparison and the
// fuzzer's mutations reach the tables behind it (every other check stays).
#include "fuzz_support.hpp"
#include "partgrasp/pipeline/recognition/part_dataset.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  partgrasp::fuzz::expect_result_or_typed_error(
      [&] { partgrasp::parse_part_dataset(partgrasp::fuzz::as_text(data, size), "ds.pgds"); });
  return 0;
}
